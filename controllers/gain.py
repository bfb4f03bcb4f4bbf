"""The ADCS gain L as a typed value, resolved once.

A gain is given as ``"opt"`` (the drive's ``L_opt``), ``"adaptive"`` (the
self-calibrating gain, starting at ``L_opt``; ``docs/adaptive.md``), ``"nominal"`` (a
sweep's: the base drive's ``L_opt``), a number >= 0 (0: no ADCS), the text of one (as a
command line gives it) or one number per world. :meth:`Gain.resolve` is the one place
that reads those forms; everything else (the ADCS path, the engine, the rack, the sweep
spec, the analytic random-vibration prediction) calls it or reads its result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError

__all__ = ["Gain", "GAIN_KINDS"]

#: How a gain was given: ``L_opt`` by name, a number, the adaptive gain's start, or a
#: sweep's base-drive ``L_opt``.
GAIN_KINDS = ("opt", "number", "adaptive", "nominal")

_ALLOWED = "'opt', a finite number >= 0, or a 1-D sequence of them (one per world)"
_ONE_ALLOWED = "'opt', 0 or a finite number >= 0"
_TEXT_ALLOWED = "'opt', 'adaptive', 0 or a finite number >= 0"


@dataclass(frozen=True, eq=False)
class Gain:
    """A resolved ADCS gain.

    Attributes
    ----------
    value : float or ndarray
        L, V per V of sensor output (an ``(N,)`` array: one per world).
    kind : str
        One of :data:`GAIN_KINDS`.
    given : object
        What was given (for records and messages).
    """

    value: float | np.ndarray
    kind: str
    given: object

    @property
    def adaptive(self) -> bool:
        """Whether the self-calibrating gain runs (``value`` is where it starts)."""
        return self.kind == "adaptive"

    @staticmethod
    def asks_adaptive(given) -> bool:
        """Whether a gain as given asks for the self-calibrating gain."""
        if isinstance(given, Gain):
            return given.adaptive
        return isinstance(given, str) and given == "adaptive"

    @classmethod
    def resolve(cls, cfg: DriveConfig, given, *, text: bool = False, adaptive: bool = False,
                nominal_cfg: DriveConfig | None = None, per_world: bool = True) -> Gain:
        """Read a gain in any of its forms (module docstring).

        Parameters
        ----------
        cfg : DriveConfig
            The drive (``"opt"`` is its ``l_opt``).
        given : Gain, "opt", "adaptive", "nominal", float, str or sequence
            A :class:`Gain` is returned as it is (resolved already).
        text : bool
            Accept a number's text (``"0.0004"``).
        adaptive : bool
            Accept ``"adaptive"``.
        nominal_cfg : DriveConfig, optional
            The base drive of a sweep; accepts ``"nominal"`` (its ``l_opt``).
        per_world : bool
            Accept a 1-D sequence (one gain per world); ``False`` for one drive.

        Returns
        -------
        Gain

        Raises
        ------
        ScenarioError
            Naming ``gain`` and what is allowed (the command line names its flag).
        """
        if isinstance(given, Gain):
            return given
        if isinstance(given, str):
            if given == "opt":
                return cls(cfg.l_opt, "opt", given)
            if adaptive and given == "adaptive":
                return cls(cfg.l_opt, "adaptive", given)
            if nominal_cfg is not None and given == "nominal":
                return cls(nominal_cfg.l_opt, "nominal", given)
            if not text:
                raise ScenarioError("gain", given, _ALLOWED)
            try:
                number = float(given)
            except ValueError:
                raise ScenarioError("gain", given, _TEXT_ALLOWED) from None
            return cls(_number(number), "number", given)
        if isinstance(given, bool):
            raise ScenarioError("gain", given, _ALLOWED)
        if isinstance(given, Real):
            return cls(_number(given), "number", given)
        if not per_world:  # one drive has one gain: a sequence is no form of it
            raise ScenarioError("gain", given, f"{_TEXT_ALLOWED if text else _ONE_ALLOWED} "
                                "(one drive: one gain, not a sequence)")
        try:
            arr = np.asarray(given, dtype=float)
        except (TypeError, ValueError):
            raise ScenarioError("gain", given, _ALLOWED) from None
        if arr.ndim != 1 or arr.size == 0:
            raise ScenarioError("gain", given, f"{_ALLOWED}; got an array of shape {arr.shape}")
        if not (np.all(np.isfinite(arr)) and np.all(arr >= 0)):
            raise ScenarioError("gain", given, _ALLOWED)
        return cls(arr, "number", given)


def _number(given) -> float:
    g = float(given)
    if not (math.isfinite(g) and g >= 0):
        raise ScenarioError("gain", given, _ALLOWED)
    return g
