"""scripts/perception_grid.py: Case 1 with the truth and with perception, on a coarse grid
(test_manager.studies.perception_grid, test_manager.cli.perception_grid)."""
from __future__ import annotations

import campaign_texts as texts
from campaign_util import run_cli
from test_manager.cli import perception_grid as perception_grid_cli

#: Two brief Case 1 points (theta -60 and 60 deg; the encounter at 30 s, 40 s runs).
BRIEF = texts.campaign("brief", budget=5, requirements=["safety", "mission"], cases=[
    texts.radial(-60, 60, 60, 30, fixed={"time_to_collision": 30, "duration": 40})])


def test_it_prints_the_truth_and_the_worst_perceived_run_per_point_and_their_minima(
        tmp_path, capsys):
    campaign = tmp_path / "brief.yaml"
    campaign.write_text(BRIEF)
    code, out, err = run_cli(perception_grid_cli, ["--campaign", str(campaign), "--step", "120",
                                                   "--seeds", "2"], capsys)
    assert code == 0, err
    header, *rows, minimum = out.splitlines()
    assert header.split() == ["theta", "safety", "truth", "safety", "min", "mission", "truth",
                              "mission", "min"]
    values = [[float(cell) for cell in row.split()] for row in rows]
    assert [row[0] for row in values] == [-60.0, 60.0]
    assert minimum.split()[0] == "minimum"
    assert [float(cell) for cell in minimum.split()[1:]] == [
        min(row[column] for row in values) for column in range(1, 5)]
    # the noisy sensors and the current change what BC-MPC does, so some robustness moves
    assert any(row[1] != row[2] or row[3] != row[4] for row in values)


def test_a_bad_campaign_or_option_is_refused_in_one_line(tmp_path, capsys):
    missing = tmp_path / "missing.yaml"
    code, out, err = run_cli(perception_grid_cli, ["--campaign", str(missing)], capsys)
    assert (code, out) == (2, "")
    assert err == f"perception_grid: {missing}: cannot be read: No such file or directory\n"
    code, _, err = run_cli(perception_grid_cli, ["--seeds", "0"], capsys)
    assert code == 2 and "--seeds >= 1" in err
