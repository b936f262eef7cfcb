"""The run folder (test_manager.runs.run_folder) and its atomic write (runs.atomic):
a new folder is complete or absent, resumes and warm starts are checked against
its provenance, and a folder reads back as its campaign ran (no simulator)."""
from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import pytest

import campaign_texts as texts
from test_manager.orchestration.composition import load_bench_campaign, load_run_campaign
from test_manager.runs import atomic, run_folder
from test_manager.runs.journal import Journal, RunRecord
from test_manager.runs.run_folder import (Provenance, RunFolder, RunFolderError, WarmStart,
                                          WarmStartError)

TEXT = texts.campaign("folder-test", budget=3, cases=[
    texts.radial(-40, 40, 40, 40, fixed={"duration": 60, "time_to_collision": 40})])
PROVENANCE = Provenance(ca="bcmpc@sha256:1", bench="sha256:2",
                        scenarios={"case1_radial": "sha256:3"})


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "campaign.yaml"
    path.write_text(TEXT)
    return load_bench_campaign(path)


def test_a_new_folder_holds_its_campaign_scenarios_and_provenance(tmp_path, config,
                                                                  monkeypatch):
    monkeypatch.setattr(run_folder.time, "strftime", lambda _format: "20260102-030405")
    folder = RunFolder.create(tmp_path / "out", config, campaign=TEXT, provenance=PROVENANCE)
    assert folder.path == (tmp_path / "out" / "folder-test-20260102-030405").resolve()
    assert folder.campaign.read_text() == TEXT
    assert folder.scenarios.is_dir() and folder.scenario_folder() == folder.scenarios
    assert (folder.scenarios / "radial.yaml").read_text() == config.cases[0].scenario_text
    assert folder.read_provenance() == PROVENANCE
    assert json.loads(folder.provenance.read_text())["provenance"] == 1
    assert load_run_campaign(folder.path).fingerprint() == config.fingerprint()
    # A second folder in the same second gets a name of its own.
    again = RunFolder.create(tmp_path / "out", config, campaign=TEXT, provenance=PROVENANCE)
    assert again.path.name == "folder-test-20260102-030405-2"
    assert not list(tmp_path.rglob("*.tmp"))


def test_a_folder_that_cannot_take_its_files_is_removed(tmp_path, config, monkeypatch):
    real_write = run_folder.write_atomic

    def full_disk(path: Path, data: bytes | str) -> None:
        if path.name == "campaign.yaml":
            raise OSError(28, "No space left on device")
        real_write(path, data)

    monkeypatch.setattr(run_folder, "write_atomic", full_disk)
    with pytest.raises(RunFolderError, match=r"cannot write .*folder-test-.*/campaign.yaml: "
                                             r"No space left on device"):
        RunFolder.create(tmp_path / "out", config, campaign=TEXT, provenance=PROVENANCE)
    assert list((tmp_path / "out").iterdir()) == []
    (tmp_path / "file").write_text("in the way\n")
    with pytest.raises(RunFolderError, match="cannot create the run folder"):
        RunFolder.create(tmp_path / "file", config, campaign=TEXT, provenance=PROVENANCE)


def test_a_resume_is_refused_under_another_system(tmp_path, config):
    folder = RunFolder.create(tmp_path, config, campaign=TEXT, provenance=PROVENANCE)
    folder.check_resume(PROVENANCE)
    RunFolder(tmp_path / "old").check_resume(PROVENANCE)  # made before provenance: passes
    edited = replace(PROVENANCE, scenarios={"case1_radial": "sha256:4"})
    with pytest.raises(RunFolderError, match=r"holds runs of CA bcmpc@sha256:1 on bench "
                                             r"sha256:2; .*the scenario file\(s\) case1_radial "
                                             r"changed"):
        folder.check_resume(edited)
    with pytest.raises(RunFolderError, match="this is CA an unknown version"):
        folder.check_resume(replace(PROVENANCE, ca=None))


def test_a_warm_start_takes_only_the_same_systems_runs(tmp_path, config):
    folder = RunFolder.create(tmp_path, config, campaign=TEXT, provenance=PROVENANCE)
    case = config.cases[0]
    with Journal.open(folder.journal, config.fingerprint(), campaign=config.name) as journal:
        for k, theta in enumerate((-40.0, 0.0), start=1):
            journal.append(RunRecord(run_id=f"radial-{k:04d}", case="radial",
                                     run_key=case.name, parameters={"theta": theta},
                                     robustness={"safety": 0.5, "mission": 0.25},
                                     status="valid"))
    start = folder.warm_start_for(config, config, PROVENANCE)
    assert [r.parameters["theta"] for r in start.records] == [-40.0, 0.0]
    assert start.records[0].run_id == f"{folder.path.name}/radial-0001"
    for other, message in ((replace(PROVENANCE, ca="bcmpc@sha256:9"), "a warm start needs "
                                                                      "the very same CA"),
                           (replace(PROVENANCE, ca=None), "the CA version is unknown"),
                           (replace(PROVENANCE, bench="sha256:9"), "other simulator/monitor")):
        with pytest.raises(WarmStartError, match=message):
            folder.warm_start_for(config, config, other)
    with pytest.raises(WarmStartError, match="provenance.json is missing"):
        RunFolder(tmp_path / "old").warm_start_for(config, config, PROVENANCE)
    # The selection becomes the new folder's warm_start.jsonl, read back by load().
    seeded = RunFolder.create(tmp_path, config, campaign=TEXT, provenance=PROVENANCE,
                              earlier=WarmStart(folder, config, start.records))
    Journal.open(seeded.journal, config.fingerprint(), campaign=config.name).close()
    loaded = seeded.load(config)
    record = loaded.record_of("radial", "safety", {"theta": 0.0})
    assert record.run_id == f"{folder.path.name}/radial-0002"
    assert loaded.case("radial") == case and loaded.journal.records == ()


def test_a_folder_reads_back_only_with_its_own_journal(tmp_path, config):
    folder = RunFolder.create(tmp_path, config, campaign=TEXT, provenance=PROVENANCE)
    with pytest.raises(RunFolderError, match=r"is not a campaign run folder: its journal "
                                             r"journal.jsonl is missing"):
        folder.load(config)
    Journal.open(folder.journal, "sha256:other", campaign="other").close()
    with pytest.raises(RunFolderError, match=r"belongs to campaign 'other' \(sha256:other\)"):
        folder.load(config)


def test_an_atomic_write_keeps_the_old_file_when_it_fails(tmp_path, monkeypatch):
    path = tmp_path / "summary.json"
    atomic.write_atomic(path, "old\n")
    fsynced = []
    real_fsync = os.fsync
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: (fsynced.append(fd), real_fsync(fd)))
    atomic.write_atomic(path, b"new\n")
    assert path.read_text() == "new\n" and len(fsynced) == 2  # the file, then its folder

    def crash(_source: object, _target: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", crash)
    with pytest.raises(OSError, match="No space left"):
        atomic.write_atomic(path, "newer\n")
    assert path.read_text() == "new\n" and sorted(p.name for p in tmp_path.iterdir()) == \
        ["summary.json"]
