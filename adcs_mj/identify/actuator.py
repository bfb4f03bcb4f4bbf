"""The actuator's modal table from its frequency response: vector fitting, then refinement.

The table is the one of ``[[actuator.modes]]`` (``models/ieej_2022.toml``): head position
per coil current

.. math::

    P(s) = \\frac{r_0}{s^2} + \\sum_i \\frac{r_i}{s^2 + 2 \\zeta_i \\omega_i s + \\omega_i^2},
    \\qquad \\omega_i = 2 \\pi f_i,

residues ``r`` in m s^-2 per A, the rigid-body term first (``freq_hz = 0``,
``damping_ratio = 0``).

Method, in three steps:

1. **Poles by vector fitting** (Gustavsen and Semlyen, IEEE Trans. Power Delivery 14,
   1999) of ``G(s) = s^2 P(s)`` (the accelerance: the double pole of the rigid body at
   ``s = 0`` becomes a constant, so every remaining pole is simple), in the scaled
   variable ``s / (2 pi f_max)``, each point weighted by ``1 / |G|`` (a relative fit, as
   the measurement's error is relative). Starting poles: pairs spread logarithmically
   evenly over the band with ``zeta = 0.01`` (even, not logarithmic: a log spread puts
   most of them below the first resonance, where they fit noise); up to 10 relocations.
2. **Model order** (``modes="auto"``): vector fitting at the :data:`DIAGRAM_ORDERS`
   orders up to ``max_modes`` pole pairs gives a stabilisation diagram; a pole of the
   highest order is a mode when each of the :data:`STABLE_ORDERS` orders below has a
   pole within :data:`STABLE_FREQ` in frequency and :data:`STABLE_ZETA` in damping
   ratio, its damping ratio is below :data:`MAX_ZETA`, and it lies in the measured
   band. With ``modes=N``, the ``N`` lightly damped in-band poles of order ``N``.
3. **Refinement**: the residues for those poles by linear least squares (real residues,
   the table's form), then every frequency, damping ratio and residue by nonlinear
   least squares (:func:`scipy.optimize.least_squares`) on the relative complex error.

Vector fitting is written here (a few dozen lines of linear algebra) rather than taken
from a library: the maintained modal-analysis package (``sdypy-EMA``/``pyEMA``) picks
its poles interactively or near natural frequencies the user supplies, with complex
modal constants and residual terms; this table needs the poles chosen automatically and
real residues in the rigid-body-plus-modes form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adcs_mj.errors import OptionError
from adcs_mj.identify.mounts import MAX_NRMSE

__all__ = ["DIAGRAM_ORDERS", "STABLE_ORDERS", "STABLE_FREQ", "STABLE_ZETA", "MAX_ZETA", "METHOD",
           "ActuatorFit", "modal_response", "vector_fit_poles", "stabilisation",
           "fit_actuator", "read_actuator_csv", "actuator_toml"]

#: Consecutive lower orders in which a mode must reappear to count as stable.
STABLE_ORDERS = 4
#: Orders of the stabilisation diagram: the highest ``max_modes`` and those below it.
DIAGRAM_ORDERS = 12
#: Relative frequency difference within which two poles are the same mode.
STABLE_FREQ = 0.005
#: Relative damping-ratio difference within which two poles are the same mode.
STABLE_ZETA = 0.10
#: Fewest frequencies an actuator fit accepts.
MIN_POINTS = 8
#: Damping ratio above which a pole is taken for a fitting artefact, not a mode.
MAX_ZETA = 0.3
METHOD = ("vector fitting of s^2 P(s) (relative weights, stabilisation diagram over the "
          "model order) for the poles, then real residues by linear least squares and "
          "every parameter by nonlinear least squares (scipy.optimize.least_squares)")


@dataclass(frozen=True)
class ActuatorFit:
    """A fitted modal table.

    Attributes
    ----------
    modes : list of dict
        ``{"freq_hz", "damping_ratio", "residue"}`` rows, rigid-body term first, then by
        frequency; residue in m s^-2 per A.
    std : list of dict
        Standard errors of the same fields (the rigid-body row's frequency and damping
        are fixed at 0: their std is 0).
    nrmse : float
        ``||P_fit - P|| / ||P||`` over the measured points.
    n_modes : int
        Resonances in the table (rows less the rigid-body term).
    stabilisation : list of dict, or None
        ``{"order", "freq_hz", "damping_ratio", "stable"}`` per order of the diagram
        (``modes="auto"``), else None.
    """

    modes: list
    std: list
    nrmse: float
    n_modes: int
    stabilisation: list | None


def modal_response(modes, freqs_hz) -> np.ndarray:
    """``P(j w)`` of a modal table (rows with ``freq_hz, damping_ratio, residue``), m/A."""
    s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
    out = np.zeros(s.shape, complex)
    for m in modes:
        w = 2 * np.pi * float(m["freq_hz"])
        out += float(m["residue"]) / (s * s + 2 * float(m["damping_ratio"]) * w * s + w * w)
    return out


def _basis(s: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Real-coefficient partial fractions of the poles (Im > 0 pairs, Im = 0 reals)."""
    cols = []
    for p in poles:
        if p.imag == 0:
            cols.append(1.0 / (s - p.real))
        else:
            a, b = 1.0 / (s - p), 1.0 / (s - np.conj(p))
            cols += [a + b, 1j * a - 1j * b]
    return np.column_stack(cols)


def _relocate(s, G, w, poles) -> np.ndarray:
    """One vector-fitting step: the zeros of the fitted sigma are the next poles."""
    from scipy.linalg import cho_factor, cho_solve

    phi = _basis(s, poles)
    n = phi.shape[1]
    # [phi, 1, -G phi] [c; d; c_sigma] = G, rows weighted, real and imaginary stacked
    A = np.hstack([phi, np.ones((s.size, 1)), -G[:, None] * phi]) * w[:, None]
    rhs = G * w
    Ar = np.vstack([A.real, A.imag])
    br = np.concatenate([rhs.real, rhs.imag])
    scale = np.linalg.norm(Ar, axis=0)
    scale[scale == 0] = 1.0
    As = Ar / scale
    # normal equations of the column-scaled system: the poles are refined by nonlinear
    # least squares afterwards, and they cost a tenth of an orthogonal solve
    x = cho_solve(cho_factor(As.T @ As), As.T @ br) / scale
    cs = x[n + 1:]
    # zeros of sigma = eig(A_p - b c_sigma^T), A_p the real pole matrix
    Ap = np.zeros((n, n))
    bvec = np.zeros(n)
    k = 0
    for p in poles:
        if p.imag == 0:
            Ap[k, k], bvec[k] = p.real, 1.0
            k += 1
        else:
            Ap[k:k + 2, k:k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
            bvec[k] = 2.0
            k += 2
    z = np.linalg.eigvals(Ap - np.outer(bvec, cs))
    z = np.where(z.real > 0, -np.conj(z), z)  # flip unstable poles into the left half-plane
    z = z[z.imag >= 0]
    return np.where(np.abs(z.imag) < 1e-12 * np.abs(z), z.real + 0j, z)


def vector_fit_poles(freqs_hz, P, n_pairs: int, *, iterations: int = 10) -> np.ndarray:
    """Poles of ``s^2 P(s)`` by vector fitting with ``n_pairs`` starting pole pairs.

    Returns
    -------
    ndarray of complex
        Poles in rad/s, one of each complex pair (Im > 0) and any real ones (Im = 0).
    """
    f = np.asarray(freqs_hz, dtype=float)
    w0 = 2 * np.pi * f[-1]
    s = 2j * np.pi * f / w0
    G = (s * w0) ** 2 * np.asarray(P)
    wts = 1.0 / np.abs(G)
    beta = 2 * np.pi * np.linspace(f[0], f[-1], n_pairs + 2)[1:-1] / w0
    poles = -0.01 * beta + 1j * beta
    for _ in range(iterations):
        new = _relocate(s, G, wts, poles)
        done = new.size == poles.size and np.allclose(np.sort_complex(new),
                                                      np.sort_complex(poles), rtol=1e-7)
        poles = new
        if done:
            break
    return poles * w0


def _modes_of(poles, f_lo, f_hi) -> list[tuple[float, float]]:
    out = []
    for p in poles:
        if p.imag <= 0:
            continue
        wn = abs(p)
        out.append((wn / (2 * np.pi), -p.real / wn))
    return sorted(fz for fz in out if f_lo <= fz[0] <= f_hi and 0 < fz[1] < MAX_ZETA)


def _same(a, b) -> bool:
    return (abs(a[0] - b[0]) <= STABLE_FREQ * a[0]
            and abs(a[1] - b[1]) <= STABLE_ZETA * a[1])


def stabilisation(freqs_hz, P, max_modes: int):
    """Vector fitting at the :data:`DIAGRAM_ORDERS` orders up to ``max_modes`` pole pairs;
    the stable modes of the highest order.

    A response without noise makes vector fitting singular above its own order: the
    orders then end at the highest one that resolves, whose modes match the response
    exactly and are all taken (the refinement and its nrmse check them).

    Returns
    -------
    stable : list of (freq_hz, damping_ratio)
    diagram : list of dict
        ``{"order", "freq_hz", "damping_ratio", "stable"}`` for every in-band pole.
    """
    f = np.asarray(freqs_hz, dtype=float)
    top = max_modes
    while True:
        orders = list(range(max(1, top - DIAGRAM_ORDERS + 1), top + 1))
        try:
            per_order = [_modes_of(vector_fit_poles(f, P, n), f[0], f[-1]) for n in orders]
            break
        except np.linalg.LinAlgError:
            # a response without noise is matched exactly at its own order, and vector
            # fitting above it is singular: the diagram ends at the highest order it
            # resolves, whose modes are exact (nothing left to stabilise against)
            if top == 1:
                raise
            top -= 1
    diagram = []
    for k, (n, modes) in enumerate(zip(orders, per_order, strict=True)):
        for fz in modes:
            below = per_order[max(0, k - STABLE_ORDERS):k]
            ok = len(below) == STABLE_ORDERS and all(any(_same(fz, g) for g in lo)
                                                     for lo in below)
            diagram.append({"order": n, "freq_hz": fz[0], "damping_ratio": fz[1],
                            "stable": bool(ok or (top < max_modes and n == top))})
    chosen = [d for d in diagram if d["order"] == top and d["stable"]]
    return [(d["freq_hz"], d["damping_ratio"]) for d in chosen], diagram


def _residues(freqs_hz, P, modes_fz):
    """Real residues ``[r0, r_1..]`` for fixed frequencies and damping ratios (linear LS)."""
    s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
    cols = [1.0 / (s * s)]
    for f, z in modes_fz:
        w = 2 * np.pi * f
        cols.append(1.0 / (s * s + 2 * z * w * s + w * w))
    A = np.column_stack(cols) / np.abs(P)[:, None]
    b = P / np.abs(P)
    Ar, br = np.vstack([A.real, A.imag]), np.concatenate([b.real, b.imag])
    scale = np.linalg.norm(Ar, axis=0)
    return np.linalg.lstsq(Ar / scale, br, rcond=None)[0] / scale


def fit_actuator(freqs_hz, P, modes="auto", *, max_modes: int = 30,
                 source: str = "--actuator-frf") -> ActuatorFit:
    """Fit the modal table to a measured actuator response.

    Parameters
    ----------
    freqs_hz : array_like
        Strictly increasing frequencies > 0, Hz.
    P : array_like of complex
        Head position per coil current, m/A.
    modes : "auto" or int
        Number of resonances, or ``"auto"`` for the stabilisation criterion.
    max_modes : int
        Highest order of the stabilisation diagram (pole pairs).

    Raises
    ------
    OptionError
        Too few points for the parameters, fewer modes than ``modes`` asks for, a
        refinement that does not converge, or a table that misses the response by an
        nrmse above :data:`adcs_mj.identify.mounts.MAX_NRMSE`.
    """
    from scipy.optimize import least_squares

    f = np.asarray(freqs_hz, dtype=float)
    P = np.asarray(P, dtype=complex)
    if f.size < MIN_POINTS:
        raise OptionError(source, f"{f.size} points", f"at least {MIN_POINTS} frequencies")
    if not np.all(np.abs(P) > 0):
        raise OptionError(source, "a zero response", "a non-zero head position at every "
                          "frequency (the fit is relative)")
    # more pole pairs than a quarter of the points fit noise, and past that the linear
    # problem of vector fitting has more unknowns than equations
    max_modes = max(1, min(int(max_modes), f.size // 4))
    n_ask = modes if modes == "auto" else int(modes)
    if n_ask != "auto" and 4 * n_ask > f.size:
        raise OptionError("modes", modes, f"at most {f.size // 4} for {f.size} frequencies "
                          "(four per mode)")
    diagram = None
    try:
        if modes == "auto":
            fz, diagram = stabilisation(f, P, max_modes)
        else:
            fz = _modes_of(vector_fit_poles(f, P, n_ask), f[0], f[-1])
    except np.linalg.LinAlgError:
        raise OptionError(source, "the measurement", "a response vector fitting can "
                          "resolve (its least-squares problem is singular: too few or "
                          "repeated points?)") from None
    if modes != "auto":
        if len(fz) < int(modes):
            raise OptionError("modes", modes, f"at most {len(fz)}: vector fitting with "
                              f"{modes} pole pairs finds only {len(fz)} lightly damped "
                              "modes in the measured band")
        fz = fz[:int(modes)]
    n = len(fz)
    if 2 * f.size < 3 * n + 1:
        raise OptionError(source, f"{f.size} points", f"at least {(3 * n + 2) // 2} "
                          f"frequencies for {n} modes (3 parameters each, and the rigid body)")
    r = _residues(f, P, fz)
    s = 2j * np.pi * f
    absP = np.abs(P)

    def model(x):
        out = x[0] / (s * s)
        for i in range(n):
            w = 2 * np.pi * x[1 + 3 * i]
            out = out + x[3 + 3 * i] / (s * s + 2 * x[2 + 3 * i] * w * s + w * w)
        return out

    def residual(x):
        e = (model(x) - P) / absP
        return np.concatenate([e.real, e.imag])

    x0 = np.concatenate([[r[0]], np.ravel([(fi, zi, ri) for (fi, zi), ri in zip(fz, r[1:],
                                                                               strict=True)])])
    scale = np.abs(x0)
    scale[scale == 0] = 1.0
    lo = np.concatenate([[-np.inf], np.ravel([(0.5 * fi, 1e-5, -np.inf) for fi, _ in fz])])
    hi = np.concatenate([[np.inf], np.ravel([(2.0 * fi, 0.999, np.inf) for fi, _ in fz])])
    fit = least_squares(residual, x0, x_scale=scale, bounds=(lo, hi), method="trf",
                        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200 * (3 * n + 1))
    if fit.status <= 0:
        raise OptionError(source, "the measurement", f"a response the modal model fits: the "
                          f"refinement did not converge ({fit.message})")
    x = fit.x
    res = residual(x)
    dof = res.size - x.size
    J = fit.jac
    s2 = float(res @ res) / dof if dof > 0 else np.inf
    try:
        cov = np.linalg.inv(J.T @ J) * s2
        std = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        std = np.full(x.size, np.inf)
    rows = [{"freq_hz": 0.0, "damping_ratio": 0.0, "residue": float(x[0])}]
    stds = [{"freq_hz": 0.0, "damping_ratio": 0.0, "residue": float(std[0])}]
    order = np.argsort(x[1::3])
    for i in order:
        rows.append({"freq_hz": float(x[1 + 3 * i]), "damping_ratio": float(x[2 + 3 * i]),
                     "residue": float(x[3 + 3 * i])})
        stds.append({"freq_hz": float(std[1 + 3 * i]), "damping_ratio": float(std[2 + 3 * i]),
                     "residue": float(std[3 + 3 * i])})
    nrmse = float(np.linalg.norm(model(x) - P) / np.linalg.norm(P))
    if not nrmse <= MAX_NRMSE:
        raise OptionError(source, "the measurement",
                          f"a response the modal model fits: the best table of {n} modes "
                          f"misses it by nrmse {nrmse:.3g} (> {MAX_NRMSE:g})")
    return ActuatorFit(modes=rows, std=stds, nrmse=nrmse, n_modes=n, stabilisation=diagram)


def read_actuator_csv(path, *, option: str = "--actuator-frf"):
    """``freq_hz, head_position_re, head_position_im`` (m per A), ``#`` comments.

    Returns
    -------
    freqs_hz : ndarray
    P : ndarray of complex

    Raises
    ------
    OptionError
        A missing or unknown column, frequencies not strictly increasing and > 0, a bad
        number.
    """
    from adcs_mj.identify.measurements import _check_freqs, read_table

    source = f"{option} {path}"
    header, data = read_table(path, source)
    need = ["freq_hz", "head_position_re", "head_position_im"]
    for h in need:
        if h not in header:
            raise OptionError(f"{source}: columns", ",".join(header), f"a column {h}")
    for h in header:
        if h not in need:
            raise OptionError(f"{source}: column", h, f"one of {need}")
    cols = {h: data[:, j] for j, h in enumerate(header)}
    _check_freqs(source, cols["freq_hz"])
    return cols["freq_hz"].copy(), cols["head_position_re"] + 1j * cols["head_position_im"]


def actuator_toml(fit: ActuatorFit, header: list[str]) -> str:
    """ACTUATOR.toml: ``[actuator]`` and its ``[[actuator.modes]]`` rows, std as comments."""
    from adcs_mj.identify.drive_file import format_value

    lines = [f"# {h}" for h in header]
    lines += ["# P(s) = sum_i residue_i / (s^2 + 2 zeta_i w_i s + w_i^2), w_i = 2 pi freq_hz_i,",
              "# residue in m s^-2 per A; the first row (freq_hz = 0) is the rigid-body term.",
              "", "[actuator]"]
    for row, sd in zip(fit.modes, fit.std, strict=True):
        lines += ["", "[[actuator.modes]]"]
        for k in ("freq_hz", "damping_ratio", "residue"):
            note = "" if row["freq_hz"] == 0 and k != "residue" else f"  # std {sd[k]:.3g}"
            lines.append(f"{k} = {format_value(row[k])}{note}")
    return "\n".join(lines) + "\n"
