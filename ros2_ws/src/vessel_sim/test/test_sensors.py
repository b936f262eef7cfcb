"""The sensor models' statistics against their parameters, over many seeded samples.

Tolerances: a rate estimated from n Bernoulli trials is within 4 binomial
standard errors of its parameter; a standard deviation estimated from n
normal samples within 4 × σ/√(2n) (its standard error); a mean interval
exactly as the schedule says (the schedule has no randomness after its
phase). Each test would fail on a model that ignored the parameter.
"""
import math

import numpy as np
import pytest

from vessel_sim.core.gauss_markov import GaussMarkov, gauss_markov_series
from vessel_sim.core.perception import AISConfig, NavigationConfig, RadarConfig
from vessel_sim.core.perception.ais import (COG_RESOLUTION, KNOT, POSITION_RESOLUTION,
                                            SOG_RESOLUTION, AISTransponder, report_interval)
from vessel_sim.core.perception.navigation import Navigation
from vessel_sim.core.perception.radar import Radar
from vessel_sim.core.perception.truth import TruthSample
from vessel_sim.core.seeding import RandomStreams


def within_binomial(count: int, trials: int, p: float) -> bool:
    return abs(count / trials - p) <= 4.0 * math.sqrt(p * (1.0 - p) / trials) + 1e-12


def within_std(samples: np.ndarray, sigma: float) -> bool:
    return abs(np.std(samples) - sigma) <= 4.0 * sigma / math.sqrt(2.0 * samples.size)


def world(t: float, target_speed: float, yaw_rate: float = 0.0, course: float = 0.3,
          target_at=(1000.0, 0.0)) -> TruthSample:
    """Own ship at rest at the origin heading north; one target moving straight."""
    velocity = (target_speed * math.cos(course), target_speed * math.sin(course))
    position = np.array([[0.0, 0.0],
                         [target_at[0] + velocity[0] * t, target_at[1] + velocity[1] * t]])
    return TruthSample(t, position, np.array([[0.0, 0.0], velocity]), np.array([0.0, course]),
                       np.array([0.0, yaw_rate]), np.array([0.0, target_speed]))


def ais_reports(config: AISConfig, speed: float, yaw_rate: float = 0.0, duration: float = 3600.0,
                seed: int = 1, step: float = 0.5):
    """The reports of a target moving straight, the world sampled every ``step`` [s]
    (exact between samples: it moves at constant velocity)."""
    start = world(0.0, speed, yaw_rate)
    transponder = AISTransponder(config, 0, 20.0, 5.0, RandomStreams(seed).generator("ais/x"),
                                 start)
    reports = transponder.reports(None, start)
    previous = start
    for k in range(1, int(duration / step) + 1):
        sample = world(step * k, speed, yaw_rate)
        reports += transponder.reports(previous, sample)
        previous = sample
    return reports


@pytest.mark.parametrize("transponder_class, knots, turning, at_anchor, interval", [
    ("A", 5.0, False, False, 10.0), ("A", 14.0, False, False, 10.0),
    ("A", 18.0, False, False, 6.0), ("A", 30.0, False, False, 2.0),
    ("A", 5.0, True, False, 10.0 / 3.0), ("A", 18.0, True, False, 2.0),
    ("A", 30.0, True, False, 2.0), ("A", 1.0, False, True, 180.0),
    ("A", 5.0, False, True, 10.0),
    ("B", 1.5, False, False, 180.0), ("B", 10.0, False, False, 30.0),
])
def test_ais_reports_come_at_the_interval_of_their_class_speed_and_turn(
        transponder_class, knots, turning, at_anchor, interval):
    config = AISConfig(transponder_class=transponder_class, at_anchor=at_anchor, dropout=0.0,
                       position_std=0.0, velocity_std=0.0)
    yaw_rate = math.radians(2.0) if turning else 0.0
    reports = ais_reports(config, knots * KNOT, yaw_rate, duration=1800.0)
    times = np.array([r.time for r in reports])
    assert report_interval(config, knots * KNOT, yaw_rate) == interval
    assert np.allclose(np.diff(times), interval, atol=1e-9)
    # The first report lies within one interval before t = 0: the picture is warm at the start.
    assert -interval <= times[0] < 0.0
    assert all(r.received == r.time + config.latency for r in reports)


def test_ais_loses_reports_at_its_dropout_rate_and_keeps_the_schedule():
    config = AISConfig(dropout=0.2)
    reports = ais_reports(config, 5.0, duration=36000.0, step=10.0)  # 10 h at 10 s: 3600 slots
    slots = int(36000.0 / 10.0) + 1
    assert within_binomial(slots - len(reports), slots, 0.2)
    gaps = np.diff([r.time for r in reports])
    assert np.allclose(gaps / 10.0, np.round(gaps / 10.0), atol=1e-9)  # lost slots, same grid


def test_ais_position_and_velocity_noise_have_their_standard_deviations():
    config = AISConfig(position_std=4.0, velocity_std=0.3, dropout=0.0)
    speed = 5.0
    reports = ais_reports(config, speed, duration=36000.0, step=10.0)
    truth = [world(r.time, speed) for r in reports]
    north = np.array([r.north - w.position[1, 0] for r, w in zip(reports, truth)])
    east = np.array([r.east - w.position[1, 1] for r, w in zip(reports, truth)])
    v_north = np.array([r.velocity_north - w.velocity[1, 0] for r, w in zip(reports, truth)])
    assert within_std(north, 4.0) and within_std(east, 4.0)
    assert abs(north.mean()) < 4.0 * 4.0 / math.sqrt(north.size)
    # The velocity carries the SOG/COG quantisation as well (variance of a uniform step:
    # step²/12), along the course (SOG) and across it (COG step times the speed).
    c, s = math.cos(0.3), math.sin(0.3)
    expected = math.sqrt(0.3 ** 2 + (c * c * SOG_RESOLUTION ** 2
                                     + s * s * (speed * COG_RESOLUTION) ** 2) / 12.0)
    assert within_std(v_north, expected)


def test_ais_fields_have_their_resolution():
    reports = ais_reports(AISConfig(position_std=2.0, velocity_std=0.2), 7.3, duration=600.0)
    for r in reports:
        assert r.sog / SOG_RESOLUTION == pytest.approx(round(r.sog / SOG_RESOLUTION), abs=1e-6)
        assert r.cog / COG_RESOLUTION == pytest.approx(round(r.cog / COG_RESOLUTION), abs=1e-6)
        assert 0.0 <= r.cog < 2.0 * math.pi
        for value in (r.north, r.east):
            assert value / POSITION_RESOLUTION == pytest.approx(
                round(value / POSITION_RESOLUTION), abs=1e-6)
        assert (r.length, r.beam) == (20.0, 5.0)


def radar_scans(config: RadarConfig, count: int, target_at=(1000.0, 0.0), seed: int = 3):
    streams = RandomStreams(seed)
    radar = Radar(config, [streams.generator("radar/x")], streams.generator("radar/clutter"),
                  streams.generator("radar/scan"))
    times = radar.scan_times(count * config.period - 1e-9)
    return times, [radar.scan(world(t, 0.0, target_at=target_at)) for t in times]


def test_radar_scans_every_period_from_a_phase_in_the_first_period():
    times, _ = radar_scans(RadarConfig(period=2.5), 40)
    assert len(times) == 40 and 0.0 <= times[0] < 2.5
    assert np.allclose(np.diff(times), 2.5)


def test_radar_detects_at_its_detection_probability_with_its_noise():
    config = RadarConfig(detection_probability=0.8, clutter_rate=0.0, range_std=6.0,
                         bearing_std=math.radians(0.7))
    _, scans = radar_scans(config, 4000, target_at=(600.0, 800.0))
    detected = [s for s in scans if s.range.size]
    assert within_binomial(len(detected), len(scans), 0.8)
    assert all(list(s.origin) == [0] for s in detected)
    ranges = np.array([s.range[0] for s in detected]) - 1000.0
    bearings = np.array([s.bearing[0] for s in detected]) - math.atan2(800.0, 600.0)
    assert within_std(ranges, 6.0) and within_std(bearings, math.radians(0.7))


@pytest.mark.parametrize("distance", [30.0, 2100.0])
def test_radar_never_detects_outside_its_coverage(distance):
    _, scans = radar_scans(RadarConfig(detection_probability=1.0, clutter_rate=0.0), 200,
                           target_at=(distance, 0.0))
    assert all(s.range.size == 0 for s in scans)


def test_clutter_is_poisson_at_its_rate_and_uniform_over_the_covered_area():
    config = RadarConfig(detection_probability=0.0, clutter_rate=5.0, range=2000.0,
                         min_range=100.0)
    _, scans = radar_scans(config, 3000)
    counts = np.array([s.range.size for s in scans])
    assert abs(counts.mean() - 5.0) <= 4.0 * math.sqrt(5.0 / counts.size)
    assert abs(counts.var() / 5.0 - 1.0) < 0.15  # Poisson: variance = mean
    ranges = np.concatenate([s.range for s in scans])
    bearings = np.concatenate([s.bearing for s in scans])
    assert ranges.min() >= 100.0 and ranges.max() <= 2000.0
    assert all((s.origin == -1).all() for s in scans)
    # Uniform in area: range² is uniform on [min², max²]; bearing uniform on (-π, π].
    squared = (ranges ** 2 - 100.0 ** 2) / (2000.0 ** 2 - 100.0 ** 2)
    assert abs(squared.mean() - 0.5) < 4.0 * math.sqrt(1.0 / 12.0 / squared.size)
    assert abs(np.mean(bearings)) < 4.0 * math.pi / math.sqrt(3.0 * bearings.size)


def test_navigation_errors_have_their_standard_deviations():
    config = NavigationConfig(gnss_position_std=2.0, gnss_time_constant=0.0,
                              gnss_velocity_std=0.1,
                              heading_std=math.radians(0.3), rate_std=math.radians(0.2),
                              speed_std=0.15)
    navigation = Navigation(config, "own", 8.45, 2.71, RandomStreams(5))
    errors = []
    for k in range(4000):
        sample = world(float(k), 0.0)
        sample = TruthSample(sample.t, sample.position, np.array([[3.0, 4.0], [0.0, 0.0]]),
                             np.array([0.5, 0.0]), np.array([0.01, 0.0]), np.array([5.0, 0.0]))
        own = navigation.measure(sample)
        errors.append((own.north, own.east, own.speed - 5.0, own.heading - 0.5,
                       own.yaw_rate - 0.01, own.speed_through_water - 5.0))
    errors = np.array(errors)
    assert within_std(errors[:, 0], 2.0) and within_std(errors[:, 1], 2.0)
    assert within_std(errors[:, 2], 0.1)  # SOG along the velocity: the along-track error
    assert within_std(errors[:, 3], math.radians(0.3))
    assert within_std(errors[:, 4], math.radians(0.2))
    assert within_std(errors[:, 5], 0.15)


def test_a_correlated_gnss_error_decays_with_its_time_constant():
    process = GaussMarkov(1.5, 20.0, np.random.default_rng(7), 1)
    samples = np.array([process.at(float(t))[0] for t in range(20000)])
    # 20000 samples 1 s apart at τ = 20 s are worth about 500 independent ones.
    assert abs(np.std(samples) - 1.5) < 4.0 * 1.5 / math.sqrt(2.0 * 500)
    lag1 = np.corrcoef(samples[:-1], samples[1:])[0, 1]
    assert lag1 == pytest.approx(math.exp(-1.0 / 20.0), abs=0.01)


def test_the_gauss_markov_series_is_stationary_with_its_std_and_correlation():
    series = gauss_markov_series(0.2, 50.0, 0.5, 200_000, np.random.default_rng(11))
    assert abs(np.std(series) - 0.2) < 0.01  # correlated samples: wider than i.i.d.
    lag = np.corrcoef(series[:-10], series[10:])[0, 1]
    assert lag == pytest.approx(math.exp(-5.0 / 50.0), abs=0.01)
    white = gauss_markov_series(0.2, 0.0, 0.5, 20_000, np.random.default_rng(11))
    assert within_std(white, 0.2)
    assert abs(np.corrcoef(white[:-1], white[1:])[0, 1]) < 4.0 / math.sqrt(white.size)
