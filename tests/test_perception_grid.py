"""scripts/perception_grid.py and scripts/perception_study.py: cases with the truth and
with perception, on coarse grids (test_manager.studies.perception_grid,
test_manager.cli.perception_grid, test_manager.cli.perception_study)."""
from __future__ import annotations

import campaign_texts as texts
from campaign_util import checkout, run_cli
from test_manager.cli import perception_grid as perception_grid_cli
from test_manager.cli import perception_study as perception_study_cli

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


def test_the_quick_study_reports_each_requirement_and_draws_truth_with_perception(
        tmp_path, capsys):
    """scripts/perception_study.py --quick: three short Case 1 points, truth and one
    perceived run each; the report's minima are those of the runs themselves."""
    from test_manager.orchestration.composition import load_bench_campaign
    from test_manager.studies.perception_grid import perception_study

    report, figures = tmp_path / "study.md", tmp_path / "figures"
    figures.mkdir()
    code, out, err = run_cli(perception_study_cli, ["--quick", "--output", str(report),
                                                    "--figures", str(figures)], capsys)
    assert code == 0, err
    assert out == ""
    text = report.read_text()
    rows = {line.split("|")[1].strip(): [cell.strip() for cell in line.split("|")[2:-1]]
            for line in text.splitlines() if line.startswith("| ") and "+" in line}
    assert set(rows) == {"safety", "mission", "colreg"}
    campaign = load_bench_campaign(checkout().campaign("default"))
    entry = perception_study_cli.QUICK[0]
    points = list(perception_study(campaign, campaign.cases[0], entry.strides, 1,
                                   dict(entry.fixed)))
    assert [p.point["theta"] for p in points] == [-160.0, -40.0, 80.0]
    for name, cells in rows.items():
        assert float(cells[0]) == round(min(p.truth[name] for p in points), 3)
        assert float(cells[1]) == round(min(p.worst(name)[0] for p in points), 3)
    assert "a target's first track on it" in text
    figure = figures / "perception_case1.png"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in err and "perception_case1.png" in err


def test_the_study_refuses_a_bad_option_in_one_line(tmp_path, capsys):
    code, out, err = run_cli(perception_study_cli, ["--seeds", "0"], capsys)
    assert (code, out) == (2, "")
    assert err.splitlines()[-1] == "perception_study.py: error: --seeds must be >= 1, got 0"
