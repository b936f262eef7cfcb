"""Deterministic sample instances of ROS message types, and field-by-field dicts.

``sample(cls, seed)`` fills every field of a generated ROS message class
(recursively, sequences with two elements, fixed arrays whole) with a value derived from the seed
and the field's position, so a round trip that drops, reorders or truncates
any field is visible in ``to_dict``.
"""
from __future__ import annotations

import importlib
from typing import Any

INTEGER_LIMITS = {"uint8": 255, "int8": 127, "uint16": 65535, "int16": 32767,
                  "uint32": 2**32 - 1, "int32": 2**31 - 1, "uint64": 2**63,
                  "int64": 2**62, "byte": 255, "octet": 255, "char": 255}


def message_class(type_name: str) -> type:
    """``"autosim_msgs/VesselState"`` or ``"autosim_msgs/msg/VesselState"`` → class."""
    parts = type_name.split("/")
    pkg, name = parts[0], parts[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _value(field_type: str, seed: int) -> Any:
    if field_type.startswith("sequence<"):
        inner = field_type[len("sequence<"):-1].split(",")[0]
        return [_value(inner, seed * 7 + k) for k in range(2)]
    if field_type.endswith("]"):  # a fixed-size array, e.g. double[16]
        inner, size = field_type[:-1].split("[")
        return [_value(inner, seed * 7 + k) for k in range(int(size))]
    if field_type in ("double", "float64", "float", "float32"):
        return seed * 1.25 - 3.5
    if field_type in INTEGER_LIMITS:
        return seed % INTEGER_LIMITS[field_type]
    if field_type == "boolean":
        return seed % 2 == 1
    if field_type in ("string", "wstring") or field_type.startswith("string<"):
        return f"s{seed}"
    return sample(message_class(field_type), seed)


def sample(cls: type, seed: int = 1) -> Any:
    msg = cls()
    for k, (field, field_type) in enumerate(cls.get_fields_and_field_types().items()):
        setattr(msg, field, _value(field_type, seed * 31 + k + 1))
    return msg


def to_dict(msg: Any) -> Any:
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: to_dict(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == "array":
        return [to_dict(v) for v in msg]
    if hasattr(msg, "tolist"):
        return msg.tolist()
    return msg
