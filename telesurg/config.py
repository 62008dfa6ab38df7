"""Typed, frozen configuration: declare a field once with its unit and bounds, validate at the edge.

Every config is a frozen dataclass whose fields are made with :func:`spec`.
:func:`build` turns TOML-shaped data into one, checking each value against
its field's type and bounds, and raises :class:`ConfigError` with one line
that names the key and what is allowed. Supported field types: float, int,
bool, str, ``Literal[...]``, fixed-length float vectors (``tuple[float, float]``),
variable-length float vectors (``tuple[float, ...]``), lists of fixed-length
rows (``tuple[tuple[float, float, float], ...]``), ``float | None`` (None: a
derived default), nested config dataclasses (TOML sub-tables) and free-form
parameter tables (``Mapping[str, Any]``, for a user's own component).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import field
from typing import Any, Literal, get_args, get_origin, get_type_hints


class ConfigError(ValueError):
    """Bad input: the message names the key and what is allowed."""


def shown(value: Any) -> str:
    """repr(value), shortened for a one-line message (telesurg.outputs.short)."""
    from telesurg.outputs import short

    return short(value)


def name_shown(text: str) -> str:
    """A section or key name for a message: as written if short and printable, else shortened."""
    return text if len(text) <= 60 and text.isprintable() else shown(text)


def spec(default: Any, unit: str = "", *, gt: float | None = None, ge: float | None = None,
         le: float | None = None, lt: float | None = None, length: int | None = None, doc: str = "",
         check: Callable[[str, Any], None] | None = None, min_length: int = 0,
         nan_ok: bool = False, row_widths: tuple[int, ...] | None = None) -> Any:
    """A config field with its unit, bounds and (for vectors) length.

    Parameters
    ----------
    default
        The field's default value (a list, dict or config is copied per instance).
    unit
        The value's unit, as the reference shows it ("s", "N/m", "rad"); empty for none.
    gt, ge, le, lt
        Bounds on a number, or on each entry of a vector: greater than, at least, at most, less than.
    length
        For a fixed-length vector, its number of entries.
    doc
        What the key means: one sentence, shown in the scenario reference. Every key must have one.
    check
        An extra validator, called with (key, coerced value); it raises :class:`ConfigError`.
    min_length
        For variable-length vectors and row lists, the fewest entries allowed.
    nan_ok
        A vector's entries may also be NaN (written ``nan`` in TOML).
    row_widths
        For a list of variable-length rows, the lengths a row may have (all rows alike).

    Returns
    -------
    dataclasses.Field
        The field, with its declaration in ``metadata``.
    """
    meta = {"unit": unit, "gt": gt, "ge": ge, "le": le, "lt": lt, "length": length, "doc": doc,
            "check": check, "min_length": min_length, "nan_ok": nan_ok, "row_widths": row_widths}
    if isinstance(default, (dict, list)) or dataclasses.is_dataclass(default):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


def toml_key(name: str) -> str:
    """The TOML spelling of a field name (``lambda_`` is ``lambda``)."""
    return name.rstrip("_")


def plain(value: Any) -> Any:
    """A config value as JSON/TOML data (tuples become lists, configs become tables)."""
    if dataclasses.is_dataclass(value):
        return to_dict(value)
    if isinstance(value, tuple):
        return [plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    return value


def to_dict(config: Any) -> dict[str, Any]:
    """A config as TOML-shaped data; None values (derived defaults) are left out."""
    out = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if value is not None:
            out[toml_key(f.name)] = plain(value)
    return out


def describe_bounds(meta: Mapping[str, Any]) -> str:
    """A number field's bounds in words, for a message: "a finite number >= 0 s"."""
    parts = []
    for key, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if meta.get(key) is not None:
            parts.append(f"{op} {meta[key]:g}")
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    return "a finite number" + (" " + " and ".join(parts) if parts else "") + unit


def _number(key: str, value: Any, meta: Mapping[str, Any], what: str | Callable[[], str] | None = None) -> float:
    """``value`` as a float within ``meta``'s bounds; ``what`` it must be (default: the bounds, described
    only when the value is refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{key}: expected {_what(what, meta)}, got {shown(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer past the float range
        v = math.inf
    if v != v and meta.get("nan_ok"):
        return v
    ok = math.isfinite(v)
    ok = ok and (meta.get("gt") is None or v > meta["gt"])
    ok = ok and (meta.get("ge") is None or v >= meta["ge"])
    ok = ok and (meta.get("lt") is None or v < meta["lt"])
    ok = ok and (meta.get("le") is None or v <= meta["le"])
    if not ok:
        raise ConfigError(f"{key} = {shown(value)}: must be {_what(what, meta)}")
    return v


def _what(what: str | Callable[[], str] | None, meta: Mapping[str, Any]) -> str:
    if what is None:
        return describe_bounds(meta)
    return what() if callable(what) else what


_UNBOUNDED = {"gt": None, "ge": None, "le": None, "lt": None}


#: A gain given once for every joint, or per joint as a list (its length is checked against the arm).
Gain = float | tuple[float, ...]


def _is_gain(hint: Any) -> bool:
    """Gain, or Gain | None (a derived default)."""
    return (get_origin(hint) in (typing.Union, types.UnionType)
            and set(get_args(hint)) - {type(None)} == {float, tuple[float, ...]})


def _is_optional(hint: Any) -> Any:
    """T for ``T | None``, else None."""
    if get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(get_args(hint)) == 2:
            return args[0]
    return None


def coerce(key: str, value: Any, hint: Any, meta: Mapping[str, Any], default: Any = None) -> Any:
    """Check one TOML value against its field's type and bounds; return the typed value."""
    if _is_gain(hint):
        if isinstance(value, (list, tuple)):
            if not value:
                raise ConfigError(f"{key} = []: expected a number, or a list with one per joint")
            return tuple(_number(key, v, meta) for v in value)
        return _number(key, value, meta, lambda: describe_bounds(meta) + ", or a list of them, one per joint")
    inner = _is_optional(hint)
    if inner is not None:
        return coerce(key, value, inner, meta, default)
    origin = get_origin(hint)
    if origin is Literal:
        allowed = get_args(hint)
        if isinstance(value, bool) and str(value).lower() in allowed:
            value = str(value).lower()  # `--set ...gravity=true` parses as TOML's true: the word meant
        if isinstance(value, bool) or value not in allowed:
            raise ConfigError(f"{key} = {shown(value)}: allowed values are {', '.join(map(repr, allowed))}")
        return value
    if hint is float:
        return _number(key, value, meta)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer, got {shown(value)}")
        _number(key, value, meta, lambda: describe_bounds(meta).replace("a finite number", "an integer"))
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {shown(value)}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {shown(value)}")
        return value
    if origin is tuple:
        args = get_args(hint)
        unit = f" ({meta['unit']})" if meta.get("unit") else ""
        if len(args) == 2 and args[1] is Ellipsis and meta.get("length") is not None and get_origin(args[0]) is None:
            # a variable-length vector whose length the build knows (an arm's joints): as a fixed one
            n = meta["length"]
            what = f"a list of {n} finite numbers{unit}"
            if not isinstance(value, (list, tuple)) or len(value) != n:
                raise ConfigError(f"{key} = {shown(value)}: expected {what}" + meta.get("length_why", ""))
            return tuple(_number(key, v, {**meta, **_UNBOUNDED}, what) for v in value)
        if len(args) == 2 and args[1] is Ellipsis:
            row = args[0]
            if get_origin(row) is tuple:  # a list of rows: of fixed length, or of one of meta["row_widths"]
                variable = get_args(row)[1:] == (Ellipsis,)
                widths = tuple(meta["row_widths"]) if variable else (len(get_args(row)),)
                n = widths[0]
                what = f"a list of [{', '.join(['number'] * n)}] rows{unit}"
                if not isinstance(value, (list, tuple)) or len(value) < meta.get("min_length", 0):
                    raise ConfigError(f"{key} = {shown(value)}: expected {what}"
                                      + (f", at least {meta['min_length']}" if meta.get("min_length") else ""))
                rows = []
                for i, r in enumerate(value):
                    allowed = widths if not rows else (len(rows[0]),)
                    if not isinstance(r, (list, tuple)) or len(r) not in allowed:
                        raise ConfigError(f"{key}[{i}] = {shown(r)}: expected {' or '.join(map(str, allowed))} "
                                          "numbers" + (" (as every row before it)" if rows else ""))
                    rows.append(tuple(_number(f"{key}[{i}]", v, _UNBOUNDED, "a finite number") for v in r))
                return tuple(rows)
            what = f"a list of finite numbers{unit}"
            if not isinstance(value, (list, tuple)) or len(value) < meta.get("min_length", 0):
                raise ConfigError(f"{key} = {shown(value)}: expected {what}"
                                  + (f" with at least {meta['min_length']}" if meta.get("min_length") else ""))
            return tuple(_number(key, v, meta) for v in value)
        n = meta["length"]
        what = f"a list of {n} finite numbers{unit}"
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise ConfigError(f"{key} = {shown(value)}: expected {what}")
        return tuple(_number(key, v, {**meta, **_UNBOUNDED}, what) for v in value)
    if origin in (Mapping, dict) or hint in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise ConfigError(f"[{key}]: expected a table of parameters, got {shown(value)}")
        return dict(value)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return build(hint, value, key, base=default)
    raise TypeError(f"unsupported config type {hint!r} for {key}")  # a bug, not bad input


@functools.cache
def _fields_of(cls: type) -> tuple[dict[str, Any], dict[str, dataclasses.Field]]:
    """A config class's resolved type hints and its fields by TOML key (resolved once per class)."""
    return get_type_hints(cls), {toml_key(f.name): f for f in dataclasses.fields(cls)}


def build(cls: type, values: Any, prefix: str, base: Any = None,
          lengths: Mapping[str, tuple[int, str]] | None = None) -> Any:
    """A ``cls`` config from TOML-shaped ``values`` over ``base`` (default: cls()); validated.

    Parameters
    ----------
    cls
        The frozen config dataclass to build.
    values
        TOML-shaped data: a mapping of the keys to set.
    prefix
        The table's dotted name, for messages ("channel", "controller.pd").
    base
        The config the values are applied over (default: ``cls()``).
    lengths
        For variable-length vector fields whose length is known here (an arm's joints),
        field name -> (length, what the message adds after "expected a list of n ...").

    Returns
    -------
    object
        A ``cls`` instance.

    Raises
    ------
    ConfigError
        On an unknown key or a value of the wrong type or out of bounds, in one line naming the key.
    """
    base = cls() if base is None else base
    if not isinstance(values, Mapping):
        raise ConfigError(f"[{prefix}]: expected a table of keys, got {shown(values)}")
    hints, by_key = _fields_of(cls)
    changes = {}
    for key, value in values.items():
        f = by_key.get(key)
        if f is None:
            raise ConfigError(f"{prefix}.{name_shown(str(key))}: unknown key; allowed keys are "
                              f"{', '.join(by_key)}")
        name = f"{prefix}.{key}"
        meta = f.metadata
        if lengths and f.name in lengths:
            meta = {**meta, "length": lengths[f.name][0], "length_why": lengths[f.name][1]}
        typed = coerce(name, value, hints[f.name], meta, getattr(base, f.name))
        if f.metadata.get("check") is not None:
            f.metadata["check"](name, typed)
        changes[f.name] = typed
    return dataclasses.replace(base, **changes)


class KeyRow(typing.NamedTuple):
    """One scenario key as the reference documents it, all read from its field's declaration."""

    key: str
    default: str
    unit: str
    doc: str
    type: str
    bounds: str


def type_name(hint: Any, meta: Mapping[str, Any]) -> str:
    """A field's type in words, as the scenario reference shows it ("number", "list of 2 numbers", ...)."""
    if _is_gain(hint):
        return "number or list (one per joint)"
    inner = _is_optional(hint)
    if inner is not None:
        return type_name(inner, meta)
    origin = get_origin(hint)
    if origin is Literal:
        return "word"
    if hint is float:
        return "number"
    names = {int: "integer", bool: "boolean", str: "string"}
    if hint in names:
        return names[hint]
    if origin is tuple:
        args = get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            row = args[0]
            if get_origin(row) is tuple:
                widths = meta.get("row_widths") or (len(get_args(row)),)
                return f"list of rows of {' or '.join(map(str, widths))} numbers"
            if meta.get("length") is not None:
                return f"list of {meta['length']} numbers"
            return "list of numbers"
        return f"list of {meta.get('length') or len(args)} numbers"
    if origin in (Mapping, dict) or hint in (dict, Mapping):
        return "table"
    return getattr(hint, "__name__", str(hint))


def bounds_text(hint: Any, meta: Mapping[str, Any]) -> str:
    """What values a field allows beyond its type: its bounds, its words, or its fewest entries."""
    if get_origin(_is_optional(hint) or hint) is Literal:
        return ", ".join(f'"{a}"' for a in get_args(_is_optional(hint) or hint))
    parts = [f"{op} {meta[key]:g}" for key, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))
             if meta.get(key) is not None]
    if meta.get("min_length"):
        n = meta["min_length"]
        parts.append(f"at least {n} {'entry' if n == 1 else 'entries'}")
    if meta.get("nan_ok"):
        parts.append("nan allowed")
    return ", ".join(parts)


def reference_rows(config: Any, prefix: str) -> list[KeyRow]:
    """Every key of a config, sub-tables included, as :class:`KeyRow` (key, default, unit, doc, type, bounds).

    A word key's allowed words are its ``bounds``; a default of None (derived from other keys) is shown as
    "derived".
    """
    rows = []
    hints = get_type_hints(type(config))
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        key = f"{prefix}.{toml_key(f.name)}"
        if dataclasses.is_dataclass(value):
            rows += reference_rows(value, key)
            continue
        doc = f.metadata.get("doc", "")
        default = "derived" if value is None else json.dumps(plain(value))
        rows.append(KeyRow(key, default, f.metadata.get("unit", ""), doc, type_name(hints[f.name], f.metadata),
                           bounds_text(hints[f.name], f.metadata)))
    return rows
