"""A reference plant for controllers: the bare arm, HDA fixed, frame rigid.

``I_act phi_dd = K_t i`` with the coil current held over each servo period (zero-order
hold), integrated exactly per sample (``T`` the servo period, ``a = K_t i / I_act``)::

    phi += v T + a T^2 / 2
    v   += a T

There is no wind-up (the HDA cannot turn) and the accelerometers read zero, so this is
the plant the seek profile and the detent loop are designed on; the MuJoCo simulation
adds the HDA's rotation on its mounts. Useful to try a controller in milliseconds:

>>> from adcs_mj.config import DriveConfig
>>> from adcs_mj.controllers import DriveServo
>>> cfg = DriveConfig()
>>> run = run_reference(cfg, DriveServo(cfg, gain=0.0), target_tracks=400.0, n_samples=400)
>>> bool(abs(run.pes_tracks[-1]) < 0.1)
True
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from adcs_mj.config import DriveConfig

__all__ = ["PureInertiaArm", "ReferenceRun", "run_reference"]


class PureInertiaArm:
    """The arm as a pure inertia driven by the coil current, sampled with a ZOH.

    Parameters
    ----------
    cfg : DriveConfig
        The drive: ``actuator.inertia_kg_m2``, ``torque_constant_n_m_per_a``,
        ``servo.tracks_per_rad`` and the sample rate.
    phi_rad, velocity_rad_s : float or ndarray
        Initial arm angle and velocity relative to the (fixed) HDA; arrays for a batch.

    Attributes
    ----------
    phi_rad : float or ndarray
        Arm angle, rad.
    velocity_rad_s : float or ndarray
        Arm velocity, rad/s.
    """

    def __init__(self, cfg: DriveConfig, *, phi_rad=0.0, velocity_rad_s=0.0):
        self.sample_period_s = cfg.servo.sample_period_s
        self.tracks_per_rad = cfg.servo.tracks_per_rad
        self.accel_per_a = cfg.actuator.torque_constant_n_m_per_a / cfg.actuator.inertia_kg_m2
        self.phi_rad = phi_rad
        self.velocity_rad_s = velocity_rad_s

    def pes_tracks(self, target_tracks):
        """Track error ``K_tpd phi - target``, tracks."""
        return self.tracks_per_rad * self.phi_rad - target_tracks

    def step(self, current_a) -> None:
        """Advance one servo period with ``current_a`` held (exact for a pure inertia)."""
        t = self.sample_period_s
        a = self.accel_per_a * current_a
        self.phi_rad = self.phi_rad + (self.velocity_rad_s * t + a * (0.5 * t * t))
        self.velocity_rad_s = self.velocity_rad_s + a * t


class ReferenceRun(NamedTuple):
    """Signals of a closed-loop run on :class:`PureInertiaArm`, one row per sample.

    Attributes
    ----------
    time_s : ndarray
        Sample times ``k T``, s, shape (n,).
    pes_tracks : ndarray
        Track error at each sample, tracks, (n,) or (n, N).
    velocity_rad_s : ndarray
        Arm velocity at each sample, rad/s.
    current_a : ndarray
        Current commanded at each sample (held until the next), A.
    mode : ndarray
        Controller mode after each update.
    """

    time_s: np.ndarray
    pes_tracks: np.ndarray
    velocity_rad_s: np.ndarray
    current_a: np.ndarray
    mode: np.ndarray


def run_reference(cfg: DriveConfig, controller, *, target_tracks, n_samples: int,
                  n_worlds: int | None = None, phi_rad=0.0, velocity_rad_s=0.0) -> ReferenceRun:
    """Run a controller on the pure-inertia arm, HDA fixed (accelerometers read 0).

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    controller : Controller
        Anything following :class:`~adcs_mj.controllers.protocol.Controller`.
    target_tracks : float or ndarray
        Target track (``(N,)`` allowed with ``n_worlds``); the arm starts on track 0.
    n_samples : int
        Servo samples to run.
    n_worlds : int, optional
        Run N arms at once with ``(N,)`` arrays (the controller's batched path).
    phi_rad, velocity_rad_s : float or ndarray
        Initial arm state.

    Returns
    -------
    ReferenceRun
    """
    n = int(n_samples)
    if n_worlds is None:
        target = float(target_tracks)
        zero = 0.0
        shape = (n,)
    else:
        target = np.broadcast_to(np.asarray(target_tracks, dtype=float), (n_worlds,)).copy()
        zero = np.zeros(n_worlds)
        shape = (n, n_worlds)
    arm = PureInertiaArm(cfg, phi_rad=phi_rad, velocity_rad_s=velocity_rad_s)
    if n_worlds is not None:
        arm.phi_rad = np.broadcast_to(np.asarray(phi_rad, dtype=float), (n_worlds,)).copy()
        arm.velocity_rad_s = np.broadcast_to(np.asarray(velocity_rad_s, dtype=float),
                                             (n_worlds,)).copy()
    controller.reset(target_tracks=target_tracks if n_worlds is not None else target,
                     n_worlds=n_worlds)
    pes_log, vel_log, cur_log, mode_log = (np.empty(shape) for _ in range(4))
    update, step = controller.update, arm.step
    for k in range(n):
        pes = arm.pes_tracks(target)
        vel = arm.velocity_rad_s
        i = update(pes, vel, zero, zero)
        pes_log[k], vel_log[k], cur_log[k], mode_log[k] = pes, vel, i, controller.mode
        step(i)
    t = np.arange(n) * cfg.servo.sample_period_s
    return ReferenceRun(t, pes_log, vel_log, cur_log, mode_log)
