"""The direct backend counts the CA planner's fallback decisions, as the DDS manager does."""
from __future__ import annotations

import os
import signal
from collections.abc import Callable

import pytest
from bcmpc_ca.core.planner import BCMPCPlanner
from stl_monitor.core.requirements import requirements_from_spec

from vessel_sim.core import SCENARIOS
from test_manager.orchestration.direct import simulate
from test_manager.orchestration.orchestrator import Interrupted, _raise_interrupted


#: A 40-s Case-1 run: 40 decisions.
PARAMETERS = SCENARIOS["case1_radial"].with_defaults({"theta": 40.0, "duration": 40.0,
                                                      "time_to_collision": 30.0})


class InjectingPlanner(BCMPCPlanner):
    """The built-in planner, calling ``inject`` at the start of the decisions numbered
    in ``at`` (1 is the first)."""

    def __init__(self, at: tuple[int, ...], inject: Callable[[], None]) -> None:
        super().__init__()
        self.at, self.inject = at, inject
        self.calls = 0

    def plan(self, *args, **kwargs):
        self.calls += 1
        if self.calls in self.at:
            self.inject()
        return super().plan(*args, **kwargs)


def _fail() -> None:
    raise RuntimeError("injected planner failure")


def test_fallback_decisions_are_counted_and_the_run_is_still_scored():
    requirements = requirements_from_spec(["safety"])
    planner = InjectingPlanner((3, 5), _fail)
    failing = simulate("case1_radial", PARAMETERS, requirements, planner=planner)
    plain = simulate("case1_radial", PARAMETERS, requirements)
    assert planner.calls == 40  # one decision per second, the last sample asks none
    assert (failing.fallbacks, plain.fallbacks) == (2, 0)
    assert failing.valid and set(failing.robustness) == {"safety"}
    # The fallback (hold course, slow down) is the behaviour scored.
    assert failing.robustness != plain.robustness


def test_sigterm_during_a_decision_stops_the_run_and_is_no_fallback():
    """The campaign's SIGTERM handler raises where the main thread is, mostly in the
    planner: its failure guard must let the stop through."""
    planner = InjectingPlanner((3,), lambda: os.kill(os.getpid(), signal.SIGTERM))
    previous = signal.signal(signal.SIGTERM, _raise_interrupted)
    try:
        with pytest.raises(Interrupted):
            simulate("case1_radial", PARAMETERS, requirements_from_spec(["safety"]),
                     planner=planner)
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert planner.calls == 3
