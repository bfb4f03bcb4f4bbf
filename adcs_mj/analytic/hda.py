"""The HDA on its shock mounts: the planar 3-DOF matrices M, B, K about the mount centre.

Coordinates are inertial, origin at the mount centre at equilibrium:
``X = [x, y, theta]`` of the HDA (m, m, rad), ``Xs`` of the supporting frame.

.. math::

    M \\ddot X + B (\\dot X - \\dot X_s) + K (X - X_s) = F
"""

from __future__ import annotations

import numpy as np

from adcs_mj.config import DriveConfig

__all__ = ["mass_matrix", "damping_matrix", "stiffness_matrix"]


def mass_matrix(cfg: DriveConfig) -> np.ndarray:
    """HDA mass matrix about the mount centre, actuator included (SI: kg, kg m, kg m^2).

    A CoM at ``(x_c, y_c)`` couples translation and rotation through
    ``M13 = -m y_c`` and ``M23 = +m x_c``; the thesis drive's CoM at (-5 mm, +5 mm)
    gives the source's ``M13 = M23 = -m r = -1.27e-2 kg m``.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    h = cfg.hda
    m = h.mass_kg
    return np.array([
        [m, 0.0, -m * h.com_y_m],
        [0.0, m, m * h.com_x_m],
        [-m * h.com_y_m, m * h.com_x_m, h.inertia_kg_m2],
    ])


def damping_matrix(cfg: DriveConfig) -> np.ndarray:
    """Mount damping matrix B (N s/m, N m s/rad): x-y coupled by ``-c_b b``.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    h = cfg.hda
    b, br, c = h.translation_damping_n_s_per_m, h.rotation_damping_n_m_s_per_rad, h.damping_coupling
    return np.array([[b, -c * b, 0.0], [-c * b, b, 0.0], [0.0, 0.0, br]])


def stiffness_matrix(cfg: DriveConfig) -> np.ndarray:
    """Mount stiffness matrix K (N/m, N m/rad): x-y coupled by ``-c_k k``.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    h = cfg.hda
    k, kr, c = h.translation_stiffness_n_per_m, h.rotation_stiffness_n_m_per_rad, h.stiffness_coupling
    return np.array([[k, -c * k, 0.0], [-c * k, k, 0.0], [0.0, 0.0, kr]])
