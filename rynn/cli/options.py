"""Command-line options generated from a config dataclass's fields (docs/CONTRACTS.md, Command-line options).

A CLI that retyped its config's defaults would let the two drift (rynn-eval's seed 7 was written in three places);
here the option's default, help text and argparse type all come from the field, declared with rynn.config.option.
"""

from __future__ import annotations

import argparse
import dataclasses
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rynn.config import unwrap_optional

# Annotations argparse parses without help: numbers get their type, text and paths stay strings (the dataclass
# converts a path itself, so the namespace holds what the user typed).
_NUMBERS = (int, float)
_TEXT = (str, Path)


def flag(name: str) -> str:
    """The option of a field: 'first_init_state' -> '--first-init-state'."""
    return "--" + name.replace("_", "-")


def field_default(f: dataclasses.Field) -> Any:
    """A field's default (its factory called), or dataclasses.MISSING for a required field."""
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return f.default


def _argument(cls: type, f: dataclasses.Field, annotation: Any) -> dict[str, Any]:
    """argparse keywords of one field: help, default (required when there is none) and a type or action."""
    if "help" not in f.metadata:
        raise TypeError(f"{cls.__name__}.{f.name} has no help text: declare it with rynn.config.option(help=...)")
    kwargs: dict[str, Any] = {"help": f.metadata["help"]}
    default = field_default(f)
    if default is dataclasses.MISSING:
        kwargs["required"] = True
    else:
        kwargs["default"] = default
    tp = unwrap_optional(annotation)
    if tp is bool:  # a switch: --x when off by default, --x/--no-x when on or undecided (None)
        kwargs["action"] = "store_true" if default is False else argparse.BooleanOptionalAction
    elif tp in _NUMBERS:
        kwargs["type"] = tp
    return kwargs


def add_dataclass_options(parser: argparse.ArgumentParser, cls: type, names: Sequence[str],
                          flags: Mapping[str, Mapping[str, Any]] | None = None) -> None:
    """Add the option of each field of `cls` in `names`, in that order, with the field's default and help.

    `flags[name]` adds or replaces argparse keywords of one option (a parsing `type` for a tuple field, a
    `metavar`); a field whose annotation argparse cannot parse alone must name its `type` there.
    """
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    hints = typing.get_type_hints(cls)
    extra = dict(flags or {})
    unknown = sorted((set(names) | set(extra)) - set(fields))
    if unknown:
        raise TypeError(f"{cls.__name__} has no field(s) {unknown}")
    for name in names:
        kwargs = {**_argument(cls, fields[name], hints[name]), **extra.get(name, {})}
        parseable = unwrap_optional(hints[name]) in (*_NUMBERS, *_TEXT, bool)
        if not parseable and "type" not in kwargs:
            raise TypeError(f"{cls.__name__}.{name}: argparse cannot parse {hints[name]}; give flags={{{name!r}: "
                            f"{{'type': ...}}}}")
        parser.add_argument(flag(name), **kwargs)


def config_values(args: argparse.Namespace, cls: type) -> dict[str, Any]:
    """The parsed values of `cls`'s fields that `args` holds (its other options are the CLI's own), to build `cls`
    from: `cls(**config_values(args, cls), ...)`."""
    return {f.name: getattr(args, f.name) for f in dataclasses.fields(cls) if f.init and hasattr(args, f.name)}
