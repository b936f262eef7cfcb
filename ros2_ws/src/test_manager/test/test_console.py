"""The campaign console: plain lines for CI logs, a live rich table on a terminal, the ETA."""
from __future__ import annotations

import io
import math

from rich.console import Console

from test_manager.orchestration.console import (CampaignConsole, format_duration,
                                                remaining_runs)
from test_manager.runs.session import Progress
from test_manager.search.campaign import parse_campaign
from test_manager.search.verifier import Verdict

CONFIG = parse_campaign({
    "campaign": "console-test", "budget": 10, "requirements": ["safety", "mission"],
    "cases": [{"name": "radial", "scenario": "case1_radial",
               "parameters": {"theta": {"low": -160, "high": 160, "step": 40,
                                        "length_scale": 40, "unit": "deg"}}}]})
R, F, V = Verdict.RUNNING, Verdict.FALSIFIED, Verdict.VERIFIED


def status(safety: tuple[int, Verdict], mission: tuple[int, Verdict]) -> list[Progress]:
    return [Progress("radial", "safety", safety[0], -0.5, safety[1]),
            Progress("radial", "mission", mission[0], math.nan if mission[0] == 0 else 0.1,
                     mission[1])]


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_remaining_runs_follow_the_mode():
    entries = status((3, R), (1, F)) + [Progress("other", "safety", 8, 0.0, R)]
    assert remaining_runs(entries, 10, "shared") == 7 + 2  # one run scores a whole case
    assert remaining_runs(entries, 10, "separate") == 7 + 0 + 2
    assert remaining_runs(status((4, V), (1, F)), 10, "shared") == 0


def test_plain_lines_report_verdicts_and_throttled_progress_but_not_every_run():
    out, clock = io.StringIO(), Clock()
    console = CampaignConsole(CONFIG, stream=out, interval=30.0, clock=clock)
    assert not console.live  # a StringIO is no terminal
    console.update(status((0, R), (0, R)), 0)
    for runs in (1, 2, 3):
        clock.now += 5.0
        console.update(status((runs, R), (1, F)), runs)
    clock.now += 30.0
    console.update(status((4, R), (1, F)), 4)
    lines = out.getvalue().splitlines()
    assert lines == [
        "[autosim] 0 runs, 0 of 2 verdicts, 10 runs at most to go, ETA ≤ ?",
        "[autosim] radial/mission: FALSIFIED after 1 simulations (min LCB +0.100)",
        # 45 s for 4 runs: 11.25 s per run, 6 runs at most to go.
        "[autosim] 4 runs, 1 of 2 verdicts, 6 runs at most to go, ETA ≤ 1 min 08 s"]


def test_verbose_adds_one_line_per_finished_run():
    out = io.StringIO()
    console = CampaignConsole(CONFIG, stream=out, verbose=True, clock=Clock())
    console.update(status((0, R), (0, R)), 0)
    console.update(status((1, R), (1, R)), 1, "radial-0001")
    console.update(status((1, R), (1, R)), 1)  # the same status again: no new line
    run_lines = [l for l in out.getvalue().splitlines() if "radial-0001" in l or "sims" in l]
    assert run_lines == ["[autosim] radial-0001: radial/safety: 1 sims, min LCB -0.500, "
                         "RUNNING | radial/mission: 1 sims, min LCB +0.100, RUNNING"]


def test_the_live_table_shows_each_requirement_with_budget_and_eta():
    clock = Clock()
    recording = Console(record=True, width=100, file=io.StringIO(), force_terminal=True)
    console = CampaignConsole(CONFIG, live=True, clock=clock, console=recording)
    console.update(status((0, R), (0, R)), 0)
    clock.now += 20.0
    console.update(status((2, R), (1, F)), 2)
    console.close()
    text = recording.export_text()
    text = text[text.rindex("radial: case1_radial over theta"):]  # the last table drawn
    safety = next(l for l in text.splitlines() if "safety" in l)
    assert "2/10" in safety and "-0.500" in safety and "RUNNING" in safety
    mission = next(l for l in text.splitlines() if "mission" in l)
    assert "1/10" in mission and "FALSIFIED" in mission
    assert "≤ 8 runs to go, ETA ≤ 1 min 20 s" in text  # 10 s per run
    assert "2 runs, 10.0 s per run" in text


def test_durations_read_as_people_say_them():
    assert [format_duration(s) for s in (4.4, 65, 7620, math.nan)] == \
        ["4 s", "1 min 05 s", "2 h 07 min", "?"]
