"""Journal: durable appends, kill-and-resume to the same verdicts, refusal
of another campaign's journal, replay checks."""
import dataclasses
import json
import math

import pytest

from test_manager.runs import journal as journal_module
from test_manager.search.campaign import parse_campaign
from test_manager.runs.journal import (Journal, JournalError, JournalMismatchError, JournalWarning,
                                       ProposalMismatchWarning, RunRecord, read_journal)
from test_manager.runs.schedule import replay


def campaign_data(mode="separate", seed=1):
    return {
        "campaign": "resume_test", "mode": mode, "seed": seed, "budget": 200,
        "gp": {"n_seed": 3},
        "requirements": ["safety", "mission", "colreg"],
        "cases": [{"name": "case1", "scenario": "case1_radial",
                   "parameters": {"theta": {"low": -160, "high": 160, "step": 2,
                                            "length_scale": 10, "unit": "deg"}}}],
    }


class Simulator:
    """Synthetic runs. The first LHS seed fails once (then works), the second
    always fails, so it is excluded after two attempts."""

    def __init__(self, config):
        seeds = config.build_search().cases[0].verifiers["safety"].seeds
        self.flaky, self.broken = seeds[0]["theta"], seeds[1]["theta"]

    def __call__(self, ask):
        theta = ask.point["theta"]
        if theta == self.broken or (theta == self.flaky and ask.attempt == 1):
            return None
        return {"safety": 0.6 + 0.2 * math.sin(theta / 30.0),
                "mission": 0.5 + 0.3 * math.cos(theta / 40.0),
                "colreg": 0.7 - 1.2 * math.exp(-((theta + 90.0) / 15.0) ** 2)}


def record_for(ask, robustness, number):
    valid = robustness is not None
    return RunRecord(run_id=f"run-{number:04d}", case=ask.case, run_key=ask.run_key,
                     parameters=dict(ask.point), robustness=robustness or {},
                     status="valid" if valid else "invalid",
                     reason="" if valid else "CA timeout",
                     end_reason="completed" if valid else "ca_timeout", samples=241 if valid else 17,
                     mcap=f"runs/run-{number:04d}.mcap", timings={"simulation": 1.25})


def drive(search, journal, simulate, stop_after=None, force=None):
    """The manager loop: ask (or take the ask a replay left outstanding), simulate,
    journal, tell. Returns False if 'killed'. ``force`` {record number: point}
    asks those points instead of the proposals, as another machine might."""
    force = force or {}
    while (ask := search.pending[0] if search.pending
           else search.ask(force.get(len(journal.records) + 1))) is not None:
        if stop_after is not None and len(journal.records) == stop_after:
            return False
        robustness = simulate(ask)
        journal.append(record_for(ask, robustness, len(journal.records) + 1))
        if robustness is None:
            search.tell_invalid(ask.point, "CA timeout")
        else:
            search.tell(ask.point, robustness)
    return True


def summary(search):
    return {key: (s.verdict, s.n_obs, s.min_lcb, s.mean.tobytes(), s.std.tobytes(),
                  tuple(e.point["theta"] for e in s.excluded))
            for key, s in search.states.items()}


def uninterrupted(tmp_path, config):
    with Journal.open(tmp_path / "full.jsonl", config.fingerprint(), campaign=config.name) as journal:
        search = config.build_search()
        assert drive(search, journal, Simulator(config))
        return search, journal.records


@pytest.mark.parametrize("mode", ["separate", "shared"])
@pytest.mark.parametrize("kill_after", [1, 4, 23])
def test_kill_and_resume_finishes_like_an_uninterrupted_run(tmp_path, mode, kill_after):
    config = parse_campaign(campaign_data(mode))
    simulate = Simulator(config)
    reference_search, reference_records = uninterrupted(tmp_path, config)
    assert any(r.status == "invalid" for r in reference_records)

    path = tmp_path / "campaign.jsonl"
    with Journal.open(path, config.fingerprint(), campaign=config.name) as journal:
        assert not drive(config.build_search(), journal, simulate, stop_after=kill_after)
        # The process dies while writing the next record: half a line, no newline.
        next_line = reference_records[kill_after].to_json()
        with path.open("a", encoding="utf-8") as dying_writer:
            dying_writer.write(next_line[: len(next_line) // 2])

    with pytest.warns(JournalWarning, match="half-written last line"):
        resumed = Journal.open(path, config.fingerprint(), campaign=config.name)
    with resumed:
        assert len(resumed.records) == kill_after
        search = config.build_search()
        assert len(replay(search, resumed.records)) == kill_after
        assert drive(search, resumed, simulate)

    contents = read_journal(path)
    assert contents.partial_line is None
    lines = path.read_text().splitlines()
    assert all(json.loads(line) for line in lines)  # nothing glued onto the cut line
    assert [r.to_json() for r in contents.records] == [r.to_json() for r in reference_records]
    assert len({r.run_id for r in contents.records}) == len(contents.records)
    assert summary(search) == summary(reference_search)


def test_another_campaigns_journal_is_refused(tmp_path):
    ours = parse_campaign(campaign_data())
    theirs = parse_campaign({**campaign_data(), "campaign": "other_campaign", "budget": 100})
    path = tmp_path / "journal.jsonl"
    Journal.open(path, theirs.fingerprint(), campaign=theirs.name).close()
    with pytest.raises(JournalMismatchError) as error:
        Journal.open(path, ours.fingerprint(), campaign=ours.name)
    message = str(error.value)
    assert "'other_campaign'" in message and "'resume_test'" in message
    assert theirs.fingerprint() in message and ours.fingerprint() in message


def test_replay_tells_a_differing_point_with_a_warning_but_refuses_an_inconsistent_journal(
        tmp_path):
    config = parse_campaign(campaign_data())
    reference, records = uninterrupted(tmp_path, config)
    observed = {r.parameters["theta"] for r in records}
    unseen = float(next(t for t in range(-160, 161, 2) if t not in observed))

    def at(position, **fields):
        changed = list(records)
        changed[position - 1] = RunRecord(**{**records[position - 1].__dict__, **fields})
        return changed

    # A journal whose 6th run is another point than this machine proposes (as
    # another BLAS may pick from a near tie), and that goes on from there.
    other_path = tmp_path / "other.jsonl"
    with Journal.open(other_path, config.fingerprint(), campaign=config.name) as other:
        elsewhere = config.build_search()
        assert drive(elsewhere, other, Simulator(config), force={6: {"theta": unseen}})
        constructed = other.records
    assert constructed[5].parameters == {"theta": unseen} != records[5].parameters
    with pytest.warns(ProposalMismatchWarning) as caught:
        search = config.build_search()
        replayed = replay(search, constructed)
    assert len(caught) == 1  # after the journaled run, the search proposes as journaled again
    message = str(caught[0].message)
    assert "journal record 6 (run 'run-0006')" in message and f"'theta': {unseen}" in message
    assert f"{dict(records[5].parameters)}" in message  # names the proposal too
    assert [slot.ask.point for _, slot in replayed] == [r.parameters for r in constructed]
    assert summary(search) == summary(elsewhere)
    # A point off the grid, or observed twice, is an inconsistent journal.
    with pytest.raises(JournalMismatchError, match=r"record 6 .*not on the grid"):
        replay(config.build_search(), at(6, parameters={"theta": 0.5}))
    told = next(r for r in records[:5] if r.status == "valid")
    with pytest.raises(JournalMismatchError, match=r"record 6 .*already observed"):
        replay(config.build_search(), at(6, parameters=dict(told.parameters)))
    with pytest.raises(JournalMismatchError, match=r"record 6 .*run 'case1/mission'"):
        replay(config.build_search(), at(6, run_key="case1/mission"))
    with pytest.raises(JournalMismatchError, match="after the campaign finished"):
        replay(config.build_search(), list(records) + [records[-1]])


def test_invalid_records_replay_as_invalid_and_twice_excludes(tmp_path):
    config = parse_campaign(campaign_data())
    reference, records = uninterrupted(tmp_path, config)
    simulate = Simulator(config)
    search = config.build_search()
    replay(search, records)
    states = search.states
    assert summary(search) == summary(reference)  # verdicts and bit-identical posteriors
    excluded = states[("case1", "safety")].excluded
    assert [e.point["theta"] for e in excluded] == [simulate.broken]
    assert search.cases[0].invalid_runs == sum(r.status == "invalid" for r in records)


def test_every_append_is_flushed_and_fsynced(tmp_path, monkeypatch):
    calls = []
    real_fsync = journal_module.os.fsync
    monkeypatch.setattr(journal_module.os, "fsync", lambda fd: (calls.append(fd), real_fsync(fd)))
    config = parse_campaign(campaign_data())
    path = tmp_path / "j.jsonl"
    with Journal.open(path, config.fingerprint(), campaign=config.name) as journal:
        header_calls = len(calls)
        ask = config.build_search().ask()
        for number in range(1, 4):
            journal.append(record_for(ask, {"safety": 0.5}, number))
            assert len(calls) == header_calls + number
            # Already on disk, readable by another reader, before close.
            assert len(read_journal(path).records) == number


def test_record_round_trips_exactly(tmp_path):
    config = parse_campaign(campaign_data())
    path = tmp_path / "j.jsonl"
    ask = config.build_search().ask()
    record = record_for(ask, {"safety": 0.1 + 0.2, "mission": -1e-17, "colreg": 1 / 3}, 1)
    with Journal.open(path, config.fingerprint(), campaign=config.name) as journal:
        journal.append(record)
        with pytest.raises(JournalError, match="already in the journal"):
            journal.append(record)
    assert read_journal(path).records == (record,)
    header = json.loads(path.read_text().splitlines()[0])
    assert header == {"journal": 1, "campaign": "resume_test", "fingerprint": config.fingerprint()}


@pytest.mark.parametrize("fields, message", [
    ({"status": "crashed"}, "status must be one of valid, invalid"),
    ({"status": "invalid", "reason": ""}, "an invalid run needs a reason"),
    ({"robustness": {}}, "a valid run needs robustness"),
    ({"robustness": {"safety": float("nan")}}, "robustness.safety must be a finite number"),
    ({"samples": -1}, "samples must be an integer >= 0"),
    ({"fallbacks": -1}, "fallbacks must be an integer >= 0"),
    ({"fallbacks": True}, "fallbacks must be an integer >= 0"),
    ({"run_id": ""}, "run_id must not be empty"),
    ({"seed": 5}, "seed and repetition go together"),
    ({"seed": 2**64, "repetition": 0}, "seed must be an integer >= 0 and < 2\\*\\*64"),
    ({"seed": 1, "repetition": -1}, "repetition must be an integer >= 0"),
])
def test_bad_records_are_refused(fields, message):
    good = dict(run_id="r1", case="case1", run_key="case1", parameters={"theta": 0.0},
                robustness={"safety": 0.5}, status="valid")
    with pytest.raises(JournalError, match=message):
        RunRecord(**{**good, **fields})


def test_fallbacks_round_trip_and_a_journal_without_them_reads_as_none(tmp_path):
    config = parse_campaign(campaign_data())
    path = tmp_path / "j.jsonl"
    ask = config.build_search().ask()
    record = dataclasses.replace(record_for(ask, {"safety": 0.5}, 1), fallbacks=3)
    with Journal.open(path, config.fingerprint(), campaign=config.name) as journal:
        journal.append(record)
    assert read_journal(path).records[0].fallbacks == 3
    # A line written before the field existed.
    header, line = path.read_text().splitlines()
    old = {k: v for k, v in json.loads(line).items() if k != "fallbacks"}
    path.write_text(f"{header}\n{json.dumps(old)}\n")
    assert read_journal(path).records[0] == dataclasses.replace(record, fallbacks=0)


def test_a_seed_is_journaled_only_for_a_seeded_run_and_round_trips(tmp_path):
    config = parse_campaign(campaign_data())
    path = tmp_path / "j.jsonl"
    search = config.build_search()
    plain = record_for(search.ask(), {"safety": 0.5}, 1)
    seeded = dataclasses.replace(record_for(search.ask(), {"safety": 0.4}, 2),
                                 seed=2**64 - 1, repetition=0)
    with Journal.open(path, config.fingerprint(), campaign=config.name) as journal:
        journal.append(plain)
        journal.append(seeded)
    _header, first, second = path.read_text().splitlines()
    assert "seed" not in json.loads(first) and "repetition" not in json.loads(first)
    assert first == plain.to_json()
    assert json.loads(second)["seed"] == 2**64 - 1 and json.loads(second)["repetition"] == 0
    assert read_journal(path).records == (plain, seeded)


def test_corrupt_middle_line_is_an_error_not_a_silent_skip(tmp_path):
    config = parse_campaign(campaign_data())
    path = tmp_path / "j.jsonl"
    ask = config.build_search().ask()
    with Journal.open(path, config.fingerprint(), campaign=config.name) as journal:
        journal.append(record_for(ask, {"safety": 0.5}, 1))
    with path.open("a") as file:
        file.write("{not json\n")
    with pytest.raises(JournalError, match=r"j.jsonl:3: is not valid JSON"):
        Journal.open(path, config.fingerprint(), campaign=config.name)


def test_half_written_header_starts_afresh(tmp_path):
    config = parse_campaign(campaign_data())
    path = tmp_path / "j.jsonl"
    path.write_text('{"journal": 1, "camp')
    with pytest.warns(JournalWarning, match="half-written header"):
        journal = Journal.open(path, config.fingerprint(), campaign=config.name)
    journal.close()
    assert read_journal(path).records == () and read_journal(path).fingerprint == config.fingerprint()
