"""The target tracker: consistency (NEES) on crossing targets, M-of-N, deletion, AIS fusion.

The consistency test follows Bar-Shalom et al. (2001, §5.4.2): over M
Monte-Carlo runs the NEES averaged per time step lies in the two-sided 95 %
χ² interval of its M·n degrees of freedom (n = 4 per target) at most
steps, when the truth moves as the filter's model says (constant velocity
with white acceleration of the filter's q) and is measured by the radar
model the filter assumes. A filter told half the radar's noise fails the
same test (the test can fail).
"""
import math

import numpy as np
import pytest
from scipy.stats import chi2

from vessel_sim.core.perception import (AISConfig, NavigationConfig, PERFECT_NAVIGATION,
                                        RadarConfig, TrackerConfig, TrackSource)
from vessel_sim.core.perception.ais import AISReport
from vessel_sim.core.perception.radar import Radar
from vessel_sim.core.perception.tracker import KalmanTracker, radar_measurements
from vessel_sim.core.perception.truth import TruthSample
from vessel_sim.core.seeding import RandomStreams

Q = 0.002  # m²/s³: targets that wander a little (σ_v 0.5 m/s over the 2 minutes)
RADAR = RadarConfig(range=2000.0, min_range=40.0, period=2.0, range_std=8.0,
                    bearing_std=math.radians(1.0), detection_probability=1.0, clutter_rate=0.0)
TRACKER = TrackerConfig(process_noise=Q)
OWN = np.zeros(2)
SCANS = 59  # every phase of the 2 s scan has 59 scans within 119 s
SETTLED = 4  # scans before the NEES is taken


def crossing_truth(times: list[float], rng: np.random.Generator) -> np.ndarray:
    """(K, 2, 4) states of two targets whose tracks cross at (800, 0) m, 23.6 s apart
    (closest 100 m), moving at 6 m/s, with white acceleration of spectral density Q."""
    start = np.array([[800.0, -6.0 * 60.0, 0.0, 6.0],      # west to east, at (800, 0) at 60 s
                      [800.0 - 6.0 * 83.6, 0.0, 6.0, 0.0]])  # south to north, there at 83.6 s
    states = np.empty((len(times), 2, 4))
    x = start.copy()
    x[:, :2] += times[0] * x[:, 2:]
    previous = times[0]
    for k, t in enumerate(times):
        dt = t - previous
        if dt > 0.0:
            q = Q * np.block([[dt ** 3 / 3 * np.eye(2), dt ** 2 / 2 * np.eye(2)],
                              [dt ** 2 / 2 * np.eye(2), dt * np.eye(2)]])
            x[:, :2] += dt * x[:, 2:]
            x += rng.multivariate_normal(np.zeros(4), q, size=2)
        states[k] = x
        previous = t
    return states


def sample(t: float, targets: np.ndarray) -> TruthSample:
    position = np.vstack([OWN, targets[:, :2]])
    velocity = np.vstack([np.zeros(2), targets[:, 2:]])
    return TruthSample(t, position, velocity, np.zeros(3), np.zeros(3), np.zeros(3))


def monte_carlo_nees(runs: int, assumed: RadarConfig) -> tuple[np.ndarray, list[str]]:
    """NEES (runs, K, 2) per run, scan and target from the fifth scan on (when a 3-of-4
    confirmation has had its scans; NaN where a target has no confirmed track), and the
    swaps: a track is its target's, the one nearest at its confirmation, and must stay
    nearer to it than to the other target."""
    swaps = []
    nees = []
    for run in range(runs):
        streams = RandomStreams(1000 + run)
        radar = Radar(RADAR, [streams.generator(f"radar/{k}") for k in range(2)],
                      streams.generator("radar/clutter"), streams.generator("radar/scan"))
        times = radar.scan_times(119.0)[:SCANS]
        truth = crossing_truth(times, streams.generator("truth"))
        tracker = KalmanTracker(TRACKER, assumed, PERFECT_NAVIGATION, {})
        owner: dict[int, int] = {}
        run_nees = []
        for k, t in enumerate(times):
            z, r = radar_measurements(radar.scan(sample(t, truth[k])), OWN, 0.0, assumed,
                                      PERFECT_NAVIGATION)
            tracker.radar_scan(t, z, r, OWN)
            row = [math.nan, math.nan]
            for track in tracker.tracks(t):
                position = np.array([track.north, track.east])
                distance = np.hypot(*(truth[k, :, :2] - position).T)
                target = owner.setdefault(track.id, int(np.argmin(distance)))
                if distance[1 - target] < distance[target]:
                    swaps.append(f"run {run} scan {k}: track {track.id} nearer the other target")
                error = np.concatenate((position, [track.velocity_north, track.velocity_east])
                                       ) - truth[k, target]
                covariance = np.array(track.covariance).reshape(4, 4)
                row[target] = float(error @ np.linalg.solve(covariance, error))
            if k >= SETTLED:
                run_nees.append(row)
        nees.append(run_nees)
    return np.array(nees), swaps


@pytest.fixture(scope="module")
def consistent():
    return monte_carlo_nees(50, RADAR)


def test_on_crossing_targets_each_track_stays_on_its_target(consistent):
    nees, swaps = consistent
    assert swaps == []
    assert nees.shape == (50, SCANS - SETTLED, 2)
    # A track lost to three misses in a row (a 3-sigma start) is started again within a few
    # scans; each target has its track nearly all the time.
    assert np.mean(np.isfinite(nees)) >= 0.99


def test_the_nees_of_the_tracks_is_consistent_over_monte_carlo_runs(consistent):
    nees, _ = consistent
    runs = nees.shape[0]
    samples = 2 * runs  # two targets per run
    low, high = (chi2.ppf(p, 4 * samples) / samples for p in (0.025, 0.975))
    per_step = np.nanmean(nees, axis=(0, 2))
    inside = np.mean((per_step >= low) & (per_step <= high))
    # Nominally 95 % of the steps; the per-step averages share their runs, so the fraction
    # scatters (0.78-1.0 over seed sets of 30 runs): at least 80 % of them.
    assert inside >= 0.8, (inside, low, high, per_step)
    assert 3.6 <= nees.mean() <= 4.4, nees.mean()


def test_a_filter_told_half_the_radar_noise_fails_the_same_check():
    overconfident = RadarConfig(range=2000.0, min_range=40.0, period=2.0, range_std=4.0,
                                bearing_std=math.radians(0.5), detection_probability=1.0,
                                clutter_rate=0.0)
    nees, _ = monte_carlo_nees(10, overconfident)
    samples = 2 * nees.shape[0]
    high = chi2.ppf(0.975, 4 * samples) / samples
    assert np.mean(np.nanmean(nees, axis=(0, 2)) <= high) < 0.2
    assert np.nanmean(nees) > 8.0


# --- the track logic, on scripted detections -------------------------------------------

R = np.diag([25.0, 25.0])[None]


def scripted(hits: list[bool], config: TrackerConfig = TrackerConfig()) -> list[int]:
    """Confirmed track count after each scan of a target at 500 m moving 5 m/s east,
    detected on the scans ``hits`` says."""
    tracker = KalmanTracker(config, RADAR, PERFECT_NAVIGATION, {})
    counts = []
    for k, hit in enumerate(hits):
        t = 2.0 * k
        z = np.array([[500.0, 5.0 * t]]) if hit else np.empty((0, 2))
        tracker.radar_scan(t, z, R if hit else np.empty((0, 2, 2)), OWN)
        counts.append(len(tracker.tracks(t)))
    return counts


def test_a_track_is_confirmed_by_its_third_detection_within_four_scans():
    assert scripted([True, True, True]) == [0, 0, 1]
    assert scripted([True, False, True, True]) == [0, 0, 0, 1]
    assert scripted([True, False, False, True, True]) == [0, 0, 0, 0, 0]  # dropped at scan 3


def test_a_confirmed_radar_track_is_deleted_after_three_misses_in_three_scans():
    assert scripted([True] * 3 + [False] * 2 + [True] + [False] * 3) == \
        [0, 0, 1, 1, 1, 1, 1, 1, 0]
    looser = TrackerConfig(delete_misses=3, delete_scans=5)
    assert scripted([True] * 3 + [False, True, False, True, False], looser)[-1] == 0


def test_a_track_coasts_at_most_its_coast_time():
    tracker = KalmanTracker(TrackerConfig(coast_time=10.0), RADAR, PERFECT_NAVIGATION, {})
    for k in range(3):
        tracker.radar_scan(2.0 * k, np.array([[500.0, 10.0 * k]]), R, OWN)
    assert len(tracker.tracks(14.0)) == 1 and tracker.tracks(14.0)[0].time_since_update == 10.0
    assert tracker.tracks(14.5) == ()


def report(t: float, received: float, north: float, east: float, mmsi: int = 257000001):
    return AISReport(0, mmsi, t, received, north, east, 5.0, math.pi / 2, 0.0, 5.0, 30.0, 6.0)


def test_ais_and_radar_of_one_target_fuse_into_one_track_with_its_identity():
    ais = AISConfig()
    tracker = KalmanTracker(TRACKER, RADAR, PERFECT_NAVIGATION, {ais.mmsi: ais})
    for k in range(3):
        tracker.radar_scan(2.0 * k, np.array([[500.0, 10.0 * k]]), R, OWN)
    (track,) = tracker.tracks(4.0)
    assert track.source is TrackSource.RADAR and track.mmsi == 0 and track.length == 0.0
    tracker.ais_report(report(3.0, 5.0, 500.0, 25.0))
    (fused,) = tracker.tracks(5.0)
    assert (fused.id, fused.source, fused.mmsi) == (track.id, TrackSource.FUSED, ais.mmsi)
    assert (fused.length, fused.beam) == (30.0, 6.0)
    tracker.radar_scan(6.0, np.array([[500.0, 30.0]]), R, OWN)
    assert [t.id for t in tracker.tracks(6.0)] == [track.id]


def test_an_ais_report_alone_starts_a_track_moved_forward_by_its_latency():
    ais = AISConfig()
    tracker = KalmanTracker(TRACKER, None, PERFECT_NAVIGATION, {ais.mmsi: ais})
    tracker.ais_report(report(10.0, 12.0, 500.0, 100.0))
    (track,) = tracker.tracks(12.0)
    assert track.source is TrackSource.AIS and track.mmsi == ais.mmsi
    # Reported at t = 10 s at east 100 m, moving east at 5 m/s: at its arrival it is at 110 m.
    assert (track.north, track.east) == pytest.approx((500.0, 110.0))
    assert track.age == 0.0 and track.time_since_update == 0.0


def test_clutter_alone_confirms_few_false_tracks():
    config = RadarConfig(detection_probability=0.0, clutter_rate=5.0)
    streams = RandomStreams(9)
    radar = Radar(config, [streams.generator("radar/x")], streams.generator("radar/clutter"),
                  streams.generator("radar/scan"))
    tracker = KalmanTracker(TrackerConfig(), config, NavigationConfig(), {})
    confirmed = set()
    nowhere = np.array([[1e5, 1e5]])
    for t in radar.scan_times(600.0):  # 300 scans, 1500 clutter detections
        world = TruthSample(t, np.vstack([OWN, nowhere]), np.zeros((2, 2)), np.zeros(2),
                            np.zeros(2), np.zeros(2))
        z, r = radar_measurements(radar.scan(world), OWN, 0.0, config, NavigationConfig())
        tracker.radar_scan(t, z, r, OWN)
        confirmed |= {track.id for track in tracker.tracks(t)}
    assert len(confirmed) <= 3, confirmed
