#!/usr/bin/env python3
"""Simulator benchmarks: ``python bench/sim_bench.py`` from the repository root.

Section "core" times the pure run engine in-process: microseconds per env
step (one 0.5 s sample = 5 integration steps of 0.1 s) with 1 and 10
obstacles, and the wall time of whole Case 1 and Case 2 runs with a
hold-course CA. Section "scenarios" times scenario files: compiling each
library file, a lookup by name, a build.
Further sections (e.g. the lock-step round trip over DDS) are added as
functions to ``SECTIONS``; each prints its own numbers.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

from vessel_sim.core import (SCENARIOS, ManoeuvreChange, Obstacle, RangeBelow,  # noqa: E402
                             Route, Scenario, ScriptedManoeuvre, Setpoint, SimEnv,
                             VesselParams, VesselState, make_scenario)

STEPS = 2000
REPEATS = 5


def hold_course(observation):
    return Setpoint(observation.ownship.course, observation.ownship.speed)


def ring_scenario(obstacle_count: int) -> Scenario:
    """Own ship sailing north; obstacles on a 3 km ring sailing tangentially,
    each with a range-triggered manoeuvre (the costliest built-in behaviour)
    that never fires, so every step does the full trigger check."""
    hull = VesselParams()
    ownship = VesselState("ownship", 0.0, 0.0, 0.0, 10.0, 0.0, hull.length, hull.beam)
    obstacles = []
    for index in range(obstacle_count):
        bearing = 2.0 * math.pi * index / obstacle_count
        state = VesselState(f"obstacle_{index}", 3000.0 * math.cos(bearing),
                            3000.0 * math.sin(bearing),
                            math.remainder(bearing + math.pi / 2, 2 * math.pi), 8.0, 0.0, 8.45, 2.71)
        behaviour = ScriptedManoeuvre((ManoeuvreChange(RangeBelow(10.0), 0.5),), math.radians(3.0))
        obstacles.append(Obstacle(state, behaviour))
    route = Route((0.0, 100000.0), (0.0, 0.0), 10.0)
    return Scenario("ring", {}, ownship, tuple(obstacles), route, duration=STEPS * 0.5 + 10.0)


def time_steps(scenario: Scenario) -> float:
    """Best-of-REPEATS microseconds per env step over STEPS steps."""
    best = math.inf
    for _ in range(REPEATS):
        env = SimEnv()
        observation = env.reset(scenario, "bench")
        started = time.perf_counter()
        for _ in range(STEPS):
            observation = env.step(hold_course(observation) if observation.setpoint_requested
                                   else None)
        best = min(best, (time.perf_counter() - started) / STEPS * 1e6)
    return best


def bench_core() -> None:
    print("== core: vessel_sim run engine (in-process, no DDS)")
    substeps = SimEnv().config.substeps
    per_step = {}
    for count in (1, 10):
        per_step[count] = time_steps(ring_scenario(count))
        print(f"env step, {count:2d} obstacle(s): {per_step[count]:8.1f} us/step "
              f"({per_step[count] / substeps:6.1f} us per integration step)")
    print(f"ratio 10 / 1 obstacles: {per_step[10] / per_step[1]:.2f}")
    # Under hold course every Case 1 run ends in collision at about t = 120 s;
    # a Case 2 run whose obstacle turns away runs the full 300 s.
    for name, overrides in (("case1_radial", {"theta": 150.0}),
                            ("case2_headon_maneuver", {"theta": 40.0})):
        scenario = make_scenario(name, SCENARIOS[name].with_defaults(overrides))
        best = math.inf
        for _ in range(REPEATS):
            started = time.perf_counter()
            trace = SimEnv().run(scenario, hold_course, "bench")
            best = min(best, time.perf_counter() - started)
        print(f"full {name} run {overrides}, hold-course CA: {best * 1e3:.1f} ms for "
              f"{trace.sample_count} samples ({trace.t[-1]:g} s sim time, "
              f"{trace.end_reason.name}), {trace.t[-1] / best:.0f}x faster than real time")


def bench_lock_step() -> None:
    """Steps per second of the DDS lock-step loop: the sim node against the
    trivial scripted CA node of the tests (every other sample requests a
    setpoint), with a scripted manager; three 300 s case-1 runs."""
    import json
    import re
    import tempfile

    from test_manager.orchestration.isolation import allocate_domain
    from test_manager.orchestration.supervisor import NodeProcess, Supervisor

    peers = ROOT / "tests" / "peers"
    params = SCENARIOS["case1_radial"].with_defaults({"theta": 40.0})
    runs = [{"run_id": f"bench-{k}", "scenario": "case1_radial", "parameters": params}
            for k in range(3)]
    with allocate_domain() as lease, tempfile.TemporaryDirectory() as logs:
        env = lease.env()
        supervisor = Supervisor(env, Path(logs))
        for name, script, *args in (("manager", "scripted_manager.py", json.dumps(runs)),
                                    ("ca", "scripted_ca.py", "hold")):
            supervisor.nodes[name] = NodeProcess(
                name, [sys.executable, str(peers / script), *args], env, Path(logs) / name)
        for name in ("manager", "ca"):
            while "READY" not in supervisor.nodes[name].output():
                time.sleep(0.05)
        sim = supervisor.start("vessel_sim", "vessel_sim.sim_node",
                               {"traffic_subscribers": 2, "event_subscribers": 1})
        supervisor.wait("vessel_sim", 300)
        walls = [float(w) for w in re.findall(r"samples, ([0-9.]+) s wall", sim.output())]
        samples = [int(n) for n in re.findall(r"COMPLETED, (\d+) samples", sim.output())]
        supervisor.stop()
    per_step = sum(walls) / sum(samples)
    print(f"DDS lock-step: {sum(samples)} samples in {sum(walls):.2f} s wall = "
          f"{1 / per_step:.0f} samples/s ({per_step * 1e3:.2f} ms/sample, a setpoint round "
          f"trip every 2nd sample; DDS round-trip floor here ~0.5 ms)")


def bench_scenarios() -> None:
    """What scenario files cost: compiling each library file, a registry lookup by
    name (which lists the library folder), and one build at the defaults."""
    from vessel_sim.core import load_scenario_file

    print("== scenario files: compile, look up, build")
    paths = SCENARIOS.paths()
    compile_ms = {}
    for name, path in paths.items():
        best = math.inf
        for _ in range(REPEATS):
            started = time.perf_counter()
            load_scenario_file(path)
            best = min(best, time.perf_counter() - started)
        compile_ms[name] = best * 1e3
    slowest = max(compile_ms, key=compile_ms.get)
    print(f"compile a file (parse, check, build once): median "
          f"{sorted(compile_ms.values())[len(compile_ms) // 2]:.1f} ms, slowest {slowest} "
          f"{compile_ms[slowest]:.1f} ms, all {len(paths)} files {sum(compile_ms.values()):.0f} ms")
    for name in ("case1_radial", "imazu_14"):
        spec = SCENARIOS[name]
        defaults = spec.defaults()
        count = 2000
        started = time.perf_counter()
        for _ in range(count):
            spec.make(defaults)
        build = (time.perf_counter() - started) / count * 1e6
        started = time.perf_counter()
        for _ in range(count // 10):
            make_scenario(name, defaults)
        by_name = (time.perf_counter() - started) / (count // 10) * 1e6
        print(f"{name}: build {build:.0f} us; make_scenario by name (lookup + build) "
              f"{by_name:.0f} us")


SECTIONS: list[Callable[[], None]] = [bench_core, bench_lock_step, bench_scenarios]


if __name__ == "__main__":
    chosen = sys.argv[1:]  # section names without "bench_", e.g. "scenarios"; none: all
    for section in SECTIONS:
        if not chosen or section.__name__.removeprefix("bench_") in chosen:
            section()
