"""Generated blocks of a results document (docs/RESULTS.md).

A study script owns the text between its BEGIN and END markers and replaces
it whole on every full run; everything around the markers is hand-written
and kept.
"""
from __future__ import annotations

from pathlib import Path


class ResultsDocError(ValueError):
    """The document has no place for the block."""


def update_block(path: Path, block: str, begin: str, end: str,
                 new_section: str | None = None) -> None:
    """Replace the text between ``begin`` and ``end`` in ``path`` by ``block``.

    Without the markers: append them, under the heading ``new_section``, if
    given; else raise :class:`ResultsDocError`. A missing file becomes a
    "# Results" document holding just the block.
    """
    generated = f"{begin}\n\n{block}\n{end}"
    if not path.is_file():
        path.write_text(f"# Results\n\n{generated}\n", encoding="utf-8")
        return
    text = path.read_text(encoding="utf-8")
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        text = head + generated + rest.split(end, 1)[1]
    elif new_section is not None:
        text = text.rstrip("\n") + f"\n\n## {new_section}\n\n{generated}\n"
    else:
        raise ResultsDocError(f"{path} has no generated block ({begin!r} … {end!r}); add the "
                              "two markers where the tables belong")
    path.write_text(text, encoding="utf-8")
