"""Typed configuration: build frozen dataclasses from YAML-like dicts, with errors that
name the field, the value and what is allowed (in the spirit of Drake's yaml_load_typed).

Supported field types: bool, int, float, str, Enum, Literal, nested dataclasses,
``tuple[float, ...]`` / ``tuple[float, float]``, ``list[Dataclass]`` and ``X | None``.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

from autograsp.errors import ConfigError

T = TypeVar("T")


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file; a missing or malformed file is a ``ConfigError``."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such file (expected a YAML file)")
    try:
        return yaml.safe_load(p.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{p}: not valid YAML: {str(err).splitlines()[0]}") from err


def _describe(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "a string"
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return "one of " + ", ".join(repr(m.value) for m in tp)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_describe(args[0])}s"
        return f"a list of {len(args)} values"
    if origin is list:
        return "a list"
    if dataclasses.is_dataclass(tp):
        return "a mapping with keys " + ", ".join(f.name for f in dataclasses.fields(tp))
    return str(tp)


def _convert(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        errors = []
        for a in args:
            try:
                return _convert(a, value, where)
            except ConfigError as err:
                errors.append(err)
        raise errors[0]
    if tp is Any:
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: got {value!r}; expected true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: got {value!r}; expected an integer")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: got {value!r}; expected a number")
        if not math.isfinite(value):
            raise ConfigError(f"{where}: got {value!r}; expected a finite number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: got {value!r}; expected a string")
        return value
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        if isinstance(value, tp):
            return value
        try:
            return tp(value)
        except ValueError:
            raise ConfigError(f"{where}: got {value!r}; expected {_describe(tp)}") from None
    if origin is typing.Literal:
        if value not in typing.get_args(tp):
            raise ConfigError(f"{where}: got {value!r}; expected {_describe(tp)}")
        return value
    if origin is tuple:
        targs = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: got {value!r}; expected {_describe(tp)}")
        if len(targs) == 2 and targs[1] is Ellipsis:
            return tuple(_convert(targs[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(value) != len(targs):
            raise ConfigError(f"{where}: got {value!r}; expected {_describe(tp)}")
        return tuple(_convert(a, v, f"{where}[{i}]") for i, (a, v) in enumerate(zip(targs, value)))
    if origin is list:
        (arg,) = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: got {value!r}; expected a list")
        return [_convert(arg, v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        return from_dict(tp, value, where)
    raise TypeError(f"unsupported config type {tp!r} at {where}")


def from_dict(cls: type[T], data: Any, where: str = "") -> T:
    """Build dataclass ``cls`` from a mapping, validating every field.

    Args:
        cls: a dataclass whose fields carry type hints.
        data: a mapping (for example parsed YAML).
        where: the dotted path of ``data`` in the enclosing document, for messages.

    Raises:
        ConfigError: an unknown key, a missing required key, a wrong type, or a value that
            the dataclass's own ``__post_init__`` rejects.
    """
    label = where or cls.__name__
    if not isinstance(data, dict):
        raise ConfigError(f"{label}: got {data!r}; expected {_describe(cls)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(
            f"{label}: unknown key {unknown[0]!r}; allowed keys are {', '.join(fields)}"
        )
    kwargs = {}
    for name, f in fields.items():
        sub = f"{where}.{name}" if where else name
        if name in data:
            kwargs[name] = _convert(hints[name], data[name], sub)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{label}: missing required key {name!r}")
    try:
        return cls(**kwargs)
    except ConfigError as err:
        if where and not str(err).startswith(where):
            raise type(err)(f"{where}.{err}") from None
        raise


def positive(where: str, value: float, unit: str) -> None:
    """A value that must be > 0: one line naming ``where`` and what was given otherwise."""
    if not value > 0:
        raise ConfigError(f"{where}: got {value!r}; expected a value > 0 {unit}")
