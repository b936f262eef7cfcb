"""Exception classes of the vessel simulator core.

Every bad input raises one of these, with a message that names the
offending item and states what is allowed; nothing is silently defaulted.
"""
from __future__ import annotations


class VesselSimError(Exception):
    """Base class of every error raised by ``vessel_sim.core``."""


class ParamsError(VesselSimError, ValueError):
    """A vessel parameter or simulator configuration value is not allowed.

    ``field`` names the offending setting (e.g. ``"sample_period"``) where
    one does, so that a caller can point at the key its user wrote.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class BehaviourError(VesselSimError, ValueError):
    """An obstacle behaviour (trigger, course change, waypoint list) is malformed."""


class ScenarioError(VesselSimError, ValueError):
    """Unknown scenario, unknown/missing/out-of-range parameter, or an invalid scenario."""


class InvalidSetpointError(VesselSimError, ValueError):
    """A course/speed setpoint is NaN, infinite or physically out of range."""


class LockStepError(VesselSimError, RuntimeError):
    """The run engine was driven against its lock-step protocol (a caller bug)."""
