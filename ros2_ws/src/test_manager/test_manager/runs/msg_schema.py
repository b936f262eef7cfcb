"""The ``ros2msg`` schema text of a message type, as rosbag2 writes it into MCAP.

:func:`ros2msg_schema` builds it from the installed ``.msg`` files, exactly as
rosbag2's ``LocalMessageDefinitionSource`` does (root text, then every nested
type once, depth first, dependencies of one type in sorted order);
:func:`ament_share_dirs` says where those files are. The recorder
(``runs/recorder.py``) stores the text as each channel's schema.
"""
from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path


class SchemaError(ValueError):
    """A message type name or a .msg file cannot be turned into a schema."""


class MessageTypeNotFoundError(SchemaError):
    """No ``<share_dir>/<pkg>/msg/<Type>.msg`` exists for a needed type."""


#: Field types that are not messages (ROS 2 .msg primitives).
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
    "uint16", "int32", "uint32", "int64", "uint64", "string", "wstring",
})

_NAME = r"[A-Za-z][A-Za-z0-9_]*"
# "Type", "pkg/Type" or "pkg/msg/Type"; group 1 = package, group 2 = type.
_FIELD_TYPE = re.compile(rf"(?:({_NAME})/(?:msg/)?)?({_NAME})")
_ROOT_TYPE = re.compile(rf"({_NAME})/(?:msg/)?({_NAME})")
# Array suffixes "[]", "[3]", "[<=3]" and string bounds "string<=10".
_ARRAY_SUFFIX = re.compile(r"\[(?:<=)?[0-9]*\]$")
_STRING_BOUND = re.compile(r"^(w?string)<=[0-9]+$")
_DELIMITER = "=" * 80
#: A fully qualified message type name (``pkg/msg/Type``), as a recorded channel's
#: schema is named.
TYPE_NAME = re.compile(rf"{_NAME}/msg/{_NAME}")


def ament_share_dirs(environ: Mapping[str, str] = os.environ) -> list[Path]:
    """The ``<prefix>/share`` directory of every prefix in ``AMENT_PREFIX_PATH``.

    The order of the variable is kept, so the first prefix wins, as in the
    ament index.
    """
    value = environ.get("AMENT_PREFIX_PATH", "")
    prefixes = [p for p in value.split(os.pathsep) if p]
    if not prefixes:
        raise SchemaError(
            "AMENT_PREFIX_PATH is unset or empty; it must list the install "
            "prefixes whose share/<pkg>/msg/*.msg files define the recorded types")
    return [Path(p) / "share" for p in prefixes]


def _parse_root_type(type_name: str) -> str:
    """``pkg/msg/Type`` or ``pkg/Type`` -> ``pkg/Type``."""
    match = _ROOT_TYPE.fullmatch(type_name) if isinstance(type_name, str) else None
    if match is None:
        raise SchemaError(
            f"message type name {type_name!r} is not allowed; use 'pkg/msg/Type' "
            "or 'pkg/Type' (letters, digits, underscores; starting with a letter)")
    return f"{match.group(1)}/{match.group(2)}"


def _field_dependency(token: str, package: str, where: str) -> str | None:
    """The message type ``pkg/Type`` a field type token needs, or None for a primitive.

    A bare ``Header`` is ``std_msgs/Header`` (the convention every ros2msg
    reader follows); any other bare name is relative to ``package``.
    """
    base = _STRING_BOUND.sub(r"\1", _ARRAY_SUFFIX.sub("", token))
    if base in PRIMITIVE_TYPES:
        return None
    match = _FIELD_TYPE.fullmatch(base)
    if match is None:
        raise SchemaError(f"{where}: field type {token!r} is not a valid .msg field type")
    pkg, name = match.groups()
    if pkg is None:
        pkg = "std_msgs" if name == "Header" else package
    return f"{pkg}/{name}"


def _msg_dependencies(text: str, package: str, source: Path) -> list[str]:
    """Sorted message types used by the fields of one .msg text.

    The type is the first token of every line that is not blank or a
    comment. Constants (``uint8 START = 0``) always have primitive types,
    so they never add a dependency. Sorted, because rosbag2 keeps the
    dependencies in a ``std::set``.
    """
    deps = set()
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        dep = _field_dependency(stripped.split(maxsplit=1)[0], package, f"{source}:{lineno}")
        if dep is not None:
            deps.add(dep)
    return sorted(deps)


def _load_msg(type_name: str, share_dirs: Sequence[Path], needed_by: str) -> tuple[str, Path]:
    package, name = type_name.split("/")
    candidates = [d / package / "msg" / f"{name}.msg" for d in share_dirs]
    for candidate in candidates:
        if candidate.is_file():
            try:
                return candidate.read_text(encoding="utf-8"), candidate
            except (OSError, UnicodeDecodeError) as exc:
                raise SchemaError(f"cannot read {candidate}: {exc}") from exc
    raise MessageTypeNotFoundError(
        f"message type {type_name!r} (needed by {needed_by}) not found; searched "
        + ", ".join(str(c) for c in candidates))


def ros2msg_schema(type_name: str, share_dirs: Sequence[Path]) -> str:
    """The complete ``ros2msg`` schema text of ``type_name``, as rosbag2 writes it.

    ``type_name`` is ``pkg/msg/Type`` or ``pkg/Type``. The text is the root
    .msg file, then, for each nested type (recursively, each once, depth
    first), a newline, a line of 80 ``=``, a line ``MSG: pkg/Type`` and that
    type's .msg file. Types are looked up as ``<share_dir>/<pkg>/msg/<Type>.msg``
    in the order of ``share_dirs`` (see :func:`ament_share_dirs`).
    """
    root = _parse_root_type(type_name)
    dirs = [Path(d) for d in share_dirs]
    if not dirs:
        raise SchemaError(f"no share directories given to look up {type_name!r}")
    root_text, root_path = _load_msg(root, dirs, "the recorded topic")
    parts = [root_text]
    emitted = {root}

    def append_dependencies(text: str, owner: str, source: Path, chain: tuple[str, ...]) -> None:
        for dep in _msg_dependencies(text, owner.split("/")[0], source):
            if dep in chain:
                raise SchemaError(
                    f"message type {dep!r} contains itself: {' -> '.join(chain + (dep,))}")
            if dep in emitted:
                continue
            emitted.add(dep)
            dep_text, dep_path = _load_msg(dep, dirs, owner)
            parts.append(f"\n{_DELIMITER}\nMSG: {dep}\n")
            parts.append(dep_text)
            append_dependencies(dep_text, dep, dep_path, chain + (dep,))

    append_dependencies(root_text, root, root_path, (root,))
    return "".join(parts)


__all__ = ["MessageTypeNotFoundError", "PRIMITIVE_TYPES", "SchemaError", "TYPE_NAME",
           "ament_share_dirs", "ros2msg_schema"]
