"""The command lines' argument parser: argparse's, with its refusals on one readable line.

argparse echoes what it refuses as it was typed: ``invalid int value:
'999…'`` quoted 5000 digits whole, and an unrecognised argument holding a
carriage return or a newline broke its one-line ``prog: error:`` message
(both found by ``tests/properties/test_prop_command_lines.py``). Every
command line of ``test_manager.cli`` uses :class:`ArgumentParser`, whose
refusal is argparse's (the usage, then ``prog: error: message``, exit
status 2) with control characters in the message escaped and a long
message cut; :func:`input_path` is the type of the paths they read.
"""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import NoReturn

from vessel_sim.core.strict_yaml import printable

#: Longest refusal message argparse's text is cut to [characters].
MESSAGE_LENGTH = 300


def one_line(message: str) -> str:
    """``message`` with every control character escaped (``\\r``, ``\\x00``), cut to
    :data:`MESSAGE_LENGTH`."""
    text = printable(message)
    return text if len(text) <= MESSAGE_LENGTH else text[:MESSAGE_LENGTH - 3] + "..."


def input_path(text: str) -> Path:
    """An argparse type for a path to read: ``Path(text)``, but an empty text is refused
    (``Path("")`` is the working directory, which nobody means by typing nothing)."""
    if not text:
        raise argparse.ArgumentTypeError("is empty; name a file or folder")
    return Path(text)


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser; a refusal's message is :func:`one_line`."""

    def error(self, message: str) -> NoReturn:
        super().error(one_line(message))


__all__ = ["MESSAGE_LENGTH", "ArgumentParser", "input_path", "one_line"]
