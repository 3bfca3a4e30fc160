"""The configuration schema: each setting's type, allowed values and one-line doc, declared once
beside its default, and the checks derived from it.

A setting is declared in `flocke.config.defaults` as

    eta: float = setting(0.001, ge=0.0, le=1.0, doc="R-STDP learning rate η")

``ge``/``gt``/``le``/``lt`` bound numbers (and every item of a tuple), ``choices`` lists the allowed
values (or names a function returning them), ``length`` fixes a tuple's length and ``multiple_of``
an integer's step. The type comes from the annotation (``int``, ``float``, ``bool``, ``str``,
``tuple[X, ...]``, ``X | None``); every float must be finite. The declaration lives in the field's
metadata, so it changes neither the dataclass's value nor `dataclasses.asdict`.

`coerce` checks one value against its field (used by `flocke.config.override` for every value it
sets), `check_tree` every value of a config dataclass (used by `flocke.config.check`), and
`settings` lists every setting (``flocke config list``, docs/configuration.md).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from collections.abc import Callable, Iterator
from typing import Any

SEED_MAX = 2**63 - 1  # seeds and step counts are stored as signed 64-bit integers (SQLite, FLOG)
SCHEMA = "flocke.schema"  # the metadata key of a field's `Spec`


class _Unstated:
    """The paper states no value for a setting."""

    def __repr__(self) -> str:
        return "UNSTATED"


UNSTATED = _Unstated()


class ConfigError(ValueError):
    """A configuration value, key or file is invalid (the message names it)."""


@dataclasses.dataclass(frozen=True)
class Spec:
    """What a setting may hold, beyond its annotated type.

    Attributes:
        doc: one line: unit first where there is one ("s, decay of …").
        ge, gt, le, lt: inclusive / exclusive bounds of a number (of each item of a tuple).
        choices: the allowed values, or a function returning them (looked up when checked).
        length: the exact length of a tuple.
        multiple_of: an integer must be a multiple of this.
        paper: the paper's value (``UNSTATED`` where the paper states none).
        departure: why flocke's default differs from ``paper`` and where that was measured.
    """

    doc: str
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    choices: tuple[Any, ...] | Callable[[], Any] | None = None
    length: int | None = None
    multiple_of: int | None = None
    paper: Any = UNSTATED
    departure: str = ""

    @property
    def has_paper(self) -> bool:
        """Whether the paper states a value for this setting."""
        return self.paper is not UNSTATED

    def allowed_values(self) -> tuple[Any, ...] | None:
        """The allowed values (``choices`` called if it is a function), or None if any value of the type."""
        if self.choices is None:
            return None
        return tuple(self.choices() if callable(self.choices) else self.choices)


def setting(
    default: Any,
    *,
    doc: str,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple[Any, ...] | Callable[[], Any] | None = None,
    length: int | None = None,
    multiple_of: int | None = None,
    paper: Any = UNSTATED,
    departure: str = "",
) -> Any:
    """A dataclass field with ``default`` and its `Spec` (see the module docstring).

    ``paper`` is the paper's value where it states one; where the default differs from it,
    ``departure`` says why and where that was measured (`flocke.config.departures`).
    """
    if paper is not UNSTATED and paper != default and not departure:
        raise TypeError(f"a default that differs from the paper's value {paper!r} needs its departure")
    spec = Spec(doc, ge, gt, le, lt, choices, length, multiple_of, paper, departure)
    return dataclasses.field(default=default, metadata={SCHEMA: spec})


def spec_of(f: dataclasses.Field) -> Spec | None:
    """The `Spec` of a dataclass field, or None if it was declared without one."""
    return f.metadata.get(SCHEMA)


@functools.cache
def field_types(cls: type) -> dict[str, Any]:
    """The resolved annotations of a config dataclass."""
    return typing.get_type_hints(cls)


@functools.cache
def field_specs(cls: type) -> dict[str, Spec | None]:
    """Each field's `Spec` (None for a section: a nested config dataclass)."""
    return {f.name: spec_of(f) for f in dataclasses.fields(cls)}


# --------------------------------------------------------------------------- describing a setting
def _num(x: float) -> str:
    if x == 2**63 - 1:
        return "2^63−1"
    if isinstance(x, int) or (float(x).is_integer() and abs(x) < 1e15):
        return str(int(x))
    return f"{x:.6g}"


def interval(spec: Spec) -> str:
    """The bounds as an interval, e.g. ``(0, 1]``, ``[0, ∞)``; '' if unbounded."""
    lo = (f"[{_num(spec.ge)}" if spec.ge is not None else None) or (
        f"({_num(spec.gt)}" if spec.gt is not None else None
    )
    hi = (f"{_num(spec.le)}]" if spec.le is not None else None) or (
        f"{_num(spec.lt)})" if spec.lt is not None else None
    )
    if lo is None and hi is None:
        return ""
    return f"{lo or '(-∞'}, {hi or '∞)'}"


def _optional(tp: Any) -> tuple[Any, bool]:
    """(the type without None, whether None is allowed)."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) != 1:
            raise TypeError(f"a setting has one type or one type | None, not {tp}")
        return args[0], len(args) < len(typing.get_args(tp))
    return tp, False


def type_name(tp: Any) -> str:
    """A short name of an annotation: ``float``, ``int | None``, ``list[str]``."""
    base, optional = _optional(tp)
    if typing.get_origin(base) is tuple:
        name = f"list[{type_name(typing.get_args(base)[0])}]"
    else:
        name = getattr(base, "__name__", str(base))
    return f"{name} | None" if optional else name


def _describe_scalar(tp: Any, spec: Spec | None) -> str:
    choices = spec.allowed_values() if spec else None
    if tp is bool:
        return "true or false"
    if choices is not None:
        return "one of " + " | ".join(str(c) for c in choices)
    rng = interval(spec) if spec else ""
    what = {int: "an integer", float: "a finite number", str: "a string"}.get(tp, str(tp))
    text = f"{what} in {rng}" if rng else what
    if spec is not None and spec.multiple_of:
        text += f", a multiple of {spec.multiple_of}"
    return text


def allowed(tp: Any, spec: Spec | None) -> str:
    """What a setting of annotation ``tp`` may hold, in words (used by every error and the docs)."""
    base, optional = _optional(tp)
    if typing.get_origin(base) is tuple:
        item = typing.get_args(base)[0]
        n = f"{spec.length} " if spec is not None and spec.length is not None else ""
        text = f"a list of {n}items, each {_describe_scalar(item, spec)}"
        if spec is not None and spec.length is None and spec.choices is not None:
            text = f"a non-empty list of items, each {_describe_scalar(item, spec)}"
    else:
        text = _describe_scalar(base, spec)
    return f"{text}, or null" if optional else text


def show(value: Any, limit: int = 60) -> str:
    """``value`` as it appears in an error (shortened to ``limit`` characters)."""
    try:
        text = repr(value)
    except Exception:  # an exotic object from the Python API must not crash the message
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 1] + "…"


# --------------------------------------------------------------------------- checking a value
def _bad(key: str, value: Any, tp: Any, spec: Spec | None) -> ConfigError:
    return ConfigError(f"{key}: {show(value)} is not {allowed(tp, spec)}")


def _scalar(value: Any, tp: Any, spec: Spec | None, key: str, full_tp: Any) -> Any:
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise _bad(key, value, full_tp, spec)
    if tp is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise _bad(key, value, full_tp, spec)
        out: Any = int(value)
    elif tp is float:
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise _bad(key, value, full_tp, spec)
        try:
            out = float(value)
        except OverflowError:
            raise _bad(key, value, full_tp, spec) from None
        if not math.isfinite(out):
            raise _bad(key, value, full_tp, spec)
    elif tp is str:
        if not isinstance(value, str):
            raise _bad(key, value, full_tp, spec)
        out = value
    else:
        raise ConfigError(f"{key}: unsupported type {tp}")
    if spec is None:
        return out
    choices = spec.allowed_values()
    if choices is not None and out not in choices:
        raise _bad(key, value, full_tp, spec)
    if tp in (int, float):
        if (
            (spec.ge is not None and not out >= spec.ge)
            or (spec.gt is not None and not out > spec.gt)
            or (spec.le is not None and not out <= spec.le)
            or (spec.lt is not None and not out < spec.lt)
            or (spec.multiple_of and out % spec.multiple_of)
        ):
            raise _bad(key, value, full_tp, spec)
    return out


def coerce(value: Any, tp: Any, spec: Spec | None, key: str) -> Any:
    """``value`` checked against annotation ``tp`` and ``spec`` (an int given for a float becomes a float,
    a list for a tuple a tuple); raises `ConfigError` naming ``key``, the value and what is allowed."""
    base, optional = _optional(tp)
    if value is None:
        if optional:
            return None
        raise _bad(key, value, tp, spec)
    if typing.get_origin(base) is tuple:
        item = typing.get_args(base)[0]
        if not isinstance(value, list | tuple):
            raise _bad(key, value, tp, spec)
        if spec is not None and spec.length is not None and len(value) != spec.length:
            raise _bad(key, value, tp, spec)
        if spec is not None and spec.choices is not None and not value:
            raise _bad(key, value, tp, spec)
        try:
            return tuple(_scalar(v, item, spec, key, tp) for v in value)
        except ConfigError:
            raise _bad(key, value, tp, spec) from None
    return _scalar(value, base, spec, key, tp)


def check_tree(cfg: Any, prefix: str = "") -> None:
    """Checks every value of config dataclass ``cfg`` (recursively) against its schema."""
    cls = type(cfg)
    types_, specs = field_types(cls), field_specs(cls)
    for name, spec in specs.items():
        value = getattr(cfg, name)
        key = f"{prefix}{name}"
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            check_tree(value, key + ".")
        else:
            coerce(value, types_[name], spec, key)


# --------------------------------------------------------------------------- listing the settings
@dataclasses.dataclass(frozen=True)
class Setting:
    """One leaf setting of a config dataclass, as listed by ``flocke config list``."""

    key: str  # dotted key
    type: Any  # annotation
    default: Any
    spec: Spec | None

    @property
    def allowed(self) -> str:
        """What the setting may hold, in words."""
        return allowed(self.type, self.spec)

    @property
    def doc(self) -> str:
        """Its one-line doc ('' if undeclared)."""
        return self.spec.doc if self.spec else ""


@dataclasses.dataclass(frozen=True)
class Section:
    """A config dataclass inside another: its dotted key and its class's one-line doc."""

    key: str
    cls: type

    @property
    def doc(self) -> str:
        """The first line of the class's docstring."""
        return (self.cls.__doc__ or "").strip().splitlines()[0] if self.cls.__doc__ else ""


def walk(cfg: Any, prefix: str = "") -> Iterator[Setting | Section]:
    """Every section and setting of config dataclass instance ``cfg``, in declaration order
    (a section's settings before its subsections')."""
    cls = type(cfg)
    types_, specs = field_types(cls), field_specs(cls)
    nested = []
    for name, spec in specs.items():
        value = getattr(cfg, name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            nested.append((name, value))
        else:
            yield Setting(f"{prefix}{name}", types_[name], value, spec)
    for name, value in nested:
        yield Section(f"{prefix}{name}", type(value))
        yield from walk(value, f"{prefix}{name}.")


def settings(cfg: Any, prefix: str = "") -> list[Setting]:
    """Every leaf setting of config dataclass instance ``cfg``."""
    return [s for s in walk(cfg, prefix) if isinstance(s, Setting)]
