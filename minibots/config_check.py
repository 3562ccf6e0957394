"""Checks a nested mapping against the config dataclasses, key by key: unknown keys (with
a did-you-mean), Literal choices, booleans, strings and numbers with their constraint.

A field names its constraint in its metadata ("check": one of CHECKS); every error names
the dotted key, the value and what was expected.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from typing import Any, Literal, get_args, get_origin

from .errors import ConfigError

INT64_MAX = 2**63 - 1   # what the kernels' integers hold: the bound of every integer key


def documented(text: str, check: str | None = None, maximum: int | None = None, **kw):
    """A dataclass field with its docstring (shown by `minibots config --defaults`), an
    optional constraint, one of CHECKS, and for an integer its largest sensible value."""
    return dataclasses.field(metadata={"doc": text, "check": check, "maximum": maximum}, **kw)


# A field's metadata "check" -> (test, what the error says was expected).
CHECKS = {
    "positive": (lambda v: v > 0, "> 0"),
    "non_negative": (lambda v: v >= 0, ">= 0"),
    "probability": (lambda v: 0 <= v <= 1, "in [0, 1]"),
}


def from_mapping(cls, data: Any, prefix: str = ""):
    """An instance of dataclass ``cls`` from a nested mapping, every key and leaf checked;
    ``prefix`` is the dotted key of ``data`` in the whole config (errors name it)."""
    where = prefix.rstrip(".") or "the config"
    if not isinstance(data, dict):
        raise ConfigError(f"{where} = {data!r}: expected a mapping of keys")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in data:
        if key not in fields:
            hint = difflib.get_close_matches(str(key), list(fields), n=1)
            also = f" (did you mean {prefix}{hint[0]}?)" if hint else ""
            raise ConfigError(f"unknown key {prefix}{key}{also}; known keys under {where}: "
                              f"{', '.join(fields)}")
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, f in fields.items():
        if name not in data:
            continue
        kind, key = hints[name], prefix + name
        if dataclasses.is_dataclass(kind):
            kwargs[name] = from_mapping(kind, data[name], key + ".")
        else:
            kwargs[name] = _coerce(key, data[name], kind, f.metadata.get("check"),
                                   f.metadata.get("maximum"))
    return cls(**kwargs)


def _coerce(key: str, value: Any, kind: Any, check: str | None,
            maximum: int | None = None) -> Any:
    """Check one leaf value against its annotated type, constraint and (integers) range."""
    if get_origin(kind) is Literal:
        choices = get_args(kind)
        if value not in choices:
            raise ConfigError(f"{key} = {value!r}: expected one of {', '.join(choices)}")
        return value
    if get_origin(kind) in (types.UnionType, typing.Union):  # X | None
        if value is None:
            return None
        kind = next(a for a in get_args(kind) if a is not type(None))
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key} = {value!r}: expected true or false")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key} = {value!r}: expected a string")
        return value
    if kind in (int, float):
        number = _number(value, integer=kind is int)
        noun = "an integer" if kind is int else "a number"
        bound = CHECKS[check][1] if check else ""
        if number is None:
            raise ConfigError(f"{key} = {value!r}: expected {noun} {bound}".rstrip())
        if check and not CHECKS[check][0](number):
            raise ConfigError(f"{key} = {value!r}: expected {noun} {bound}")
        if kind is int:
            _check_range(key, value, number, check, maximum or INT64_MAX)
        return number
    return value  # free-form scenario data, checked by minibots.world


def _check_range(key: str, value: Any, number: int, check: str | None, maximum: int) -> None:
    """Refuse an integer above ``maximum`` (or below int64), naming the accepted range."""
    lowest = {"positive": 1, "non_negative": 0}.get(check, -INT64_MAX - 1)
    if not lowest <= number <= maximum:
        raise ConfigError(f"{key} = {value!r}: expected an integer from {lowest:,} to "
                          f"{maximum:,}")


def _number(value: Any, integer: bool) -> int | float | None:
    """A number from YAML data; also accepts '1e6'-style strings (YAML 1.1 reads them as text)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            return None
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    if integer:
        if isinstance(value, float) and not value.is_integer():
            return None
        return int(value)
    return float(value)
