"""The HDA's mounts from shaker tests: a weighted complex least-squares fit of ``T``.

The model is the analytic one (:func:`adcs_mj.analytic.hda_transfer_matrix`): for a
trial set of the eight mount fields of ``[hda]`` (:data:`MOUNT_FIELDS`, in the base
file's ``frequency_convention``), the columns of ``T`` from the driven frame axes to the
measured HDA accelerations. The residual of one point is

.. math::

    r_k = \\sqrt{w_k}\\, \\frac{T_k(p) - H_k}{\\max(|H_k|, 10^{-3} \\max_k |H|)},

real and imaginary parts stacked over frequencies, outputs and tests: relative, so a
1 % measurement error weighs the same at resonance and far above it; ``w_k`` is 1 for a
given FRF and the inverse relative variance of an H1 estimate for time records
(:attr:`MeasuredFRF.weights`). :func:`scipy.optimize.least_squares` (trust region,
bounds that keep the mount matrices positive definite and the inertia above the CoM's
parallel-axis term) starts from the base file's values; if that does not converge
inside the bounds to a relative rms residual of :data:`GOOD_MISFIT`, it starts again
from the three best points of a grid of the two mount frequencies (0.4 to 2.5 times
the base's, the other fields at the base's), and the lowest converged cost wins.

Standard errors: ``sqrt(diag(s^2 (J^T J)^-1))``, ``J`` the residual's Jacobian at the
solution (central differences) and ``s^2 = |r|^2 / (N - p)`` the residual variance.

Mass and inertia are not fitted: every response is a ratio of accelerations, so M, B
and K scaled together give the same ``T`` (the mass never shows), and the inertia
enters only through the CoM terms ``m c / I``, of relative size ``m |c|^2 / I`` (0.14
for the thesis drive): they are weighed, and come from the base file.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from adcs_mj.analytic.hda import hda_transfer_matrix
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ConfigError, OptionError
from adcs_mj.identify.drive_file import format_value
from adcs_mj.identify.measurements import MODEL_OUTPUT, MeasuredFRF

__all__ = ["MOUNT_FIELDS", "METHOD", "MAX_NRMSE", "sees_y_sign", "MountFit", "fit_mounts",
           "model_response"]

#: The fitted fields of ``[hda]``, in the order of every parameter vector.
MOUNT_FIELDS = ("translation_freq_hz", "translation_damping_ratio", "rotation_freq_hz",
                "rotation_damping_ratio", "stiffness_coupling", "damping_coupling",
                "com_x_m", "com_y_m")
#: What the record's ``method`` says.
METHOD = ("weighted complex least squares of the analytic HDA transfer matrix T "
          "(scipy.optimize.least_squares, trust-region reflective), relative residuals; "
          "standard errors from the Jacobian and the residual variance")
#: Largest normalised rms misfit of any output a converged fit may leave.
MAX_NRMSE = 0.5
#: Relative rms residual at which a refinement is taken as the answer without trying
#: the next start (a fit to within the measurement's noise).
GOOD_MISFIT = 0.1
_INPUT_COL = {"x": 0, "y": 1, "theta": 2}
#: Grid of the two mount frequencies, relative to the base file's, for the start.
_GRID = np.geomspace(0.4, 2.5, 9)


@dataclass(frozen=True)
class MountFit:
    """The fitted mounts of one identification.

    Attributes
    ----------
    fitted : dict
        ``{field: value}`` for :data:`MOUNT_FIELDS` (Hz, dimensionless, m).
    std : dict
        ``{field: standard error}``, same units; ``inf`` when the data do not
        determine the field (a singular ``J^T J``: e.g. one output that does not see it).
    nrmse : dict
        ``{axis: {output: ||T - H|| / ||H||}}`` over the test's frequencies, each point
        weighted as in the fit (all alike for a given FRF; by coherence for H1).
    points_used : int
        Complex points (frequency, output, test) in the fit.
    cfg : DriveConfig
        The base configuration with the fitted values.
    cost : float
        ``|r|^2 / 2`` at the solution.
    nfev : int
        Model evaluations of the refinement.
    """

    fitted: dict
    std: dict
    nrmse: dict
    points_used: int
    cfg: DriveConfig
    cost: float
    nfev: int


def _with(cfg: DriveConfig, values) -> DriveConfig:
    """``cfg`` with the mount fields set (a trial point of the fit; DriveConfig validates
    it, and with the ``"modal"`` convention solves its mounts)."""
    return dataclasses.replace(cfg, hda=dataclasses.replace(
        cfg.hda, **{k: float(v) for k, v in zip(MOUNT_FIELDS, values, strict=True)}))


def model_response(cfg: DriveConfig, meas: MeasuredFRF, freqs_hz=None) -> np.ndarray:
    """The analytic ``T`` of ``cfg`` for ``meas``' axis and outputs, shape (n, outputs)."""
    f = meas.freqs_hz if freqs_hz is None else freqs_hz
    T = hda_transfer_matrix(cfg, f, outputs=[MODEL_OUTPUT[o] for o in meas.outputs])
    return T[:, :, _INPUT_COL[meas.axis]]


def _bounds(cfg: DriveConfig) -> tuple[np.ndarray, np.ndarray]:
    h = cfg.hda
    # |c| < sqrt(I/m): keeps I > m |c|^2 for any direction of the CoM offset
    r = 0.999 * np.sqrt(h.inertia_kg_m2 / h.mass_kg / 2.0)
    lo = np.array([1e-3, 1e-4, 1e-3, 1e-4, -0.999, -0.999, -r, -r])
    hi = np.array([1e6, 0.999, 1e6, 0.999, 0.999, 0.999, r, r])
    return lo, hi


def sees_y_sign(measurements: list[MeasuredFRF]) -> bool:
    """Whether some response passes through y once (and so fixes the sign of y).

    Mirroring the drive in y -- ``stiffness_coupling``, ``damping_coupling`` and
    ``com_x_m`` all changing sign -- flips exactly the responses between y and x or
    theta (frame x or theta to ``hda_y_dd``, frame y to ``hda_x_dd`` or
    ``hda_theta_dd``) and leaves the others unchanged.
    """
    for m in measurements:
        cross = ("hda_x_dd", "hda_theta_dd") if m.axis == "y" else ("hda_y_dd",)
        if any(o in m.outputs for o in cross):
            return True
    return False


def fit_mounts(measurements: list[MeasuredFRF], base: DriveConfig) -> MountFit:
    """Fit the mount fields of ``base`` to shaker-test frequency responses.

    Parameters
    ----------
    measurements : list of MeasuredFRF
        One per driven axis (at most one per axis), any outputs and frequencies.
    base : DriveConfig
        Mass, inertia, frequency convention and the start of the fit.

    Returns
    -------
    MountFit

    Raises
    ------
    OptionError
        Fewer complex points than fitted fields, two tests of one axis, or a fit that
        does not converge (the message says why).
    ConfigError
        A base drive with ``hda.flexible`` enabled (the fit is of the rigid HDA).
    """
    from scipy.optimize import least_squares

    if base.hda.flexible.enabled:
        raise ConfigError("hda.flexible.enabled", True,
                          "false in the base file: identify fits the rigid HDA's mounts")
    axes = [m.axis for m in measurements]
    if len(set(axes)) != len(axes):
        dup = next(a for a in axes if axes.count(a) > 1)
        raise OptionError("measurements", dup, "one test per frame axis")
    npts = sum(m.response.size for m in measurements)
    if npts < len(MOUNT_FIELDS):
        raise OptionError("measurements", f"{npts} complex points",
                          f"at least {len(MOUNT_FIELDS)} (one per fitted field)")
    what = ", ".join(m.source.split(" ", 1)[-1] for m in measurements)  # AXIS=FILE
    # the option the files came with, for the messages below
    option = next((m.source.split(" ", 1)[0] for m in measurements
                   if m.source.startswith("--")), "--shaker")
    for m in measurements:  # the fit is relative: a column that saw nothing has no scale
        dead = [o for j, o in enumerate(m.outputs) if not np.any(m.response[:, j])]
        if dead:
            raise OptionError(option, f"{m.source.split(' ', 1)[-1]}: {dead[0]}",
                              "a measured output (this column is zero at every frequency; "
                              "leave it out)")
    scales, sqrt_w = [], []
    for m in measurements:
        mag = np.abs(m.response)
        scales.append(np.maximum(mag, 1e-3 * mag.max(axis=0, keepdims=True)))
        sqrt_w.append(np.sqrt(m.weights))

    def residual(p):
        parts = []
        try:
            cfg = _with(base, p)  # validated: DriveConfig checks itself
            for m, sc, sw in zip(measurements, scales, sqrt_w, strict=True):
                e = sw * (model_response(cfg, m) - m.response) / sc
                parts += [e.real.ravel(), e.imag.ravel()]
        except (ConfigError, ValueError, np.linalg.LinAlgError):
            # a trial point no mounts realise ("modal" convention) or an overdamped one
            return np.full(2 * npts, 1e6)
        r = np.concatenate(parts)
        return r if np.all(np.isfinite(r)) else np.full(r.size, 1e6)

    h = base.hda
    p0 = np.array([getattr(h, k) for k in MOUNT_FIELDS], dtype=float)
    lo, hi = _bounds(base)
    p0 = np.clip(p0, lo + 1e-9, hi - 1e-9)
    scale = np.array([p0[0], 0.05, p0[2], 0.05, 0.01, 0.01, 1e-3, 1e-3])

    def refine(start):
        with np.errstate(all="ignore"):
            return least_squares(residual, start, bounds=(lo, hi), x_scale=scale,
                                 method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12,
                                 max_nfev=400)

    fit, why = None, ""
    for start in _starts(residual, p0):
        trial = refine(start)
        if trial.status <= 0:
            why = f"the least-squares fit did not converge ({trial.message})"
            continue
        at_bound = [MOUNT_FIELDS[i] for i in np.flatnonzero(trial.active_mask)]
        if at_bound:
            why = (f"the fit ran into the limit of {', '.join(at_bound)} (not a converged "
                   "mount model)")
            continue
        if fit is None or trial.cost < fit.cost:
            fit = trial
        # a relative rms misfit of 10 % or less: the noise, not another minimum
        if np.sqrt(2.0 * fit.cost / (2 * npts)) <= GOOD_MISFIT:
            break
    if fit is None:
        raise OptionError(option, what, f"data the mount model fits: {why}")
    p = np.array([float(format_value(v)) for v in fit.x])  # the digits FITTED.toml gets
    J = _central_jacobian(residual, p, scale * 1e-5)
    r = residual(p)
    dof = r.size - p.size
    s2 = float(r @ r) / dof if dof > 0 else np.inf
    std = _std(J, s2)
    try:
        cfg = _with(base, p)
    except ConfigError as exc:
        raise OptionError(option, what,
                          f"data the mount model fits: the fitted drive is invalid ({exc})"
                          ) from None
    nrmse: dict = {}
    for m in measurements:
        e2 = m.weights * np.abs(model_response(cfg, m) - m.response) ** 2
        h2 = m.weights * np.abs(m.response) ** 2
        nrmse[m.axis] = {o: float(np.sqrt(e2[:, j].sum() / h2[:, j].sum()))
                         for j, o in enumerate(m.outputs)}
    worst = max((v, a, o) for a, d in nrmse.items() for o, v in d.items())
    if worst[0] > MAX_NRMSE:
        raise OptionError(option, what,
                          f"data the mount model fits: the best fit misses frame {worst[1]} "
                          f"to {worst[2]} by nrmse {worst[0]:.3g} (> {MAX_NRMSE:g})")
    return MountFit(
        fitted={k: float(v) for k, v in zip(MOUNT_FIELDS, p, strict=True)},
        std={k: float(v) for k, v in zip(MOUNT_FIELDS, std, strict=True)},
        nrmse=nrmse, points_used=int(npts), cfg=cfg, cost=float(fit.cost),
        nfev=int(fit.nfev))


def _starts(residual, p0: np.ndarray):
    """Starts of the refinement, best first: the base file's values, then the three best
    points of a grid of the two mount frequencies around them (the others at the
    base's), the grid evaluated only if the base's start is not good enough.

    The base's start comes first because a grid can be blind: with no coupling and the
    CoM on the mount centre, the rotational mode does not show in any response, and
    every rotation frequency of the grid costs the same.
    """
    yield p0
    costs = []
    for gt in _GRID:
        for gr in _GRID:
            p = p0.copy()
            p[0], p[2] = p0[0] * gt, p0[2] * gr
            if gt == gr == 1.0:
                continue
            with np.errstate(all="ignore"):
                costs.append((float(np.sum(residual(p) ** 2)), abs(np.log(gt * gr)), tuple(p)))
    # ties (a blind direction) go to the grid point nearest the base's start
    for _, _, p in sorted(costs)[:3]:
        yield np.array(p)


def _central_jacobian(fun, p: np.ndarray, step: np.ndarray) -> np.ndarray:
    cols = []
    for i in range(p.size):
        d = np.zeros_like(p)
        d[i] = step[i]
        cols.append((fun(p + d) - fun(p - d)) / (2.0 * step[i]))
    return np.column_stack(cols)


def _std(J: np.ndarray, s2: float) -> np.ndarray:
    """``sqrt(diag(s2 (J^T J)^-1))``; ``inf`` for directions the data do not determine."""
    # column scaling first: the fields differ by six orders of magnitude
    norms = np.linalg.norm(J, axis=0)
    norms[norms == 0] = 1.0
    Js = J / norms
    u, sv, vt = np.linalg.svd(Js, full_matrices=False)
    ok = sv > 1e-10 * sv[0]
    cov_s = (vt[ok].T / sv[ok] ** 2) @ vt[ok]
    std = np.sqrt(np.clip(np.diag(cov_s) * s2, 0.0, None)) / norms
    # a field that leans on a dropped direction is not determined
    blind = np.any(np.abs(vt[~ok]) > 1e-3, axis=0) if np.any(~ok) else np.zeros(J.shape[1], bool)
    std[blind] = np.inf
    return std
