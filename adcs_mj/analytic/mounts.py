"""Mount physics: the HDA's M, B, K and the constants solved from measured modes.

What the configuration's derived values need (:class:`adcs_mj.config.HDAConfig`'s
stiffnesses under the ``"modal"`` convention and its ``flexible_joints``), and what the
rest of the analytic model builds on (:mod:`adcs_mj.analytic.hda` re-exports every
name):

- :func:`mount_matrices`: the one place M, B and K are built from per-axis constants;
- :func:`solve_modal_mounts`: ``k, k_r, b, b_r`` that give the coupled HDA its measured
  modes (``hda.frequency_convention = "modal"``);
- the flexible HDA (``[hda.flexible]``): the base/core split, its 6-DOF matrices and
  modes, and :func:`solve_flexible_joints`.

This module reads an ``HDAConfig`` by its attributes and imports nothing of the
configuration, so the configuration can call it (``docs/architecture.md`` puts it in
the configuration's layer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from adcs_mj.errors import ConfigError

__all__ = [
    "mount_matrices", "solve_modal_mounts", "HDAMode", "RigidPart", "FlexibleSplit",
    "flexible_split", "flexible_matrices", "solve_flexible_joints",
]

#: The mount coordinates, in :func:`mount_matrices`' order.
_DOF = ("x", "y", "theta")
#: The core's deflection relative to the base (m, m, rad), in base axes at the core's
#: CoM: the MuJoCo joints ``hda_flex_x``, ``hda_flex_y``, ``hda_flex_theta``.
_FLEX_DOF = ("flex_x", "flex_y", "flex_theta")


def mount_matrices(hda, stiffness: tuple[float, float], damping: tuple[float, float]
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, B and K of the HDA on its mounts for given per-axis mount constants.

    The one place the three matrices are built: :func:`mass_matrix`,
    :func:`damping_matrix` and :func:`stiffness_matrix` call it with the configured
    constants, and :func:`solve_modal_mounts` with trial ones while it solves the
    ``"modal"`` frequency convention.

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


def _coupled_modes(h, k: float, kr: float, b: float, br: float):
    """(damped Hz, zeta) of the mean translational and the rotational mode of M, B, K."""
    m, inertia = h.mass_kg, h.inertia_kg_m2
    mass, damp, stiff = mount_matrices(h, (k, kr), (b, br))
    minv = np.linalg.inv(mass)
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ stiff, -minv @ damp]])
    lam, vec = np.linalg.eig(a)
    upper = np.flatnonzero(lam.imag > 0)
    if len(upper) != 3:
        return None
    # the rotational mode is the one whose kinetic energy is most in theta
    diag = np.array([m, m, inertia])
    share = [diag[2] * abs(vec[2, i]) ** 2 / float(diag @ np.abs(vec[:3, i]) ** 2)
             for i in upper]
    rot = upper[int(np.argmax(share))]
    trans = [i for i in upper if i != rot]
    fd = lambda i: lam[i].imag / (2 * math.pi)  # noqa: E731
    zeta = lambda i: -lam[i].real / abs(lam[i])  # noqa: E731
    return (np.mean([fd(i) for i in trans]), np.mean([zeta(i) for i in trans]),
            fd(rot), zeta(rot))


def solve_modal_mounts(h) -> tuple[float, float, float, float]:
    """k, k_r, b, b_r that give the coupled model the configured modes (``"modal"``).

    Solves the mount constants (N/m, N m/rad, N s/m, N m s/rad) so that the coupled
    3-DOF model (the CoM offset couples rotation with translation through M) has the
    configured mean damped frequency and damping ratio of its two translational modes
    and those of its rotational mode. Starting point: the per-axis ``"damped"`` values.

    Parameters
    ----------
    h : HDAConfig

    Raises
    ------
    ConfigError
        If no positive mount stiffness and damping reproduces them.
    """
    from scipy.optimize import least_squares

    target = np.array([h.translation_freq_hz, h.translation_damping_ratio,
                       h.rotation_freq_hz, h.rotation_damping_ratio])
    wt, wr = 2 * math.pi * h.translation_freq_hz, 2 * math.pi * h.rotation_freq_hz
    x0 = np.log([wt**2 * h.mass_kg, wr**2 * h.inertia_kg_m2,
                 2 * h.translation_damping_ratio * wt * h.mass_kg,
                 2 * h.rotation_damping_ratio * wr * h.inertia_kg_m2])

    def residual(logx):
        with np.errstate(all="ignore"):
            got = _coupled_modes(h, *np.exp(logx))
        if got is None or not np.all(np.isfinite(got)):
            return np.full(4, 1e3)  # overdamped or degenerate: far from any target
        return (np.array(got) - target) / target

    # log-parameters within 6 decades of the per-axis guess keep every matrix finite
    fit = least_squares(residual, x0, bounds=(x0 - 14.0, x0 + 14.0), xtol=1e-15,
                        ftol=1e-15, gtol=1e-15)
    sol = fit.x
    if np.max(np.abs(residual(sol))) > 1e-9:
        raise ConfigError("hda.frequency_convention", "modal",
                          "mount frequencies and damping ratios that some positive "
                          "stiffness and damping can give the coupled HDA; these cannot "
                          "(use 'damped' or 'natural')",
                          related=tuple(f"hda.{k}" for k in (
                              "translation_freq_hz", "rotation_freq_hz",
                              "translation_damping_ratio", "rotation_damping_ratio",
                              "mass_kg", "inertia_kg_m2", "com_x_m", "com_y_m")))
    return tuple(float(v) for v in np.exp(sol))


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
    group : str
        ``"mount"`` (the HDA on its mounts) or ``"flexible"`` (the core against the
        base: most of the kinetic energy in :data:`adcs_mj.analytic.hda.FLEX_STATES`' deflections).
    """

    natural_freq_hz: float
    damped_freq_hz: float
    damping_ratio: float
    dominant_dof: str
    participation: dict
    eigenvalue: complex
    group: str = "mount"

    @property
    def kind(self) -> str:
        """``"rotation"`` if theta holds most of the energy, else ``"translation"``.

        For a flexible mode (:attr:`group` ``"flexible"``): ``"rotation"`` if the core's
        hinge holds more energy than its two slides.
        """
        if self.group == "flexible":
            p = self.participation
            return "rotation" if p["flex_theta"] > p["flex_x"] + p["flex_y"] else "translation"
        return "rotation" if self.participation["theta"] > 0.5 else "translation"


def _mode(lam: complex, share: np.ndarray, names, **extra) -> HDAMode:
    """An :class:`HDAMode` from its eigenvalue and kinetic-energy shares per DOF."""
    wn = abs(lam)
    return HDAMode(
        natural_freq_hz=float(wn / (2 * np.pi)),
        damped_freq_hz=float(lam.imag / (2 * np.pi)),
        damping_ratio=float(-lam.real / wn),
        # 1e-9 tolerance: x and y tie exactly in the coupled pair; prefer x.
        dominant_dof=names[int(np.flatnonzero(share >= share.max() - 1e-9)[0])],
        participation={d: float(p) for d, p in zip(names, share, strict=True)},
        eigenvalue=complex(lam),
        **extra,
    )


# ---------------------------------------------------------------------------
# Flexible HDA: base on the mounts, core on stiff springs (``[hda.flexible]``).
# ---------------------------------------------------------------------------

class RigidPart(NamedTuple):
    """A planar rigid body: mass (kg), CoM (m, from the mount centre), inertia about its CoM."""

    mass_kg: float
    com_m: np.ndarray
    izz_kg_m2: float

    def mass_matrix(self) -> np.ndarray:
        """3x3 mass matrix in ``(x, y, theta)`` about the mount centre (kg, kg m, kg m^2)."""
        m, (cx, cy) = self.mass_kg, self.com_m
        return np.array([[m, 0.0, -m * cy], [0.0, m, m * cx],
                         [-m * cy, m * cx, self.izz_kg_m2 + m * (cx * cx + cy * cy)]])


class FlexibleSplit(NamedTuple):
    """The HDA as base plus core (each with the arm as a point mass if it carries it)."""

    base: RigidPart
    core: RigidPart


def flexible_split(hda) -> FlexibleSplit:
    """Split the HDA into the base (on the mounts) and the core of ``hda.flexible``.

    The base is what the core leaves of the HDA's mass ``m``, CoM ``c`` and inertia
    ``I`` about the mount centre:

    .. math::

        m_b = m - m_c, \\quad c_b = (m c - m_c c_c) / m_b, \\quad
        I_b = I - (I_c + m_c |c_c|^2) - m_b |c_b|^2 .

    Raises
    ------
    ConfigError
        If ``I_b <= 0``.
    """
    fx = hda.flexible
    c = np.array([hda.com_x_m, hda.com_y_m])
    cc = np.array([fx.com_x_m, fx.com_y_m])
    mb = hda.mass_kg - fx.mass_kg
    cb = (hda.mass_kg * c - fx.mass_kg * cc) / mb
    ib = hda.inertia_kg_m2 - fx.inertia_kg_m2 - fx.mass_kg * float(cc @ cc) - mb * float(cb @ cb)
    if not ib > 0.0:
        raise ConfigError(
            "hda.flexible.inertia_kg_m2", fx.inertia_kg_m2,
            f"< {fx.inertia_kg_m2 + ib:.6g} kg m^2 so that the base keeps a positive inertia "
            f"about its CoM ({cb[0]:.6g}, {cb[1]:.6g}) m (or move hda.flexible.com_x_m/com_y_m "
            "closer to the HDA's CoM, or lower hda.flexible.mass_kg)")
    return FlexibleSplit(RigidPart(mb, cb, ib), RigidPart(fx.mass_kg, cc, fx.inertia_kg_m2))


def _core_map(cc) -> np.ndarray:
    """``T``: core pose about the mount centre = base pose + ``T`` (deflection at ``c_c``)."""
    return np.array([[1.0, 0.0, cc[1]], [0.0, 1.0, -cc[0]], [0.0, 0.0, 1.0]])


def flexible_matrices(hda, joints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, B, K (6x6) of the flexible HDA in ``q = [x, y, theta, flex_x, flex_y, flex_theta]``.

    ``(x, y, theta)`` is the base's absolute pose about the mount centre (the mount
    deflection when the frame is still), ``flex_*`` the core's deflection relative to
    the base at the core's CoM ``c_c`` (the MuJoCo joints ``hda_flex_*``). Linearised,
    the core's pose about the mount centre is ``X_b + T r`` with
    ``T = [[1, 0, c_cy], [0, 1, -c_cx], [0, 0, 1]]``, so

    .. math::

        M = \\begin{bmatrix} M_b + M_c & M_c T \\\\ T^T M_c & T^T M_c T \\end{bmatrix},
        \\quad K = \\operatorname{diag}(K_{mount}, k_t, k_t, k_r), \\quad
        B = \\operatorname{diag}(B_{mount}, b_t, b_t, b_r),

    ``T^T M_c T = diag(m_c, m_c, I_c)``. The mounts (``hda.*``, as for the rigid HDA)
    act on the base alone.

    Parameters
    ----------
    hda : HDAConfig
    joints : (float, float, float, float)
        ``(k_t, k_r, b_t, b_r)``: N/m, N m/rad, N s/m, N m s/rad.

    Returns
    -------
    M, B, K : ndarray, shape (6, 6)
    """
    split = flexible_split(hda)
    Mc = split.core.mass_matrix()
    T = _core_map(split.core.com_m)
    M = np.block([[split.base.mass_matrix() + Mc, Mc @ T], [T.T @ Mc, T.T @ Mc @ T]])
    _, Bm, Km = mount_matrices(
        hda, (hda.translation_stiffness_n_per_m, hda.rotation_stiffness_n_m_per_rad),
        (hda.translation_damping_n_s_per_m, hda.rotation_damping_n_m_s_per_rad))
    kt, kr, bt, br = joints
    K = np.zeros((6, 6))
    B = np.zeros((6, 6))
    K[:3, :3], B[:3, :3] = Km, Bm
    K[3:, 3:], B[3:, 3:] = np.diag([kt, kt, kr]), np.diag([bt, bt, br])
    return M, B, K


def _flexible_modes(hda, joints) -> list[HDAMode]:
    M, B, K = flexible_matrices(hda, joints)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Minv @ K, -Minv @ B]])
    lam, vec = np.linalg.eig(A)
    names = _DOF + _FLEX_DOF
    m_diag = np.diag(M)
    modes = []
    for i in np.flatnonzero(lam.imag > 0):
        energy = m_diag * np.abs(vec[:6, i]) ** 2
        share = energy / energy.sum()
        modes.append(_mode(lam[i], share, names,
                           group="flexible" if share[3:].sum() > 0.5 else "mount"))
    if len(modes) != 6 or sum(md.group == "flexible" for md in modes) != 3:
        raise ValueError(f"hda: expected 3 mount and 3 flexible underdamped modes, found "
                         f"{[(round(md.natural_freq_hz, 1), md.group) for md in modes]}")
    return sorted(modes, key=lambda md: md.natural_freq_hz)


def _flexible_targets(modes):
    """(rotation fd, zeta, mean translation fd, mean zeta) of the flexible modes."""
    flex = [md for md in modes if md.group == "flexible"]
    rot = max(flex, key=lambda md: md.participation["flex_theta"])
    trans = [md for md in flex if md is not rot]
    return (rot.damped_freq_hz, rot.damping_ratio,
            float(np.mean([md.damped_freq_hz for md in trans])),
            float(np.mean([md.damping_ratio for md in trans])))


def solve_flexible_joints(hda) -> tuple[float, float, float, float]:
    """Core-to-base springs that give the coupled HDA the configured flexible modes.

    Solves ``(k_t, k_r, b_t, b_r)`` (N/m, N m/rad, N s/m, N m s/rad) so that the
    rotational flexible mode has the damped frequency ``rotation_freq_hz`` and damping
    ratio ``rotation_damping_ratio``, and the two translational ones the mean
    ``translation_freq_hz`` and ``translation_damping_ratio``, with the mounts and the
    mass coupling of the split (:func:`flexible_matrices`) included. Starting point:
    each joint alone with the reduced mass ``m_b m_c / m`` (inertia alike about ``c_c``).

    Raises
    ------
    ConfigError
        If ``hda.flexible`` is off, the split is infeasible or no positive springs
        reproduce the modes.
    """
    from scipy.optimize import least_squares

    fx = hda.flexible
    if not fx.enabled:
        raise ConfigError("hda.flexible.enabled", fx.enabled, "true for flexible joints")
    split = flexible_split(hda)
    mb, mc = split.base.mass_kg, split.core.mass_kg
    d = split.base.com_m - split.core.com_m
    ib = split.base.izz_kg_m2 + mb * float(d @ d)       # base about the core's CoM
    m_red, i_red = mb * mc / (mb + mc), ib * fx.inertia_kg_m2 / (ib + fx.inertia_kg_m2)
    wt, wr = 2 * np.pi * fx.translation_freq_hz, 2 * np.pi * fx.rotation_freq_hz
    x0 = np.log([wt**2 * m_red, wr**2 * i_red, 2 * fx.translation_damping_ratio * wt * m_red,
                 2 * fx.rotation_damping_ratio * wr * i_red])
    target = np.array([fx.rotation_freq_hz, fx.rotation_damping_ratio,
                       fx.translation_freq_hz, fx.translation_damping_ratio])

    def residual(logx):
        k = np.exp(logx)
        try:
            got = _flexible_targets(_flexible_modes(hda, (k[0], k[1], k[2], k[3])))
        except ValueError:
            return np.full(4, 1e3)  # a mode overdamped or not flexible: far from the target
        return (np.array(got) - target) / target

    fit = least_squares(residual, x0, bounds=(x0 - 5.0, x0 + 5.0), xtol=1e-15, ftol=1e-15,
                        gtol=1e-15)
    if np.max(np.abs(residual(fit.x))) > 1e-9:
        raise ConfigError("hda.flexible.rotation_freq_hz", fx.rotation_freq_hz,
                          "flexible modes that positive core-to-base springs can give this "
                          "split of the HDA")
    return tuple(float(v) for v in np.exp(fit.x))
