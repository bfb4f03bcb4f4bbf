"""The ADCS sensor filter as a typed value, resolved once.

A filter is given as a name of :data:`~adcs_mj.constants.FILTER_CORNERS_HZ`
(``"none"``, ``"lp200"``, ``"lp400"``), a corner frequency in Hz of the same two-pole
low-pass, one of those per world, or ``None`` (the drive's ``sensor.filter``).
:meth:`Filter.resolve` is the one place that reads those forms; the servo's ADCS path
(``controllers.adcs.resolve_filter_corners``), the analytic loop
(``analytic.loop.resolve_filter``, which also takes a continuous system of the user's),
the compensator design, the analyses and the configuration's choices call it or read
:data:`FILTER_NAMES`. It sits in the foundation layer so that the configuration and
the analytic model can use it; it reads a drive only through ``cfg.sensor.filter`` and
``cfg.servo.sample_rate_hz``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

import numpy as np

from adcs_mj.constants import FILTER_CORNERS_HZ, FILTER_NAMES
from adcs_mj.errors import ScenarioError

__all__ = ["Filter", "FILTER_KINDS", "FILTER_NAMES"]

#: How a filter was given: by name, as a corner in Hz, or one of those per world.
FILTER_KINDS = ("name", "corner", "per_world")

_CONTINUOUS_NAME = (f"one of {list(FILTER_CORNERS_HZ)}, a corner frequency in Hz, "
                    "or a continuous SISO control system")
_CONTINUOUS_CORNER = "a corner frequency in Hz, finite and > 0"


def _sampled_allowed(cfg) -> str:
    nyq = 0.5 * cfg.servo.sample_rate_hz
    return (f"one of {list(FILTER_CORNERS_HZ)}, a corner frequency in Hz with "
            f"0 < f < {nyq:g} (half the servo rate), or a sequence of these (one per world)")


@dataclass(frozen=True, eq=False)
class Filter:
    """A resolved ADCS sensor low-pass.

    Attributes
    ----------
    corners : float, None or list
        Corner frequency ``wc / 2 pi`` in Hz, ``None`` for no filter, or a list of those
        (one per world) when ``kind == "per_world"``.
    given : object
        What was given (``cfg.sensor.filter`` when nothing was), for records and messages.
    kind : str
        One of :data:`FILTER_KINDS`.
    default : bool
        Whether it is the drive's ``sensor.filter`` (nothing was given).
    """

    corners: float | None | list
    given: object
    kind: str
    default: bool = False

    @property
    def per_world(self) -> bool:
        """Whether there is one filter per world."""
        return self.kind == "per_world"

    @classmethod
    def resolve(cls, cfg, given=None, *, continuous: bool = False) -> Filter:
        """Read a filter in any of its forms (module docstring).

        Parameters
        ----------
        cfg : DriveConfig or None
            The drive: ``given=None`` takes its ``sensor.filter``; a sampled corner must
            lie below half its ``servo.sample_rate_hz``. May be ``None`` when
            ``continuous`` and ``given`` is not ``None``.
        given : Filter, str, float, sequence or None
            A :class:`Filter` is returned as it is (resolved already).
        continuous : bool
            For the continuous analytic loop: one filter (no sequence), any corner > 0
            (no sampling rate bounds it), and the analytic loop's message, which also
            allows a control system.

        Returns
        -------
        Filter

        Raises
        ------
        ScenarioError
            Naming ``filter``, the value and what is allowed: an unknown name, a corner
            <= 0, not finite or (sampled) at/above half the servo rate, or an empty or
            nested sequence.
        """
        if isinstance(given, Filter):
            return given
        default = given is None
        if default:
            given = cfg.sensor.filter
        if isinstance(given, str):
            if given not in FILTER_CORNERS_HZ:
                raise ScenarioError("filter", given,
                                    _CONTINUOUS_NAME if continuous else _sampled_allowed(cfg))
            return cls(FILTER_CORNERS_HZ[given], given, "name", default)
        if isinstance(given, Real) and not isinstance(given, bool):
            return cls(_corner(cfg, given, continuous), given, "corner", default)
        if not continuous and isinstance(given, (list, tuple, np.ndarray)):
            items = list(given)
            if not items or isinstance(given, np.ndarray) and given.ndim != 1:
                raise ScenarioError("filter", given, _sampled_allowed(cfg))
            corners = [cls.resolve(cfg, f).corners if isinstance(f, (str, Real))
                       and not isinstance(f, bool) else _refuse(cfg, f) for f in items]
            return cls(corners, given, "per_world", default)
        if continuous:
            raise ScenarioError("filter", given, _CONTINUOUS_NAME)
        raise ScenarioError("filter", given, _sampled_allowed(cfg))

    @classmethod
    def named(cls, name, *, error=ScenarioError, option: str = "filter") -> Filter:
        """A filter that must be given by name (the design tool, the analyses' tables).

        Parameters
        ----------
        name : str
            One of :data:`FILTER_NAMES`.
        error : type
            The error to raise (``OptionError`` for a tool's option).
        option : str
            The parameter the error names.

        Raises
        ------
        error
            If ``name`` is not one of :data:`FILTER_NAMES`.
        """
        if not isinstance(name, str) or name not in FILTER_CORNERS_HZ:
            raise error(option, name, f"one of {list(FILTER_CORNERS_HZ)}")
        return cls(FILTER_CORNERS_HZ[name], name, "name")


def _refuse(cfg, item):
    raise ScenarioError("filter", item, _sampled_allowed(cfg))


def _corner(cfg, given, continuous: bool) -> float:
    f = float(given)
    if continuous:
        if not (math.isfinite(f) and f > 0):
            raise ScenarioError("filter", given, _CONTINUOUS_CORNER)
        return f
    if math.isfinite(f) and 0 < f < 0.5 * cfg.servo.sample_rate_hz:
        return f
    raise ScenarioError("filter", given, _sampled_allowed(cfg))
