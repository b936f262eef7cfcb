"""Named presets of a scenario file's ``perception:`` and ``environment:`` blocks.

A preset is a block written in the file's own terms (degrees, the file's
keys), laid under what the file gives (``scenario_blocks.py``):
``perception: {preset: typical_coastal, radar: {clutter_rate: 2}}``.

``typical_coastal`` perception: every target carries AIS class A, the own
ship an ARPA-like radar and GNSS, gyro and log, and a Kalman tracker fuses
them. It switches those sensors on; their values are the settings'
defaults (``perception/config.py``), tabled with their sources in
``docs/scenarios.md``:

- AIS: report intervals and field resolutions of ITU-R M.1371-5; the
  reporting ship's GNSS σ 3 m (typical GNSS 1–3 m, plus the antenna's
  offset from the hull's centre), velocity σ 0.05 m/s (a Doppler
  velocity); 2 s latency (the issue's example of a late report); 5 %
  lost reports (a loaded data link; a choice, sweep it).
- radar: NTNU colav-simulator's radar scenario (2000 m, one scan per 2 s,
  detection probability 0.95, 5 clutter detections per scan) with its
  polar noise (σ 8 m, 1 deg); 40 m minimum range (IMO's radar performance
  standard, MSC.192(79), asks for detection from 40 m).
- navigation: GNSS σ 1.5 m wandering with a 60 s correlation time (a GNSS
  position error drifts slowly with the satellites, atmosphere and
  multipath; the 60 s is a choice) and 0.05 m/s, gyro σ 0.2 deg, rate of
  turn σ 0.1 deg/s, log σ 0.1 m/s (REFERENCE.md: GNSS 1–3 m, gyro
  0.1–0.5 deg).
- tracker: constant-velocity Kalman filter with q = 0.15 m²/s³
  (colav-simulator's), a 99 % gate, 3-of-4 confirmation, 3-of-3 deletion,
  30 s coasting.

``typical_coastal`` environment: a 0.5 m/s (1 kn) current, a common tidal
stream along a coast, setting towards 090 (across a northbound route),
varying by σ 0.05 m/s and 5 deg with a 5-minute time constant. No wind.
"""
from __future__ import annotations

from types import MappingProxyType

PERCEPTION_PRESETS = MappingProxyType({
    "typical_coastal": {"navigation": {}, "ais": {}, "radar": {}, "tracker": {"type": "kalman"}},
})

ENVIRONMENT_PRESETS = MappingProxyType({
    "typical_coastal": {"current": {"speed": 0.5, "direction": 90.0,
                                    "variation": {"speed_std": 0.05, "direction_std": 5.0,
                                                  "time_constant": 300.0}}},
})
