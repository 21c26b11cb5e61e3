"""Scenario inheritance: ``extends = "arcadia"`` (or a path) at the top of a scenario file.

A scenario file that starts with ``extends = BASE`` is the base scenario with the file's own
keys written over it:

- a table (``[road]``, ``[vehicle]``, ``[eco]``, ``[acc]``, ``[traffic]`` ...) is merged key by
  key, at any depth, so ``[eco] reliability = 0.95`` changes that one key and keeps the rest;
- every other value, arrays included, replaces the base's: ``[[signals]]`` in the file is the
  whole list of signals (the base's are dropped), ``speed_zones = []`` removes the base's zones;
- a key that the base's table does not have (a typo such as ``[road] lenght_m``) is an error
  naming the key, the file and the keys the table has; nothing is silently added;
- ``name`` defaults to the file's stem and ``description`` to ``"extends BASE"``, so the
  outputs of a derived scenario are never labelled as its base;

``BASE`` is a built-in name (``ecoacc scenario list``) or a path, relative to the directory of
the file that names it; a base may extend another (at most :data:`MAX_EXTENDS_DEPTH` levels, no
circle). Every output records the fully resolved scenario (``ecoacc scenario show``), not the
chain, so a run stays reproducible when the base file changes later.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, get_args, get_origin, get_type_hints

from ecoacc.errors import ConfigError

EXTENDS_KEY = "extends"
MAX_EXTENDS_DEPTH = 8  # [-] levels of extends a chain may have


def table_type(tp: Any) -> type | None:
    """The dataclass of a field typed ``T`` or ``T | None``, else ``None`` (not a table)."""
    if dataclasses.is_dataclass(tp):
        return tp
    if get_origin(tp) is not None and get_origin(tp) is not tuple:
        tables = [a for a in get_args(tp) if dataclasses.is_dataclass(a)]
        return tables[0] if tables else None
    return None


def _keys(cls: type) -> dict[str, Any]:
    """TOML key -> field type of the dataclass ``cls``."""
    hints = get_type_hints(cls)
    return {f.metadata.get("key", f.name): hints[f.name] for f in dataclasses.fields(cls) if f.init}


def merge_onto(base: Mapping[str, Any], child: Mapping[str, Any], cls: type, *, path: str,
               source: str, base_name: str) -> dict[str, Any]:
    """``child`` written over ``base`` (both raw TOML mappings of the dataclass ``cls``).

    Tables merge key by key; other values (arrays included) replace. A key of ``child`` that
    ``cls`` does not have raises :class:`ConfigError` naming it, ``source`` and the known keys.
    """
    keys = _keys(cls)
    out = dict(base)
    prefix = f"{path}." if path else ""
    for key, value in child.items():
        if key not in keys:
            where = f"[{path}]" if path else "the top level"
            raise ConfigError(
                f"{prefix}{key}", value,
                f"a key of {where} of the base scenario {base_name!r} (extended in {source}); "
                "known keys: " + ", ".join(keys))
        table = table_type(keys[key])
        if table is not None and isinstance(value, Mapping):
            below = out.get(key)
            out[key] = merge_onto(below if isinstance(below, Mapping) else {}, value, table,
                                  path=f"{prefix}{key}", source=source, base_name=base_name)
        else:
            out[key] = value
    return out


def resolve_extends(data: dict[str, Any], *, source: str, base_dir: Path | None, cls: type,
                    read: Callable[[str], tuple[dict[str, Any], str, Path | None]],
                    chain: tuple[str, ...] = ()) -> dict[str, Any]:
    """The raw mapping ``data`` (read from ``source``) with its ``extends`` chain applied.

    ``read(ref)`` returns ``(mapping, source, base_dir)`` of a built-in name or a path; a
    relative path is taken from ``base_dir`` (the directory of the file that names it).
    """
    if EXTENDS_KEY not in data:
        return data
    ref = written = data[EXTENDS_KEY]
    if not isinstance(ref, str) or not ref.strip():
        raise ConfigError(EXTENDS_KEY, ref, "a built-in scenario name or the path of a scenario file "
                          f"(in {source})")
    if len(chain) >= MAX_EXTENDS_DEPTH:
        raise ConfigError(EXTENDS_KEY, written, f"a chain of at most {MAX_EXTENDS_DEPTH} scenarios "
                          f"extending each other ({' -> '.join((*chain, source))})")
    if base_dir is not None and not Path(ref).is_absolute() and (base_dir / ref).is_file():
        ref = str(base_dir / ref)
    try:
        base_raw, base_source, base_base_dir = read(ref)
    except ConfigError as exc:
        if exc.field != "scenario":
            raise
        raise ConfigError(EXTENDS_KEY, data[EXTENDS_KEY], f"{exc.allowed} (in {source}; a relative path "
                          "is taken from that file's directory)") from None
    if base_source in (*chain, source):
        raise ConfigError(EXTENDS_KEY, written, "a base that does not extend the file itself "
                          f"(circle: {' -> '.join((*chain, source, base_source))})")
    base = resolve_extends(base_raw, source=base_source, base_dir=base_base_dir, cls=cls,
                           read=read, chain=(*chain, source))
    child = {k: v for k, v in data.items() if k != EXTENDS_KEY}
    merged = merge_onto(base, child, cls, path="", source=source, base_name=written)
    if "name" not in child:
        merged["name"] = Path(source).stem
    if "description" not in child:
        merged["description"] = f"extends {written}"

    return merged
