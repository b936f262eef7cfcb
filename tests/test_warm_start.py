"""Warm starts and their refusals, and compare_runs on direct-backend run folders.

``test_manager.cli.run_campaign.main`` runs in-process (the command line's code without the
interpreter start-up), on the direct backend: a warm start is decided
before any backend runs, and the direct backend's runs are bit-identical
to the DDS graph's (tests/test_campaign_e2e.py). Re-scoring on recorded
MCAP files is covered with real DDS campaigns in tests/test_campaign_e2e.py.
"""
from __future__ import annotations

import json
import shutil

import pytest

from campaign_util import E2E_CAMPAIGN, ROOT, checkout, journal, run_cli, run_dir_of
from test_manager.analysis.compare import verdict_change
from test_manager.cli import compare_runs, run_campaign


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    return run_cli(run_campaign, ["--backend", "direct", "--fail-on", "none", *argv], capsys)


@pytest.fixture(scope="module")
def earlier(tmp_path_factory):
    """A finished campaign: e2e.yaml on the direct backend (3 runs)."""
    out = tmp_path_factory.mktemp("earlier")
    code = run_campaign.main(["--backend", "direct", "--fail-on", "none", "--campaign",
                              str(E2E_CAMPAIGN), "--out", str(out)], checkout())
    assert code == 0
    return next(out.iterdir())


def _campaign(tmp_path, old: str, new: str):
    path = tmp_path / "campaign.yaml"
    text = E2E_CAMPAIGN.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    return path


def test_a_warm_start_takes_over_the_earlier_runs_and_survives_a_resume(earlier, tmp_path,
                                                                        capsys):
    bigger = _campaign(tmp_path, "budget: 3", "budget: 5")
    code, out, err = _run(capsys, "--campaign", str(bigger), "--out", str(tmp_path / "out"),
                          "--warm-start", str(earlier))
    assert code == 0, err
    assert f"warm start: 3 runs of {earlier}" in out
    run_dir = run_dir_of(out)
    summary = json.loads((run_dir / "summary.json").read_text())
    safety = next(e for e in summary["entries"] if e["requirement"] == "safety")
    # 3 earlier observations + 2 new runs = the budget of 5; nothing simulated twice.
    assert safety["simulations"] == 5 and len(journal(run_dir)) == 2
    earlier_points = [r["parameters"] for r in journal(earlier)]
    assert not [r for r in journal(run_dir) if r["parameters"] in earlier_points]
    assert summary["provenance"]["warm_start"]["runs"] == 3
    assert "| warm start | 3 earlier runs of" in (run_dir / "report.md").read_text()
    # The folder is self-contained: it resumes (replays) without its source.
    moved = tmp_path / "moved"
    shutil.move(str(earlier), moved)
    try:
        code, out, err = _run(capsys, "--resume", str(run_dir))
        assert code == 0, err
    finally:
        shutil.move(str(moved), earlier)


def test_a_warm_start_from_other_simulator_settings_is_refused(earlier, tmp_path, capsys):
    campaign = _campaign(tmp_path, "sim: {ca_timeout: 10.0}",
                         "sim: {ca_timeout: 10.0, sample_period: 0.2}")
    code, _out, err = _run(capsys, "--campaign", str(campaign), "--out", str(tmp_path / "out"),
                           "--warm-start", str(earlier))
    assert code == 2 and "simulator settings" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_a_changed_requirement_definition_is_not_warm_started(earlier, tmp_path, capsys):
    campaign = _campaign(tmp_path, "always (d >= 1000)", "always (d >= 900)")
    code, out, err = _run(capsys, "--campaign", str(campaign), "--out", str(tmp_path / "out"),
                          "--warm-start", str(earlier))
    assert code == 0, err
    run_dir = run_dir_of(out)
    told = [json.loads(line) for line in
            (run_dir / "warm_start.jsonl").read_text().splitlines()[1:]]
    assert [sorted(r["robustness"]) for r in told] == [["safety"]] * 3
    summary = json.loads((run_dir / "summary.json").read_text())
    wide = next(e for e in summary["entries"] if e["requirement"] == "wide_berth")
    # Its own first run falsifies it: a new observation, not an earlier one.
    assert wide["verdict"] == "FALSIFIED" and wide["counterexample"]["run_id"] == "case1-0001"


def test_a_changed_scenario_file_is_not_warm_started_and_a_resume_keeps_its_copy(
        earlier, tmp_path, capsys, monkeypatch):
    library = tmp_path / "scenarios"
    shutil.copytree(ROOT / "scenarios", library)
    (radial,) = library.rglob("case1_radial.yaml")
    radial.write_text(radial.read_text() + "# edited\n")  # any byte counts
    monkeypatch.setenv("AUTOSIM_SCENARIOS", str(library))
    code, _out, err = _run(capsys, "--campaign", str(E2E_CAMPAIGN), "--out",
                           str(tmp_path / "out"), "--warm-start", str(earlier))
    assert code == 2 and "unchanged scenario file" in err
    copy = tmp_path / "copy"
    shutil.copytree(earlier, copy)
    before = (copy / "provenance.json").read_text()
    code, _out, err = _run(capsys, "--resume", str(copy))
    # A run folder holds its own scenario copies: a resume runs those, never the
    # edited library file, so it cannot mix two scenarios and is accepted.
    assert code != 2 and "changed" not in err, err
    assert "# edited" not in (copy / "scenarios" / "case1.yaml").read_text()
    assert (copy / "provenance.json").read_text() == before


def test_a_warm_start_needs_a_known_and_equal_ca_version(earlier, tmp_path, capsys):
    argv = ["--campaign", str(E2E_CAMPAIGN), "--out", str(tmp_path / "out"), "--backend",
            "dds", "--warm-start", str(earlier), "--ca", "external"]
    code, _out, err = _run(capsys, *argv)
    assert code == 2 and "the CA version is unknown" in err
    code, _out, err = _run(capsys, *argv, "--ca-version", "acme-ca 2.1")
    assert code == 2 and "observations are of CA bcmpc@sha256:" in err
    assert "this campaign tests external:acme-ca 2.1" in err
    unrecorded = tmp_path / "old"
    shutil.copytree(earlier, unrecorded)
    (unrecorded / "provenance.json").unlink()
    code, _out, err = _run(capsys, "--campaign", str(E2E_CAMPAIGN), "--out",
                           str(tmp_path / "out"), "--warm-start", str(unrecorded))
    assert code == 2 and "records no CA version" in err
    assert not (tmp_path / "out").exists()


def test_a_run_folder_is_not_resumed_under_another_ca(earlier, tmp_path, capsys):
    copy = tmp_path / "copy"
    shutil.copytree(earlier, copy)
    record = json.loads((copy / "provenance.json").read_text())
    (copy / "provenance.json").write_text(json.dumps({**record, "ca": "bcmpc@sha256:0ther"}))
    code, _out, err = _run(capsys, "--resume", str(copy))
    assert code == 2 and "one campaign's runs come from one system" in err


def test_verdict_changes_are_ordered():
    assert verdict_change("VERIFIED", "FALSIFIED") == "regressed"
    assert verdict_change("INCONCLUSIVE", "FALSIFIED") == "regressed"
    assert verdict_change("VERIFIED", "INCONCLUSIVE") == "regressed"
    assert verdict_change("FALSIFIED", "VERIFIED") == "improved"
    assert verdict_change("VERIFIED", "RUNNING") == "undecided"
    assert verdict_change("VERIFIED", None) == "only in A"
    assert verdict_change("FALSIFIED", "FALSIFIED") == "same"


def test_compare_runs_refuses_folders_of_other_campaigns(earlier, tmp_path, capsys):
    other = tmp_path / "other"
    shutil.copytree(earlier, other)
    text = (other / "campaign.yaml").read_text().replace("campaign: e2e", "campaign: e2f")
    (other / "campaign.yaml").write_text(text)
    assert compare_runs.main([str(earlier), str(other)], checkout()) == 2
    assert "compare two runs of the same campaign" in capsys.readouterr().err
    assert compare_runs.main([str(earlier), str(tmp_path)], checkout()) == 2
    assert "has no campaign.yaml" in capsys.readouterr().err
