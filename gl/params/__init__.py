"""Parameters a user sets, declared once: name, type, default, range, label, help text, the
command-line flag, and how the status bar shows it. Everything that shows or takes a
parameter (the command line of render, bench and gui, the window's Controls, the saved
settings, the records' fields) is derived from these declarations.

A ``ParameterSet`` is one owner's parameters (an AO technique's, in gl/techniques/<name>/params.py;
the ones every technique shares, in gl/settings.py). Its values are a frozen dataclass made
from the declarations (``ParameterSet.values``), checked when made: a value out of range is
a ValueError that names the flag and what is allowed.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, make_dataclass, replace
from typing import Any

# What a parameter does to the estimate, which decides what a reference keeps of it:
# "samples": how many samples a pixel takes (the converged reference replaces it with its
# own, large count; e and E step it); "pattern": how the samples are laid out (the converged
# reference has its own pattern); "model": what is estimated (a bias, a thickness, a
# falloff): the converged reference keeps it, and references of another value are stale.
ROLES = ("samples", "pattern", "model")
KINDS = (int, float, bool, str)


def _number(value: float) -> str:
    return f"{value:g}"


@dataclass(frozen=True)
class Parameter:
    """One parameter. ``low``/``high`` bound ints and floats (inclusive); ``choices`` are
    a str's allowed values. ``status`` formats it for the status bar ({value}, {label}; None
    hides it); ``tag`` for a file name ({value}; None leaves it out). ``shown_if`` names a
    (parameter, value) it only matters with (the seed of a random set)."""

    name: str
    kind: type
    default: Any
    label: str
    help: str
    low: float | None = None
    high: float | None = None
    above: bool = False  # ``low`` itself is not allowed (a radius above 0)
    choices: tuple[str, ...] = ()
    flag: str = ""
    role: str = "model"
    step: float | None = None  # the Controls' single step (floats)
    decimals: int = 3
    status: str | None = "{label} {value}"
    quiet_default: bool = False  # the status bar leaves it out at its default
    length: bool = False  # a length in scene units: it scales with the scene (the radius)
    shown_if: tuple[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise TypeError(f"parameter {self.name}: kind must be one of int, float, bool, str")
        if self.role not in ROLES:
            raise ValueError(f"parameter {self.name}: role must be one of {', '.join(ROLES)}")
        if not self.flag:
            object.__setattr__(self, "flag", "--" + self.name.replace("_", "-"))
        self.check(self.default)

    @property
    def dest(self) -> str:
        """The argparse destination of its flag."""
        return self.flag.lstrip("-").replace("-", "_")

    def allowed(self) -> str:
        """What it takes, in words: "an integer from 1 to 16", "one of a, b, c"."""
        if self.kind is bool:
            return "on or off"
        if self.kind is str:
            return "one of " + ", ".join(self.choices)
        what = "an integer" if self.kind is int else "a number"
        if self.above and self.high is None:
            return f"{what} above {_number(self.low)}"
        if self.above:
            return f"{what} above {_number(self.low)} and at most {_number(self.high)}"
        if self.low is not None and self.high is not None:
            return f"{what} from {_number(self.low)} to {_number(self.high)}"
        if self.low is not None:
            return f"{what} of at least {_number(self.low)}"
        if self.high is not None:
            return f"{what} of at most {_number(self.high)}"
        return f"{what}"

    def problem(self, value) -> str:
        """Why ``value`` is refused: "must be an integer from 1 to 16, got 17"."""
        return f"must be {self.allowed()}, got {value!r}"

    def _bad(self, value) -> ValueError:
        return ValueError(f"{self.flag} {self.problem(value)}")

    def check(self, value):
        """``value`` if it is allowed (an int given for a float becomes a float), else a
        ValueError naming the flag and what is allowed."""
        if self.kind is bool:
            if not isinstance(value, bool):
                raise self._bad(value)
            return value
        if self.kind is str:
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise self._bad(value)
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self._bad(value)
        if self.kind is int:
            if isinstance(value, float):
                if not value.is_integer():
                    raise self._bad(value)
                value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise self._bad(value)
        if (self.low is not None and (value < self.low or (self.above and value == self.low))) or \
                (self.high is not None and value > self.high):
            raise self._bad(value)
        return value

    def parse(self, text: str):
        """A value from command-line text (ValueError naming the flag on bad text)."""
        text = str(text).strip()
        if self.kind is bool:
            lowered = text.lower()
            if lowered in ("on", "true", "yes", "1"):
                return True
            if lowered in ("off", "false", "no", "0"):
                return False
            raise self._bad(text)
        if self.kind is str:
            try:
                return self.check(text)
            except ValueError:
                raise self._bad(text) from None
        try:
            return self.check(int(text) if self.kind is int else float(text))
        except ValueError:
            raise self._bad(text) from None  # as it was typed

    def argument_type(self) -> Callable[[str], Any]:
        """An argparse type: ``parse`` with argparse's error type."""

        def parse(text: str):
            try:
                return self.parse(text)
            except ValueError:  # argparse names the flag itself
                raise argparse.ArgumentTypeError(self.problem(text)) from None

        parse.__name__ = self.name  # argparse names the type in some messages
        return parse

    def text(self, value) -> str:
        """The value as the status bar and the help show it."""
        if self.kind is bool:
            return "on" if value else "off"
        if self.kind is float:
            return _number(value)
        return str(value)

    def status_text(self, values) -> str | None:
        """How the status bar shows it among ``values`` (None: not shown)."""
        value = getattr(values, self.name)
        if self.status is None or not self.applies(values) or \
                (self.quiet_default and value == self.default):
            return None
        return self.status.format(value=self.text(value), label=self.label)

    def applies(self, values) -> bool:
        """Whether it matters with the other ``values`` (``shown_if``)."""
        if self.shown_if is None:
            return True
        other, wanted = self.shown_if
        return getattr(values, other) == wanted


class ParameterSet:
    """The parameters of one owner (``key``: an AO technique's name). ``values(**kw)``
    makes its frozen values, defaults filled in, every value checked."""

    def __init__(self, key: str, parameters: tuple[Parameter, ...]):
        names = [p.name for p in parameters]
        if len(set(names)) != len(names):
            raise ValueError(f"{key}: parameter names repeat: {names}")
        self.key = key
        self.parameters = tuple(parameters)
        self.by_name = {p.name: p for p in parameters}

        def check(values) -> None:
            for p in self.parameters:
                object.__setattr__(values, p.name, p.check(getattr(values, p.name)))

        type_name = "".join(part.title() for part in key.split("_")) + "Values"
        self.values_type = make_dataclass(
            type_name, [(p.name, p.kind, field(default=p.default)) for p in parameters],
            frozen=True, namespace={"__post_init__": check,
                                    "__doc__": f"The values of {key}'s parameters."})
        self.defaults = self.values_type()

    def __repr__(self) -> str:
        return f"ParameterSet({self.key!r}, {[p.name for p in self.parameters]})"

    def __iter__(self):
        return iter(self.parameters)

    def __getitem__(self, name: str) -> Parameter:
        return self.by_name[name]

    def values(self, **changes):
        """Values with ``changes`` over the defaults; ValueError on an unknown name or a
        value out of range (naming the flag)."""
        return self.replace(self.defaults, **changes)

    def replace(self, values, **changes):
        unknown = sorted(set(changes) - set(self.by_name))
        if unknown:
            raise ValueError(f"{self.key} has no parameter {', '.join(unknown)} (its "
                             f"parameters: {', '.join(self.by_name) or 'none'})")
        return replace(values, **changes)

    def as_dict(self, values) -> dict[str, Any]:
        return {f.name: getattr(values, f.name) for f in fields(values)}

    def of_role(self, role: str) -> tuple[Parameter, ...]:
        return tuple(p for p in self.parameters if p.role == role)
