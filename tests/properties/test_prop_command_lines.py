"""Property: any command line of run_campaign.py and check_scenario.py exits 0 or 2 in one
line, never with a traceback, and a refusal writes nothing.

The command lines are valid ones with one to three edits: an option added
with a hostile or a valid value (paths that are empty, folders, devices,
FIFOs, under ``/proc``, too long or not UTF-8; numbers that are NaN,
infinite, beyond float range, subnormal or not numbers; grids that are
empty, too fine or off the declared range), a token dropped or repeated,
junk. Each is run in-process (``test_manager.cli.<command>.main``) in a
checkout of its own, a temporary folder whose ``campaigns/default.yaml`` is
the one-simulation campaign of ``data/tiny_campaign.yaml``, with the direct
backend (always the last option), so that an accepted command line
simulates at most a few 20-second runs. Exit status 0, or 1 when the gate
fails (``--fail-on``), means it was accepted and ran: its run folder (or
picture) is there; 2 means it was refused: one line ``prog: problem`` (or
argparse's usage and one ``prog: error:`` line) and the checkout exactly as
before, no run folder, no picture, no JUnit file.
"""
from __future__ import annotations

import contextlib
import io
import os
import shutil
from pathlib import Path

import pytest
from hypothesis import event, given
from hypothesis import strategies as st

import autosim_env
from fuzz_util import PYTHON_ERRORS, ROOT, fuzz
from test_manager.cli import check_scenario, run_campaign
from test_manager.cli.checkout import Checkout

DATA = Path(__file__).resolve().parent / "data"
ENV = autosim_env.runtime_env()


def make_checkout(root: Path) -> Checkout:
    """A checkout at ``root``: the tiny campaign as its default, and things that are no
    files to write (a folder, a file, a FIFO)."""
    (root / "campaigns").mkdir()
    shutil.copy(DATA / "tiny_campaign.yaml", root / "campaigns" / "default.yaml")
    shutil.copy(DATA / "tiny.yaml", root / "campaigns" / "tiny.yaml")
    (root / "dir").mkdir()
    (root / "file").write_text("not yaml: [")
    os.mkfifo(root / "fifo")
    return Checkout(root, ENV)


def listing(root: Path) -> set[str]:
    return {str(path.relative_to(root)) for path in root.rglob("*")}


# --- values --------------------------------------------------------------------

#: Paths to read or write; {root} is the checkout (the working directory, too).
PATHS = st.sampled_from([
    "", ".", "..", "/dev/null", "/dev/zero", "/proc/nonexistent/x", "/proc/self/status",
    "{root}/dir", "{root}/file", "{root}/fifo", "{root}/file/x", "{root}/missing/x.yaml",
    "{root}/" + "n" * 256, "~", "-", "--", "a b", "{root}/campaigns/default.yaml",
    "{root}/campaigns/tiny.yaml", os.fsdecode(b"{root}/\xff\xfe"), "x\ty", "{root}/new/out",
    "relative.xml", "é"]) | st.text(max_size=12)
NUMBER_WORDS = ["nan", "inf", "-inf", "1e400", "-1e400", "1e-300", "5e-324", "0", "-0", "-1",
                "1", "2", "20", "5", "0.5", "1_0", " 5", "0x10", "", "x", "1e3", "٣", "+3", "1.5"]
#: Numbers of 400 digits (beyond float range) and of 5000 (beyond what int() reads).
LONG_NUMBERS = st.sampled_from([400, 5000]).map(lambda digits: "-" + "9" * digits)
NUMBERS = st.sampled_from(NUMBER_WORDS) | LONG_NUMBERS | st.text(max_size=6)
SMALL_INTEGERS = st.sampled_from(["0", "-1", "1", "2", "x", "", "1.0", "1e3", "٣", "+1",
                                  " 2"]) | LONG_NUMBERS | st.text(max_size=4)
GRIDS = st.builds(lambda name, low, step, high: f"{name}={low}:{step}:{high}",
                  st.sampled_from(["course", "speed", "nope", "", "COURSE"]),
                  st.sampled_from(NUMBER_WORDS + ["170", "190", "10", "175"]),
                  st.sampled_from(["20", "5", "2.5", "1", "0.5", "1e-300", "5e-324", "1e-6", "0",
                                   "-1", "nan", "x", ""]),
                  st.sampled_from(NUMBER_WORDS + ["170", "190", "10", "185"]))
SWEEPS = st.sampled_from(["course", "speed", "course=170:20:190", "speed=5:5:10", "course=",
                          "=1:2:3", "course=170:20", "course=1:2:3:4", "course=nan:1:200",
                          "course=170:1e-300:190"]) | GRIDS | st.text(max_size=12)
TEXTS = st.sampled_from(["", " ", "x", "\x00", "é", "-x", "none"]) | st.text(max_size=10)

RUN_CAMPAIGN_OPTIONS: dict[str, st.SearchStrategy | None] = {
    "--campaign": PATHS, "--scenario": PATHS, "--resume": PATHS, "--warm-start": PATHS,
    "--out": PATHS, "--junit": PATHS, "--sweep": SWEEPS, "--budget": SMALL_INTEGERS,
    "--ca": st.sampled_from(["bcmpc", "bcmpc:late_reaction", "bcmpc:", "external", "", "x",
                             "BCMPC"]) | TEXTS,
    "--ca-version": TEXTS, "--ca-wait-timeout": NUMBERS, "--stall-timeout": NUMBERS,
    "--remote-wait-timeout": NUMBERS, "--max-restarts": SMALL_INTEGERS,
    # No --workers above 1 and no --ray-address: the direct backend would start Ray.
    "--workers": st.sampled_from(["1", "0", "-1", "x", "1.5", ""]),
    "--remote-workers": SMALL_INTEGERS, "--domain-id": SMALL_INTEGERS,
    "--interface": TEXTS, "--peers": TEXTS, "--live-port": SMALL_INTEGERS,
    "--fail-on": st.sampled_from(["none", "falsified", "inconclusive", "falsified,inconclusive",
                                  "", ",", "FALSIFIED", "verified", "none,falsified"]) | TEXTS,
    "--backend": st.sampled_from(["", "DDS", "x", "direct"]),
    "--live": None, "--verbose": None,
}
#: Options with values that keep a valid command line valid (and cheap).
RUN_CAMPAIGN_VALID: dict[str, st.SearchStrategy | None] = {
    "--verbose": None, "--fail-on": st.sampled_from(["none", "falsified,inconclusive"]),
    "--ca": st.sampled_from(["bcmpc", "bcmpc:late_reaction"]),
    "--junit": st.sampled_from(["{root}/junit.xml", "{root}/new/deeper/junit.xml"]),
    "--out": st.sampled_from(["{root}/elsewhere", "relative"]),
    "--stall-timeout": st.just("60"), "--max-restarts": st.just("0"),
    "--workers": st.just("1")}
CHECK_SCENARIO_OPTIONS: dict[str, st.SearchStrategy | None] = {
    "--png": PATHS, "--set": st.builds(lambda name, value: f"{name}={value}",
                                       st.sampled_from(["course", "speed", "nope", "", "course="]),
                                       NUMBERS) | TEXTS,
}
#: Valid ones; a picture of an accepted file is drawn (0.7 s), so it is rare.
CHECK_SCENARIO_VALID: dict[str, st.SearchStrategy | None] = {
    "--png": st.just("{root}/picture.png"), "--set": st.sampled_from(["course=175", "speed=6"])}


@st.composite
def edited(draw: st.DrawFn, base: list[list[str]], options: dict[str, st.SearchStrategy | None],
           extra: dict[str, st.SearchStrategy | None]) -> list[str]:
    """The options ``base`` (each a list: the option and its value) after one to three
    edits: an option of ``options`` added (with a drawn value), one of ``extra`` (a valid
    one), an option dropped or repeated, one token of an option dropped, or junk."""
    groups = [list(group) for group in base]
    for _ in range(draw(st.integers(1, 3))):
        # Mostly edits that make the command line hostile: an accepted one runs (~1 s).
        kind = draw(st.sampled_from(["option"] * 5 + ["extra", "drop option", "repeat"]
                                    + ["drop token", "junk"] * 2))
        at = draw(st.integers(0, len(groups)))
        if kind in ("option", "extra"):
            table = options if kind == "option" else extra
            name = draw(st.sampled_from(sorted(table)))
            values = table[name]
            groups.insert(at, [name] if values is None else [name, draw(values)])
        elif kind == "drop option" and groups:
            del groups[min(at, len(groups) - 1)]
        elif kind == "drop token" and groups:
            group = groups.pop(min(at, len(groups) - 1))
            del group[draw(st.integers(0, len(group) - 1))]
            if group:
                groups.insert(at, group)
        elif kind == "repeat" and groups:
            groups.insert(at, list(groups[min(at, len(groups) - 1)]))
        else:
            groups.insert(at, [draw(TEXTS | st.sampled_from(["--bogus", "-x", "--", "--camp",
                                                             "--help"]))])
    return [token for group in groups for token in group]


def run(command, argv: list[str], root: Path) -> tuple[int, str, str]:
    """``command.main(argv)`` in the checkout ``root`` (also the working directory);
    (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            contextlib.chdir(root):
        try:
            code = command.main(argv, Checkout(root, ENV))
        except SystemExit as exit_:  # argparse: --help, or a refusal
            code = exit_.code
    return code, out.getvalue(), err.getvalue()


def check_refusal(prog: str, stderr: str) -> None:
    """One line ``prog: problem``, or argparse's usage and one ``prog: error:`` line."""
    lines = stderr.splitlines()
    if lines and lines[0].startswith("usage: "):
        errors = [line for line in lines if line.startswith(f"{prog}: error: ")]
        assert len(errors) == 1 and lines[-1] == errors[0], stderr
        message = errors[0]
    else:
        assert len(lines) == 1 and lines[0].startswith(prog.split(".")[0] + ": "), stderr
        message = lines[0]
    assert len(message) < 1000 and not PYTHON_ERRORS.search(message), message


def concrete(argv: list[str], root: Path) -> list[str]:
    return [token.replace("{root}", str(root)) for token in argv]


# --- run_campaign.py -------------------------------------------------------------

CAMPAIGN_BASES = [[["--campaign", "{root}/campaigns/default.yaml"]],
                  [["--scenario", "{root}/campaigns/tiny.yaml"], ["--sweep", "course=170:20:190"],
                   ["--budget", "1"]],
                  []]  # the checkout's default campaign, into the checkout's runs/


def check_run_campaign(argv: list[str], root: Path) -> None:
    before = listing(root)
    code, stdout, stderr = run(run_campaign, [*argv, "--backend", "direct"], root)
    assert "Traceback" not in stdout + stderr, stdout + stderr
    assert code in (0, 1, 2), (code, stdout, stderr)
    if code == 2:
        event("run_campaign: refused")
        check_refusal("run_campaign.py", stderr)
        assert listing(root) == before, sorted(listing(root) - before)
    elif "--help" in argv and stdout.startswith("usage: "):
        event("run_campaign: help")
    else:
        event("run_campaign: ran")
        assert code == 0 or "FAILED" in stdout, stdout  # 1: the gate (--fail-on) failed
        (announced,) = [line for line in stdout.splitlines()
                        if line.startswith("[autosim] campaign ")]
        run_dir = Path(announced.rsplit(") in ", 1)[1])
        assert (run_dir / "journal.jsonl").is_file() and (run_dir / "report.md").is_file()
        junit = last_value(argv, "--junit")
        assert junit is None or (root / junit).is_file(), junit


def last_value(argv: list[str], option: str) -> str | None:
    """The value of the last ``option`` in ``argv`` (argparse keeps the last one)."""
    at = max((i for i, token in enumerate(argv[:-1]) if token == option), default=None)
    return None if at is None else argv[at + 1]


@fuzz(examples=30)
@given(st.sampled_from(CAMPAIGN_BASES), st.data())
def test_any_run_campaign_command_line_runs_or_is_refused_in_one_line(tmp_path_factory, base,
                                                                      data):
    root = tmp_path_factory.mktemp("checkout")
    make_checkout(root)
    argv = data.draw(edited(base, RUN_CAMPAIGN_OPTIONS, RUN_CAMPAIGN_VALID))
    check_run_campaign(concrete(argv, root), root)


#: Command lines refused wrongly before (issue 29's, then the suite's minimal examples).
FOUND_RUN_CAMPAIGN = [
    ["--campaign", "{root}/campaigns/default.yaml", "--junit", "/proc/nonexistent/x.xml"],
    ["--scenario", "{root}/campaigns/tiny.yaml", "--sweep", "course=nan:1:200"],
    ["--scenario", "{root}/campaigns/tiny.yaml", "--sweep", "course=170:1e-300:190"],
    ["--campaign", "/dev/zero"],
    ["--campaign", "{root}/fifo"],
    ["--budget", "-" + "9" * 5000, "--campaign", "{root}/campaigns/default.yaml"],  # quoted whole
    ["\r", "{root}/campaigns/default.yaml"],  # the carriage return broke argparse's line
    ["--scenario", "{root}/campaigns/tiny.yaml", "--sweep", "course=170:5e-324:190"],
    ["--campaign", "a\nb.yaml"], ["--resume", "{root}/\r"],  # file names on one line
    ["--campaign", "c" * 5000], ["--resume", "r/" * 2500],  # and of readable length
]


def test_a_quick_campaign_takes_a_default_campaign_whose_case_names_a_file(tmp_path):
    """The suite's first minimal example: --scenario loaded the default campaign without
    a scenario resolver, so a default whose case names a scenario file (the suite's
    checkout) was refused with "cases[0].scenario: must match ...", a key of another file."""
    make_checkout(tmp_path)
    code, stdout, stderr = run(run_campaign, [
        "--scenario", str(tmp_path / "campaigns" / "tiny.yaml"), "--sweep", "course=170:20:190",
        "--budget", "1", "--backend", "direct"], tmp_path)
    assert code == 0, stderr
    assert "campaign 'quick-tiny'" in stdout


# --- check_scenario.py -----------------------------------------------------------

VALID_SCENARIOS = st.sampled_from(["{root}/campaigns/tiny.yaml",
                                   str(ROOT / "scenarios" / "imazu" / "imazu_01.yaml")])
SCENARIOS = st.one_of(VALID_SCENARIOS, VALID_SCENARIOS, PATHS)


def check_check_scenario(argv: list[str], root: Path) -> None:
    before = listing(root)
    code, stdout, stderr = run(check_scenario, argv, root)
    assert "Traceback" not in stdout + stderr, stdout + stderr
    assert code in (0, 2), (code, stdout, stderr)
    if code == 2:
        event("check_scenario: refused")
        check_refusal("check_scenario.py", stderr)
        assert stdout == "" and listing(root) == before, sorted(listing(root) - before)
    elif stdout.startswith("usage: "):
        event("check_scenario: help")
    else:
        event("check_scenario: valid")
        assert "is valid" in stdout, stdout
        picture = last_value(argv, "--png")
        assert picture is None or (root / picture).read_bytes()[:4] == b"\x89PNG", picture


@fuzz(examples=45)
@given(SCENARIOS, st.data())
def test_any_check_scenario_command_line_is_valid_or_refused_in_one_line(tmp_path_factory,
                                                                         scenario, data):
    root = tmp_path_factory.mktemp("checkout")
    make_checkout(root)
    argv = data.draw(edited([[scenario]], CHECK_SCENARIO_OPTIONS, CHECK_SCENARIO_VALID))
    check_check_scenario(concrete(argv, root), root)


FOUND_CHECK_SCENARIO = [
    ["{root}/campaigns/tiny.yaml", "--png", ""],
    ["{root}/campaigns/tiny.yaml", "--png", "{root}/dir"],
    ["{root}/campaigns/tiny.yaml", "--set", "course=1e400"],
    ["{root}/fifo"],
    ["--set", "course=-" + "9" * 5000, "{root}/campaigns/tiny.yaml"],  # quoted whole
    ["--png", "{root}/picture.png", "\x1e"],  # the deep profile's: printed raw, a line break
    ["course=-" + "9" * 5000],  # the deep profile's: a 5000-character file name shown whole
]


FOUND = [*((run_campaign, [*argv, "--backend", "direct"]) for argv in FOUND_RUN_CAMPAIGN),
         *((check_scenario, argv) for argv in FOUND_CHECK_SCENARIO)]


@pytest.mark.parametrize("command, argv", FOUND,
                         ids=[" ".join(argv)[:60] for _command, argv in FOUND])
def test_a_command_line_found_by_the_suite_is_refused(command, argv, tmp_path):
    make_checkout(tmp_path)
    before = listing(tmp_path)
    code, stdout, stderr = run(command, concrete(argv, tmp_path), tmp_path)
    assert (code, stdout) == (2, ""), stderr
    check_refusal(command.__name__.rsplit(".", 1)[1] + ".py", stderr)
    assert listing(tmp_path) == before
