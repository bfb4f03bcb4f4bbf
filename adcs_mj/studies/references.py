"""Analytic counterparts of MuJoCo runs: what the studies compare the testbed against.

- :func:`windup_analytic` -- the HDA angle of the analytic mount model under a wind-up
  scenario's bang-bang current (frame fixed, zero-order hold per servo sample);
- :func:`hda_impulse_analytic` -- the digital loop's track error after a hammer tap on
  the HDA (an ideal impulse or a finite half-sine contact).
"""

from __future__ import annotations

import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError

__all__ = ["windup_analytic", "hda_impulse_analytic"]


def windup_analytic(cfg: DriveConfig, scenario, t_s: np.ndarray) -> np.ndarray:
    """HDA angle of the analytic mount model under a wind-up scenario's bang-bang current.

    Parameters
    ----------
    cfg : DriveConfig
    scenario : Scenario
        A ``windup`` scenario (open-loop :class:`BangBangCurrent`).
    t_s : ndarray
        Servo sample instants, s (uniform, period ``T``); the current is held over each
        sample as the simulator does.

    Returns
    -------
    ndarray
        HDA angle at ``t_s``, rad, with the frame fixed: the 12-state model of
        :func:`adcs_mj.analytic.hda_matrices` driven by the reaction torque
        ``tau = -K_t K_amp i(t)`` on the HDA, discretised exactly (zero-order hold).
    """
    from scipy.linalg import expm

    from adcs_mj.analytic import HDA_INPUTS, HDA_OUTPUTS, hda_matrices

    A, B, C, D = hda_matrices(cfg)
    j = HDA_INPUTS.index("tau")
    row = HDA_OUTPUTS.index("theta")
    T = float(t_s[1] - t_s[0])
    n = A.shape[0]
    E = expm(np.block([[A, B[:, j:j + 1]], [np.zeros((1, n + 1))]]) * T)
    Ad, Bd = E[:n, :n], E[:n, n:]
    torque = -cfg.actuator.torque_constant_n_m_per_a * scenario.open_loop.current(t_s)
    x = np.zeros(n)
    out = np.empty(len(t_s))
    for k, u in enumerate(torque):
        out[k] = C[row] @ x + D[row, j] * u
        x = Ad @ x + Bd[:, 0] * u
    return out


def hda_impulse_analytic(cfg: DriveConfig, gain: float, filter, impulse: float,
                         k0: int, n: int, *, contact_s: float = 0.0, axis: str = "theta",
                         at_m: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """Track error of the digital loop after a hammer tap on the HDA (sampled analytic loop).

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L, V/V.
    filter : str
    impulse : float
        Impulse of the tap: N m s about z for ``axis="theta"``, N s along x or y.
    k0 : int
        Sample at which the tap lands (the ideal impulse: after that sample's
        measurements; a finite contact: its force is held from ``t_k0`` on).
    n : int
        Number of samples.
    contact_s : float
        Hammer contact time, s: 0 is the ideal impulse, else a half-sine pulse
        (:func:`adcs_mj.simulation.scenarios.half_sine_pulse_samples`).
    axis : {"x", "y", "theta"}
    at_m : (float, float)
        Point of application relative to the mount centre, m (x, y taps).

    Returns
    -------
    ndarray, shape (n,)
        Track error at the samples, tracks.

    Notes
    -----
    The ideal impulse is a jump of the plant state, ``dx = Bd[:, (Fx, Fy, tau)] g J``
    with ``g`` the tap's generalised direction (:func:`adcs_mj.physics.plant.hammer_direction`):
    HDA velocities by ``M^-1 g J``, the arm's relative velocity by minus the HDA's angular
    velocity jump, applied to the sampled loop of
    :func:`adcs_mj.analytic.sampled_closed_loop_matrices` between sample ``k0``'s readings
    and the step -- the same ideal tap as
    :meth:`adcs_mj.physics.plant.DrivePlant.apply_hda_impulse`, unseen by the sensors.

    A finite contact is the loop's internal-force inputs ``Fx, Fy, tau`` held per servo
    sample (:func:`adcs_mj.analytic.simulate_sampled_loop`): the pulse the hammer motors
    play in MuJoCo, seen by the accelerometers while it lasts.
    """
    from adcs_mj.analytic import (
        HDA_INPUTS,
        plant_matrices,
        sampled_closed_loop_matrices,
        simulate_sampled_loop,
    )
    from adcs_mj.physics.plant import hammer_direction
    from adcs_mj.simulation.scenarios import half_sine_pulse_samples

    g = np.array(hammer_direction(axis, at_m))
    forces = [HDA_INPUTS.index(name) for name in ("Fx", "Fy", "tau")]
    if contact_s:
        f = half_sine_pulse_samples(impulse, contact_s, cfg.servo.sample_period_s)
        if not (0 <= k0 and k0 + len(f) <= n):
            raise ScenarioError("k0", k0, f"a tap whose contact ends within the {n} samples")
        d = np.zeros((n, len(HDA_INPUTS)))
        d[k0:k0 + len(f), forces] = np.outer(f, g)
        return simulate_sampled_loop(cfg, gain, filter, d).xe_tracks
    A, _, C, _, _ = sampled_closed_loop_matrices(cfg, gain, filter, outputs=("Xe",))
    p = plant_matrices(cfg)
    jump = np.zeros(A.shape[0])
    jump[:p.A.shape[0]] = p.Bd[:, forces] @ g * impulse
    x = np.zeros(A.shape[0])
    out = np.empty(n)
    for k in range(n):
        out[k] = C[0] @ x
        if k == k0:
            x = x + jump
        x = A @ x
    return out
