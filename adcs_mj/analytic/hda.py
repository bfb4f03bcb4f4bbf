"""The HDA on its shock mounts: the planar 3-DOF matrices M, B, K about the mount centre.

Coordinates are inertial, origin at the mount centre at equilibrium:
``X = [x, y, theta]`` of the HDA (m, m, rad), ``Xs`` of the supporting frame.

.. math::

    M \\ddot X + B (\\dot X - \\dot X_s) + K (X - X_s) = F

On top of the three matrices: the 12-state model with frame inputs
(:func:`hda_state_space`, states ``[Xd, X, Xsd, Xs]``, inputs the frame accelerations
and the forces on the HDA), its transfer matrix ``T`` (the "HDA assembly"), its mount
modes, and row 3 of ``T`` as rational functions in lowest terms.
"""

from __future__ import annotations

from typing import NamedTuple

import control
import numpy as np

from adcs_mj.analytic.mounts import (  # re-exported: the mount physics' own home
    _DOF,
    FlexibleSplit,
    HDAMode,
    RigidPart,
    _core_map,
    _flexible_modes,
    _mode,
    flexible_matrices,
    flexible_split,
    mount_matrices,
    solve_flexible_joints,
)
from adcs_mj.analytic.response import check_freqs, freqresp
from adcs_mj.config import DriveConfig

__all__ = [
    "mount_matrices", "mass_matrix", "damping_matrix", "stiffness_matrix",
    "HDA_STATES", "HDA_INPUTS", "HDA_OUTPUTS", "FRAME_STATE_SLICE",
    "HDAMode", "RationalTF",
    "hda_matrices", "hda_state_space", "hda_transfer_matrix", "hda_modes", "hda_tf_row3",
    "FLEX_STATES", "FLEX_OUTPUTS", "RigidPart", "FlexibleSplit", "flexible_split",
    "flexible_matrices", "solve_flexible_joints", "hda_state_names", "hda_output_names",
]


def _configured(cfg: DriveConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    h = cfg.hda
    return mount_matrices(
        h, (h.translation_stiffness_n_per_m, h.rotation_stiffness_n_m_per_rad),
        (h.translation_damping_n_s_per_m, h.rotation_damping_n_m_s_per_rad))


def mass_matrix(cfg: DriveConfig) -> np.ndarray:
    """HDA mass matrix about the mount centre, actuator included (SI: kg, kg m, kg m^2).

    See :func:`mount_matrices` for the CoM coupling terms.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    return _configured(cfg)[0]


def damping_matrix(cfg: DriveConfig) -> np.ndarray:
    """Mount damping matrix B (N s/m, N m s/rad): x-y coupled by ``-c_b b``.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    return _configured(cfg)[1]


def stiffness_matrix(cfg: DriveConfig) -> np.ndarray:
    """Mount stiffness matrix K (N/m, N m/rad): x-y coupled by ``-c_k k``.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    return _configured(cfg)[2]


# ---------------------------------------------------------------------------
# The 12-state model with frame inputs, its transfer matrix, modes and row 3.
# ---------------------------------------------------------------------------

#: State names of the 12-state model: HDA velocities and positions, then the frame's.
HDA_STATES = ("xd", "yd", "thetad", "x", "y", "theta",
              "xsd", "ysd", "thetasd", "xs", "ys", "thetas")
#: Inputs: frame accelerations (m/s^2, m/s^2, rad/s^2), then forces on the HDA (N, N, N m).
HDA_INPUTS = ("xs_dd", "ys_dd", "thetas_dd", "Fx", "Fy", "tau")
#: Outputs: HDA accelerations, absolute positions, and positions relative to the frame.
HDA_OUTPUTS = ("x_dd", "y_dd", "theta_dd", "x", "y", "theta", "x_rel", "y_rel", "theta_rel")
#: Indices of the frame-kinematics states (pure integrators of the frame acceleration).
FRAME_STATE_SLICE = slice(6, 12)


class RationalTF(NamedTuple):
    """A SISO transfer function ``num(s) / den(s)``, descending powers of s (rad/s).

    ``den`` is monic. An identically zero transfer function is ``num = [0.], den = [1.]``.
    """

    num: np.ndarray
    den: np.ndarray

    def __call__(self, s):
        """Evaluate at complex frequency ``s`` (rad/s), array-like."""
        s = np.asarray(s)
        return np.polyval(self.num, s) / np.polyval(self.den, s)


def hda_matrices(cfg: DriveConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The matrices ``A, B, C, D`` of the 12-state HDA model (SI units).

    States, inputs and outputs are :data:`HDA_STATES`, :data:`HDA_INPUTS` and
    :data:`HDA_OUTPUTS`.

    Returns
    -------
    A : ndarray, shape (12, 12)
    B : ndarray, shape (12, 6)
    C : ndarray, shape (9, 12)
    D : ndarray, shape (9, 6)

    Notes
    -----
    .. math::

        \\ddot X = -M^{-1} B \\dot X - M^{-1} K X + M^{-1} B \\dot X_s
                   + M^{-1} K X_s + M^{-1} F,
        \\qquad \\ddot X_s = a_s

    Only the frame's acceleration ``a_s`` enters; its mass never appears.

    With ``hda.flexible`` enabled the model has 18 states: :func:`hda_state_names`
    (the 12 above, then the core's deflection rates and deflections
    :data:`FLEX_STATES`) and 12 outputs, :func:`hda_output_names` (the base's, then
    :data:`FLEX_OUTPUTS`); see :func:`flexible_matrices`.
    """
    if cfg.hda.flexible.enabled:
        A, B, C, D = _flexible_system(cfg)
        return A, B[:, :6], C, D[:, :6]
    M, Bm, K = mass_matrix(cfg), damping_matrix(cfg), stiffness_matrix(cfg)
    Minv = np.linalg.inv(M)
    MB, MK = Minv @ Bm, Minv @ K
    Z, Id = np.zeros((3, 3)), np.eye(3)
    acc_row = np.hstack([-MB, -MK, MB, MK])          # Xdd as a function of the states
    A = np.vstack([
        acc_row,
        np.hstack([Id, Z, Z, Z]),                   # d/dt X = Xd
        np.hstack([Z, Z, Z, Z]),                    # d/dt Xsd = a_s (input)
        np.hstack([Z, Z, Id, Z]),                   # d/dt Xs = Xsd
    ])
    B = np.vstack([
        np.hstack([Z, Minv]),
        np.hstack([Z, Z]),
        np.hstack([Id, Z]),
        np.hstack([Z, Z]),
    ])
    C = np.vstack([
        acc_row,
        np.hstack([Z, Id, Z, Z]),
        np.hstack([Z, Id, Z, -Id]),
    ])
    D = np.vstack([np.hstack([Z, Minv]), np.zeros((6, 6))])
    return A, B, C, D


def hda_state_space(cfg: DriveConfig) -> control.StateSpace:
    """The 12-state HDA model with frame inputs as a named ``control.StateSpace``.

    Parameters
    ----------
    cfg : DriveConfig

    Returns
    -------
    control.StateSpace
        States :data:`HDA_STATES` (m/s, rad/s, m, rad), inputs :data:`HDA_INPUTS`
        (``tau`` is a torque *on the HDA*, N m; the VCM's reaction is ``-tau_motor``),
        outputs :data:`HDA_OUTPUTS` (m/s^2, rad/s^2, m, rad).

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> sys = hda_state_space(DriveConfig())
    >>> sys.nstates, sys.ninputs, sys.noutputs
    (12, 6, 9)
    """
    A, B, C, D = hda_matrices(cfg)
    return control.ss(A, B, C, D, states=list(hda_state_names(cfg)), inputs=list(HDA_INPUTS),
                      outputs=list(hda_output_names(cfg)), name="hda")


def hda_transfer_matrix(cfg: DriveConfig, freqs_hz, *,
                        outputs=("x_dd", "y_dd", "theta_dd")) -> np.ndarray:
    """The HDA assembly ``T``: complex frequency response from every input to ``outputs``.

    Parameters
    ----------
    cfg : DriveConfig
    freqs_hz : array_like of float
        Frequencies, Hz, all > 0 (the frame states are integrators: ``s = 0`` is a
        pole of the realisation, though not of ``T``).
    outputs : sequence of str
        Output names from :data:`HDA_OUTPUTS`; default the three accelerations.

    Returns
    -------
    ndarray of complex, shape (n_freqs, len(outputs), 6)
        ``T[k, i, j]``: input ``j`` (order :data:`HDA_INPUTS`) to output ``i`` at
        ``freqs_hz[k]``; (m/s^2)/(m/s^2) etc. for frame inputs, 1/kg or 1/(kg m^2)
        for forces.

    Raises
    ------
    ValueError
        If a frequency is not finite and > 0, or an output name is unknown.
    """
    freqs = check_freqs(freqs_hz)
    rows = []
    names = hda_output_names(cfg)
    for name in outputs:
        if name not in names:
            raise ValueError(
                f"outputs: {name!r} is not an HDA output; expected one of {names}")
        rows.append(names.index(name))
    A, B, C, D = hda_matrices(cfg)
    return freqresp(A, B, C[rows], D[rows], 2j * np.pi * freqs)


def hda_modes(cfg: DriveConfig) -> list[HDAMode]:
    """The damped modes of the HDA, by increasing natural frequency.

    Three mount modes; with ``hda.flexible`` enabled, six: the three mount modes and
    the three flexible modes (:attr:`HDAMode.group`).

    Parameters
    ----------
    cfg : DriveConfig

    Returns
    -------
    list of HDAMode

    Notes
    -----
    Eigenvalues of the 6-state mount dynamics ``[Xd, X]`` (the frame states only add
    six poles at ``s = 0``). With no coupling and no CoM offset each mode is a single
    DOF: ``w_n = sqrt(k/m)``, ``zeta = b / (2 sqrt(k m))``.
    """
    if cfg.hda.flexible.enabled:
        return _flexible_modes(cfg.hda, cfg.hda.flexible_joints)
    A, _, _, _ = hda_matrices(cfg)
    lam, vec = np.linalg.eig(A[:6, :6])
    m_diag = np.diag(mass_matrix(cfg))
    modes = []
    for i in np.flatnonzero(lam.imag > 0):
        shape = vec[3:6, i]
        energy = m_diag * np.abs(shape) ** 2
        share = energy / energy.sum()
        modes.append(_mode(lam[i], share, _DOF))
    if len(modes) != 3:
        raise ValueError(f"hda: expected 3 underdamped mount modes, found {len(modes)} "
                         "(a damping ratio near 1 with strong coupling?)")
    return sorted(modes, key=lambda md: md.natural_freq_hz)


def hda_tf_row3(cfg: DriveConfig) -> dict[str, RationalTF]:
    """Row 3 of ``T`` (inputs to HDA angular acceleration) as rational functions in lowest terms.

    Parameters
    ----------
    cfg : DriveConfig

    Returns
    -------
    dict
        ``{"T31": RationalTF, ..., "T36": RationalTF}``, descending powers of s (rad/s),
        monic denominators. ``T31..T33`` are (rad/s^2) per frame acceleration,
        ``T34, T35`` rad/s^2 per N, ``T36`` rad/s^2 per N m of torque on the HDA.

    With ``hda.flexible`` enabled the row is the base's ``theta_dd`` (the output
    ``theta_dd`` of :func:`hda_transfer_matrix`), from the 6x6 polynomial matrix of
    :func:`flexible_matrices`.

    Notes
    -----
    Built from the polynomial matrix :math:`P(s) = M s^2 + B s + K`, not from the
    12-state realisation, so the frame's ``s^2`` never enters:

    .. math::

        T_{\\rm frame} = P^{-1} (B s + K), \\qquad T_{\\rm force} = s^2 P^{-1},
        \\qquad P^{-1} = \\operatorname{adj} P / \\det P.

    Common powers of s are cancelled exactly; other common roots (which appear
    when a coordinate decouples, e.g. no CoM offset) are cancelled when the
    numerator vanishes at a denominator root to 1e-9 of its scale (in the scaled
    variable ``s / w0``, ``w0`` the geometric mean of the root magnitudes).
    """
    if cfg.hda.flexible.enabled:
        return _flexible_tf_row3(cfg)
    M, Bm, K = mass_matrix(cfg), damping_matrix(cfg), stiffness_matrix(cfg)
    P = [[np.array([M[i, j], Bm[i, j], K[i, j]]) for j in range(3)] for i in range(3)]
    # Row 3 of adj(P): adj[2, j] = cofactor of element (j, 2).
    adj3 = [_cofactor(P, j, 2) for j in range(3)]
    det = _trim(_polysum(np.polymul(P[2][j], _cofactor(P, 2, j)) for j in range(3)))
    out = {}
    for j in range(3):  # frame inputs: sum_k adj[2, k] (B s + K)[k, j]
        num = _polysum(np.polymul(adj3[k], [Bm[k, j], K[k, j]]) for k in range(3))
        out[f"T3{j + 1}"] = _lowest_terms(num, det)
    for j in range(3):  # forces: s^2 adj[2, j]
        out[f"T3{j + 4}"] = _lowest_terms(np.polymul([1.0, 0.0, 0.0], adj3[j]), det)
    return out


def _poly_det(P) -> np.ndarray:
    """Determinant of a square matrix of polynomials (Laplace along the first row)."""
    n = len(P)
    if n == 1:
        return np.asarray(P[0][0], dtype=float)
    out = np.zeros(1)
    for j in range(n):
        if not np.any(P[0][j]):
            continue  # the flexible P is sparse: skip the zero entries' minors
        minor = [[P[r][c] for c in range(n) if c != j] for r in range(1, n)]
        out = np.polyadd(out, (-1) ** j * np.polymul(P[0][j], _poly_det(minor)))
    return out


def _flexible_tf_row3(cfg: DriveConfig) -> dict[str, RationalTF]:
    """:func:`hda_tf_row3` of the flexible HDA: the base's theta_dd from its 6x6 P(s).

    The mounts act on the base alone (:func:`flexible_matrices`), so the frame enters
    through ``[B_mount s + K_mount; 0]`` and the forces through ``[I; 0]``.
    """
    h = cfg.hda
    M, Bq, Kq = flexible_matrices(h, h.flexible_joints)
    _, Bm, Km = mount_matrices(
        h, (h.translation_stiffness_n_per_m, h.rotation_stiffness_n_m_per_rad),
        (h.translation_damping_n_s_per_m, h.rotation_damping_n_m_s_per_rad))
    n = M.shape[0]
    P = [[np.array([M[i, j], Bq[i, j], Kq[i, j]]) for j in range(n)] for i in range(n)]

    def cofactor(i, j):
        minor = [[P[r][c] for c in range(n) if c != j] for r in range(n) if r != i]
        return (-1) ** (i + j) * _poly_det(minor)

    adj3 = [cofactor(k, 2) for k in range(n)]  # row 3 of adj(P)
    det = _trim(_polysum(np.polymul(P[2][k], adj3[k]) for k in range(n)))
    out = {}
    for j in range(3):  # frame inputs reach the base's three DOFs only
        num = _polysum(np.polymul(adj3[k], [Bm[k, j], Km[k, j]]) for k in range(3))
        out[f"T3{j + 1}"] = _lowest_terms(num, det)
    for j in range(3):
        out[f"T3{j + 4}"] = _lowest_terms(np.polymul([1.0, 0.0, 0.0], adj3[j]), det)
    return out


def _polysum(polys) -> np.ndarray:
    out = np.zeros(1)
    for p in polys:
        out = np.polyadd(out, p)
    return out


def _trim(p: np.ndarray) -> np.ndarray:
    """Drop exactly-zero leading coefficients (keep one coefficient)."""
    p = np.asarray(p, dtype=float)
    nz = np.flatnonzero(p != 0.0)
    return p[nz[0]:] if nz.size else np.zeros(1)


def _cofactor(P, i: int, j: int) -> np.ndarray:
    """Cofactor of element (i, j) of a 3x3 matrix of polynomials."""
    r = [k for k in range(3) if k != i]
    c = [k for k in range(3) if k != j]
    minor = np.polysub(np.polymul(P[r[0]][c[0]], P[r[1]][c[1]]),
                       np.polymul(P[r[0]][c[1]], P[r[1]][c[0]]))
    return (-1) ** (i + j) * minor


def _lowest_terms(num, den, tol: float = 1e-9) -> RationalTF:
    """Cancel common factors of ``num/den``; return with a monic denominator."""
    num, den = _trim(num), _trim(den)
    if not np.any(num):
        return RationalTF(np.zeros(1), np.ones(1))
    # Exact powers of s: set them aside and cancel the common ones exactly, so that
    # the numerical deflation below never smears roundoff into exact zeros.
    kn, kd = _zero_tail(num), _zero_tail(den)
    common = min(kn, kd)
    kn, kd = kn - common, kd - common
    num, den = num[:len(num) - (kn + common)], den[:len(den) - (kd + common)]
    # Work in sigma = s / w0 so that the coefficients are of one scale.
    # w0: geometric mean magnitude of the (non-zero) roots of den.
    w0 = abs(den[-1] / den[0]) ** (1.0 / (len(den) - 1)) if len(den) > 1 else 1.0
    num_s = num * w0 ** np.arange(len(num) - 1, -1, -1)
    den_s = den * w0 ** np.arange(len(den) - 1, -1, -1)
    changed = True
    while changed and len(den_s) > 1 and len(num_s) > 1:
        changed = False
        for r in np.roots(den_s):
            if r.imag < 0:
                continue
            scale = np.polyval(np.abs(num_s), abs(r))
            if abs(np.polyval(num_s, r)) > tol * scale:
                continue
            if abs(r.imag) > tol * max(abs(r), 1.0):
                factor = np.array([1.0, -2.0 * r.real, abs(r) ** 2])
            else:
                factor = np.array([1.0, -r.real])
            if len(num_s) < len(factor):
                continue
            num_s = np.polydiv(num_s, factor)[0]
            den_s = np.polydiv(den_s, factor)[0]
            changed = True
            break
    num = np.concatenate([num_s / w0 ** np.arange(len(num_s) - 1, -1, -1), np.zeros(kn)])
    den = np.concatenate([den_s / w0 ** np.arange(len(den_s) - 1, -1, -1), np.zeros(kd)])
    return RationalTF(num / den[0], den / den[0])


def _zero_tail(p: np.ndarray) -> int:
    """Number of exactly-zero trailing coefficients (the power of s that divides p)."""
    nz = np.flatnonzero(p)
    return len(p) - 1 - int(nz[-1])


# ---------------------------------------------------------------------------
# Flexible HDA: base on the mounts, core on stiff springs (``[hda.flexible]``).
# ---------------------------------------------------------------------------

#: States the flexible model appends to :data:`HDA_STATES`: deflection rates, deflections.
FLEX_STATES = ("flex_xd", "flex_yd", "flex_thetad", "flex_x", "flex_y", "flex_theta")
#: Outputs the flexible model appends to :data:`HDA_OUTPUTS`: the core's absolute
#: accelerations at its CoM (m/s^2, m/s^2, rad/s^2).
FLEX_OUTPUTS = ("core_x_dd", "core_y_dd", "core_theta_dd")


def hda_state_names(cfg: DriveConfig) -> tuple[str, ...]:
    """State names of :func:`hda_matrices`: :data:`HDA_STATES` (+ :data:`FLEX_STATES`)."""
    return HDA_STATES + (FLEX_STATES if cfg.hda.flexible.enabled else ())


def hda_output_names(cfg: DriveConfig) -> tuple[str, ...]:
    """Output names of :func:`hda_matrices`: :data:`HDA_OUTPUTS` (+ :data:`FLEX_OUTPUTS`)."""
    return HDA_OUTPUTS + (FLEX_OUTPUTS if cfg.hda.flexible.enabled else ())


def _flexible_system(cfg: DriveConfig):
    """A, B, C, D of the 18-state flexible HDA; B, D have a 7th input ``tau_core`` (N m)."""
    h = cfg.hda
    M, Bq, Kq = flexible_matrices(h, h.flexible_joints)
    Minv = np.linalg.inv(M)
    _, Bm, Km = mount_matrices(
        h, (h.translation_stiffness_n_per_m, h.rotation_stiffness_n_m_per_rad),
        (h.translation_damping_n_s_per_m, h.rotation_damping_n_m_s_per_rad))
    # generalised forces: mounts pull the base toward the frame; forces act on the base
    # at the mount centre; a torque on the core enters theta and flex_theta.
    Gs_v = np.vstack([Bm, np.zeros((3, 3))])           # times Xsd
    Gs_p = np.vstack([Km, np.zeros((3, 3))])           # times Xs
    Gf = np.vstack([np.eye(3), np.zeros((3, 3))])      # Fx, Fy, tau on the base
    g_core = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 1.0])  # tau on the core
    # qdd = P [qd; q; Xsd; Xs] + Q [a_s; F; tau_core]
    P = np.hstack([-Minv @ Bq, -Minv @ Kq, Minv @ Gs_v, Minv @ Gs_p])
    Q = np.hstack([np.zeros((6, 3)), Minv @ Gf, (Minv @ g_core)[:, None]])
    # state order: [qd_b (3), q_b (3), Xsd (3), Xs (3), qd_f (3), q_f (3)]
    n = 18
    iqd = [0, 1, 2, 12, 13, 14]
    iq = [3, 4, 5, 15, 16, 17]
    order = iqd + iq + [6, 7, 8, 9, 10, 11]            # columns of P in state indices
    Pn = np.zeros((6, n))
    Pn[:, order] = P
    A = np.zeros((n, n))
    B = np.zeros((n, 7))
    A[iqd] = Pn
    B[iqd] = Q
    A[iq, iqd] = 1.0
    B[6:9, :3] = np.eye(3)                              # d/dt Xsd = a_s
    A[9:12, 6:9] = np.eye(3)                            # d/dt Xs = Xsd
    T = _core_map(flexible_split(h).core.com_m)
    # core at its CoM: point c_c of the core, i.e. X_b + T r evaluated at c_c
    cc = flexible_split(h).core.com_m
    at_c = np.array([[1.0, 0.0, -cc[1]], [0.0, 1.0, cc[0]], [0.0, 0.0, 1.0]])
    core_acc = at_c @ np.hstack([np.eye(3), T])         # times qdd
    C = np.zeros((12, n))
    D = np.zeros((12, 7))
    C[0:3], D[0:3] = Pn[:3], Q[:3]
    C[3:6, 3:6] = np.eye(3)
    C[6:9, 3:6], C[6:9, 9:12] = np.eye(3), -np.eye(3)
    C[9:12], D[9:12] = core_acc @ Pn, core_acc @ Q
    return A, B, C, D
