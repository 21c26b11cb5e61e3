"""Declarative validation of frozen config dataclasses from TOML tables.

Each config dataclass field may carry ``metadata`` with

- ``doc``: one-line description (with unit),
- ``ge`` / ``gt`` / ``le`` / ``lt``: numeric bounds,
- ``choices``: allowed values for strings.

:func:`from_mapping` builds a dataclass from a plain ``dict`` (as parsed by :mod:`tomllib`),
rejecting unknown keys, wrong types and out-of-range values with a :class:`ConfigError` that
names the dotted field path, the value and what is allowed. :func:`to_mapping` is the inverse
(used by ``ecoacc scenario show`` to print the fully resolved scenario).
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar, get_args, get_origin, get_type_hints

from ecoacc.errors import ConfigError

T = TypeVar("T")


def field(default: Any = dataclasses.MISSING, *, doc: str, **checks: Any) -> Any:
    """A dataclass field with a docstring and validation metadata."""
    meta = {"doc": doc, **checks}
    if isinstance(default, list | dict):
        raise TypeError("use default_factory semantics via tuple defaults")
    return dataclasses.field(default=default, metadata=meta)


def type_name(tp: Any) -> str:
    """The TOML type of a field typed ``tp``, in words ("number", "array of table" ...)."""
    origin = get_origin(tp)
    if origin is tuple:
        return f"array of {type_name(get_args(tp)[0])}"
    if origin in (typing.Union, types.UnionType):
        return " or ".join(type_name(a) for a in get_args(tp) if a is not type(None))
    if dataclasses.is_dataclass(tp):
        return "table"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(tp, str(tp))


def check_bounds(path: str, value: float, meta: Mapping[str, Any]) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(path, value, "a finite number")
    bounds = []
    ok = True
    if "ge" in meta:
        bounds.append(f">= {meta['ge']}")
        ok &= value >= meta["ge"]
    if "gt" in meta:
        bounds.append(f"> {meta['gt']}")
        ok &= value > meta["gt"]
    if "le" in meta:
        bounds.append(f"<= {meta['le']}")
        ok &= value <= meta["le"]
    if "lt" in meta:
        bounds.append(f"< {meta['lt']}")
        ok &= value < meta["lt"]
    if not ok:
        raise ConfigError(path, value, "a number " + " and ".join(bounds))


BOUND_KEYS = ("ge", "gt", "le", "lt")


def check_field_bounds(obj: Any, prefix: str = "") -> None:
    """Check every bounded numeric field of a dataclass instance (``ge``/``gt``/``le``/``lt``).

    For option classes built in code (not from TOML): a value that is not a number where a
    bounded number is expected, or one out of bounds, raises :class:`ConfigError` naming
    ``prefix + field``. ``None`` (an optional field left unset) is accepted.
    """
    for f in dataclasses.fields(obj):
        if not any(k in f.metadata for k in BOUND_KEYS):
            continue
        value = getattr(obj, f.name)
        if value is None:
            continue
        path = f"{prefix}{f.name}"
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(path, value, "a number")
        check_bounds(path, value, f.metadata)


def _convert(path: str, raw: Any, tp: Any, meta: Mapping[str, Any]) -> Any:
    origin = get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if raw is None:
            return None
        return _convert(path, raw, args[0], meta)
    if dataclasses.is_dataclass(tp):
        if not isinstance(raw, Mapping):
            raise ConfigError(path, raw, "a table")
        return from_mapping(tp, raw, path)
    if origin is tuple:
        if not isinstance(raw, list | tuple):
            raise ConfigError(path, raw, type_name(tp))
        (elem,) = [a for a in get_args(tp) if a is not Ellipsis]
        return tuple(
            _convert(f"{path}[{i}]", item, elem, meta) for i, item in enumerate(raw)
        )
    if tp is float:
        if isinstance(raw, bool) or not isinstance(raw, int | float):
            raise ConfigError(path, raw, "a number")
        value = float(raw)
        check_bounds(path, value, meta)
        return value
    if tp is int:
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise ConfigError(path, raw, "an integer")
        check_bounds(path, raw, meta)
        return raw
    if tp is bool:
        if not isinstance(raw, bool):
            raise ConfigError(path, raw, "true or false")
        return raw
    if tp is str:
        if not isinstance(raw, str):
            raise ConfigError(path, raw, "a string")
        if "choices" in meta and raw not in meta["choices"]:
            raise ConfigError(path, raw, "one of " + ", ".join(map(repr, meta["choices"])))
        return raw
    raise TypeError(f"unsupported config type {tp!r} at {path}")  # programming error


def from_mapping(cls: type[T], data: Mapping[str, Any], path: str = "") -> T:
    """Build the frozen dataclass ``cls`` from ``data``; raise :class:`ConfigError` on bad input."""
    if not isinstance(data, Mapping):
        raise ConfigError(path or "<root>", data, "a table")
    hints = get_type_hints(cls)
    fields = {f.metadata.get("key", f.name): f for f in dataclasses.fields(cls) if f.init}
    prefix = f"{path}." if path else ""
    for key in data:
        if key not in fields:
            raise ConfigError(
                f"{prefix}{key}", data[key], "no such key; known keys: " + ", ".join(fields)
            )
    kwargs: dict[str, Any] = {}
    for key, f in fields.items():
        if key not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{prefix}{key}", None, f"a required {type_name(hints[f.name])}")
            continue
        kwargs[f.name] = _convert(f"{prefix}{key}", data[key], hints[f.name], f.metadata)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        if path and not exc.field.startswith(path):
            raise ConfigError(f"{prefix}{exc.field}", exc.value, exc.allowed) from None
        raise


def to_mapping(obj: Any) -> Any:
    """Inverse of :func:`from_mapping`: a TOML-serialisable structure (``None`` fields dropped)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None:
                continue
            out[f.metadata.get("key", f.name)] = to_mapping(value)
        return out
    if isinstance(obj, tuple | list):
        return [to_mapping(v) for v in obj]
    return obj


def field_docs(cls: type) -> dict[str, str]:
    """Map of field name to its ``doc`` metadata (for the resolved-TOML comments)."""
    return {f.metadata.get("key", f.name): f.metadata.get("doc", "") for f in dataclasses.fields(cls)}
