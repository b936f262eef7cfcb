"""The certificate-defaults study (test_manager.studies.certificate_study) and its script.

Synthetic ground truths with known failure widths on θ = -40:1:40 (81 points,
ℓ = 5 deg, so the resolution 1.5 ℓ is a box of 7 grid points), and the
script's quick mode on a coarse sub-grid of the committed Case-1 ground truth.
"""
from __future__ import annotations

import numpy as np
import pytest
from campaign_util import checkout
from test_manager.studies import certificate_study as cs
from test_manager.studies import ground_truth as gt
from test_manager.cli import certificate_study as certificate_study_cli
from test_manager.search.case import CaseDefinition, ParameterRange
from test_manager.search.certificate import CALIBRATED_RESOLUTION_RATIO
from test_manager.search.claims import CalibratedScale, FittedScale, StatedDelta, ValidationGate
from test_manager.search.verifier import GPSettings

CASE = CaseDefinition("c", "case1_radial", (ParameterRange("theta", -40, 40, 1, 5, "deg"),), {},
                      ("safety",))


def truth_with_failure(points: int, start: float = 10.0) -> gt.GroundTruth:
    """0.6 everywhere but ``points`` consecutive grid points from θ = ``start`` deg at -0.3."""
    theta = CASE.grid[:, 0]
    values = np.where((theta >= start) & (theta < start + points), -0.3, 0.6)
    truth = gt.GroundTruth.empty(CASE, ("safety",), {"code": {"source_digest": "sha256:test"}})
    truth.robustness[:] = values[None, :]
    truth.valid[:] = True
    truth.done[:] = True
    truth.end_reason[:] = 0
    truth.samples[:] = 601
    return truth


@pytest.mark.parametrize("points, wide", [(0, False), (1, False), (6, False), (7, True),
                                          (20, True)])
def test_a_failure_is_wide_when_it_holds_a_box_as_wide_as_the_resolution(points, wide):
    assert cs.wide_failure(truth_with_failure(points), "safety") is wide


def test_configurations_set_the_multiplier_gate_and_fit_on_the_campaigns_settings():
    base = GPSettings(kappa=1.5, confidence=StatedDelta(0.05), checks=(ValidationGate(),))
    assert cs.settings_for("table4", base) == GPSettings(kappa=1.5)
    assert cs.settings_for("table4", base).multiplier(321) == 3.0
    delta = cs.settings_for("delta+gate+fit", base)
    assert (delta.confidence, delta.checks, delta.scale, delta.kappa) == \
        (StatedDelta(cs.DELTA), (ValidationGate(),), FittedScale(), 1.5)
    calibrated = cs.settings_for("delta+gate+cal", base)
    assert calibrated.scale == CalibratedScale() and not calibrated.scale.fits
    # A configuration's name is its parts' labels.
    assert all(cs.settings_for(name, base).label() == name for name in cs.CONFIGURATIONS)
    with pytest.raises(ValueError, match=r"unknown configuration 'delta\+magic'"):
        cs.settings_for("delta+magic", base)


def test_a_failure_at_the_grid_edge_is_wide_when_it_fills_a_box_clipped_to_the_grid():
    # The box around θ = -40 deg clipped to the grid is -40 … -37: 4 points.
    assert cs.wide_failure(truth_with_failure(4, start=-40.0), "safety")
    assert not cs.wide_failure(truth_with_failure(3, start=-40.0), "safety")


def test_a_calibrated_configuration_is_judged_at_its_own_resolution():
    # 3 length scales of 5 deg: a box of 15 grid points; 7 are wide for 1.5 ℓ only.
    assert cs.wide_failure(truth_with_failure(7), "safety")
    assert not cs.wide_failure(truth_with_failure(14), "safety", CALIBRATED_RESOLUTION_RATIO)
    assert cs.wide_failure(truth_with_failure(15), "safety", CALIBRATED_RESOLUTION_RATIO)
    cell = cs.study_cell(truth_with_failure(7), "safety", "delta+cal", GPSettings(),
                         seeds=(0,), budget=81)
    assert not cell.wide_failure
    assert cell.floor == 81 // 15  # disjoint boxes 3 ℓ wide; 81 // 7 at 1.5 ℓ
    assert cs.study_cell(truth_with_failure(7), "safety", "table4", GPSettings(), seeds=(0,),
                         budget=81).floor == 81 // 7


def test_a_verified_over_a_wide_failure_is_counted_false_and_a_narrow_one_apart():
    narrow = cs.study_cell(truth_with_failure(1), "safety", "table4", GPSettings(),
                           seeds=(0, 1, 2), budget=81)
    assert narrow.truth == "FALSIFIED" and not narrow.wide_failure
    assert narrow.narrow_verified == narrow.verdicts.get("VERIFIED", 0) >= 1
    assert narrow.false_verified == 0
    wide = cs.study_cell(truth_with_failure(20), "safety", "table4", GPSettings(),
                         seeds=(0, 1, 2), budget=81)
    assert wide.wide_failure and wide.verdicts == {"FALSIFIED": 3} and wide.false_verified == 0
    assert 0 < wide.median_simulations < 81
    totals = cs.totals([narrow, wide])["table4"]
    assert totals["narrow_verified"] == narrow.narrow_verified and totals["false_verified"] == 0


def certificate_study(argv: list[str]) -> int:
    """``scripts/certificate_study.py ARGV``, in this process."""
    return certificate_study_cli.main(argv, checkout())


def test_the_script_quick_mode_writes_its_tables(tmp_path):
    output = tmp_path / "certificate.md"
    assert certificate_study(["--quick", "--stride", "8", "--seeds", "1", "--centres", "1",
                        "--truths", "case1", "--configurations", "table4", "delta+gate",
                        "--output", str(output)]) == 0
    text = output.read_text(encoding="utf-8")
    assert "### Per configuration" in text and "### Resolution on spike landscapes" in text
    for requirement in ("safety", "mission", "colreg"):
        assert f"| case1 | {requirement} |" in text
    assert "| delta+gate |" in text and "**case1 grid, table4**" in text


def test_a_flawed_ca_systems_truth_gets_rows_of_its_own(tmp_path):
    output = tmp_path / "certificate.md"
    assert certificate_study(["--quick", "--stride", "8", "--seeds", "1", "--centres", "1",
                        "--truths", "case1", "case1-speed_gate", "--configurations", "table4",
                        "--output", str(output)]) == 0
    rows = [line for line in output.read_text(encoding="utf-8").splitlines()
            if line.startswith("| case1")]
    assert [row.split(" | ")[0] for row in rows] == ["| case1"] * 3 + ["| case1-speed_gate"] * 3


def test_the_script_measures_the_resolution_alone(tmp_path):
    output = tmp_path / "resolution.md"
    assert certificate_study(["--resolution-only", "--widths", "1.5", "--centres", "1",
                        "--resolution-seeds", "0", "--configurations", "delta",
                        "--output", str(output)]) == 0
    text = output.read_text(encoding="utf-8")
    assert "**case1 grid, delta**" in text and "**case2 grid, delta**" in text
    assert "### Per configuration" not in text and "LHS seeds 0" in text


@pytest.mark.parametrize("arguments, message", [
    (["--configurations", "delta+magic"], "unknown configuration(s) delta+magic"),
    (["--seeds", "0"], "--seeds, --centres, --centres-case2, --stride and --budget must be >= 1"),
    (["--resolution-only", "--widths", "1", "0"], "--widths must be > 0, got 0"),
    (["--truths", "case9"], "no ground truth"),
])
def test_the_script_refuses_bad_arguments_with_status_2(tmp_path, capsys, arguments,
                                                         message):
    output = tmp_path / "x.md"
    assert certificate_study(["--quick", *arguments, "--output", str(output)]) == 2
    assert message in capsys.readouterr().err
    assert not output.exists()
