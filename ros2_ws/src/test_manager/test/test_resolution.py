"""The resolution of a Verified claim, on spike landscapes (no simulator)."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from test_manager.studies import resolution
from test_manager.search.campaign import load_campaign
from test_manager.search.certificate import (CALIBRATED_RESOLUTION_RATIO, RESOLUTION_RATIO,
                                             length_scale_for)
from test_manager.search.claims import (CalibratedScale, CoverResolution, FixedScale,
                                        StatedDelta)
from test_manager.search.verifier import GPSettings, Verdict, Verifier

CAMPAIGNS = Path(__file__).resolve().parents[4] / "campaigns"


@pytest.fixture(scope="module")
def default_case():
    """The default campaign's Case-1 grid (321 points, ℓ = 10 deg) and its GP settings."""
    config = load_campaign(CAMPAIGNS / "default.yaml")
    (case,) = config.cases
    return case, config.gp


def _fixed(settings):
    """``settings`` with the fixed scale and no covering: the paper's model with δ."""
    return dataclasses.replace(settings, scale=FixedScale(), checks=())


def test_a_spike_is_a_box_of_its_width_in_length_scales(default_case):
    case, _ = default_case
    centre = case.index_of({"theta": 40.0})
    values = resolution.spike_landscape(case, centre, 1.5)  # 15 deg wide: 33 … 47 deg
    failing = case.grid[values < 0, 0]
    np.testing.assert_array_equal(failing, np.arange(33.0, 48.0))
    assert set(np.unique(values)) == {resolution.DEPTH, resolution.BASE}


@pytest.fixture(scope="module")
def default_resolution(default_case):
    case, settings = default_case
    return resolution.measure(case, settings, widths=(0.25, 1.0, RESOLUTION_RATIO), centres=12,
                              budget=300)


def test_the_default_campaign_finds_every_failure_as_wide_as_its_resolution(default_resolution):
    by_width = {row.width: row for row in default_resolution.rows}
    widest = by_width[RESOLUTION_RATIO]
    assert widest.detected == widest.trials == 12
    assert default_resolution.ratio is not None and default_resolution.ratio <= RESOLUTION_RATIO
    assert default_resolution.resolution() == pytest.approx((default_resolution.ratio * 10.0,))
    # A failure a quarter of a length scale wide (3 grid points) is often verified away:
    # that is why a Verified must state its resolution.
    narrow = by_width[0.25]
    assert narrow.points == 3 and narrow.verified >= 3


def test_a_missed_spike_is_one_the_verifier_never_sampled(default_case):
    case, settings = default_case
    centre_rng = np.random.default_rng((250, resolution.SPIKE_STREAM))
    for centre in centre_rng.choice(case.n_points, size=12, replace=False):
        values = resolution.spike_landscape(case, int(centre), 0.25)
        verifier = resolution.run_on_values(
            Verifier(case, "safety", budget=300, seed=0, settings=settings), values)
        points, _ = verifier.observed()
        sampled = np.isin(case.grid[values < 0, 0], points[:, 0])
        assert (verifier.verdict is Verdict.FALSIFIED) == sampled.any()


def test_a_calibrated_scale_finds_every_failure_as_wide_as_its_resolution(default_case):
    # A calibrated σ verifies flat landscapes sooner, so its stated resolution is wider.
    case, settings = default_case
    calibrated = dataclasses.replace(_fixed(settings), scale=CalibratedScale())
    table = resolution.measure(case, calibrated, widths=(1.0, CALIBRATED_RESOLUTION_RATIO),
                               centres=12, budget=300)
    by_width = {row.width: row for row in table.rows}
    assert by_width[CALIBRATED_RESOLUTION_RATIO].detected == 12
    fixed = resolution.measure(case, _fixed(settings), widths=(1.0,), centres=12, budget=300)
    assert by_width[1.0].detected <= fixed.rows[0].detected


def test_a_resolution_plans_the_length_scale():
    assert length_scale_for(15.0) == pytest.approx(15.0 / RESOLUTION_RATIO)
    calibrated = GPSettings(confidence=StatedDelta(0.01), scale=CalibratedScale())
    assert calibrated.resolution_ratio() == CALIBRATED_RESOLUTION_RATIO
    assert dataclasses.replace(calibrated, checks=(CoverResolution(),)).resolution_ratio() \
        == RESOLUTION_RATIO  # covering guarantees 1.5 ℓ again
    assert length_scale_for(15.0, calibrated.resolution_ratio()) == pytest.approx(5.0)
    assert resolution.resolution_of(RESOLUTION_RATIO, (6.0, 2.0)) == pytest.approx((9.0, 3.0))


def test_covering_the_resolution_finds_every_failure_as_wide_as_it(default_case):
    # A calibrated σ alone misses boxes 1.5 ℓ wide (docs/verification.md); covering
    # them makes the resolution a guarantee instead of a measurement.
    case, settings = default_case
    assert settings.scale == CalibratedScale() and settings.checks == (CoverResolution(),)
    table = resolution.measure(case, settings, widths=(RESOLUTION_RATIO,), centres=40, budget=300)
    assert table.rows[0].detected == 40


def test_the_miss_rate_bound_after_trials_without_a_miss():
    assert resolution.miss_rate_bound(100) == pytest.approx(0.0295, abs=1e-4)
    assert resolution.miss_rate_bound(300) == pytest.approx(0.00994, abs=1e-4)
