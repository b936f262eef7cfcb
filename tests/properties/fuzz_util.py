"""Hypothesis profiles and document mutators of the property suite (``tests/properties``).

Profiles, chosen by the environment variable ``AUTOSIM_FUZZ``:

- ``ci`` (the default): each test's fixed example count, ``derandomize``
  (the same examples on every run, so a failure reproduces) and no example
  database;
- ``deep``: twenty times the examples, random, with hypothesis' example
  database in ``.hypothesis/`` (a failure found once is tried first next
  time). Run by hand: ``AUTOSIM_FUZZ=deep python3 scripts/run_tests.py tests/properties``.

The mutators turn a real input file (a scenario or a campaign) into a
hostile one the way a user's slip or an attacker would: a value of another
type or an extreme one, a key missing, misspelt, duplicated or unknown, a
value wrapped in the wrong nesting, lines repeated, dropped or re-indented,
bytes that are no UTF-8, and deep or huge documents.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
SCENARIO_FILES = tuple(sorted((ROOT / "scenarios").rglob("*.yaml")))
CAMPAIGN_FILES = tuple(sorted((ROOT / "campaigns").glob("*.yaml"))) + (
    ROOT / "tests" / "reliability" / "data" / "rel.yaml", ROOT / "tests" / "data" / "e2e.yaml")

PROFILE = os.environ.get("AUTOSIM_FUZZ", "ci")
if PROFILE not in ("ci", "deep"):
    raise ValueError(f"AUTOSIM_FUZZ={PROFILE!r}: the profiles are ci (default) and deep")
_SCALE = 20 if PROFILE == "deep" else 1


def fuzz(examples: int) -> settings:
    """The settings of one property: ``examples`` in the ci profile (module docstring)."""
    deep = PROFILE == "deep"
    return settings(max_examples=examples * _SCALE, derandomize=not deep, deadline=None,
                    database=settings.default.database if deep else None, print_blob=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


# --- values of every type and extreme ---------------------------------------------

NUMBERS = st.one_of(
    st.integers(-3, 400), st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -0.0, 1e308, -1e308, 5e-324, -(10 ** 30), 2 ** 63, float("nan"),
                     float("inf"), 1e-300, 86401, 1e6 + 1]),
    st.integers(300, 500).map(lambda digits: 10 ** digits))
#: Numbers as text only: more digits than Python converts (4300), or integers that YAML
#: builds by arithmetic (hex, base 60) beyond what Python can write out again.
NUMBER_TEXT = NUMBERS.map(str) | st.sampled_from([
    "1" * 5000, "-" + "9" * 4301, "0x" + "f" * 5000, "1" + ":59" * 3000, "0b" + "1" * 20000])
EXPRESSION_TEXT = st.sampled_from([
    "min(t_cpa)", "max(t_cpa)", "min()", "abs()", "hypot(1)", "atan2d(1, 2, 3)",
    "1 / 0", "sqrt(-1)", "acosd(2)", "1e300 * 1e300", "1 / (1e300 * 1e300)", "theta", "x ** 2",
    "__import__('os')", "t_cpa + ", "((((1))))", "-----1", "1e999", "tand(90)",
    "min(1, 1e300 * 1e300 - 1e300 * 1e300)", "a.b", "[1]", "1 if 1 else 2", "f'x'", "1_0",
    "0x10", "x @ y", "~1", "not 1", "(x := 1)"])
TEXT = st.one_of(
    st.text(max_size=30), EXPRESSION_TEXT, st.sampled_from([
        "", " ", "\x00", "\ufeff", "é", "日本", "\u202e", "yes", "no", "null", "~", ".nan", "1e3",
        "*x", "&a", "!!python/object:os.system", "{", "[", "'", '"', "#", "- ", ": "]),
    st.integers(1000, 5000).map(lambda length: "a" * length))
SCALARS = st.one_of(st.none(), st.booleans(), NUMBERS, TEXT)
VALUES = st.recursive(SCALARS, lambda children: st.one_of(
    st.lists(children, max_size=4), st.dictionaries(TEXT, children, max_size=4)), max_leaves=8)


# --- mutations of a loaded document -------------------------------------------------

def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (keys and indices) to a value inside ``node``, the root first."""
    found = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            found += _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            found += _paths(value, prefix + (index,))
    return found


def _parent(document: Any, path: tuple) -> Any:
    for step in path[:-1]:
        document = document[step]
    return document


def _misspelt(key: str, how: int) -> str:
    if not key:
        return "x"
    return [key[:-1], key + "s", key.upper(), key[1:] + key[0], key.replace("_", "-"),
            key + " ", f"{key}_{key}"][how % 7] or key + "x"


@st.composite
def mutated_tree(draw: st.DrawFn, document: Any) -> Any:
    """``document`` (plain dicts and lists) after one to three random edits."""
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(document)
        path = draw(st.sampled_from(paths))
        kind = draw(st.sampled_from(["value", "value", "delete", "misspell", "unknown key",
                                     "wrap", "unwrap", "repeat"]))
        if not path:  # the root itself
            document = draw(VALUES) if kind == "value" else [document]
            continue
        parent, step = _parent(document, path), path[-1]
        value = parent[step]
        if kind == "value":
            parent[step] = draw(VALUES)
        elif kind == "delete":
            del parent[step]
        elif kind == "misspell" and isinstance(step, str):
            renamed = _misspelt(step, draw(st.integers(0, 6)))
            parent[renamed] = parent.pop(step)
        elif kind == "unknown key" and isinstance(value, dict):
            value[draw(TEXT)] = draw(VALUES)
        elif kind == "wrap":
            parent[step] = draw(st.sampled_from([[value], {"value": value}, [[value]]]))
        elif kind == "unwrap" and isinstance(value, (dict, list)):
            items = list(value.values()) if isinstance(value, dict) else value
            parent[step] = items[0] if items else None
        elif kind == "repeat" and isinstance(value, list):
            parent[step] = value * draw(st.sampled_from([2, 60, 1100]))
    return document


def dump(document: Any) -> str:
    """YAML text of ``document`` (any value the mutators make)."""
    return yaml.safe_dump(document, sort_keys=False, allow_unicode=True, width=10 ** 6)


# --- mutations of the text ------------------------------------------------------------

@st.composite
def mutated_text(draw: st.DrawFn, text: str, huge: int = 1_000_001) -> str | bytes:
    """``text`` after one or two edits of its lines or characters; sometimes bytes
    that are no UTF-8 text, nesting beyond the recursion limit, or a comment of
    ``huge`` characters."""
    for _ in range(draw(st.integers(1, 2))):
        lines = text.splitlines(keepends=True) or [""]
        index = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["repeat line", "drop line", "indent", "dedent", "insert",
                                     "truncate", "replace number", "binary", "deep", "huge"]))
        if kind == "repeat line":  # a duplicated key, or a duplicated list item
            lines.insert(index, lines[index])
        elif kind == "drop line":
            del lines[index]
        elif kind == "indent":
            lines[index] = "  " + lines[index]
        elif kind == "dedent":
            lines[index] = lines[index].lstrip()
        elif kind == "insert":
            at = draw(st.integers(0, len(lines[index])))
            lines[index] = lines[index][:at] + draw(TEXT) + lines[index][at:]
        elif kind == "truncate":
            lines = lines[:index]
        elif kind == "replace number":
            lines[index] = re.sub(r"-?\d+(\.\d+)?", lambda _m: draw(NUMBER_TEXT), lines[index],
                                  count=1)
        elif kind == "binary":
            raw = "".join(lines).encode()
            at = draw(st.integers(0, len(raw)))
            return raw[:at] + draw(st.sampled_from([b"\xff", b"\xc3", b"\x80\x80", b"\xfe\xff"])) \
                + raw[at:]
        elif kind == "deep":  # 500 is beyond the recursion limit; PyYAML takes ~0.3 s on it
            depth = draw(st.sampled_from([50, 500]))
            lines[index] = lines[index].rstrip("\n") + " " + "[" * depth + "]" * depth + "\n"
        elif kind == "huge":
            lines.insert(index, "# " + "x" * huge + "\n")
        text = "".join(lines)
    return text


def source_document(path: Path) -> Any:
    """The plain YAML tree of a real input file."""
    return yaml.safe_load(path.read_text(encoding="utf-8"))


#: Exception names that, inside a message, mean a bug was caught and reworded.
PYTHON_ERRORS = re.compile(r"\b(TypeError|KeyError|AttributeError|IndexError|ZeroDivisionError|"
                           r"RecursionError|OverflowError|AssertionError|UnboundLocalError|"
                           r"NameError|object is not|not subscriptable|not iterable)\b")


def assert_one_line(message: str) -> None:
    """A refusal is one line of readable size that rewords no Python error; STL
    syntax errors add the formula's line and a caret under the column (two lines)."""
    first, *excerpt = message.split("\n")
    assert first, message
    assert not excerpt or (len(excerpt) == 2 and excerpt[1].strip() == "^"), message
    assert len(first) < 1000, message[:2000]
    assert not PYTHON_ERRORS.search(first), message


def names_a_key(path: str, text: str, top_keys: set[str]) -> bool:
    """Whether key path ``path`` starts at a key of the schema, a key written in
    ``text`` (an unknown or misspelt one) or a quoted one (an odd key)."""
    root = path.split(".")[0].split("[")[0]
    return root in top_keys or root in text or path.startswith(("'", '"'))
