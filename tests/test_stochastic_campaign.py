"""A stochastic campaign end to end: run_campaign with the stochastic claim (issue 24).

``tests/data/stochastic.yaml`` (Case 1 with the typical coastal perception,
two runs of a point when it is first asked, 8 runs) runs in this process on
the direct backend (the DDS identity of seeded repetitions is
``tests/test_perception_e2e.py``'s). Checked against the journal, read as
plain JSON:

- every run is seeded with ``vessel_sim.core.run_seed(campaign seed, run key,
  point, repetition)``, the repetitions of a point are 0, 1, … in journal
  order, no (point, repetition) is run twice, and some point was run again;
- a run simulated again from its journal line's seed gives its robustness;
- the summary and the report state the Verified (p, δ) claim in words and
  its verdict: safety Inconclusive, with the points where the bound is not
  met and where the runs went; wide_berth (every run violates it)
  Falsified, with its run's repetition and the violation probability at its
  point;
- a campaign cut off after some runs and resumed journals exactly the
  uninterrupted campaign's runs; with two workers the same properties hold;
- the repeated ground truth of the case (``scripts/ground_truth.py
  --repetitions``) holds the very runs the campaign journals.
"""
from __future__ import annotations

import json
import shutil
from collections import Counter

import numpy as np
import pytest

from campaign_util import ROOT, checkout, journal, run_cli, run_dir_of
from stl_monitor.core.requirements import requirements_from_spec
from test_manager.analysis.replay import resimulate
from test_manager.cli import run_campaign
from test_manager.orchestration.composition import (complete_parameters, load_run_campaign,
                                                    requirement_specs)
from vessel_sim.core import run_seed

CAMPAIGN = ROOT / "tests" / "data" / "stochastic.yaml"
#: The run fields that make a run (timings and run files differ between runs).
FIELDS = ("run_id", "case", "run_key", "parameters", "robustness", "status", "samples", "seed",
          "repetition")


def _campaign(capsys, out, *extra: str):
    code, stdout, stderr = run_cli(run_campaign, [
        "--campaign", str(CAMPAIGN), "--out", str(out), "--backend", "direct",
        "--fail-on", "none", *extra], capsys)
    assert code == 0, stdout + stderr
    return run_dir_of(stdout)


@pytest.fixture(scope="module")
def once(tmp_path_factory):
    """The campaign's run folder, run once with one worker."""
    out = tmp_path_factory.mktemp("stochastic")
    code = run_campaign.main(["--campaign", str(CAMPAIGN), "--out", str(out), "--backend",
                              "direct", "--fail-on", "none"], checkout())
    assert code == 0
    (run_dir,) = [path for path in out.iterdir() if path.is_dir()]
    return run_dir


def _fields(records):
    return [{k: r[k] for k in FIELDS} for r in records]


def _check_repetitions(records, campaign_seed: int) -> None:
    assert records and all(r["status"] == "valid" for r in records)
    seen = Counter()
    for record in records:
        point = tuple(sorted(record["parameters"].items()))
        assert record["repetition"] == seen[point], record  # 0, 1, … in journal order
        seen[point] += 1
        assert record["seed"] == run_seed(campaign_seed, record["run_key"],
                                          record["parameters"], record["repetition"])
    assert len({r["seed"] for r in records}) == len(records)
    assert max(seen.values()) >= 2, seen  # some point was run again, with another seed


def test_every_run_has_the_seed_of_its_point_and_repetition(once):
    config = load_run_campaign(once)
    records = journal(once)
    assert len(records) == config.budget
    _check_repetitions(records, config.seed)
    # Two runs of one point differ (random perception), so the claim has spread to model.
    by_point: dict[tuple, set] = {}
    for record in records:
        by_point.setdefault(tuple(record["parameters"].items()), set()).add(
            record["robustness"]["safety"])
    assert any(len(values) > 1 for values in by_point.values())


def test_a_run_simulated_again_from_its_journal_seed_gives_its_robustness(once):
    config = load_run_campaign(once)
    requirements = requirements_from_spec(requirement_specs(config))
    record = next(r for r in journal(once) if r["repetition"] == 1)
    case = config.case(record["case"])
    again, valid = resimulate(
        case.scenario, complete_parameters(case, case.scenario_parameters(record["parameters"])),
        requirements, sample_period=config.sim.sample_period, ca_period=config.sim.ca_period,
        run_id=record["run_id"], scenario_source=case.scenario_text, seed=record["seed"])
    assert valid and dict(again.final) == record["robustness"]


def test_the_summary_states_the_stochastic_verdict(once):
    summary = json.loads((once / "summary.json").read_text())
    entry, falsified = summary["entries"]
    # Eight runs cannot bound a violation probability of 0.01 at five points.
    assert entry["verdict"] == "INCONCLUSIVE"
    assert "exceeds p = 0.01" in entry["detail"]
    violation = entry["violation"]
    assert (violation["violation_probability"], violation["delta"]) == (0.01, 0.05)
    assert violation["unmet_count"] >= 1 and violation["max_upper"] > 0.01
    runs = Counter(tuple(r["parameters"].items()) for r in journal(once))
    assert {tuple(p["point"].items()): p["runs"] for p in violation["most_runs"]} == \
        {point: n for point, n in runs.items()
         if point in {tuple(p["point"].items()) for p in violation["most_runs"]}}
    report = (once / "report.md").read_text()
    assert "## Violation probability" in report
    assert ("- A Verified (0.01, 0.05) claim for case1 / safety: under the model, at every grid "
            "point a run violates the requirement with probability at most p = 0.01, except "
            "with probability δ = 0.05: not made: the bound exceeds p at "
            f"{violation['unmet_count']} grid point(s).") in report
    # wide_berth: its first run violates; the counterexample names its repetition, and the
    # violation probability at its point from its runs (one of one) and from the model.
    assert falsified["requirement"] == "wide_berth" and falsified["verdict"] == "FALSIFIED"
    first = journal(once)[0]
    assert falsified["counterexample"]["run_id"] == first["run_id"]
    assert falsified["counterexample"]["repetition"] == first["repetition"] == 0
    at = falsified["violation"]["counterexample"]
    assert (at["point"], at["violations"], at["runs"]) == (first["parameters"], 1, 1)
    low, high = at["interval"]
    assert 0 < low < 1 == high
    assert (f"Repetition 0 of its point (its seed replays it exactly). There 1 of 1 runs "
            f"violated: the violation probability is 1 from those runs (Clopper–Pearson "
            f"{100 * at['confidence']:g} %: {low:.3g}–1)") in report
    assert "Verified (0.01, 0.05) claim for case1 / wide_berth" in report
    assert "refuted by a violating run (its seed reproduces it)" in report


def test_a_resumed_campaign_repeats_no_run(once, tmp_path, capsys):
    full = journal(once)
    cut = tmp_path / "cut"
    shutil.copytree(once, cut)
    for name in ("summary.json", "report.md"):
        (cut / name).unlink()
    shutil.rmtree(cut / "figures")
    lines = (once / "journal.jsonl").read_text().splitlines()
    kept = 3  # the second repetition of the first point is journaled, its third run not
    (cut / "journal.jsonl").write_text("\n".join(lines[:1 + kept]) + "\n")
    code, stdout, stderr = run_cli(run_campaign, ["--resume", str(cut), "--backend", "direct",
                                                  "--fail-on", "none"], capsys)
    assert code == 0, stdout + stderr
    assert f"resumed: replayed {kept} journaled runs" in stdout
    assert _fields(journal(cut)) == _fields(full)


def test_a_resume_whose_journal_numbers_a_repetition_otherwise_is_refused(once, tmp_path,
                                                                          capsys):
    cut = tmp_path / "cut"
    shutil.copytree(once, cut)
    lines = (once / "journal.jsonl").read_text().splitlines()
    second = json.loads(lines[2])
    assert second["repetition"] == 0
    second["repetition"] = 1
    (cut / "journal.jsonl").write_text("\n".join([*lines[:2], json.dumps(second)]) + "\n")
    code, _stdout, stderr = run_cli(run_campaign, ["--resume", str(cut), "--backend", "direct"],
                                    capsys)
    assert code == 2
    assert "journal record 2 (run 'case1-0002') is repetition 1 of its point, but here that " \
           "run is repetition 0" in stderr


def test_two_workers_seed_every_repetition_too(once, tmp_path, capsys):
    run_dir = _campaign(capsys, tmp_path, "--workers", "2")
    records = journal(run_dir)
    assert len(records) == load_run_campaign(once).budget
    _check_repetitions(records, load_run_campaign(once).seed)


def test_a_repeated_ground_truth_holds_the_campaign_s_runs(once, tmp_path, capsys):
    """scripts/ground_truth.py --repetitions 2 of the campaign's case: every run a
    seeded repetition, the same run (seed, robustness) a shared-mode campaign
    journals for that point and repetition; a checkpointed partial file is
    continued, and the options are checked."""
    from test_manager.cli import ground_truth as ground_truth_cli
    from test_manager.studies import repeated_truth as rt

    args = ["case1", "--campaign", str(CAMPAIGN), "--out", str(tmp_path), "--workers", "1"]
    code, _out, err = run_cli(ground_truth_cli, [*args, "--repetitions", "2",
                                                 "--checkpoint", "3"], capsys)
    assert code == 0, err
    truth = rt.load(tmp_path / "case1-repeated.npz")
    assert truth.repetitions == 2 and truth.complete and truth.valid.all()
    assert truth.requirements == ("safety", "wide_berth")
    config = load_run_campaign(once)
    for record in journal(once):
        if record["repetition"] >= 2:
            continue
        index = truth.case.index_of(record["parameters"])
        assert truth.seed(index, record["repetition"]) == record["seed"]
        for name, value in record["robustness"].items():
            assert truth.runs(name)[index, record["repetition"]] == pytest.approx(value,
                                                                                 abs=1e-6)
    assert truth.metadata["campaign_seed"] == config.seed
    assert not (tmp_path / "case1-repeated.partial.npz").exists()
    # A partial file with some runs done is continued: only the rest is simulated.
    truth.done[2:] = False
    rt.save(truth, tmp_path / "case1-repeated.partial.npz")
    (tmp_path / "case1-repeated.npz").unlink()
    code, _out, err = run_cli(ground_truth_cli, [*args, "--repetitions", "2"], capsys)
    assert code == 0, err
    assert f"{2 * truth.case.n_points} runs, 4 already done" in err
    again = rt.load(tmp_path / "case1-repeated.npz")
    assert np.array_equal(again.robustness, truth.robustness)
    for extra, message in ([[], "case 'case1' is stochastic (every run of a point differs): "
                                "give --repetitions R"],
                           [["--repetitions", "0"], "--repetitions must be >= 1, got 0"],
                           [["--repetitions", "2", "--plot"], "--repetitions takes neither"]):
        code, _out, err = run_cli(ground_truth_cli, [*args, *extra], capsys)
        assert code == 2 and message in err, err
    deterministic = ["case1", "--out", str(tmp_path), "--repetitions", "2"]
    code, _out, err = run_cli(ground_truth_cli, deterministic, capsys)
    assert code == 2 and "case 'case1' is deterministic" in err, err
