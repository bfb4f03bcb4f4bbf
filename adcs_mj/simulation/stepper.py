"""The stepper contract of the run kernel, and the drive I/O every stepper shares.

:class:`~adcs_mj.simulation.engine.Engine` runs one per-sample loop over a *stepper*:
the object that holds the worlds' MuJoCo state, measures them at each servo sample,
takes the servo's command and advances them through the servo period. :class:`Stepper`
declares what the engine calls; :class:`DriveIO` is the base the package's steppers
(one world on its ``MjData``, many on a batch, the analog ADCS path, a rack) build on.
It owns the rules they share, each written once here:

- the addresses of the drive's signals (arm angle and velocity, the accelerometer
  pair, the coil's control) in the single-drive layout of the logs;
- the track error, :func:`pes_tracks`;
- the readings at ``t_k``: MuJoCo's buffer as it is (the ideal channel) or the
  accelerometer channel's output (:meth:`DriveIO.measure`);
- the channel's reset at ``t = 0`` and the hand-over of each reading to it
  (:meth:`DriveIO.reset_channel`, :meth:`DriveIO.push_channel`);
- the servo period on one ``MjData``, :func:`step_period`, whose first physics step
  reuses the sample's forward pass (:func:`step_from_forward`);
- MuJoCo's warnings: captured instead of printed (:func:`captured_mujoco_warnings`),
  counted (:func:`warning_counts`) and said in one text (:func:`warning_text`).
"""

from __future__ import annotations

import contextlib
import threading
from typing import Protocol, runtime_checkable

import mujoco
import numpy as np

from adcs_mj.physics.plant import warning_counts
from adcs_mj.physics.sensors import delay_split

__all__ = ["Stepper", "DriveIO", "pes_tracks", "step_from_forward", "step_period",
           "captured_mujoco_warnings", "warning_counts", "warning_text", "FULLPHYSICS",
           "STAGE_VEL", "NO_SENSORS"]

FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)  # an int: pybind converts an enum per call
NO_SENSORS = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


@runtime_checkable
class Stepper(Protocol):
    """What :class:`~adcs_mj.simulation.engine.Engine` calls on the worlds it runs.

    Per servo sample ``k`` (``t_k = k T``) the engine calls, in this order:
    :meth:`measure`, :meth:`impulse` (for each ideal hammer tap due at ``k``),
    :meth:`command`, :meth:`advance`. Before :meth:`measure` it logs :meth:`state` and
    :attr:`sens`; every check window (and at the end) it reads :meth:`warned`,
    :attr:`time` and writes :attr:`alive`.

    Attributes
    ----------
    n_worlds : int or None
        Worlds advanced; ``None``: one world whose measurements are Python floats
        (else every measurement is an ``(N,)`` array, also for ``N = 1``).
    target : float or ndarray
        The track each world follows, tracks; the engine sets a new array when targets
        change mid-run.
    sens : ndarray
        MuJoCo's sensor readings at ``t_k``, live: ``(nsensordata,)`` or ``(N, ...)``,
        in the single-drive layout.
    time : ndarray
        ``(N,)`` each world's MuJoCo clock, s (a batched stepper): MuJoCo's reset of a
        world after a bad state sets it back, which the engine reports.
    alive : ndarray
        ``(N,)`` bool (a batched stepper): the engine clears a diverged world's flag;
        the stepper stops advancing it.
    """

    n_worlds: int | None
    target: float | np.ndarray

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The live ``qpos`` (rad, m) and ``qvel`` (rad/s, m/s) at ``t_k``."""

    def measure(self) -> tuple:
        """``(pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2)`` at ``t_k``:
        what the servo is given (the pair as its channel delivers it)."""

    def impulse(self, j: int, imp) -> None:
        """Apply an ideal hammer tap (a velocity jump no sensor sees) to world ``j``."""

    def command(self, k: int, current_a) -> None:
        """Hold the coil current ``u_k`` (A) and sample k's frame and hammer inputs."""

    def advance(self) -> None:
        """Advance through the period to ``t_{k+1}``, ending on the readings there."""

    def warned(self) -> str | None:
        """MuJoCo's warnings of a one-world stepper in words (:func:`warning_text`),
        or ``None`` (a batch says them by a world's clock falling behind)."""


def pes_tracks(tracks_per_rad, arm_angle_rad, target_tracks):
    """The position error signal: the head's track minus the target, tracks.

    ``servo.tracks_per_rad * arm angle - target``, for floats and arrays alike.
    """
    return tracks_per_rad * arm_angle_rad - target_tracks


def step_from_forward(ms: mujoco.MjModel, d: mujoco.MjData) -> None:
    """One RK4 physics step from a state whose full forward pass ``d`` holds.

    Only the acceleration stage is redone (the controls may have changed since the
    forward pass), then the Runge-Kutta step: bit-identical to ``mj_step`` with RK4.
    """
    mujoco.mj_forwardSkip(ms, d, STAGE_VEL, 1)
    mujoco.mj_RungeKutta(ms, d, 4)


def step_period(m: mujoco.MjModel, ms: mujoco.MjModel, d: mujoco.MjData, nstep: int,
                read_after: int, *, reuse_forward: bool, push, push_at_end: bool) -> None:
    """Advance one ``MjData`` through a servo period with its inputs held.

    The accelerometers are read after ``read_after`` of the ``nstep`` physics steps
    (``push()`` hands the readings on), and the period ends on a full ``mj_forward``
    at the next sample instant, which gives that sample's readings and logs.

    Parameters
    ----------
    m, ms : mujoco.MjModel
        The model, and the same model without the sensor stage for the steps between
        readings (``ms`` may be ``m``); one ``MjData`` serves both.
    d : mujoco.MjData
    nstep, read_after : int
        Physics steps per period; after how many of them the accelerometers are read.
    reuse_forward : bool
        ``d`` holds a full forward at this state (RK4 only): the first step is
        :func:`step_from_forward`, bit-identical to ``mj_step``.
    push : callable
        Hands the readings in ``d.sensordata`` to the accelerometer channel.
    push_at_end : bool
        Whether readings taken at the period's end are pushed (not when the servo reads
        MuJoCo's buffer directly).
    """
    done = 0
    if reuse_forward:
        step_from_forward(ms, d)
        done = 1
    if read_after > done:
        mujoco.mj_step(ms, d, read_after - done)
    if read_after < nstep:
        mujoco.mj_forward(m, d)
        push()
        mujoco.mj_step(ms, d, nstep - read_after)
    # the readings at the next sample instant, with this period's inputs still held
    mujoco.mj_forward(m, d)
    if read_after == nstep and push_at_end:
        push()


@contextlib.contextmanager
def captured_mujoco_warnings():
    """Collect MuJoCo's warnings instead of letting it print them and write MUJOCO_LOG.TXT.

    MuJoCo's default handler prints to stdout and appends to ``MUJOCO_LOG.TXT`` in the
    working directory; a run names its warnings in its one divergence message instead.
    The handler is process-global (MuJoCo has one), so it is restored on exit.

    Yields
    ------
    list of str
        The warnings' texts, in order (appended from the rollout threads too).
    """
    found: list[str] = []
    lock = threading.Lock()

    def handler(message: str) -> None:
        with lock:
            found.append(str(message).strip())

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(handler)
    try:
        yield found
    finally:
        mujoco.set_mju_user_warning(previous)


def warning_text(d: mujoco.MjData) -> str | None:
    """``"MuJoCo warned NAME xCOUNT, ..."`` for the warnings ``d`` counts, or ``None``."""
    if not d.warning.number.any():
        return None
    return "MuJoCo warned " + ", ".join(f"{n} x{c}" for n, c in warning_counts(d))


class DriveIO:
    """The drive I/O every stepper shares (see the module docstring).

    A subclass sets :attr:`n_worlds` and calls :meth:`bind_io` once its state arrays
    exist: ``qpos``, ``qvel`` and ``sens`` (one ``MjData``'s, or ``(N, ...)`` rows in
    the single-drive layout). Addresses are those of ``preps[0].plant``.

    Attributes
    ----------
    nstep, read_after : int
        Physics steps per servo period; after how many of them the accelerometers are
        read (``nstep`` minus the delay's remaining steps, :func:`delay_split`).
    ia, iv, sa, sb, ivcm : int
        Arm angle (``qpos``), arm velocity (``qvel``), accelerometers A and B (their
        sensing axis; ``+1`` is the in-plane axis across it) and the coil's control.
    ktpd, target : float or ndarray
        ``servo.tracks_per_rad`` and the target, tracks (per world when batched).
    channel : AccelerometerChannel
    pass_through : bool
        The servo reads MuJoCo's buffer as it is: the channel changes nothing and the
        pair is read at the sample instant.
    perp : bool
        The channel needs the transverse axes too.
    """

    n_worlds: int | None = None

    def bind_io(self, preps, channel, *, pass_through: bool | None = None) -> None:
        """Take the group's addresses, scales, targets and channel; reset the channel
        with the readings at ``t = 0``.

        ``pass_through`` overrides the rule (a stepper that reads the pair only at the
        period's end).
        """
        first = preps[0]
        plant = first.plant
        self.nstep = first.cfg.steps_per_sample
        self.read_after = self.nstep - delay_split(first.cfg)[1]
        self.ia, self.iv = plant.arm_qpos_adr, plant.arm_dof_adr
        self.sa, self.sb = plant.accel_a_adr, plant.accel_b_adr
        self.ivcm = plant.vcm_ctrl_adr
        if self.n_worlds is None:
            self.ktpd = first.cfg.servo.tracks_per_rad
            self.target = float(first.world.scenario.target_tracks)
        else:
            self.ktpd = np.array([p.cfg.servo.tracks_per_rad for p in preps])
            self.target = np.array([float(p.world.scenario.target_tracks) for p in preps])
        self.channel = channel
        self.pass_through = (channel.passthrough and self.read_after == self.nstep
                             if pass_through is None else pass_through)
        self.perp = channel.needs_transverse
        channel.reset(*self._pair(self.sens, transverse=True))

    def _pair(self, sens, *, transverse: bool) -> tuple:
        """The pair's readings in ``sens``: A, B (and their transverse axes)."""
        sa, sb = self.sa, self.sb
        if self.n_worlds is None:  # floats out of one MjData's buffer
            if transverse:
                return sens[sa], sens[sb], sens[sa + 1], sens[sb + 1]
            return sens[sa], sens[sb]
        return tuple(sens[:, i].copy() for i in (sa, sb, sa + 1, sb + 1))

    def reset_channel(self) -> None:
        """Restart the channel from the readings in :attr:`sens` (``t = 0``)."""
        self.channel.reset(*self._pair(self.sens, transverse=True))

    def push_channel(self, sens=None) -> None:
        """Hand the pair's readings (default :attr:`sens`) to the channel."""
        self.channel.push(*self._pair(self.sens if sens is None else sens,
                                      transverse=self.perp))

    def pes(self, arm_angle_rad):
        """The track error at the given arm angle(s), tracks (:func:`pes_tracks`)."""
        return pes_tracks(self.ktpd, arm_angle_rad, self.target)

    def measure(self):
        """``(pes, arm velocity, a_A, a_B)`` at ``t_k`` (``(N,)`` arrays of the rows)."""
        q, v, s = self.qpos, self.qvel, self.sens
        pes = pes_tracks(self.ktpd, q[:, self.ia], self.target)
        if self.pass_through:  # the ideal channel: MuJoCo's readings at the sample
            return pes, v[:, self.iv], s[:, self.sa], s[:, self.sb]
        a, b = self.channel.measure()
        return pes, v[:, self.iv], a, b

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.qpos, self.qvel

    def warned(self) -> str | None:
        return None
