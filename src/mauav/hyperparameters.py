"""Hyperparameters as frozen dataclasses: parsing ``--set SECTION.NAME=VALUE`` values into one, and
checking its fields against named rules, each break one :class:`ConfigError` line.

The one implementation behind the learning algorithms' configs (``mauav train``) and the
generalist's (``mauav train-generalist``).
"""

import dataclasses
import difflib
import math
import numbers
from collections.abc import Callable
from typing import Any

from mauav.config import ConfigError, coerce_field

Rule = tuple[Callable[[Any], bool], str]
"""A hyperparameter's check and the text naming what is allowed."""


def _number(ok: Callable[[float], bool]) -> Callable[[Any], bool]:
    def check(v: Any) -> bool:
        return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and ok(float(v))

    return check


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def integer(low: int, high: int | None = None) -> Rule:
    """An integer in [low, high]."""
    text = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"

    def ok(v: Any) -> bool:
        return _is_int(v) and v >= low and (high is None or v <= high)

    return ok, text


def number(low: float, high: float, low_open: bool = False, high_open: bool = False) -> Rule:
    """A finite number in [low, high] (open at either end with ``low_open`` / ``high_open``)."""
    left, right = "(" if low_open else "[", ")" if high_open else "]"
    check = _number(lambda v: (v > low if low_open else v >= low) and (v < high if high_open else v <= high))
    return check, f"a number in {left}{low:g}, {high:g}{right}"


def positive() -> Rule:
    """A finite number > 0."""
    return _number(lambda v: v > 0), "a number > 0"


def choice(*allowed: Any) -> Rule:
    """One of ``allowed`` (compared with its type: True is not 1)."""

    def ok(v: Any) -> bool:
        return any(type(v) is type(a) and v == a for a in allowed)

    return ok, "one of " + ", ".join(repr(a) for a in allowed)


def flag() -> Rule:
    """True or false."""
    return (lambda v: isinstance(v, bool)), "true or false"


def widths() -> Rule:
    """A non-empty sequence of layer widths in [1, 4096]."""

    def ok(v: Any) -> bool:
        return len(v) > 0 and all(_is_int(w) and 1 <= w <= 4096 for w in v)

    return ok, "a non-empty list of integers in [1, 4096]"


def check_hyperparameters(config: Any, section: str, rules: dict[str, Rule]) -> None:
    """Raise one :class:`ConfigError` line for the first field of ``config`` that breaks its rule."""
    for name, (ok, allowed) in rules.items():
        value = getattr(config, name)
        if value is None and name in getattr(config, "_OPTIONAL", ()):
            continue
        try:
            good = ok(value)
        except TypeError:
            good = False
        if not good:
            raise ConfigError(f"{section}.{name} = {value!r} is invalid: allowed is {allowed}")


def parse_hyperparameters(cls: type, section: str, values: dict[str, Any] | None) -> Any:
    """The ``cls`` instance of ``values`` (strings parsed to each field's type; the class validates
    itself). An unknown name is one line with the closest known name."""
    names = [f.name for f in dataclasses.fields(cls)]
    parsed = {}
    for key, value in (values or {}).items():
        if key not in names:
            close = difflib.get_close_matches(key, names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else f"; valid: {', '.join(names)}"
            raise ConfigError(f"unknown key {section + '.' + key!r}{hint}")
        parsed[key] = coerce_field(cls, key, value, f"{section}.{key}")
    return cls(**parsed)
