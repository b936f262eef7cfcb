"""Every flawed BC-MPC variant is caught: FALSIFIED within a stated budget (issue 15, item 4).

Mutation testing of the bench itself. Each variant of ``bcmpc_ca.core.variants``
(docs/flaws.md) runs a campaign on one case and requirement it fails, through
the direct backend exactly as ``run_campaign.py --backend direct --ca
bcmpc:VARIANT`` runs it (the GP verifier, the monitor's requirement, the
simulator). If a change to the verifier, the monitor or the bench stops
catching a flaw, its campaign ends INCONCLUSIVE or VERIFIED and the test
fails. The unflawed BC-MPC runs the same campaigns and must not be
falsified, so the test tells a flaw from a bench that falsifies everything.

Coarse grids and short runs keep it quick: Case 1 every 10 deg with the
collision 50 s out and 90 s runs; Case 2 every 4 deg x 1 m/s over obstacle
speeds 14-20 m/s, 90 s runs (speed_gate's failure region, U > 18 m/s and
|theta| <= 4 deg, is 6 of these 217 points). Budget = 1.5 x the most
simulations to FALSIFIED measured over campaign seeds 1-6, rounded up
(measured: late_reaction 3, blind_sector 3, stationary_targets 2,
short_horizon 7, head_on_port 7, speed_gate 16). The seed is 2, because with
seed 1 the single LHS seed point of Case 2 falls inside speed_gate's region
and the search would not be exercised.

The variants that only perception exposes (track_jump_gate, speed_change_stop)
are caught on Case 1 with the typical coastal perception (the same grid, a
stochastic case: its campaigns state the stochastic claim, one run of a point
when first asked, each run seeded with run_seed(campaign seed, case, point,
repetition); measured over seeds 1-6: track_jump_gate 5, speed_change_stop 4 at
most), and are not falsified on the same Case 1 with perfect perception (its
deterministic twin, under the deterministic claim) within the same budget,
where they plan exactly as the unflawed BC-MPC; the unflawed BC-MPC is not
falsified with the perception either.
"""
from __future__ import annotations

import io
from pathlib import Path

import pytest
import yaml

from bcmpc_ca.core.variants import VARIANTS
from test_manager.orchestration.composition import complete_parameters, load_bench_campaign
from test_manager.orchestration.console import CampaignConsole
from test_manager.orchestration.orchestrator import Options, run_direct
from test_manager.runs.session import CampaignSession
from test_manager.search.verifier import Verdict

SEED = 2
CASE1 = {"name": "case1", "scenario": "case1_radial",
         "parameters": {"theta": {"low": -160, "high": 160, "step": 10, "length_scale": 20,
                                  "unit": "deg"}},
         "fixed": {"time_to_collision": 50, "duration": 90}}
CASE2 = {"name": "case2", "scenario": "case2_headon_maneuver",
         "parameters": {"theta": {"low": -60, "high": 60, "step": 4, "length_scale": 8,
                                  "unit": "deg"},
                        "obstacle_speed": {"low": 14, "high": 20, "step": 1, "length_scale": 2,
                                           "unit": "m/s"}},
         "fixed": {"duration": 90}}
# Case 1 as the CA system perceives it with the typical coastal perception (the
# coastal_case1 case of campaigns/perception_flaws.yaml): the variants that only
# perception exposes fail here and are bit-identical to the unflawed planner on CASE1,
# its deterministic twin. The perception makes it stochastic: its campaigns state
# the stochastic claim (perception_flaws.yaml's).
CASE1_COASTAL = {**CASE1, "name": "coastal_case1", "perception": {"preset": "typical_coastal"}}
STOCHASTIC_CLAIM = {"confidence": {"delta": 0.01, "violation_probability": 0.001},
                    "repetitions": {"initial": 1}}
PERCEPTION_ONLY = ("track_jump_gate", "speed_change_stop")
# variant: (case, the requirement it fails there, budget of simulations)
CATCHES = {
    "late_reaction": (CASE1, "safety", 5),
    "blind_sector": (CASE1, "safety", 5),
    "stationary_targets": (CASE1, "safety", 3),
    "short_horizon": (CASE1, "colreg", 11),
    "head_on_port": (CASE1, "colreg", 11),
    "speed_gate": (CASE2, "safety", 24),
    "track_jump_gate": (CASE1_COASTAL, "safety", 8),
    "speed_change_stop": (CASE1_COASTAL, "safety", 6),
}
# The unflawed planner on each case and requirement, with the largest budget used there.
SETTINGS = {}
for _case, _requirement, _budget in CATCHES.values():
    _key = (_case["name"], _requirement)
    SETTINGS[_key] = (_case, _requirement, max(_budget, SETTINGS.get(_key, (0, 0, 0))[2]))


def campaign_verdict(tmp_path: Path, ca: str, case: dict, requirement: str,
                     budget: int) -> tuple[Verdict, int]:
    """Run a one-case, one-requirement campaign with CA system ``ca`` through the
    direct backend (the stochastic claim on a case with perception, else the
    deterministic one); return its verdict and the simulations it took."""
    spec = {"campaign": f"flaw_{case['name']}_{requirement}", "seed": SEED, "budget": budget,
            "requirements": [requirement], "cases": [case]}
    if "perception" in case:
        spec["gp"] = STOCHASTIC_CLAIM
    campaign = tmp_path / "campaign.yaml"
    campaign.write_text(yaml.safe_dump(spec, sort_keys=False))
    config = load_bench_campaign(campaign)
    run_dir = tmp_path / "run"
    run_direct(config, Options(run_dir=run_dir, resume=False, ca=ca),
               CampaignConsole(config, stream=io.StringIO()))
    replayed = CampaignSession(config, run_dir, complete_parameters, resume=True)
    try:
        state = replayed.states[(case["name"], requirement)]
        return state.verdict, state.n_obs
    finally:
        replayed.close()


def test_every_variant_has_a_catch():
    assert set(CATCHES) == set(VARIANTS)


@pytest.mark.parametrize("variant", list(CATCHES))
def test_flawed_variant_is_falsified_within_its_budget(tmp_path, variant):
    case, requirement, budget = CATCHES[variant]
    verdict, simulations = campaign_verdict(tmp_path, f"bcmpc:{variant}", case, requirement,
                                            budget)
    assert verdict is Verdict.FALSIFIED, (
        f"bcmpc:{variant} ({VARIANTS[variant].flaw}) was not caught on {case['name']} / "
        f"{requirement}: {verdict.name} after {simulations} of {budget} simulations")


@pytest.mark.parametrize("variant", PERCEPTION_ONLY)
def test_a_perception_only_flaw_is_not_caught_with_perfect_perception(tmp_path, variant):
    _, requirement, budget = CATCHES[variant]
    verdict, simulations = campaign_verdict(tmp_path, f"bcmpc:{variant}", CASE1, requirement,
                                            budget)
    assert verdict is not Verdict.FALSIFIED, (
        f"bcmpc:{variant} is falsified on case1 / {requirement} with perfect perception after "
        f"{simulations} simulations: its flaw is not one that only perception exposes")


@pytest.mark.parametrize("setting", list(SETTINGS), ids="/".join)
def test_unflawed_bcmpc_is_not_falsified_on_the_same_campaigns(tmp_path, setting):
    verdict, simulations = campaign_verdict(tmp_path, "bcmpc", *SETTINGS[setting])
    assert verdict is not Verdict.FALSIFIED, (
        f"the unflawed BC-MPC is falsified on {'/'.join(setting)} after {simulations} "
        "simulations: the bench would 'catch' every CA system there")
