"""The test manager's core with N workers, without ROS: hand-out, recording, closing,
abandoning a gone worker's run, cancelled runs, drain, DONE, faults (a clock the test moves)."""
import logging

import pytest

from test_manager.runs.manager import (CA_STALL_RUNS, CA_STALLED_EXIT, DONE_LINGER_S,
                                       RECORDING_GRACE_S, RESTART_GRACE_S, START_BARRIER_S,
                                       STORAGE_ERROR_EXIT,
                                       VERDICT_TIMEOUT_S, Channel, ManagerCore, MonitorVerdict,
                                       RunEnd, worker_namespaces, worker_topic)
from test_manager.runs.mcap_log import open_run
from test_manager.runs.msg_schema import ament_share_dirs, ros2msg_schema
from test_manager.runs.qos_profiles import OfferedQos
from test_manager.runs.session import CampaignSession
from test_manager.search.campaign import parse_campaign

WORKERS = ("/w0", "/w1")
CDR = b"\x00\x01\x00\x00" + b"\x00" * 8  # an encapsulation header and some bytes
QOS = OfferedQos(reliability="reliable", durability="volatile", history="keep_all", depth=0)


def config(budget=6, mode="shared"):
    return parse_campaign({
        "campaign": "core", "mode": mode, "seed": 2, "budget": budget, "gp": {"n_seed": 2},
        "requirements": ["safety", "mission"],
        "cases": [{"name": "case1", "scenario": "case1_radial",
                   "parameters": {"theta": {"low": -160, "high": 160, "step": 20,
                                            "length_scale": 40, "unit": "deg"}}}]})


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


@pytest.fixture
def make(tmp_path, caplog):
    """``make(workers=..., record=..., budget=...)``: a core on a fresh run folder."""
    schema = ros2msg_schema("autosim_msgs/msg/TrafficState", ament_share_dirs())
    made = []

    def build(workers=WORKERS, record=True, budget=6, resume=False, run_dir=None, mode="shared",
              start_barrier=0.0):
        clock = Clock()
        cfg = config(budget, mode)
        session = CampaignSession(cfg, run_dir or tmp_path / "run", lambda _s, p: dict(p),
                                  resume=resume, workers=len(workers))
        statuses = []
        core = ManagerCore(cfg, session, workers,
                           [Channel("sim/traffic", "autosim_msgs/msg/TrafficState", schema, QOS)],
                           ca="bcmpc", sample_topic="sim/traffic", requirement_specs=["safety", "mission"],
                           log=logging.getLogger("core"), record=record,
                           on_status=statuses.append, now=clock, start_barrier=start_barrier)
        core.clock, core.statuses = clock, statuses
        made.append(core)
        return core

    caplog.set_level(logging.INFO, logger="core")
    yield build
    for core in made:
        core.close()


def run_to_end(core, worker, run, robustness=None, samples=3, reason="completed"):
    """The run's START, ``samples`` traffic samples, END and a valid verdict."""
    core.started(worker, run.run_id)
    for _ in range(samples):
        core.record(worker, "sim/traffic", CDR, 1)
    core.ended(worker, RunEnd(run.run_id, reason, samples))
    core.verdict(worker, MonitorVerdict(run.run_id, True, robustness or
                                        {"safety": 0.5, "mission": 0.6}, "", samples))


def test_names_of_workers_and_their_topics():
    assert worker_namespaces(1) == ("/",) and worker_namespaces(3) == ("/w0", "/w1", "/w2")
    assert worker_topic("/", "sim/traffic") == "/sim/traffic"
    assert worker_topic("/w1", "sim/traffic") == "/w1/sim/traffic"


def test_two_workers_get_two_runs_recorded_in_their_own_files(make):
    core = make()
    a, b = core.serve("/w0"), core.serve("/w1")
    assert (a.action, b.action) == ("run", "run") and a.run.run_id != b.run.run_id
    assert core.serve("/w0").run is a.run  # a lost answer is repeated
    assert core.status().worker_runs == {"/w0": a.run.run_id, "/w1": b.run.run_id}
    run_to_end(core, "/w1", b.run, samples=2)
    assert core.session.held == (b.run.run_id,)  # waits for run 1
    run_to_end(core, "/w0", a.run, samples=3)
    records = core.session.journal.records
    assert [r.run_id for r in records] == [a.run.run_id, b.run.run_id]
    for record, worker, samples in ((records[0], "/w0", 3), (records[1], "/w1", 2)):
        log = open_run(core.session.run_dir / record.mcap)
        assert log.recording_status == "completed" and record.samples == samples
        assert log.metadata["autosim.run"]["worker"] == worker
        assert set(log.channels) == {f"{worker}/sim/traffic"}
        assert sum(1 for _ in log.raw_messages()) == samples


def test_no_run_is_handed_out_before_every_worker_asked_or_the_barrier_passed(make, caplog):
    core = make(start_barrier=START_BARRIER_S)
    assert core.serve("/w0").action == "wait"  # /w1 is still starting
    assert "waiting for worker(s) /w1 to ask before the first run" in caplog.text
    assert core.serve("/w1").action == "run" and core.serve("/w0").action == "run"
    late = make(start_barrier=START_BARRIER_S, run_dir=core.session.run_dir.parent / "late")
    assert late.serve("/w1").action == "wait"
    late.clock.t += START_BARRIER_S
    assert late.serve("/w1").action == "run"  # /w0 never asked: start without it
    assert "worker(s) /w0 did not ask within 30 s; starting without them" in caplog.text
    assert late.serve("/w0").action == "run"


def test_decoded_messages_of_another_run_are_not_recorded(make):
    core = make()
    run = core.serve("/w0").run
    core.record("/w0", "sim/traffic", CDR, 1, run_id="case1-9999")
    core.record("/w0", "sim/traffic", CDR, 1, run_id=run.run_id)
    assert core.runs["/w0"].recorded == {"sim/traffic": 1}


def test_a_restarted_worker_gives_its_run_to_the_next_worker(make):
    core = make()
    a = core.serve("/w0").run
    b = core.serve("/w1").run
    core.started("/w0", a.run_id)
    # /w0 asks during its run without END: it was restarted, or END is on its way.
    assert core.serve("/w0").action == "wait"
    core.clock.t += RESTART_GRACE_S
    core.check()
    assert "/w0" not in core.runs and not core.session.journal.records
    aborted = core.session.run_dir / "runs" / "case1" / f"{a.run_id}.aborted-1.mcap"
    assert open_run(aborted).recording_status == "aborted"
    run_to_end(core, "/w1", b)
    again = core.serve("/w1")  # the abandoned run goes to whoever asks first
    assert again.run.run_id == a.run_id and core.status().worker_runs["/w1"] == a.run_id
    run_to_end(core, "/w1", again.run)
    assert [r.run_id for r in core.session.journal.records] == [a.run_id, b.run_id]


def test_an_end_that_was_on_its_way_is_no_restart(make):
    core = make()
    run = core.serve("/w0").run
    core.started("/w0", run.run_id)
    assert core.serve("/w0").action == "wait"
    core.ended("/w0", RunEnd(run.run_id, "completed", 0))
    core.clock.t += 10 * RESTART_GRACE_S
    core.check()
    assert core.runs["/w0"].run is run


@pytest.mark.parametrize("how", ["aborted", "gone", "no verdict"])
def test_a_run_whose_worker_broke_is_abandoned(make, how):
    core = make()
    run = core.serve("/w0").run
    core.started("/w0", run.run_id)
    if how == "aborted":  # its simulator was stopped
        core.ended("/w0", RunEnd(run.run_id, "aborted", 4))
    elif how == "gone":  # its participant left the graph
        core.check(gone=["/w0"])
    else:  # its monitor died after END
        core.ended("/w0", RunEnd(run.run_id, "completed", 0))
        core.clock.t += VERDICT_TIMEOUT_S + 1
        core.check()
    assert "/w0" not in core.runs and core.serve("/w1").run.run_id == run.run_id


def test_runs_out_when_a_falsification_decides_the_case_are_cancelled(make):
    core = make()
    first, second = core.serve("/w0").run, core.serve("/w1").run
    core.started("/w1", second.run_id)
    run_to_end(core, "/w0", first, robustness={"safety": -0.5, "mission": -0.5})
    assert core.session.done  # falsified: run 2 is cancelled while /w1 simulates it
    assert core.runs["/w1"].cancelled and core.runs["/w1"].recorder is None
    aborted = core.session.run_dir / "runs" / "case1" / f"{second.run_id}.aborted-1.mcap"
    assert open_run(aborted).metadata["autosim.recording"]["detail"].startswith("cancelled")
    assert core.serve("/w0").action == "done" and not core.finished
    run_to_end(core, "/w1", second)  # its verdict arrives: dropped
    assert [r.status for r in core.session.journal.records] == ["valid", "cancelled"]
    assert core.serve("/w1").action == "done" and core.finished


def test_finished_once_every_worker_was_told_done_or_after_the_linger(make):
    core = make(workers=("/w0", "/w1", "/w2"), budget=2)
    for worker in ("/w0", "/w1"):
        run_to_end(core, worker, core.serve(worker).run)
    assert core.serve("/w0").action == "done" and not core.finished
    core.clock.t += DONE_LINGER_S + 1  # /w1 and /w2 never ask again
    assert core.finished


def test_an_unknown_worker_and_one_without_its_publishers_wait(make, caplog):
    core = make()
    assert core.serve("/w7").action == "wait"
    assert "'/w7', which is not a worker of this campaign (its workers: /w0, /w1)" in caplog.text
    assert core.serve("/w0", unmatched=["monitor/verdict"]).action == "wait"
    assert "worker /w0: waiting for publishers on monitor/verdict" in caplog.text
    assert not core.runs


def test_drain_finishes_the_runs_that_finished_runs_wait_for(make):
    core = make()
    first, second = core.serve("/w0").run, core.serve("/w1").run
    run_to_end(core, "/w1", second)
    core.drain()
    assert core.blocking() == [first.run_id] and not core.finished
    assert core.serve("/w1").action == "wait"  # no new runs while draining
    run_to_end(core, "/w0", first)
    assert core.finished and len(core.session.journal.records) == 2


def test_drain_with_nothing_held_finishes_at_once_and_close_sets_runs_aside(make):
    core = make()
    run = core.serve("/w0").run
    core.started("/w0", run.run_id)
    core.drain()
    assert core.finished
    core.close()
    aborted = core.session.run_dir / "runs" / "case1" / f"{run.run_id}.aborted-1.mcap"
    assert open_run(aborted).recording_status == "aborted"
    assert not list(core.session.run_dir.rglob("*.partial"))


def test_runs_in_a_row_without_setpoints_stop_the_manager(make, caplog):
    core = make(workers=("/",))
    ids = []
    for _ in range(CA_STALL_RUNS):
        run = core.serve("/").run
        ids.append(run.run_id)
        core.started("/", run.run_id)
        core.ended("/", RunEnd(run.run_id, "ca_timeout", 0))
        core.verdict("/", MonitorVerdict(run.run_id, False, {}, "CA timeout", 0))
    assert core.exit_code == CA_STALLED_EXIT and core.finished
    assert (f"the CA node stopped answering: runs {', '.join(ids)} got no ca/setpoint within "
            "the timeout (CA_TIMEOUT) on worker /") in caplog.text


def test_a_journal_that_cannot_be_written_stops_the_manager_without_journaling(make, caplog):
    core = make(record=False)
    run = core.serve("/w0").run

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    core.session.journal.append = full_disk
    run_to_end(core, "/w0", run)
    assert core.exit_code == STORAGE_ERROR_EXIT and core.finished
    assert not core.session.journal.records and core.session.outstanding
    assert (f"run {run.run_id} cannot be recorded or journaled in {core.session.run_dir}: "
            "[Errno 28] No space left on device; it is not journaled, and the campaign "
            "stops") in caplog.text
    assert core.serve("/w1").action == "wait"


def test_a_run_file_that_cannot_be_made_stops_the_manager(make, tmp_path):
    core = make()
    (core.session.run_dir / "runs").write_text("in the way\n")
    assert core.serve("/w0").action == "wait"
    assert core.exit_code == STORAGE_ERROR_EXIT and not core.runs
    assert not core.session.holders  # nothing is held by a worker that got no run


def test_recording_grace_closes_an_incomplete_recording(make):
    core = make()
    run = core.serve("/w0").run
    core.started("/w0", run.run_id)
    core.record("/w0", "sim/traffic", CDR, 1)
    core.ended("/w0", RunEnd(run.run_id, "completed", 3))
    core.verdict("/w0", MonitorVerdict(run.run_id, True, {"safety": 0.5, "mission": 0.6}, "", 3))
    assert "/w0" in core.runs  # two samples still on their way to the recorder
    core.clock.t += RECORDING_GRACE_S
    core.check()
    log = open_run(core.session.run_dir / core.session.journal.records[0].mcap)
    assert "recording incomplete" in log.metadata["autosim.recording"]["detail"]


def test_the_samples_of_truth_batches_complete_a_recording_whose_channels_all_have_messages(
        tmp_path):
    """END counts samples; the recorder counts them in the truth batches it records.
    A file has channels only for topics that had messages (no perception here), and a
    seeded run's metadata names its seed and repetition."""
    share = ament_share_dirs()
    channels = [Channel(topic, name, ros2msg_schema(name, share), QOS) for topic, name in (
        ("sim/truth", "autosim_msgs/msg/TruthBatch"),
        ("monitor/robustness", "autosim_msgs/msg/RobustnessBatch"),
        ("sim/traffic", "autosim_msgs/msg/TrafficState"),
        ("sim/perception", "autosim_msgs/msg/PerceivedTraffic"))]
    cfg = config()
    session = CampaignSession(cfg, tmp_path / "run", lambda _s, p: dict(p), resume=False,
                              run_seed=lambda c, case, parameters, ask: 2**64 - 1)
    core = ManagerCore(cfg, session, ["/"], channels, ca="bcmpc", sample_topic="sim/truth",
                       robustness_topic="monitor/robustness",
                       requirement_specs=["safety", "mission"], log=logging.getLogger("core"),
                       now=Clock())
    run = core.serve("/").run
    core.started("/", run.run_id)
    core.record("/", "sim/truth", CDR, 1, samples=1)
    core.record("/", "sim/traffic", CDR, 1)
    core.record("/", "sim/truth", CDR, 1, samples=2)
    core.ended("/", RunEnd(run.run_id, "completed", 4))
    core.verdict("/", MonitorVerdict(run.run_id, True, {"safety": 0.5, "mission": 0.6}, "", 4))
    core.record("/", "monitor/robustness", CDR, 1, samples=3)
    assert core.runs  # 3 of 4 samples recorded: the last batch is still on its way
    core.record("/", "sim/truth", CDR, 1, samples=1)
    core.check()
    assert core.runs  # and so are the robustness values of the last sample
    core.record("/", "monitor/robustness", CDR, 1, samples=1)
    core.check()
    (record,) = session.journal.records
    assert (record.seed, record.repetition) == (2**64 - 1, 0)
    log = open_run(session.run_dir / record.mcap)
    assert set(log.channels) == {"/sim/truth", "/sim/traffic", "/monitor/robustness"}
    assert log.channels["/sim/truth"].message_count == 3
    assert log.metadata["autosim.run"]["seed"] == str(2**64 - 1)
    assert log.metadata["autosim.run"]["repetition"] == "0"
    core.close()
