"""The engine's two digital steppers: one world on its ``MjData``, many on a batch.

Both are :class:`~adcs_mj.simulation.stepper.DriveIO` steppers and compute the same
floating-point operations, so world i of a batch equals its single run bit for bit
(tested). Both run the physics-only model
(:func:`adcs_mj.physics.model.physics_model`); the steps between two readings run
with the sensor stage switched off (a fifth of a step's work).
"""

from __future__ import annotations

import mujoco
import mujoco.batch
import numpy as np

from adcs_mj.simulation.stepper import (
    FULLPHYSICS,
    NO_SENSORS,
    DriveIO,
    pes_tracks,
    step_from_forward,
    step_period,
    warning_text,
)

__all__ = ["OneWorld", "BatchWorlds", "stepping_model", "STATE_FIELDS"]

#: The ``MjData`` fields of a full-physics state (``mjSTATE_FULLPHYSICS``), as a batch
#: binds them.
STATE_FIELDS = ("time", "qpos", "qvel", "act", "history", "mocap_pos", "mocap_quat",
                "plugin_state")


def stepping_model(plant) -> mujoco.MjModel:
    """The plant's model without the sensor stage, made once per plant (same layout,
    so one ``MjData`` serves both)."""
    ms = getattr(plant, "_stepping_model", None)
    if ms is None:
        ms = plant.model.__copy__()
        ms.opt.disableflags |= NO_SENSORS
        plant._stepping_model = ms
    return ms


def _contiguous(adr, what: str) -> int:
    a0 = adr[0]
    if tuple(adr) != tuple(range(a0, a0 + len(adr))):
        raise RuntimeError(f"the {what}' controls must be contiguous")
    return a0


class OneWorld(DriveIO):
    """One world on its own ``MjData``; measurements as Python floats.

    Its :meth:`measure`, :meth:`command` and :meth:`advance` are closures over the
    ``MjData``'s buffers (memoryviews: no numpy call per sample), made once here: the
    hot path of every single-drive run.
    """

    n_worlds = None

    def __init__(self, p, channel):
        plant = p.plant
        self.plant = plant
        self.m, self.d = m, d = plant.model, plant.data
        self.ms = ms = stepping_model(plant)
        # reusing the sample's forward as the first stage holds for RK4 only
        self.rk4 = rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        mujoco.mj_setState(m, d, p.state0, FULLPHYSICS)
        d.ctrl[:] = p.ctrl0
        mujoco.mj_forward(m, d)
        self.qpos, self.qvel, self.sens = d.qpos, d.qvel, d.sensordata
        # no delay line, gain error or noise, read at the sample: MuJoCo's buffer
        self.bind_io([p], channel)
        self.fresh = True  # d holds a full forward at the current state and time
        q, v, s, c = (memoryview(x) for x in (d.qpos, d.qvel, d.sensordata, d.ctrl))
        ia, iv, sa, sb, ivcm, ktpd = self.ia, self.iv, self.sa, self.sb, self.ivcm, self.ktpd
        chan = channel.measure
        if self.pass_through:
            def measure():
                return pes_tracks(ktpd, q[ia], self.target), v[iv], s[sa], s[sb]
        else:
            def measure():
                a, b = chan()
                return pes_tracks(ktpd, q[ia], self.target), v[iv], a, b
        self.measure = measure

        drive, hammer = p.drive, p.hammer
        if drive is not None:
            f0, nf = _contiguous(plant.frame_ctrl_adr, "frame motors"), len(plant.frame_ctrl_adr)
            dmv = memoryview(np.ascontiguousarray(drive, dtype=float).reshape(-1))
        if hammer is not None:
            h0 = _contiguous(plant.hammer_ctrl_adr, "hammer motors")
            hmv = memoryview(np.ascontiguousarray(hammer, dtype=float).reshape(-1))

        def command(k: int, current_a) -> None:
            c[ivcm] = current_a
            if drive is not None:
                c[f0:f0 + nf] = dmv[k * nf:(k + 1) * nf]
            if hammer is not None:
                c[h0:h0 + 3] = hmv[k * 3:k * 3 + 3]
        self.command = command

        nstep, read = self.nstep, self.read_after
        # a period with the readings at its end and nothing to hand the channel: the
        # common one, its calls unrolled (step_period's, without its branches)
        plain = self.pass_through and read == nstep and rk4
        rest, mj_step, mj_forward = nstep - 1, mujoco.mj_step, mujoco.mj_forward
        push_at_end = not self.pass_through

        def push() -> None:
            self.push_channel(s)

        def advance() -> None:
            if plain and self.fresh:
                step_from_forward(ms, d)
                if rest:
                    mj_step(ms, d, rest)
                mj_forward(m, d)
                return
            step_period(m, ms, d, nstep, read, reuse_forward=self.fresh and rk4, push=push,
                        push_at_end=push_at_end)
            self.fresh = rk4
        self.advance = advance

    def impulse(self, j: int, imp) -> None:
        self.plant.apply_hda_impulse(imp.amp, imp.axis, imp.at_m)
        self.fresh = False  # the velocity stage no longer matches qvel

    def warned(self) -> str | None:
        return warning_text(self.d)


class BatchWorlds(DriveIO):
    """Many worlds on a :class:`mujoco.batch.Batch`; measurements as ``(N,)`` arrays.

    Each world is a state row of the batch (time, positions, velocities, controls and
    the solver's warm start), stepped by the ``mj_step`` calls of
    :func:`~adcs_mj.simulation.stepper.step_period` and read by an ``mj_forward`` at the
    sample: the single world's operations, bit for bit. The steps between readings run
    with the sensor stage switched off on the batch's private model copies (their flags
    are read live); it is switched on for the forward pass that takes the readings. The
    batch shares one ``MjData`` per thread (a persistent one per world would cost
    MuJoCo's 13 MB arena each, and saves nothing with RK4, whose every step begins with
    a full forward pass).
    """

    def __init__(self, group: list, n_threads: int, channel, *,
                 pass_through: bool | None = None):
        first = group[0]
        plant0 = first.plant
        self.group = group
        nw = len(group)
        self.n_worlds = nw
        # private copies (the batch reads their flags live): one per distinct model
        copies: dict[int, mujoco.MjModel] = {}
        for p in group:
            if id(p.plant.model) not in copies:
                copies[id(p.plant.model)] = p.plant.model.__copy__()
        self.models = list(copies.values())
        m0 = self.models[0]
        batch = mujoco.batch.Batch(m0, nsim=nw, nthread=n_threads)
        batch.set_models(m0 if len(self.models) == 1
                         else [copies[id(p.plant.model)] for p in group])
        self.batch = batch
        # live (N, ...) views of the batch's state rows, and its readings after each call
        self.qpos, self.qvel, self.ctrl = (batch.bind(f) for f in ("qpos", "qvel", "ctrl"))
        self.time = batch.bind("time")  # s; MuJoCo's reset of a world sets its clock back
        self._scratch = mujoco.MjData(m0)
        self._rows = [(f, batch.bind(f)) for f in STATE_FIELDS
                      if np.size(getattr(self._scratch, f))]
        for j, p in enumerate(group):
            self._set_state(j, p.state0)
        self.ctrl[:] = np.stack([p.ctrl0 for p in group])
        # bound before the first call: a derived field is filled by the calls after it
        self.sens = batch.bind("sensordata")
        self.batch.forward()
        self.bind_io(group, channel, pass_through=pass_through)
        self.alive = np.ones(nw, bool)
        driven = [j for j, p in enumerate(group) if p.drive is not None]
        self.drive = None
        if driven:
            self.f0, self.nf = plant0.frame_ctrl_adr[0], len(plant0.frame_ctrl_adr)
            self.drive = np.zeros((first.n_samples, nw, self.nf))
            for j in driven:
                self.drive[:, j, :] = group[j].drive
        tapped = [j for j, p in enumerate(group) if p.hammer is not None]
        self.hammer = None
        if tapped:
            self.h0 = plant0.hammer_ctrl_adr[0]
            self.hammer = np.zeros((first.n_samples, nw, 3))
            for j in tapped:
                self.hammer[:, j, :] = group[j].hammer

    def _set_state(self, j: int, state: np.ndarray) -> None:
        """World j's state rows from a full-physics state vector."""
        d = self._scratch
        mujoco.mj_setState(self.models[0], d, state, FULLPHYSICS)
        for f, row in self._rows:
            row[j] = getattr(d, f)

    def impulse(self, j: int, imp) -> None:
        """A hammer tap on world j: the plant's own impulse on its scratch ``MjData``."""
        p = self.group[j]
        d = p.plant.data
        for f, row in self._rows:
            getattr(d, f)[...] = row[j]
        p.plant.apply_hda_impulse(imp.amp, imp.axis, imp.at_m)
        self.qvel[j] = d.qvel  # the batch sees the new velocity and recomputes its stages

    def command(self, k: int, current_a) -> None:
        ctrl = self.ctrl
        ctrl[:, self.ivcm] = current_a
        if self.drive is not None:
            ctrl[:, self.f0:self.f0 + self.nf] = self.drive[k]
        if self.hammer is not None:
            ctrl[:, self.h0:self.h0 + 3] = self.hammer[k]

    def sensors(self, on: bool) -> None:
        """Switch the sensor stage of the batch's models on or off."""
        for mdl in self.models:
            if on:
                mdl.opt.disableflags &= ~NO_SENSORS
            else:
                mdl.opt.disableflags |= NO_SENSORS

    def _steps_then_read(self, nstep: int, ids) -> None:
        self.sensors(False)
        self.batch.step(ids, nstep=nstep)
        self.sensors(True)
        self.batch.forward(ids)

    def live_ids(self):
        """The worlds still running (``None``: all): a diverged world stops, its last
        state stays, finite, for the logs."""
        return None if self.alive.all() else np.flatnonzero(self.alive)

    def advance(self) -> None:
        ids = self.live_ids()
        nstep, read = self.nstep, self.read_after
        self._steps_then_read(read, ids)
        if read < nstep:
            self.push_channel()
            self._steps_then_read(nstep - read, ids)
        elif not self.pass_through:
            self.push_channel()
