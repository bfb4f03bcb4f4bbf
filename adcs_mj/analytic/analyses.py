"""Analyses of the continuous detent loop with ADCS: the numbers of the source's section 5.

Stability limit and root locus in the ADCS gain ``L``; the optimal gain and the
improvement factor per disturbance frequency; the improvement factor against a
relative gain error. All are built on :mod:`adcs_mj.analytic.loop`.

Error measure
-------------
Where a scalar track error over a band is needed (:func:`band_error`, the gain-error
study), it is the **peak** magnitude of the track error per unit frame acceleration,
``max |Xe / xs_dd|`` in tracks per (m/s^2), over the band (default 10-200 Hz at 1 Hz
steps): the worst sinusoidal vibration in the band. ``measure="rms"`` gives the RMS of
``|Xe / xs_dd|`` over the same grid instead.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar

from adcs_mj.analytic.loop import LOOP_INPUTS, _check_gain, _LoopBuilder
from adcs_mj.analytic.response import check_freqs, freqresp
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ConfigError, ScenarioError

__all__ = [
    "first_unstable_gain",
    "DEFAULT_BAND_HZ",
    "VANISHING_ERROR_RATIO",
    "l_opt",
    "closed_loop_poles",
    "is_stable",
    "stability_limit",
    "root_locus",
    "band_error",
    "improvement_vs_gain_error",
    "optimal_gain_vs_frequency",
    "improvement_at_lopt",
]

#: The source's disturbance band, 10-200 Hz at 1 Hz steps.
DEFAULT_BAND_HZ = np.arange(10.0, 201.0, 1.0)
#: An error below this fraction of the L = 0 error counts as cancelled (factor ``None``).
VANISHING_ERROR_RATIO = 1e-12


def l_opt(cfg: DriveConfig) -> float:
    """Optimal ADCS gain ``L_opt = I_act / (K_t K_amp Q)``, V per V of sensor output.

    Parameters
    ----------
    cfg : DriveConfig

    Returns
    -------
    float
        ``cfg.l_opt`` (3.7974e-4 for the thesis drive).
    """
    return cfg.l_opt


def _sorted_poles(p: np.ndarray) -> np.ndarray:
    # A fixed order (real part, then imaginary part) so that outputs are reproducible.
    p = np.asarray(p, dtype=complex)
    return p[np.lexsort((p.imag, p.real))]


def closed_loop_poles(cfg: DriveConfig, gain: float, filter="none") -> np.ndarray:
    """Poles of the detent loop with ADCS gain ``gain``, rad/s.

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L.
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`

    Returns
    -------
    ndarray of complex
        Sorted by real part, then imaginary part.

    Notes
    -----
    The six frame-kinematics states (integrators of the exogenous frame acceleration,
    uncontrollable from the coil current) are left out: the loop's matrix is block
    triangular with a zero block there, so they only add six poles at ``s = 0`` that
    belong to the disturbance. What remains: the three mount modes, the arm, the lead
    and the filter states.
    """
    return _sorted_poles(_LoopBuilder(cfg, filter).poles(_check_gain(gain)))


def is_stable(cfg: DriveConfig, gain: float, filter="none") -> bool:
    """Whether every loop pole (:func:`closed_loop_poles`) has a negative real part."""
    return bool(closed_loop_poles(cfg, gain, filter).real.max() < 0.0)


def stability_limit(cfg: DriveConfig, filter="none", *, rtol: float = 1e-9,
                    max_factor: float = 1e6) -> float:
    """The smallest ``L > 0`` above which the loop has a pole in the right half plane.

    Parameters
    ----------
    cfg : DriveConfig
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`
    rtol : float
        Relative width of the final bracket.
    max_factor : float
        Search up to ``max_factor * L_opt``.

    Returns
    -------
    float
        The root-locus crossing, V/V; ``math.inf`` if the loop stays stable up to
        ``max_factor * L_opt``.

    Raises
    ------
    ConfigError
        If the loop is already unstable at ``L = 0`` (the detent servo itself).

    Notes
    -----
    The poles are scanned on a geometric grid (ratio 1.05) from ``1e-3 L_opt`` up; the
    first unstable grid point and the stable one before it are then bisected.
    """
    b = _LoopBuilder(cfg, filter)

    def unstable(gain: float) -> bool:
        return bool(b.poles(gain).real.max() > 0.0)

    worst = b.poles(0.0).real.max()
    if worst >= 0.0:
        raise ConfigError("servo", "detent loop",
                          f"a detent loop stable without ADCS (L = 0): max Re(pole) = "
                          f"{worst:.6g} rad/s")
    return first_unstable_gain(unstable, cfg.l_opt * 1e-3, cfg.l_opt * max_factor,
                               ratio=1.05, rtol=rtol)


def first_unstable_gain(unstable, start: float, stop: float, *, ratio: float,
                        rtol: float) -> float:
    """The smallest gain at which ``unstable(gain)`` turns true, by scan and bisection.

    Parameters
    ----------
    unstable : callable
        ``unstable(gain) -> bool``; false at 0 and below ``start``.
    start, stop : float
        Geometric scan range, V/V.
    ratio : float
        Approximate ratio between successive scan gains.
    rtol : float
        Relative width of the final bracket.

    Returns
    -------
    float
        The crossing, V/V; ``math.inf`` if stable up to ``stop``.
    """
    lo, hi = 0.0, None
    n = int(np.log(stop / start) / np.log(ratio)) + 2
    for gain in np.geomspace(1.0, stop / start, n) * start:
        if unstable(gain):
            hi = float(gain)
            break
        lo = float(gain)
    if hi is None:
        return math.inf
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return 0.5 * (lo + hi)


def root_locus(cfg: DriveConfig, filter, gains) -> np.ndarray:
    """Loop poles for each gain.

    Parameters
    ----------
    cfg : DriveConfig
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`
    gains : array_like of float
        ADCS gains L.

    Returns
    -------
    ndarray of complex, shape (len(gains), n_poles)
        Row ``i``: the poles at ``gains[i]``, rad/s, sorted as in
        :func:`closed_loop_poles` (rows are not tracked along branches).
    """
    b = _LoopBuilder(cfg, filter)
    return np.array([_sorted_poles(b.poles(_check_gain(float(g)))) for g in np.atleast_1d(gains)])


def _xe_at(b: _LoopBuilder, gain: float, s: np.ndarray, j: int) -> np.ndarray:
    A, B, C, D = b.matrices(gain, outputs=("Xe",))
    return freqresp(A, B[:, j:j + 1], C, D[:, j:j + 1], s)[:, 0, 0]


def _input_index(input: str) -> int:
    if input not in LOOP_INPUTS:
        raise ScenarioError("input", input, f"one of {list(LOOP_INPUTS)}")
    return LOOP_INPUTS.index(input)


def _measure(mag: np.ndarray, measure: str) -> float:
    if measure == "peak":
        return float(mag.max())
    if measure == "rms":
        return float(np.sqrt(np.mean(mag**2)))
    raise ScenarioError("measure", measure, "'peak' or 'rms'")


def band_error(cfg: DriveConfig, gain: float, filter="none", freqs_hz=DEFAULT_BAND_HZ, *,
               input="xs_dd", measure="peak") -> float:
    """Scalar track error over a band: peak (or RMS) of ``|Xe / input|`` on ``freqs_hz``.

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L.
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`
    freqs_hz : array_like of float
        Frequency grid, Hz (default 10-200 Hz at 1 Hz).
    input : str
        Disturbance input, default frame x acceleration.
    measure : {"peak", "rms"}

    Returns
    -------
    float
        Tracks per unit input (per m/s^2 for the default input).
    """
    s = 2j * np.pi * check_freqs(freqs_hz)
    b = _LoopBuilder(cfg, filter)
    return _measure(np.abs(_xe_at(b, _check_gain(gain), s, _input_index(input))), measure)


def improvement_vs_gain_error(cfg: DriveConfig, errors, freqs_hz=DEFAULT_BAND_HZ, *,
                              input="xs_dd", measure="peak") -> np.ndarray:
    """Improvement factor of the unfiltered ADCS against a relative gain error.

    Parameters
    ----------
    cfg : DriveConfig
        ``cfg.sensor.gain_error`` (normally 0) multiplies on top.
    errors : array_like of float
        Relative gain errors ``e``: the loop runs at ``L = (1 + e) L_opt``.
    freqs_hz : array_like of float
        Band of the error measure (see the module docstring).
    input : str
        Disturbance input, default frame x acceleration.
    measure : {"peak", "rms"}

    Returns
    -------
    ndarray of float
        ``band_error(L = 0) / band_error(L = (1 + e) L_opt)``; ``inf`` where the error
        vanishes (below :data:`VANISHING_ERROR_RATIO` of the ``L = 0`` error, e.g.
        ``e = 0``).

    Notes
    -----
    With ``lambda = 1 + e`` the error dynamics are driven by ``(lambda - 1) theta_hda_dd``,
    so for small ``e`` the factor is about ``1 / |e|``; at ``e = 1`` (``L = 2 L_opt``) the
    ADCS is about as bad as none.
    """
    s = 2j * np.pi * check_freqs(freqs_hz)
    j = _input_index(input)
    b = _LoopBuilder(cfg, "none")
    ref = _measure(np.abs(_xe_at(b, 0.0, s, j)), measure)
    out = []
    for e in np.atleast_1d(np.asarray(errors, dtype=float)):
        err = _measure(np.abs(_xe_at(b, (1.0 + e) * cfg.l_opt, s, j)), measure)
        out.append(math.inf if err <= VANISHING_ERROR_RATIO * ref else ref / err)
    return np.array(out)


def optimal_gain_vs_frequency(cfg: DriveConfig, filter, freqs_hz, *, input="xs_dd",
                              grid_points: int = 201) -> np.ndarray:
    """The static gain ``L_star`` that minimises ``|Xe / input|`` at each frequency.

    Parameters
    ----------
    cfg : DriveConfig
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`
    freqs_hz : array_like of float
        Frequencies > 0, Hz.
    input : str
        Disturbance input, default frame x acceleration.
    grid_points : int
        Points of the coarse grid on ``[0, L_max]``.

    Returns
    -------
    ndarray of float, shape (n_freqs,)
        ``L_star`` per frequency, V/V. Unfiltered it is ``L_opt`` at every frequency.

    Notes
    -----
    The search is over ``[0, L_max]`` with ``L_max`` just below the stability limit
    (``100 L_opt`` if the loop never goes unstable): a coarse grid, then
    ``scipy.optimize.minimize_scalar`` (bounded) on ``|Xe|^2`` between the grid
    neighbours of the best point.
    """
    freqs = check_freqs(freqs_hz)
    s = 2j * np.pi * freqs
    j = _input_index(input)
    b = _LoopBuilder(cfg, filter)
    limit = stability_limit(cfg, b.filter)
    lmax = (1.0 - 1e-6) * limit if math.isfinite(limit) else 100.0 * cfg.l_opt
    grid = np.linspace(0.0, lmax, grid_points)
    coarse = np.array([np.abs(_xe_at(b, g, s, j)) for g in grid])  # (n_grid, n_freqs)
    out = np.empty(len(freqs))
    for k, sk in enumerate(s):
        i = int(np.argmin(coarse[:, k]))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        res = minimize_scalar(lambda g, sk=sk: float(np.abs(_xe_at(b, g, np.array([sk]), j)[0])
                                                     ** 2),
                              bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-10 * cfg.l_opt, "maxiter": 200})
        best = float(res.x)
        # Keep the grid point if the polish did not improve on it (flat or edge minimum).
        out[k] = best if res.fun <= coarse[i, k] ** 2 else float(grid[i])
    return out


def improvement_at_lopt(cfg: DriveConfig, filter, freqs_hz, *, input="xs_dd") -> list:
    """Improvement factor at ``L = L_opt`` per frequency: error at ``L = 0`` / error at ``L_opt``.

    Parameters
    ----------
    cfg : DriveConfig
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`
    freqs_hz : array_like of float
        Frequencies > 0, Hz.
    input : str
        Disturbance input, default frame x acceleration.

    Returns
    -------
    list of float or None
        ``None`` where the error at ``L_opt`` vanishes (below
        :data:`VANISHING_ERROR_RATIO` of the ``L = 0`` error), as it does unfiltered.
    """
    s = 2j * np.pi * check_freqs(freqs_hz)
    j = _input_index(input)
    b = _LoopBuilder(cfg, filter)
    e0 = np.abs(_xe_at(b, 0.0, s, j))
    e1 = np.abs(_xe_at(b, cfg.l_opt, s, j))
    return [None if a <= VANISHING_ERROR_RATIO * r else float(r / a) for r, a in zip(e0, e1,
                                                                                     strict=True)]
