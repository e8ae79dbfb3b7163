"""YAML <-> nested dataclass configs, with validation and command-line overrides (`train.steps=200`)."""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import draccus
import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A config file or override names an unknown key or holds a value of the wrong type."""


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def unwrap_optional(tp: Any) -> Any:
    """`X | None` -> X; any other annotation unchanged."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return tp


def option(default: Any = dataclasses.MISSING, *, help: str, **kwargs: Any) -> Any:
    """A config dataclass field that carries its help text, for the command-line option generated from it
    (rynn.cli.options): the default and the help are then written once, here, never again in a CLI."""
    return dataclasses.field(default=default, metadata={"help": help}, **kwargs)


def from_dict(cls: type[T], data: dict[str, Any] | None, path: str = "") -> T:
    """Build dataclass `cls` from a plain dict, recursing into nested dataclass fields, with every value type-checked.

    Decoding is draccus's (the config library LeRobot uses): unknown keys, values of the wrong type ("abc" for an
    int, a bare string where a tuple is expected) and the dataclasses' own validation all raise one ConfigError
    naming the field (prefixed with `path`). Missing keys take the field default.
    """
    where = path or cls.__name__
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"expected a mapping for {where}, got {type(data).__name__}")
    _precheck(cls, data, path)
    try:
        return draccus.decode(cls, dict(data))
    except (draccus.utils.DecodingError, draccus.utils.ParsingError, TypeError, ValueError) as exc:
        raise _config_error(exc, path) from None


def _precheck(cls: type, data: dict[str, Any], path: str) -> None:
    """Unknown keys (named with the valid ones), and a string where a tuple or list is expected (which would
    otherwise become a tuple of its characters), at every level."""
    hints = typing.get_type_hints(cls)
    fields = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise ConfigError(f"unknown key(s) {unknown} in {path or cls.__name__}; valid keys: {sorted(fields)}")
    for name, value in data.items():
        tp = unwrap_optional(hints[name])
        sub = f"{path}.{name}" if path else name
        if _is_dataclass_type(tp) and isinstance(value, dict):
            _precheck(tp, value, sub)
        elif typing.get_origin(tp) in (tuple, list) and isinstance(value, str):
            raise ConfigError(f"`{sub}`: expected a list, got the string {value!r} (write [{value}])")


def _config_error(exc: BaseException, path: str) -> ConfigError:
    """The innermost meaningful message of a draccus failure (a dataclass's own check wins), with the field path."""
    cause: BaseException | None = exc
    while cause is not None:
        if isinstance(cause, ConfigError):
            return cause
        cause = cause.__cause__ or cause.__context__
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    if path:
        msg = msg.replace("`", f"`{path}.", 1) if msg.count("`") >= 2 else f"{path}: {msg}"
    return ConfigError(msg)


def to_dict(obj: Any) -> dict[str, Any]:
    """A dataclass as a plain, JSON/YAML-serialisable dict (tuples become lists)."""

    def conv(v: Any) -> Any:
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            return {f.name: conv(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, (list, tuple)):
            return [conv(x) for x in v]
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        if isinstance(v, Path):
            return str(v)
        return v

    return conv(obj)


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply `a.b.c=value` overrides (values parsed as YAML) to a nested dict, in place; returns it."""
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"override {item!r} is not of the form key.path=value")
        key, raw = item.split("=", 1)
        parts = key.strip().split(".")
        node = data
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"override {item!r}: {p!r} is not a section")
        node[parts[-1]] = yaml.safe_load(raw)
    return data


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping, with a clear error when the file is missing or not a mapping."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"config file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as e:  # one line: where and what, not a parser traceback
        mark = getattr(e, "problem_mark", None)
        where = f" line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ConfigError(f"{path}:{where}: not valid YAML: {getattr(e, 'problem', None) or e}") from e
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a YAML mapping at top level, got {type(data).__name__}")
    return data


def load_config(cls: type[T], path: str | Path | None = None, overrides: list[str] | None = None) -> T:
    """Load dataclass `cls` from a YAML file (optional) plus command-line overrides."""
    data = load_yaml(path) if path is not None else {}
    apply_overrides(data, list(overrides or []))
    return from_dict(cls, data)


def save_json(obj: Any, path: str | Path) -> None:
    """Write a dataclass (or dict) as indented JSON."""
    d = to_dict(obj) if dataclasses.is_dataclass(obj) else obj
    Path(path).write_text(json.dumps(d, indent=2, sort_keys=True) + "\n")
