"""Strict YAML for hand-written input files: PyYAML's safe loader minus its silent surprises.

    data = load_strict_yaml(text)     # plain dicts, lists, str, int, float, bool, None
    data.line_of("targets")           # 1-based line of a mapping key

What ``yaml.safe_load`` would accept quietly and this refuses, with the line:

- a duplicate mapping key (PyYAML keeps the last one);
- aliases (``*name``): a file that says the same thing twice should say it
  twice, and expanding aliases is the classic way to make a small file
  huge; merge keys (``<<``) for the same reason;
- unhashable keys (a list or mapping as a key).

Mappings come back as :class:`LocatedDict` and sequences as
:class:`LocatedList`, ordinary ``dict``/``list`` subclasses that also know
the line of each key or item, so a schema check can say where a bad value
is. Nesting deeper than Python's recursion limit is refused as well.
Errors are :class:`StrictYamlError` with one-line messages; no module here
knows what the document means.

:func:`replace_keys` gives the text of a mapping document with some of its
top-level keys replaced (a campaign case's own blocks over a scenario
file's), as PyYAML writes it: the data survive exactly (floats are written
by ``repr``), comments and layout do not.
"""
from __future__ import annotations

from collections.abc import Hashable, Mapping

import yaml


class StrictYamlError(ValueError):
    """The text is not YAML or uses a refused construct; ``line`` is 1-based or None."""

    def __init__(self, line: int | None, problem: str) -> None:
        super().__init__(f"line {line}: {problem}" if line else problem)
        self.line = line
        self.problem = problem


class LocatedDict(dict):
    """A mapping from a YAML file that knows its own line and each key's line."""

    line: int = 0

    def __init__(self, line: int) -> None:
        super().__init__()
        self.line = line
        self.key_lines: dict[object, int] = {}

    def line_of(self, key: object) -> int:
        """Line of ``key`` (the mapping's own line if the key is absent)."""
        return self.key_lines.get(key, self.line)


class LocatedList(list):
    """A sequence from a YAML file that knows its own line and each item's line."""

    line: int = 0

    def __init__(self, items: list, line: int, item_lines: list[int]) -> None:
        super().__init__(items)
        self.line = line
        self.item_lines = item_lines

    def line_of(self, index: int) -> int:
        """Line of item ``index`` (the sequence's own line if out of range)."""
        return self.item_lines[index] if 0 <= index < len(self.item_lines) else self.line


def _line(node: yaml.Node) -> int:
    return node.start_mark.line + 1


class _StrictLoader(yaml.SafeLoader):
    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise StrictYamlError(event.start_mark.line + 1,
                                  f"alias *{event.anchor} is not allowed; write the value out")
        return super().compose_node(parent, index)


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode) -> LocatedDict:
    data = LocatedDict(_line(node))
    for key_node, value_node in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            raise StrictYamlError(_line(key_node), "merge keys (<<) are not allowed; "
                                                   "write the keys out")
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, Hashable):
            raise StrictYamlError(_line(key_node), f"a {type(key).__name__} cannot be a key")
        if key in data:
            raise StrictYamlError(_line(key_node), f"duplicate key {key!r} (first at line "
                                                   f"{data.line_of(key)})")
        data[key] = loader.construct_object(value_node, deep=True)
        data.key_lines[key] = _line(key_node)
    return data


def _construct_sequence(loader: _StrictLoader, node: yaml.SequenceNode) -> LocatedList:
    return LocatedList([loader.construct_object(child, deep=True) for child in node.value],
                       _line(node), [_line(child) for child in node.value])


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


def load_strict_yaml(text: str) -> object:
    """Parse one YAML document strictly (see the module docstring)."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        problem = " ".join(part for part in (error.context, error.problem) if part)
        raise StrictYamlError(mark.line + 1 if mark else None,
                              f"is not valid YAML: {problem}") from None
    except yaml.YAMLError as error:
        raise StrictYamlError(None, "is not valid YAML: " + " ".join(str(error).split())) from None
    except RecursionError:
        raise StrictYamlError(None, "is nested too deeply (beyond Python's recursion "
                                    "limit)") from None


def plain(data: object) -> object:
    """``data`` (as loaded) with every LocatedDict/LocatedList a plain dict/list."""
    if isinstance(data, dict):
        return {key: plain(value) for key, value in data.items()}
    if isinstance(data, list):
        return [plain(item) for item in data]
    return data


def replace_keys(text: str, replacements: Mapping[str, object]) -> str:
    """The YAML text of the mapping document ``text`` with each top-level key of
    ``replacements`` set to its value (a new key is appended; the value False
    removes the key). Raises StrictYamlError for text that is no mapping."""
    data = load_strict_yaml(text)
    if not isinstance(data, dict):
        raise StrictYamlError(None, "is not a mapping of keys to values")
    merged = plain(data)
    for key, value in replacements.items():
        if value is False:
            merged.pop(key, None)
        else:
            merged[key] = plain(value)
    return yaml.safe_dump(merged, sort_keys=False, allow_unicode=True, width=1000)
