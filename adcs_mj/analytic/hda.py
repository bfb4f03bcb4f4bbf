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

from dataclasses import dataclass
from typing import NamedTuple

import control
import numpy as np

from adcs_mj.analytic.response import check_freqs, freqresp
from adcs_mj.config import DriveConfig

__all__ = [
    "mount_matrices", "mass_matrix", "damping_matrix", "stiffness_matrix",
    "HDA_STATES", "HDA_INPUTS", "HDA_OUTPUTS", "FRAME_STATE_SLICE",
    "HDAMode", "RationalTF",
    "hda_matrices", "hda_state_space", "hda_transfer_matrix", "hda_modes", "hda_tf_row3",
]


def mount_matrices(hda, stiffness: tuple[float, float], damping: tuple[float, float]
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, B and K of the HDA on its mounts for given per-axis mount constants.

    The one place the three matrices are built: :func:`mass_matrix`,
    :func:`damping_matrix` and :func:`stiffness_matrix` call it with the configured
    constants, and :class:`adcs_mj.config.HDAConfig` with trial ones while it solves
    the ``"modal"`` frequency convention.

    Parameters
    ----------
    hda : HDAConfig
        Mass, inertia, CoM offset and the x-y coupling factors ``c_k``, ``c_b``.
    stiffness : (float, float)
        ``(k, k_r)``: translational stiffness, N/m, and rotational, N m/rad.
    damping : (float, float)
        ``(b, b_r)``: translational damping, N s/m, and rotational, N m s/rad.

    Returns
    -------
    M, B, K : ndarray, shape (3, 3)
        SI units about the mount centre. A CoM at ``(x_c, y_c)`` couples translation
        and rotation through ``M13 = -m y_c`` and ``M23 = +m x_c`` (the thesis
        drive's CoM at (-5 mm, +5 mm) gives the source's ``M13 = M23 = -m r =
        -1.27e-2 kg m``); B and K couple x and y by ``-c b`` and ``-c k``.
    """
    m = hda.mass_kg
    M = np.array([
        [m, 0.0, -m * hda.com_y_m],
        [0.0, m, m * hda.com_x_m],
        [-m * hda.com_y_m, m * hda.com_x_m, hda.inertia_kg_m2],
    ])

    def coupled(trans: float, rot: float, c: float) -> np.ndarray:
        return np.array([[trans, -c * trans, 0.0], [-c * trans, trans, 0.0], [0.0, 0.0, rot]])

    return M, coupled(*damping, hda.damping_coupling), coupled(*stiffness, hda.stiffness_coupling)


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
_DOF = ("x", "y", "theta")


@dataclass(frozen=True)
class HDAMode:
    """One damped mount mode of the HDA.

    Attributes
    ----------
    natural_freq_hz : float
        Undamped natural frequency ``|lambda| / (2 pi)``, Hz.
    damped_freq_hz : float
        Damped frequency ``Im(lambda) / (2 pi)``, Hz.
    damping_ratio : float
        ``-Re(lambda) / |lambda|``, dimensionless.
    dominant_dof : str
        ``"x"``, ``"y"`` or ``"theta"``: the coordinate holding the largest share of
        the mode's kinetic energy (x and y tie in the x-y coupled translational pair;
        the tie is broken toward x).
    participation : dict
        Kinetic-energy share of each coordinate, ``{"x": .., "y": .., "theta": ..}``
        (diagonal of M times the squared mode-shape amplitude), summing to 1.
    eigenvalue : complex
        The pole ``lambda`` with positive imaginary part, rad/s.
    """

    natural_freq_hz: float
    damped_freq_hz: float
    damping_ratio: float
    dominant_dof: str
    participation: dict
    eigenvalue: complex

    @property
    def kind(self) -> str:
        """``"rotation"`` if theta holds most of the energy, else ``"translation"``."""
        return "rotation" if self.participation["theta"] > 0.5 else "translation"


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
    """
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
    return control.ss(A, B, C, D, states=list(HDA_STATES), inputs=list(HDA_INPUTS),
                      outputs=list(HDA_OUTPUTS), name="hda")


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
    for name in outputs:
        if name not in HDA_OUTPUTS:
            raise ValueError(
                f"outputs: {name!r} is not an HDA output; expected one of {HDA_OUTPUTS}")
        rows.append(HDA_OUTPUTS.index(name))
    A, B, C, D = hda_matrices(cfg)
    return freqresp(A, B, C[rows], D[rows], 2j * np.pi * freqs)


def hda_modes(cfg: DriveConfig) -> list[HDAMode]:
    """The three damped mount modes of the HDA, by increasing natural frequency.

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
    A, _, _, _ = hda_matrices(cfg)
    lam, vec = np.linalg.eig(A[:6, :6])
    m_diag = np.diag(mass_matrix(cfg))
    modes = []
    for i in np.flatnonzero(lam.imag > 0):
        shape = vec[3:6, i]
        energy = m_diag * np.abs(shape) ** 2
        share = energy / energy.sum()
        wn = abs(lam[i])
        modes.append(HDAMode(
            natural_freq_hz=float(wn / (2 * np.pi)),
            damped_freq_hz=float(lam[i].imag / (2 * np.pi)),
            damping_ratio=float(-lam[i].real / wn),
            # 1e-9 tolerance: x and y tie exactly in the coupled pair; prefer x.
            dominant_dof=_DOF[int(np.flatnonzero(share >= share.max() - 1e-9)[0])],
            participation={d: float(p) for d, p in zip(_DOF, share, strict=True)},
            eigenvalue=complex(lam[i]),
        ))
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
