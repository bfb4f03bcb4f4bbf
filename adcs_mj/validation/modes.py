"""Mount modes of the MuJoCo drive, linearised at rest, against the analytic modes.

MuJoCo's one-step transition (``mjd_transitionFD``; finite differences of ``mj_step``
for RK4, see :func:`adcs_mj.physics.plant.linearize`) of the drive with the frame
welded to the world is turned into continuous eigenvalues ``s = log(z) / h``
(:func:`adcs_mj.physics.plant.modes_from_linearization`) and paired, by increasing
natural frequency, with the eigenvalues of the analytic mount model
(:func:`adcs_mj.analytic.hda_modes`). The frame is rigid here because the analytic
model's frame is an acceleration source (infinitely heavy); the free arm's
eigenvalues at ``z = 1`` are not modes and are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

from adcs_mj.analytic import hda_modes
from adcs_mj.config import DriveConfig
from adcs_mj.physics.plant import DrivePlant, linearize, modes_from_linearization

__all__ = ["ModeComparison", "ModesResult", "compare_modes"]


@dataclass(frozen=True)
class ModeComparison:
    """One mount mode, analytic and MuJoCo.

    Attributes
    ----------
    kind : str
        ``"translation"`` or ``"rotation"`` (analytic kinetic-energy share of theta).
    dominant_dof : str
        ``"x"``, ``"y"`` or ``"theta"`` (analytic).
    mujoco_joint : str
        Joint holding most of the MuJoCo mode's kinetic energy.
    analytic_hz, mujoco_hz : float
        Undamped natural frequencies ``|s| / (2 pi)``, Hz.
    analytic_damped_hz, mujoco_damped_hz : float
        Damped frequencies ``Im(s) / (2 pi)``, Hz.
    analytic_zeta, mujoco_zeta : float
        Damping ratios ``-Re(s) / |s|``.
    group : str
        ``"mount"`` or ``"flexible"`` (analytic, see :class:`adcs_mj.analytic.HDAMode`).
    """

    kind: str
    dominant_dof: str
    mujoco_joint: str
    analytic_hz: float
    mujoco_hz: float
    analytic_damped_hz: float
    mujoco_damped_hz: float
    analytic_zeta: float
    mujoco_zeta: float
    group: str = "mount"

    @property
    def rel_error_hz(self) -> float:
        """``mujoco_hz / analytic_hz - 1``."""
        return self.mujoco_hz / self.analytic_hz - 1.0

    @property
    def rel_error_zeta(self) -> float:
        """``mujoco_zeta / analytic_zeta - 1``."""
        return self.mujoco_zeta / self.analytic_zeta - 1.0


@dataclass(frozen=True)
class ModesResult:
    """All mount modes of both models.

    Attributes
    ----------
    pairs : tuple of ModeComparison
        Paired by increasing natural frequency (as many as the shorter list).
    n_analytic, n_mujoco : int
        Number of oscillatory modes each model has; a difference fails the check.
    """

    pairs: tuple
    n_analytic: int
    n_mujoco: int

    def passed(self, freq_rel_tol: float, zeta_rel_tol: float) -> bool:
        """Same number of modes, and every pair within the relative tolerances."""
        return self.n_analytic == self.n_mujoco and all(
            abs(p.rel_error_hz) <= freq_rel_tol and abs(p.rel_error_zeta) <= zeta_rel_tol
            for p in self.pairs)


def compare_modes(cfg: DriveConfig, *, analytic_cfg: DriveConfig | None = None) -> ModesResult:
    """Linearise the MuJoCo drive at rest and compare its modes with the analytic ones.

    Parameters
    ----------
    cfg : DriveConfig
        The drive built in MuJoCo (frame rigid).
    analytic_cfg : DriveConfig, optional
        Drive of the analytic reference (default ``cfg``).

    Returns
    -------
    ModesResult

    Examples
    --------
    >>> from adcs_mj.config import default_config
    >>> res = compare_modes(default_config())
    >>> [round(p.analytic_hz, 2) for p in res.pairs]
    [33.58, 35.86, 81.98]
    >>> res.passed(5e-3, 2e-2)
    True
    """
    lin = linearize(DrivePlant(cfg, frame="rigid", scene=False))
    mj = modes_from_linearization(lin)
    an = hda_modes(cfg if analytic_cfg is None else analytic_cfg)
    pairs = tuple(
        ModeComparison(kind=a.kind, dominant_dof=a.dominant_dof, mujoco_joint=m.dominant_joint,
                       analytic_hz=a.natural_freq_hz, mujoco_hz=m.natural_hz,
                       analytic_damped_hz=a.damped_freq_hz, mujoco_damped_hz=m.damped_hz,
                       analytic_zeta=a.damping_ratio, mujoco_zeta=m.damping_ratio,
                       group=a.group)
        for a, m in zip(an, mj, strict=False))
    return ModesResult(pairs, len(an), len(mj))
