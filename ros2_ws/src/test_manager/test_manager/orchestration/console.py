"""The campaign's console: one live table per case on a terminal, plain lines in CI logs.

:class:`CampaignConsole` is fed the campaign status after every finished
run (``update``), by the DDS orchestrator (from ``test_manager/status``)
and by the direct backend alike, and messages of the orchestrator
(``say``).

- On a terminal it shows, with ``rich``, one table per case: requirement,
  simulations against the budget with a progress bar, min LCB and verdict,
  and under it the case's runs still at most to go with an ETA from the
  measured rate (seconds per run of this process). An ETA is an upper
  bound: a verdict can come before the budget is used.
- Elsewhere (a CI log, a pipe) it prints plain lines: a verdict when it is
  reached, and a progress line at most every ``interval`` seconds.
- ``verbose`` adds one line per finished run in both modes.

Several workers (``/w0``, ``/w1``, …) only change the rate; the table
stays one per case, since the verdicts are the test manager's.
"""
from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from typing import IO

from rich.console import Console, Group
from rich.live import Live
from rich.progress_bar import ProgressBar
from rich.table import Table
from rich.text import Text

from ..runs.session import Progress
from ..search.campaign import CampaignConfig
from ..search.verifier import Verdict

VERDICT_STYLE = {Verdict.RUNNING: "cyan", Verdict.VERIFIED: "bold green",
                 Verdict.FALSIFIED: "bold red", Verdict.INCONCLUSIVE: "yellow"}


def format_progress(entries: Sequence[Progress]) -> str:
    """One line: ``case/requirement: n sims, min LCB x, VERDICT | ...``."""
    return " | ".join(f"{e.case}/{e.requirement}: {e.simulations} sims, "
                      f"min LCB {e.min_lcb:+.3f}, {e.verdict.name}" for e in entries)


def remaining_runs(entries: Sequence[Progress], budget: int, mode: str) -> int:
    """Runs still at most to go for ``entries`` (one case, or several) [-].

    In shared mode one run scores every requirement of its case, so a case
    needs as many runs as its least advanced undecided requirement; in
    separate mode each requirement has runs of its own.
    """
    per_case: dict[str, list[int]] = {}
    for e in entries:
        per_case.setdefault(e.case, []).append(
            max(budget - e.simulations, 0) if e.verdict == Verdict.RUNNING else 0)
    combine = max if mode == "shared" else sum
    return sum(combine(values) for values in per_case.values())


def format_duration(seconds: float) -> str:
    """``42 s``, ``3 min 05 s``, ``2 h 07 min``."""
    if not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


class CampaignConsole:
    """Progress of one campaign on ``stream`` (module docstring)."""

    def __init__(self, config: CampaignConfig, *, stream: IO[str] | None = None,
                 live: bool | None = None, verbose: bool = False, interval: float = 30.0,
                 clock: Callable[[], float] = time.monotonic,
                 console: Console | None = None) -> None:
        """``live``: the rich table (default: when ``stream`` is a terminal);
        ``interval``: seconds between plain progress lines; ``console``: a rich
        console to draw on (e.g. one that records, for a screenshot)."""
        self.config = config
        self.stream = stream if stream is not None else sys.stdout
        self.live = self.stream.isatty() if live is None else live
        self.verbose = verbose
        self.interval = interval
        self.clock = clock
        self.entries: list[Progress] = []
        self._runs = 0
        self._start: tuple[float, int] | None = None  # (time, runs) of the first update
        self._last_plain = -math.inf
        self._verdicts: dict[tuple[str, str], Verdict] = {}
        self._rich = console or Console(file=self.stream, highlight=False)
        self._display: Live | None = None
        if self.live:
            self._display = Live(self.render(), console=self._rich, auto_refresh=False,
                                 transient=False)
            self._display.start()

    # --- input ------------------------------------------------------------------

    def say(self, line: str) -> None:
        """A message of the orchestrator (printed above the live table)."""
        if self._display is not None:
            self._rich.print(f"[autosim] {line}", markup=False, highlight=False)
        else:
            print(f"[autosim] {line}", file=self.stream, flush=True)

    def update(self, entries: Sequence[Progress], runs: int, run_id: str = "") -> None:
        """The status after ``runs`` finished runs (valid and invalid, the whole
        campaign's); ``run_id`` names the run that just finished, if known.
        The first update, the status before this process ran anything, is
        where the measured rate starts."""
        now = self.clock()
        if self._start is None:
            self._start = (now, runs)
        finished_one = runs > self._runs
        self.entries, self._runs = list(entries), runs
        if self.verbose and finished_one:
            self.say(f"{run_id + ': ' if run_id else ''}{format_progress(self.entries)}")
        if self._display is not None:
            self._display.update(self.render(), refresh=True)
            return
        for e in self.entries:
            if e.verdict != Verdict.RUNNING and \
                    self._verdicts.get((e.case, e.requirement)) != e.verdict:
                self.say(f"{e.case}/{e.requirement}: {e.verdict.name} after {e.simulations} "
                         f"simulations (min LCB {e.min_lcb:+.3f})")
            self._verdicts[(e.case, e.requirement)] = e.verdict
        if not self.verbose and now - self._last_plain >= self.interval and self.entries:
            self._last_plain = now
            self.say(self.summary_line())

    def close(self) -> None:
        if self._display is not None:
            self._display.update(self.render(), refresh=True)
            self._display.stop()
            self._display = None

    # --- what is shown ------------------------------------------------------------

    def seconds_per_run(self) -> float:
        """Measured wall time per run of this process [s] (NaN before two updates)."""
        if self._start is None or self._runs <= self._start[1]:
            return math.nan
        return (self.clock() - self._start[0]) / (self._runs - self._start[1])

    def eta(self, entries: Sequence[Progress]) -> float:
        """Upper bound of the wall time [s] until ``entries`` all have verdicts."""
        return remaining_runs(entries, self.config.budget, self.config.mode) * \
            self.seconds_per_run()

    def summary_line(self) -> str:
        done = sum(e.verdict != Verdict.RUNNING for e in self.entries)
        return (f"{self._runs} runs, {done} of {len(self.entries)} verdicts, "
                f"{remaining_runs(self.entries, self.config.budget, self.config.mode)} runs at "
                f"most to go, ETA ≤ {format_duration(self.eta(self.entries))}")

    def render(self) -> Group:
        """One table per case of the current status."""
        tables = []
        for case in self.config.cases:
            entries = [e for e in self.entries if e.case == case.name]
            if not entries:
                continue
            parameters = ", ".join(p.name for p in case.parameters)
            to_go = remaining_runs(entries, self.config.budget, self.config.mode)
            caption = "done" if to_go == 0 else \
                f"≤ {to_go} runs to go, ETA ≤ {format_duration(self.eta(entries))}"
            table = Table(title=f"{case.name}: {case.scenario} over {parameters}",
                          title_justify="left", caption=caption, caption_justify="left")
            for column, justify in (("requirement", "left"), ("simulations", "right"),
                                    ("budget used", "left"), ("min LCB", "right"),
                                    ("verdict", "left")):
                table.add_column(column, justify=justify)  # type: ignore[arg-type]
            for e in entries:
                table.add_row(e.requirement, f"{e.simulations}/{self.config.budget}",
                              ProgressBar(total=self.config.budget, completed=e.simulations,
                                          width=24),
                              "—" if math.isnan(e.min_lcb) else f"{e.min_lcb:+.3f}",
                              Text(e.verdict.name, style=VERDICT_STYLE[e.verdict]))
            tables.append(table)
        rate = self.seconds_per_run()
        footer = Text(f"{self._runs} runs" + ("" if math.isnan(rate) else
                                              f", {rate:.1f} s per run"), style="dim")
        return Group(*tables, footer)


__all__ = ["CampaignConsole", "format_duration", "format_progress", "remaining_runs"]
