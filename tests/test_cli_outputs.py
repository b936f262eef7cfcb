"""Every output path of the command lines is checked before any work (issue 29).

``run_campaign.py --junit /proc/nonexistent/x.xml`` ran the whole campaign
and only then exited 3, and ``check_scenario.py FILE --png ''`` printed a
traceback. Now each file or folder a command line writes is checked first
(``test_manager/cli/outputs.py``): refused in one line naming the option and
the path as typed, exit status 2, nothing written. The commands get inputs
that would be refused later (or would take long), so a refusal of the
output shows that it came first.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from campaign_util import ROOT, run_cli
from test_manager.cli import (certificate_study, check_scenario, compare_runs, ground_truth,
                              replay, run_campaign, run_worker, study)
from test_manager.cli.outputs import OutputError, output_file, output_folder

TINY = ROOT / "tests" / "properties" / "data" / "tiny.yaml"
TINY_CAMPAIGN = ROOT / "tests" / "properties" / "data" / "tiny_campaign.yaml"
UNDER_PROC = "/proc/nonexistent/x.out"
PROC_REFUSAL = "cannot be written: nothing can be created in /proc: No such file or directory"


@pytest.fixture
def places(tmp_path):
    """A folder, a file, a FIFO and a file where a folder should be, under ``tmp_path``."""
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("x")
    os.mkfifo(tmp_path / "fifo")
    return tmp_path


@pytest.mark.parametrize("given, problem", [
    ("", "--x '': is empty; name the file to write"),
    ("a\0b", "--x 'a\\x00b': contains a NUL byte, which no path can hold"),
    ("{tmp}/folder", "--x {tmp}/folder: is a folder; name the file to write"),
    ("/dev/null", "--x /dev/null: is not a regular file (a device, FIFO or socket); name a "
                  "file to write"),
    ("{tmp}/fifo", "--x {tmp}/fifo: is not a regular file"),
    ("{tmp}/file/x.png", "--x {tmp}/file/x.png: cannot be written: Not a directory"),
    (UNDER_PROC, f"--x {UNDER_PROC}: {PROC_REFUSAL}"),
    ("{tmp}/" + "n" * 256, "holds a name longer than 255 bytes"),
    ("{tmp}/a folder", "--x '/"),  # not as typed: quoted (and cut), as it has a space
])
def test_a_file_that_cannot_be_written_is_refused_naming_the_option(given, problem, places):
    (places / "a folder").mkdir()
    given = given.replace("{tmp}", str(places))
    with pytest.raises(OutputError) as refused:
        output_file("--x", given)
    assert problem.replace("{tmp}", str(places)) in str(refused.value)
    assert "\n" not in str(refused.value) and len(str(refused.value)) < 400


def test_a_writable_file_or_folder_passes_and_nothing_is_left_behind(places):
    before = sorted(places.rglob("*"))
    assert output_file("--x", str(places / "new" / "deeper" / "x.xml")) == \
        places / "new" / "deeper" / "x.xml"
    assert output_file("--x", str(places / "file")) == places / "file"  # replaced when written
    assert output_folder("--x", str(places / "folder")) == places / "folder"
    assert output_folder("--x", places / "a" / "b") == places / "a" / "b"
    assert output_file("--x", None) is None and output_folder("--x", None) is None
    assert sorted(places.rglob("*")) == before  # the probes are gone, no folder was made


@pytest.mark.parametrize("given, problem", [
    ("{tmp}/file", "--x {tmp}/file: is a file, not a folder"),
    ("{tmp}/file/sub", "--x {tmp}/file/sub: cannot be written: Not a directory"),
    ("/proc/nonexistent", f"--x /proc/nonexistent: {PROC_REFUSAL}"),
    ("", "--x '': is empty; name the folder to write"),
])
def test_a_folder_that_cannot_be_made_is_refused(given, problem, places):
    with pytest.raises(OutputError) as refused:
        output_folder("--x", given.replace("{tmp}", str(places)))
    assert str(refused.value) == problem.replace("{tmp}", str(places))


def test_a_junit_file_that_cannot_be_written_is_refused_before_the_campaign(tmp_path, capsys):
    out = tmp_path / "out"
    code, stdout, error = run_cli(run_campaign, [
        "--campaign", str(TINY_CAMPAIGN), "--backend", "direct", "--out", str(out),
        "--junit", "/proc/nonexistent/x.xml"], capsys)
    assert (code, stdout) == (2, "")
    assert error == f"run_campaign: --junit /proc/nonexistent/x.xml: {PROC_REFUSAL}\n"
    assert not out.exists()  # no run folder: nothing was simulated


def test_an_empty_picture_path_is_refused_in_one_line(tmp_path, capsys):
    code, stdout, error = run_cli(check_scenario, [str(TINY), "--png", ""], capsys)
    assert (code, stdout) == (2, "")
    assert error == "check_scenario: --png '': is empty; name the file to write\n"


# Each command line with an unwritable output and an input it would refuse later: the
# output's refusal comes first. (command, argv, the option refused)
BEFORE_WORK = [
    (run_campaign, ["--campaign", "/nonexistent.yaml", "--backend", "direct",
                    "--junit", UNDER_PROC], "--junit"),
    (run_campaign, ["--campaign", "/nonexistent.yaml", "--backend", "direct",
                    "--out", UNDER_PROC], "--out"),
    (check_scenario, ["/nonexistent.yaml", "--png", UNDER_PROC], "--png"),
    (replay, ["/nonexistent.mcap", "--plot", UNDER_PROC], "--plot"),
    (replay, ["/nonexistent.mcap", "--foxglove", UNDER_PROC], "--foxglove"),
    (compare_runs, ["/nonexistent-a", "/nonexistent-b", "--json", UNDER_PROC], "--json"),
    (compare_runs, ["/nonexistent-a", "/nonexistent-b", "--markdown", UNDER_PROC], "--markdown"),
    (ground_truth, ["nocase", "--campaign", "/nonexistent.yaml", "--out", UNDER_PROC], "--out"),
    (study, ["--campaign", "/nonexistent.yaml", "--output", UNDER_PROC], "--output"),
    (study, ["--campaign", "/nonexistent.yaml", "--output", "x.md", "--figures", UNDER_PROC],
     "--figures"),
    (certificate_study, ["--campaign", "/nonexistent.yaml", "--output", UNDER_PROC], "--output"),
    (run_worker, ["--namespace", "/w1", "--domain-id", "999", "--logs", UNDER_PROC], "--logs"),
]


@pytest.mark.parametrize("command, argv, option", BEFORE_WORK,
                         ids=[f"{c.__name__.rsplit('.', 1)[1]} {o}" for c, _, o in BEFORE_WORK])
def test_every_output_option_is_checked_before_any_work(command, argv, option, tmp_path,
                                                        capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _stdout, error = run_cli(command, argv, capsys)
    assert code == 2, error
    assert error.endswith(f": {option} {UNDER_PROC}: {PROC_REFUSAL}\n"), error
    assert error.count("\n") == 1 and "Traceback" not in error
    assert list(tmp_path.iterdir()) == []


def test_a_bad_campaign_of_a_study_or_ground_truth_is_refused_in_one_line(tmp_path, capsys):
    """Both let the CampaignError escape as a traceback."""
    for command, argv in ((ground_truth, ["case1", "--out", str(tmp_path)]),
                          (study, ["--quick", "--output", str(tmp_path / "s.md")])):
        code, _stdout, error = run_cli(command, [*argv, "--campaign", "/nonexistent.yaml"],
                                       capsys)
        assert code == 2, error
        assert error.endswith(": /nonexistent.yaml: cannot be read: No such file or "
                              "directory\n"), error
    assert list(Path(tmp_path).iterdir()) == []
