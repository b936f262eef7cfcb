"""Flawed variants of the BC-MPC: the real planner, each with one known, realistic defect.

Mutation testing applied to CA systems: a test bench earns trust by
catching faults it was not told about. Every variant is a named
:class:`BCMPCConfig` of the unchanged planner; it changes the CA system
only, never the scenario or the monitor. ``docs/flaws.md`` tables what
each one gets wrong, what a real system would have to get wrong to show
it, and where it fails.

The unflawed planner is variant ``""`` (:data:`UNFLAWED`).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

from .config import BCMPCConfig
from .planner import BCMPCPlanner

UNFLAWED = ""


@dataclass(frozen=True)
class Variant:
    """A flawed BC-MPC: its name, its flaw in one sentence, and its configuration."""

    name: str
    flaw: str
    config: BCMPCConfig


class UnknownVariantError(ValueError):
    """A variant name that is not in :data:`VARIANTS`."""


VARIANTS = MappingProxyType({v.name: v for v in (
    Variant("late_reaction",
            "sees an obstacle only inside 150 m (a short-range sensor as the only input)",
            BCMPCConfig(detection_range=150.0)),
    Variant("blind_sector",
            "sees nothing at relative bearings 22.5-112.5 deg (a failed starboard-bow "
            "sensor unit)",
            BCMPCConfig(blind_sector_deg=(22.5, 112.5))),
    Variant("short_horizon",
            "predicts 10 s ahead instead of 60 s (level-2 branches from 5 s)",
            BCMPCConfig(horizon=10.0, level1_duration=5.0)),
    Variant("head_on_port",
            "Rule-14 cost wrong-signed: passes a head-on vessel starboard to starboard, "
            "turning to port",
            BCMPCConfig(head_on_passing_side="starboard")),
    Variant("stationary_targets",
            "ignores the obstacles' speed: predicts every obstacle at rest",
            BCMPCConfig(obstacle_prediction="stationary")),
    Variant("speed_gate",
            "the tracker drops obstacles faster than 18 m/s (a velocity gate set for "
            "slow traffic)",
            BCMPCConfig(max_tracked_speed=18.0)),
    Variant("track_jump_gate",
            "distrusts a track for 10 s after it moves more than 3 m off where its "
            "previous fix and velocity put it, and does not see it meanwhile (a "
            "plausibility check tuned on perfect tracks)",
            BCMPCConfig(max_track_jump=3.0, distrust_time=10.0)),
    Variant("speed_change_stop",
            "takes a target whose speed estimate changes by more than 0.2 m/s between "
            "decisions as stopping and predicts it at rest for 10 s (a manoeuvre check "
            "tuned on perfect tracks)",
            BCMPCConfig(max_speed_change=0.2, distrust_time=10.0)),
)})


def variant_config(name: str) -> BCMPCConfig:
    """The configuration of variant ``name`` (:data:`UNFLAWED` for the real planner)."""
    if name == UNFLAWED:
        return BCMPCConfig()
    if name not in VARIANTS:
        raise UnknownVariantError(f"unknown BC-MPC variant {name!r}; known variants: "
                                  f"{', '.join(VARIANTS)}")
    return VARIANTS[name].config


def make_planner(name: str = UNFLAWED) -> BCMPCPlanner:
    """A fresh planner of variant ``name``."""
    return BCMPCPlanner(variant_config(name))
