"""Perception: what the CA system sees of the world through its sensors and tracker.

Sensor models (``ais``, ``radar``, ``navigation``), the tracker
(``tracker``), their settings (``config``), the records the CA system
receives (``types``) and the layer that runs them for one run (``layer``),
on the true world as the engine hands it over (``truth``). Pure numpy and
scipy; every random number comes from a named stream of the run seed
(``..seeding``).
"""
from .config import (AISConfig, NavigationConfig, PERFECT_NAVIGATION, PerceptionConfig,
                     RadarConfig, TrackerConfig)
from .layer import PerceptionLayer
from .types import (AISReceived, MeasuredOwnShip, PerceivedInput, RadarPicture, Track,
                    TrackSource)

__all__ = ["AISConfig", "AISReceived", "MeasuredOwnShip", "NavigationConfig", "PERFECT_NAVIGATION",
           "PerceivedInput", "PerceptionConfig", "PerceptionLayer", "RadarConfig", "RadarPicture", "Track",
           "TrackSource", "TrackerConfig"]
