"""The scenario option schema: :class:`Option` (one option's type, default, unit,
range and help: the same object checks a factory's argument, makes the command-line
option and the sweep factor) and :class:`Metric` (what a scenario adds to the common
metrics).

They sit below the scenario data types (:mod:`adcs_mj.simulation.scenario_data`), the
scenarios that use them and the registry (:mod:`adcs_mj.simulation.registry`, which
re-exports them), so a scenario module declares its options without importing the
registry that loads it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from adcs_mj.errors import ScenarioError

__all__ = ["Option", "Metric", "with_default"]


def _is_number(value) -> bool:
    return (not isinstance(value, bool) and isinstance(value, (int, float))
            and math.isfinite(value))


@dataclass(frozen=True)
class Option:
    """One option of a scenario: the same object drives the factory's check, the
    command-line option and the sweep factor.

    Attributes
    ----------
    name : str
        The option's name as a sweep factor and argparse destination (``"freq"``).
    type : type or str
        ``float``, ``int``, ``str``, ``"point"`` (an ``(x, y)`` pair, ``--at X,Y`` on
        the command line and the factors ``at_x``, ``at_y`` in sweeps) or a callable
        that parses the command-line text (command line only).
    default : object
        Default value, in ``unit``; ``None``: the factory decides (``default_text``
        says how).
    param : str
        The factory's keyword and the name library errors carry (``"freq_hz"``).
    unit : str
        Unit of the value (``"Hz"``, ``"g"``, ``"ms"``); empty for words.
    help : str
        One line for ``--help``.
    choices : tuple of str
        Allowed words of a ``str`` option.
    low, high : float or None
        Allowed range of a number; ``low_open``/``high_open`` exclude the end.
    nonzero : bool
        Zero is not allowed.
    allowed : str
        The allowed range in words, for the error message (default generated).
    default_text : str
        What ``None`` means as a default (``"the seek plus 30 ms"``).
    flag : str
        Command-line flag; default ``--`` plus ``name`` with dashes.
    metavar : str or None
        Placeholder in ``--help``.
    cli, sweep : bool
        Whether the command line / sweeps offer the option.
    leading : bool
        Also accepted before the scenario name (``simulate --duration 0.1 seek``), as
        the command line always allowed for ``--duration`` and ``--settle-tracks``.
    """

    name: str
    type: Any
    default: Any
    param: str = ""
    unit: str = ""
    help: str = ""
    choices: tuple = ()
    low: float | None = None
    high: float | None = None
    low_open: bool = True
    high_open: bool = False
    nonzero: bool = False
    allowed: str = ""
    default_text: str = ""
    flag: str = ""
    metavar: str | None = None
    cli: bool = True
    sweep: bool = True
    leading: bool = False

    def __post_init__(self):
        if not self.param:
            object.__setattr__(self, "param", self.name)
        if not self.flag:
            object.__setattr__(self, "flag", "--" + self.name.replace("_", "-"))

    # -- checking ------------------------------------------------------------------
    def allowed_text(self) -> str:
        """What the option allows, in words."""
        if self.allowed:
            return self.allowed
        if self.choices:
            return f"one of {list(self.choices)}"
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        unit = f" {self.unit}" if self.unit else ""
        what = "a finite number" + (" " + " and ".join(parts) if parts else "")
        return what + (unit if parts else "") + (", not 0" if self.nonzero else "")

    def validate(self, value):
        """The value, checked against type and range and normalised (``float``, tuple).

        Raises
        ------
        ScenarioError
            Naming :attr:`param`, the value and :meth:`allowed_text`.
        """
        if self.type == "point":
            try:
                x, y = value
            except (TypeError, ValueError):
                raise ScenarioError(self.param, value, "a point (x, y) in metres") from None
            if not (_is_number(x) and _is_number(y)):
                raise ScenarioError(self.param, value, "a finite point (x, y) in metres")
            if self.high is not None and math.hypot(x, y) > self.high:  # a radius
                raise ScenarioError(self.param, value, self.allowed_text())
            return (float(x), float(y))
        if self.type is str:
            if self.choices and value not in self.choices:
                raise ScenarioError(self.param, value, self.allowed_text())
            return value
        if self.type not in (float, int):  # a command-line-only composite: its factory checks
            return value
        if not _is_number(value):
            raise ScenarioError(self.param, value, self.allowed_text() if self.allowed
                                and "finite" in self.allowed else "a finite number")
        v = float(value)
        if (self.low is not None and (v < self.low or (self.low_open and v == self.low))) \
                or (self.high is not None
                    and (v > self.high or (self.high_open and v == self.high))) \
                or (self.nonzero and v == 0):
            raise ScenarioError(self.param, value, self.allowed_text())
        return int(v) if self.type is int else v

    def described(self) -> str:
        """Help text with unit and default."""
        if self.default is None:
            dflt = self.default_text or "chosen by the scenario"
        elif self.type == "point":
            dflt = ",".join(f"{v:g}" for v in self.default)
        else:
            dflt = f"{self.default:g}" if isinstance(self.default, float) else str(self.default)
        unit = f", {self.unit}" if self.unit and self.unit not in self.help else ""
        return f"{self.help}{unit} (default {dflt})"


@dataclass(frozen=True)
class Metric:
    """Metrics one scenario adds to the common ones.

    Attributes
    ----------
    keys : tuple of str
        The keys ``fn`` may return (``fn`` returns ``{}`` when the run's data do not
        call for them, e.g. a steady amplitude during a seek).
    fn : callable
        ``fn(signals, scenario, window) -> dict``; ``window`` is the boolean mask of
        the samples the common metrics use (the steady part of periodic scenarios).
    """

    keys: tuple
    fn: Callable


def with_default(option: Option, default, **kw) -> Option:
    """A copy of ``option`` with another default (e.g. the impulse's 0.1 s run)."""
    return replace(option, default=default, **kw)

