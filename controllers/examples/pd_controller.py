"""A user's own controller: a PD track follower plus the ADCS feed-forward.

It follows :class:`adcs_mj.controllers.protocol.Controller` and can replace the drive's
servo in any simulation (``Simulator(cfg, scenario, controller=PDTrackFollower(cfg))``).
It has no branch in :meth:`PDTrackFollower.update`, so the same code runs on floats
(one drive) and on ``(N,)`` arrays (a batch).

The PD gains place the continuous closed-loop poles of the bare arm
``K_amp K_t K_tpd / (I_act s^2)`` at ``s^2 + 2 zeta w s + w^2``:

.. math:: k_p = \\frac{w^2}{G}, \\quad k_d = \\frac{2 \\zeta w}{G}, \\quad
          G = \\frac{K_{amp} K_t K_{tpd}}{I_{act}} \\ \\text{(tracks/s}^2\\text{ per V)}
"""

from __future__ import annotations

import math

from adcs_mj.config import DriveConfig
from adcs_mj.controllers.adcs import AdcsPath
from adcs_mj.controllers.protocol import MODE_DETENT

__all__ = ["PDTrackFollower"]


class PDTrackFollower:
    """Track following by position-plus-velocity feedback, with ADCS.

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    bandwidth_hz : float
        Closed-loop natural frequency ``w / 2 pi``, Hz.
    damping_ratio : float
        Closed-loop damping ratio zeta.
    gain, filter : see :class:`~adcs_mj.controllers.adcs.AdcsPath`
        ADCS gain L and sensor filter.

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> from adcs_mj.controllers.reference_plant import run_reference
    >>> cfg = DriveConfig()
    >>> run = run_reference(cfg, PDTrackFollower(cfg), target_tracks=0.0, n_samples=400,
    ...                     phi_rad=0.5 / cfg.servo.tracks_per_rad)   # start half a track off
    >>> bool(abs(run.pes_tracks[-1]) < 1e-3)
    True
    """

    telemetry = ("adcs_v",)

    def __init__(self, cfg: DriveConfig, *, bandwidth_hz: float = 300.0,
                 damping_ratio: float = 0.7, gain="opt", filter="none"):
        a, s = cfg.actuator, cfg.servo
        g = a.amplifier_a_per_v * a.torque_constant_n_m_per_a * s.tracks_per_rad / a.inertia_kg_m2
        w = 2.0 * math.pi * bandwidth_hz
        self.kp_v_per_track = w * w / g
        # the measured velocity is rad/s of arm angle: K_tpd turns it into tracks/s
        self.kd_v_per_rad_s = 2.0 * damping_ratio * w / g * s.tracks_per_rad
        self.amp = a.amplifier_a_per_v
        self.adcs = AdcsPath(cfg, gain=gain, filter=filter)
        self.mode = MODE_DETENT
        self.adcs_v = 0.0

    def reset(self, *, target_tracks, n_worlds=None) -> None:
        """Clear the ADCS filter; this controller has no other memory."""
        self.adcs.reset(n_worlds=n_worlds)

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        """Coil current, A: ``K_amp (-(k_p pes + k_d v) + v_ADCS)``."""
        adcs = self.adcs.voltage(accel_a_m_s2, accel_b_m_s2)
        self.adcs_v = adcs
        u = -(self.kp_v_per_track * pes_tracks + self.kd_v_per_rad_s * arm_velocity_rad_s)
        return self.amp * (u + adcs)
