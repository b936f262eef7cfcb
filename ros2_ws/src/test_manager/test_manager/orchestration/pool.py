"""Direct-backend simulations on N workers: in this process, or on Ray.

A :class:`SimulationPool` runs :func:`run_job` (``direct.simulate`` plus
its timing) for jobs submitted under a key, and hands results back as they
finish:

- :class:`InlinePool`: one worker, this process, no start-up cost (the
  campaign and ground-truth default with one worker);
- :class:`RayPool`: N workers on Ray (``ray`` from PyPI). By default a
  local Ray is started for the run (``num_cpus`` = N, a 100 MB object store,
  no dashboard, workers' output not forwarded) and shut down after it;
  with ``address`` an existing cluster is joined (``ray.init(address=...)``)
  and left running. Results are taken with ``ray.wait`` as they finish.
  Retries are explicit: a task whose worker process dies (killed, out of
  memory) is run again up to :data:`RAY_MAX_RETRIES` times, while an
  exception inside the simulation is not retried (it is deterministic, so
  it would only repeat) and is raised as :class:`PoolError`. An abandoned
  job (e.g. a cancelled run) is left to finish in its worker and its result
  dropped: ``ray.cancel`` races with a task that is just finishing and then
  aborts the driver (Ray 2.58: "Tried to complete task that was not
  pending", seen here on Ctrl-C), and a run is short enough to let it end.

Workers need the bench's environment (``PYTHONPATH`` and the other paths
of ``scripts/autosim_env.runtime_env()``, ``AUTOSIM_*``, BLAS settings). A
local Ray inherits it from this process; a joined cluster gets it as
``runtime_env={"env_vars": ...}`` (:func:`worker_env`), so its nodes need
this checkout, set up, at the same path, and its Python the venv's (start
the nodes with ``.venv/bin/ray start ...`` from the checkout). Each worker
runs BLAS on one thread: the workers already use every core.

Fault injection (for tests of determinism): with ``AUTOSIM_INJECT_DELAY=
"MAX_S:SEED"`` in the environment, every job sleeps a seeded-random time,
uniform in [0, MAX_S) seconds and drawn from (SEED, run id), before it
returns, so that results arrive in an order that changes with SEED.
"""
from __future__ import annotations

import json
import os
import time
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Protocol

import numpy as np

from vessel_sim.core import LoopSettings

from .ca import BCMPC
from .direct import simulate

#: Environment variable of the fault-injection hook (module docstring).
INJECT_DELAY = "AUTOSIM_INJECT_DELAY"
#: Times Ray runs a task again whose worker process died.
RAY_MAX_RETRIES = 2
#: Object store of a local Ray [bytes]: results are a few hundred bytes each.
RAY_OBJECT_STORE = 100 * 2**20
#: Variables a worker on another node needs, besides every ``AUTOSIM_*`` one.
WORKER_VARIABLES = ("PYTHONPATH", "LD_LIBRARY_PATH", "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH",
                    "RMW_IMPLEMENTATION", "MPLBACKEND", "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
_ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class PoolError(RuntimeError):
    """A simulation failed in its worker, or the pool cannot start; says which and why."""


@dataclass(frozen=True)
class SimSettings:
    """What every job of a campaign shares: the requirements (the monitor's JSON
    spec, see ``bench.requirement_specs``), the sample and CA periods [s],
    the CA system under test (``ca.py``: built-in or a policy in Python) and how the
    driver loop publishes (the simulator node's ``LoopSettings``: the truth
    in the batches the monitor node would score)."""

    requirement_specs: tuple[object, ...]
    sample_period: float
    ca_period: float
    ca: str = BCMPC
    loop: LoopSettings = LoopSettings()


@dataclass(frozen=True)
class Job:
    """One simulation: ``parameters`` gives every scenario parameter;
    ``scenario_source`` is the text of the scenario file the run is built
    from (None: the library scenario ``scenario``), so a worker on another
    host needs no scenario files; ``seed`` the run seed of a stochastic
    scenario (``vessel_sim.core.run_seed``; None: it draws no random numbers)."""

    scenario: str
    parameters: Mapping[str, float]
    run_id: str
    scenario_source: str | None = None
    seed: int | None = None


@dataclass(frozen=True)
class JobResult:
    """What a simulation gives back (its trace stays in the worker).

    ``end_reason`` is the ``EndReason`` value; ``fallbacks`` the planner's
    fallback decisions; ``seconds`` the simulation's wall time [s] in its
    worker, injected delay excluded.
    """

    robustness: Mapping[str, float]
    valid: bool
    reason: str
    end_reason: int
    samples: int
    fallbacks: int
    seconds: float


@lru_cache(maxsize=4)
def _requirements(specs_json: str) -> list[Any]:
    from stl_monitor.core.requirements import requirements_from_spec
    return requirements_from_spec(json.loads(specs_json))


def injected_delay(run_id: str, setting: str | None) -> float:
    """The delay [s] the fault-injection hook adds to run ``run_id``
    (``setting`` is the value of :data:`INJECT_DELAY`, "MAX_S:SEED"; None: 0)."""
    if not setting:
        return 0.0
    try:
        maximum, seed = setting.split(":")
        maximum_s, seed_value = float(maximum), int(seed)
    except ValueError:
        raise PoolError(f"{INJECT_DELAY} must be 'MAX_S:SEED', e.g. '0.5:1', got "
                        f"{setting!r}") from None
    rng = np.random.default_rng([seed_value, zlib.crc32(run_id.encode())])
    return float(rng.uniform(0.0, maximum_s))


def run_job(settings: SimSettings, job: Job) -> JobResult:
    """Simulate ``job`` with the direct backend (the function every worker runs)."""
    started = time.monotonic()
    result = simulate(job.scenario, job.parameters,
                      _requirements(json.dumps(settings.requirement_specs)),
                      sample_period=settings.sample_period, ca_period=settings.ca_period,
                      run_id=job.run_id, ca=settings.ca, scenario_source=job.scenario_source,
                      seed=job.seed, loop=settings.loop)
    seconds = time.monotonic() - started
    time.sleep(injected_delay(job.run_id, os.environ.get(INJECT_DELAY)))
    return JobResult(dict(result.robustness), result.valid, result.reason,
                     int(result.end_reason), result.samples, result.fallbacks, seconds)


def worker_env(env: Mapping[str, str]) -> dict[str, str]:
    """The part of the bench's environment ``env`` that workers need, BLAS on one thread."""
    wanted = {name: value for name, value in env.items()
              if name in WORKER_VARIABLES or name.startswith("AUTOSIM_")}
    return {**wanted, **_ONE_THREAD}


class SimulationPool(Protocol):
    """Runs jobs under keys; :meth:`wait` gives back those that finished."""

    workers: int

    def submit(self, key: str, job: Job) -> None: ...
    def wait(self, timeout: float) -> list[tuple[str, JobResult]]: ...
    def abandon(self, key: str) -> None: ...
    def close(self) -> None: ...


class InlinePool:
    """One worker: each job runs in this process when :meth:`wait` is called."""

    workers = 1

    def __init__(self, settings: SimSettings) -> None:
        self.settings = settings
        self._jobs: dict[str, Job] = {}

    def submit(self, key: str, job: Job) -> None:
        self._jobs[key] = job

    def wait(self, timeout: float) -> list[tuple[str, JobResult]]:
        """Run the oldest job and return it (``timeout`` does not apply)."""
        if not self._jobs:
            return []
        key = next(iter(self._jobs))
        return [(key, run_job(self.settings, self._jobs.pop(key)))]

    def abandon(self, key: str) -> None:
        self._jobs.pop(key, None)

    def close(self) -> None:
        self._jobs.clear()


class RayPool:
    """``workers`` jobs at once on Ray (module docstring).

    A Ray already initialised in this process (e.g. by a test fixture) is
    used as it is and left running.
    """

    def __init__(self, settings: SimSettings, workers: int, *, address: str | None = None,
                 env: Mapping[str, str] | None = None) -> None:
        import ray

        self._ray = ray
        self.workers = workers
        self._owner = not ray.is_initialized()
        if self._owner:
            init_ray(workers, address=address, env=env)
        self._remote = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES,
                                  retry_exceptions=False)(run_job)
        self._settings = ray.put(settings)
        self._refs: dict[Any, str] = {}

    def submit(self, key: str, job: Job) -> None:
        self._refs[self._remote.remote(self._settings, job)] = key

    def wait(self, timeout: float) -> list[tuple[str, JobResult]]:
        """The jobs that finished within ``timeout`` seconds (at least one, if any
        finishes in time), in no particular order."""
        if not self._refs:
            return []
        ready, _ = self._ray.wait(list(self._refs), num_returns=1, timeout=timeout)
        if ready:  # everything else that is done already, too
            ready, _ = self._ray.wait(list(self._refs), num_returns=len(self._refs), timeout=0)
        finished = []
        for ref in ready:
            key = self._refs.pop(ref)
            try:
                finished.append((key, self._ray.get(ref)))
            except self._ray.exceptions.RayError as error:
                raise PoolError(f"the simulation of {key} failed in its Ray worker: "
                                f"{error}") from None
        return finished

    def abandon(self, key: str) -> None:
        """Never return the result of job ``key`` (it may still run to its end)."""
        self._refs = {ref: owner for ref, owner in self._refs.items() if owner != key}

    def close(self) -> None:
        """Abandon what is left; shut Ray down if this pool started it (that ends
        the jobs still running; a joined cluster ends them with this driver)."""
        self._refs.clear()
        if self._owner and self._ray.is_initialized():
            self._ray.shutdown()


def init_ray(workers: int, *, address: str | None = None,
             env: Mapping[str, str] | None = None) -> None:
    """Start a local Ray of ``workers`` CPUs, or join the cluster at ``address``
    (module docstring); ``env`` is the bench's environment (default: this process's)."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no reports to the internet
    import ray

    options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                               "logging_level": "WARNING"}
    if address is None:
        # A local Ray inherits this process's environment; passing it as
        # runtime_env too would start every worker afresh (+4 s here).
        options.update(num_cpus=workers, object_store_memory=RAY_OBJECT_STORE)
    else:
        options.update(address=address, runtime_env={"env_vars": worker_env(env or os.environ)})
    try:
        ray.init(**options)
    except (ConnectionError, ValueError, RuntimeError) as error:
        where = f"the Ray cluster at {address}" if address else "a local Ray"
        raise PoolError(f"cannot start or join {where}: {error}") from None


def open_pool(settings: SimSettings, workers: int, *, address: str | None = None,
              env: Mapping[str, str] | None = None) -> SimulationPool:
    """:class:`InlinePool` for one worker without a cluster, else :class:`RayPool`."""
    if workers == 1 and address is None:
        return InlinePool(settings)
    return RayPool(settings, workers, address=address, env=env)

