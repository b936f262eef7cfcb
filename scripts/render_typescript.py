#!/usr/bin/env python3
"""Render a frame of a recorded terminal session as SVG: ``render_typescript.py TYPESCRIPT OUT.svg``.

For screenshots of the console's live table from a real run: record the run
with ``script -qc "stty cols 100; python3 scripts/run_campaign.py ..." TYPESCRIPT``,
then render one of the frames the live table drew (``--frame``: 0 the first,
-1 the last; ``--containing TEXT``: the last frame with TEXT in it). Frames
are the text between rich's cursor-up redraws; colours are kept.
docs/console_table.svg was made this way.
"""
from __future__ import annotations

import argparse
import io
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

from rich.console import Console  # noqa: E402
from rich.text import Text  # noqa: E402

# rich.live moves up and erases its previous frame before drawing the next one.
REDRAW = re.compile(r"\r(?:\x1b\[2K\x1b\[1A)+\x1b\[2K")
CONTROL = re.compile(r"\x1b\[\?25[hl]")  # cursor hide/show


def frames(typescript: str) -> list[str]:
    """The live table's frames in the session, in order."""
    body = CONTROL.sub("", typescript.split("\n", 1)[1] if typescript.startswith("Script")
                       else typescript)
    return [frame.replace("\r\n", "\n").strip("\n") for frame in REDRAW.split(body)]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="render_typescript.py",
                                     description=__doc__.split("\n\n")[1])
    parser.add_argument("typescript", type=Path)
    parser.add_argument("out", type=Path, help="the SVG to write")
    parser.add_argument("--frame", type=int, default=-1)
    parser.add_argument("--containing", default=None)
    parser.add_argument("--title", default="python3 scripts/run_campaign.py")
    parser.add_argument("--width", type=int, default=100)
    args = parser.parse_args(argv)
    found = frames(args.typescript.read_bytes().decode("utf-8", errors="replace"))
    if args.containing is not None:
        found = [f for f in found if args.containing in f]
        if not found:
            print(f"render_typescript: no frame contains {args.containing!r}", file=sys.stderr)
            return 2
    frame = found[args.frame]
    console = Console(record=True, width=args.width, file=io.StringIO(), force_terminal=True)
    console.print(Text.from_ansi(frame))
    args.out.write_text(console.export_svg(title=args.title), encoding="utf-8")
    print(f"frame {args.frame % len(found)} of {len(found)} written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
