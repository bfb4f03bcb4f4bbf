"""Random vibration through the sampled loop: predicted PES sigma and its statistical error.

For a stationary frame acceleration with one-sided PSD ``S(f)`` (the sequence at the
servo samples, held between them; :mod:`adcs_mj.simulation.random_vibration`) the
sampled track error is stationary with one-sided PSD ``S_pes = |H(f)|^2 S(f)``, ``H``
the sampled loop's response from the held input
(:func:`~adcs_mj.analytic.discrete.sampled_track_error_response`), so

.. math::

    \\sigma_{PES}^2 = \\int_{f_1}^{f_n} |H(f)|^2 S(f)\\, df .

The integral runs over the profile's band (S is zero outside), per segment between
breakpoints (where S has kinks), by Simpson's rule on a uniform grid in ``ln f``. Its
error is estimated from the same evaluations: Simpson on every other point; the
reported :attr:`RandomPrediction.quadrature_rel_error` is that coarse grid's deviation,
an upper bound of the fine grid's (whose error is ~1/16 of it).

Statistical error of a measured sigma
-------------------------------------
For a zero-mean stationary Gaussian sequence with autocovariance ``R(m)`` the sample
variance over ``n`` samples, ``V = (1/n) sum x_k^2``, has
``var(V) = (2/n^2) sum_{|m|<n} (n - |m|) R(m)^2 -> (2/n) sum_m R(m)^2`` for a long
record. By Parseval, ``sum_m R(m)^2 = fs int_{-fs/2}^{fs/2} S_2(f)^2 df`` with the
two-sided PSD ``S_2 = S_1 / 2``, so with ``T_rec = n / fs``

.. math::

    \\mathrm{var}(V) = \\frac{2}{T_{rec}} \\int S_2^2\\, df
                    = \\frac{1}{T_{rec}} \\int_0^{f_s/2} S_1(f)^2\\, df ,

and, since ``sigma = sqrt(V)`` (``d sigma / sigma = dV / 2V``), the relative standard
error of a sigma estimate is

.. math::

    \\frac{\\mathrm{se}(\\hat\\sigma)}{\\sigma}
      = \\frac{1}{2\\sigma^2} \\sqrt{\\frac{\\int S_1^2\\, df}{T_{rec}}}
      = \\frac{1}{2\\sqrt{B_{eff} T_{rec}}}, \\qquad
    B_{eff} = \\frac{(\\int S_1 df)^2}{\\int S_1^2 df}

(a flat band of width B gives the classic ``1/(2 sqrt(B T))``). It is applied to the
PES's own spectrum ``S_pes`` (:meth:`RandomPrediction.relative_standard_error`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from adcs_mj.analytic.discrete import sampled_track_error_response
from adcs_mj.config import DriveConfig
from adcs_mj.controllers.adcs import resolve_gain
from adcs_mj.errors import ScenarioError

__all__ = [
    "AXIS_INPUTS",
    "DEFAULT_POINTS_PER_DECADE",
    "RandomPrediction",
    "pes_sigma_prediction",
    "sigma_relative_standard_error",
]

#: The loop input a frame axis drives.
AXIS_INPUTS = {"x": "xs_dd", "y": "ys_dd", "theta": "thetas_dd"}
#: Default density of the quadrature grid, points per decade of frequency: the mount
#: resonances (a few per cent damping) get >= 25 points across their half-power width; the
#: quadrature error is then ~1e-12 (tested).
DEFAULT_POINTS_PER_DECADE = 1000
_STANDARD_GRAVITY_M_S2 = 9.80665


def sigma_relative_standard_error(mean_square: float, psd_square_integral: float,
                                  record_s: float) -> float:
    """Relative standard error of a sigma estimate from a record (long-record limit).

    Parameters
    ----------
    mean_square : float
        ``sigma^2 = int S_1 df`` (units^2).
    psd_square_integral : float
        ``int S_1^2 df`` (units^4/Hz), ``S_1`` the one-sided PSD.
    record_s : float
        Record length ``T_rec``, s.

    Returns
    -------
    float
        ``se(sigma_hat) / sigma = sqrt(int S_1^2 df / T_rec) / (2 sigma^2)``.

    Examples
    --------
    A flat band of 1000 Hz over 1 s: ``1 / (2 sqrt(1000))``.

    >>> round(sigma_relative_standard_error(1.0, 1e-3, 1.0), 6)
    0.015811
    """
    if not (math.isfinite(record_s) and record_s > 0):
        raise ScenarioError("record_s", record_s, "a record length > 0 s")
    return 0.5 * math.sqrt(psd_square_integral / record_s) / mean_square


@dataclass(frozen=True)
class RandomPrediction:
    """The analytic PES statistics under a random frame acceleration.

    Attributes
    ----------
    sigma_tracks : float
        Predicted standard deviation of the track error, tracks.
    quadrature_rel_error : float
        Estimated relative error bound of ``sigma_tracks`` from the quadrature.
    freqs_hz : ndarray
        The quadrature grid, Hz.
    pes_psd_tracks2_per_hz : ndarray
        One-sided PES PSD ``|H|^2 S`` on the grid, tracks^2/Hz.
    psd_square_integral : float
        ``int S_pes^2 df``, tracks^4/Hz.
    axis : str
    gain : float
        L used.
    filter : str or float
    input_rms : float
        The profile's rms, g (x, y) or rad/s^2 (theta).
    """

    sigma_tracks: float
    quadrature_rel_error: float
    freqs_hz: np.ndarray
    pes_psd_tracks2_per_hz: np.ndarray
    psd_square_integral: float
    axis: str
    gain: float
    filter: object
    input_rms: float

    @property
    def effective_bandwidth_hz(self) -> float:
        """``B_eff = sigma^4 / int S_pes^2 df``, Hz."""
        return self.sigma_tracks ** 4 / self.psd_square_integral

    def relative_standard_error(self, record_s: float) -> float:
        """Relative standard error of a sigma measured over ``record_s`` seconds."""
        return sigma_relative_standard_error(self.sigma_tracks ** 2, self.psd_square_integral,
                                             record_s)


def _simpson(y: np.ndarray, h: float) -> float:
    """Composite Simpson on an odd number of equally spaced points."""
    return float(h / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum() + 2.0 * y[2:-1:2].sum()))


def pes_sigma_prediction(cfg: DriveConfig, gain, filter, profile, axis: str | None = None, *,
                         points_per_decade: int = DEFAULT_POINTS_PER_DECADE,
                         sample_rate_hz: float | None = None) -> RandomPrediction:
    """Predicted PES sigma, ``sqrt(int |H|^2 S df)``, of the sampled loop.

    Parameters
    ----------
    cfg : DriveConfig
    gain : float or "opt"
        ADCS gain L.
    filter : str or float
        ADCS sensor filter (``"none"``, ``"lp200"``, ``"lp400"`` or a corner, Hz).
    profile : RandomProfile
        The one-sided PSD (:class:`adcs_mj.simulation.random_vibration.RandomProfile`, or
        anything with ``freqs_hz``, ``level(f)``, ``axis``, ``rms`` and
        ``check_nyquist(fs)``), g^2/Hz (x, y) or (rad/s^2)^2/Hz (theta).
    axis : {"x", "y", "theta"}, optional
        Default the profile's (``"x"`` if it has none).
    points_per_decade : int
        Quadrature density (each segment gets a multiple of 4 intervals, at least 8).
    sample_rate_hz : float, optional
        Servo rate; default ``cfg.servo.sample_rate_hz``.

    Returns
    -------
    RandomPrediction
    """
    axis = profile.axis_for(axis) if hasattr(profile, "axis_for") else (
        axis or profile.axis or "x")
    if axis not in AXIS_INPUTS:
        raise ScenarioError("axis", axis, f"one of {list(AXIS_INPUTS)}")
    if isinstance(points_per_decade, bool) or not isinstance(points_per_decade, int) \
            or points_per_decade < 10:
        raise ScenarioError("points_per_decade", points_per_decade, "an integer >= 10")
    fs = cfg.servo.sample_rate_hz if sample_rate_hz is None else float(sample_rate_hz)
    profile.check_nyquist(fs)
    L = float(resolve_gain(cfg, gain))
    si2 = (_STANDARD_GRAVITY_M_S2 if axis in ("x", "y") else 1.0) ** 2
    # one grid per segment: S is smooth (a power law) inside, kinked at breakpoints
    grids, steps = [], []
    for f0, f1 in pairwise(profile.freqs_hz):
        u0, u1 = math.log(f0), math.log(f1)
        m = max(8, 4 * math.ceil(points_per_decade * (u1 - u0) / math.log(10) / 4))
        f = np.exp(np.linspace(u0, u1, m + 1))
        f[0], f[-1] = f0, f1  # exp(log f) may round past the breakpoint, where S = 0
        grids.append(f)
        steps.append((u1 - u0) / m)
    f_all = np.concatenate(grids)
    H = sampled_track_error_response(cfg, L, filter, f_all, AXIS_INPUTS[axis],
                                     sample_rate_hz=sample_rate_hz)
    spes_all = np.abs(H) ** 2 * profile.level(f_all) * si2
    var = var_coarse = sq = 0.0
    start = 0
    for f, h in zip(grids, steps, strict=True):
        s = spes_all[start:start + len(f)]
        start += len(f)
        # integrate in u = ln f: df = f du
        var += _simpson(s * f, h)
        var_coarse += _simpson((s * f)[::2], 2 * h)
        sq += _simpson(s ** 2 * f, h)
    sigma = math.sqrt(var)
    # relative error of sigma is half that of the variance
    qerr = 0.5 * abs(var - var_coarse) / var
    return RandomPrediction(sigma, qerr, f_all, spes_all, sq, axis, L, filter,
                            float(profile.rms))
