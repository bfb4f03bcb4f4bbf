"""The analog ADCS path at the physics rate: a stepper for the run kernel.

``adcs.path = "analog"`` (``docs/compensators.md``): the digital servo's current command
``s_k`` is held over each servo period, while the accelerometer pair's HDA angular
acceleration, through the sensor filter realised in analog, is summed into the
current amplifier continuously, and the amplifier's current loop (first order,
``actuator.current_loop_bandwidth_hz``; ``inf``: an ideal current source) drives the
coil. The analytic counterpart is :mod:`adcs_mj.analytic.hybrid`.

Per physics step ``[t_n, t_n + h)`` of every world:

1. ``mj_forward`` at ``t_n`` with the coil current of the step before, ``i_(n-1)``,
   gives the pair's reading ``theta_m,n = (1 + e) (a_A - a_B) / s``;
2. the reading without the coil's own share, ``a_n = theta_m,n + c i_(n-1)``, with
   ``c`` MuJoCo's coupling of the measured signal to the coil current (measured once on
   the model, ``-d theta_m / d i``): in the analog loop the coil current depends on the
   acceleration it causes, an algebraic loop with an ideal amplifier and a stiff one
   with a fast current loop, which this solves exactly instead of lagging it a step;
3. the analog states (filter, current) advance over the step by the exact solution of
   their linear ODE driven by ``a(t) = a_n + sigma (t - t_n)`` (``sigma`` the backward
   slope of ``a``) and ``s_k``, with the coupling ``-c i(t)`` inside it; the step's
   coil current is their mean current over the step, clipped at
   ``servo.current_limit_a``;
4. MuJoCo integrates the step with that current held (``mj_forwardSkip`` from the
   acceleration stage, then ``mj_RungeKutta``, bit-identical to ``mj_step``).

Holding the step's mean current, and the linear model of ``a``, err by ``O(h^2)`` per
unit time: the results converge to the hybrid loop as ``h -> 0`` (tested). A step
change of the frame drive or the hammer force at a sample instant does not enter the
slope: the slope is taken with the previous inputs, the value with the new ones.

The steppers have the batched interface (``(N,)`` measurements, ``n_worlds = N`` even
for one drive). One world advances with Python floats on its own ``MjData``
(:class:`AnalogWorld`); several advance together on a :class:`mujoco.batch.Batch`, their
analog states as ``(N,)`` arrays (:class:`AnalogBatch`), in the same floating-point
operations: world i of a batch equals its single run bit for bit.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from scipy.linalg import expm

from adcs_mj.accel_pair import angular_acceleration
from adcs_mj.analytic.loop import resolve_filter
from adcs_mj.errors import ScenarioError
from adcs_mj.simulation.stepper import (
    FULLPHYSICS,
    NO_SENSORS,
    STAGE_VEL,
    DriveIO,
    warning_text,
)
from adcs_mj.simulation.worlds import BatchWorlds

ACC = int(mujoco.mjtStage.mjSTAGE_ACC)  # an int: pybind converts an enum per call

__all__ = ["AnalogWorld", "AnalogBatch", "ScalarAsVector", "analog_step_coefficients",
           "analog_stepper", "check_analog_run", "measured_coupling", "step_functions"]



def analog_step_coefficients(cfg, gain: float, filter, coupling: float, h: float):
    """One physics step of the analog path's states, in closed form.

    The states ``z = [x_f (filter), (i: the coil current, finite bandwidth)]`` obey

    .. math::

        \\dot x_f = A_f x_f + B_f (a - c i), \\qquad
        i_{cmd} = s + g (C_f x_f + D_f (a - c i)), \\qquad
        \\dot i = w_b (i_{cmd} - i)\\ \\ (w_b = \\infty:\\ i = i_{cmd})

    with ``g = K_amp L Q``, ``a`` the measured acceleration without the coil's share
    (rad/s^2) and ``s`` the servo's command (A). Over a step with ``a`` linear in time
    and ``s`` held, the exact solution of this linear ODE gives

    ``z' = P [z, a_n, sigma, s]`` and the step's mean current ``i_mean = K [z, a_n, sigma, s]``.

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L, V/V.
    filter : str, float or None
        The sensor filter (realised as a continuous filter).
    coupling : float
        ``c``, rad/s^2 per A of the measured signal.
    h : float
        Physics step, s.

    Returns
    -------
    P : list of list of float
        ``nz`` rows of ``nz + 3`` coefficients.
    K : list of float
        ``nz + 3`` coefficients.
    C0 : list of float
        The coil current at the step's start, ``i(t_n) = C0 [z, a_n, sigma, s]``.
    """
    f = resolve_filter(cfg.sensor.filter if filter is None else filter,
                       damping_ratio=cfg.sensor.filter_damping_ratio)
    nf = f.nstates
    g = cfg.actuator.amplifier_a_per_v * gain * cfg.sensor.gain_v_per_rad_s2
    df = f.D[0, 0]
    wb = 2.0 * math.pi * cfg.actuator.current_loop_bandwidth_hz
    finite = math.isfinite(wb)
    nz = nf + (1 if finite else 0)
    # i = Ci z + Da a + Ds s
    if finite:
        Ci = np.zeros(nz)
        Ci[-1] = 1.0
        Da, Ds = 0.0, 0.0
    else:
        delta = 1.0 + g * df * coupling
        if abs(delta) < 1e-12:
            raise ScenarioError("gain", gain, "a gain at which the analog path's algebraic "
                                "loop is well posed")
        Ci = np.zeros(nz)
        Ci[:nf] = g * f.C[0] / delta
        Da, Ds = g * df / delta, 1.0 / delta
    Az = np.zeros((nz, nz))
    Ba, Bs = np.zeros(nz), np.zeros(nz)
    if nf:
        # x_f' = Af x_f + Bf (a - c i)
        Az[:nf, :nf] = f.A
        Az[:nf] -= coupling * np.outer(f.B[:, 0], Ci)
        Ba[:nf] = f.B[:, 0] * (1.0 - coupling * Da)
        Bs[:nf] = -coupling * f.B[:, 0] * Ds
    if finite:
        # i' = wb (s + g Cf x_f + g df (a - c i) - i)
        Az[-1, :nf] = wb * g * f.C[0]
        Az[-1, -1] = -wb * (1.0 + g * df * coupling)
        Ba[-1] = wb * g * df
        Bs[-1] = wb
    # the augmented system over [z, a, sigma, s, J = integral of z]
    n = 2 * nz + 3
    M = np.zeros((n, n))
    M[:nz, :nz] = Az
    M[:nz, nz] = Ba
    M[:nz, nz + 2] = Bs
    M[nz, nz + 1] = 1.0                 # a' = sigma
    M[nz + 3:, :nz] = np.eye(nz)        # J' = z
    E = expm(M * h)
    P = E[:nz, :nz + 3]
    J = E[nz + 3:, :nz + 3]
    # mean current: Ci J / h + Da (a_n + sigma h / 2) + Ds s
    K = Ci @ J / h
    K[nz] += Da
    K[nz + 1] += Da * h / 2.0
    K[nz + 2] += Ds
    C0 = [float(x) for x in Ci] + [float(Da), 0.0, float(Ds)]
    return [[float(x) for x in row] for row in P], [float(x) for x in K], C0


def _reading(sens, sa: int, sb: int, scale):
    """The pair's measured angular acceleration, rad/s^2 (``scale = (1 + e) / s``);
    ``sens[sa]`` a float or a row of worlds."""
    return (sens[sa] - sens[sb]) * scale


def measured_coupling(plant, state0, ctrl0) -> float:
    """``c = -d theta_m / d i`` on the model at its initial state, rad/s^2 per A.

    Two forward passes on a scratch ``MjData`` with the coil current 0 and half its
    limit (MuJoCo clamps the control to its range); the
    measured signal is affine in the controls (no contact active), so this is exact
    there, and within the mass matrix's change with the HDA angle (~1e-4) elsewhere.
    Without the sensor gain error (the caller applies ``1 + e``).
    """
    m = plant.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, state0, FULLPHYSICS)
    d.ctrl[:] = ctrl0
    sa, sb, sep = plant.accel_a_adr, plant.accel_b_adr, plant.separation_m
    step = 0.5 * float(m.actuator_ctrlrange[plant.vcm_ctrl_adr, 1]) \
        if m.actuator_ctrllimited[plant.vcm_ctrl_adr] else 1.0
    out = []
    for i in (0.0, step):
        d.ctrl[plant.vcm_ctrl_adr] = i
        mujoco.mj_forward(m, d)
        out.append(angular_acceleration(d.sensordata[sa], d.sensordata[sb], sep))
    return -(out[1] - out[0]) / step


class _AnalogDrive:
    """One world: its ``MjData``, the analog states as floats, the step's coefficients."""

    def __init__(self, p, models: dict, *, data: bool = True):
        plant = p.plant
        m = plant.model
        ms = models.get(id(m))
        if ms is None:
            ms = m.__copy__()
            ms.opt.disableflags |= NO_SENSORS
            models[id(m)] = ms
        self.m, self.ms = m, ms
        self.plant = plant
        if data:  # its own MjData (a batch holds the state rows of its worlds instead)
            self.d = mujoco.MjData(m)
            mujoco.mj_setState(m, self.d, p.state0, FULLPHYSICS)
            self.d.ctrl[:] = p.ctrl0
            mujoco.mj_forward(m, self.d)
        cfg = p.cfg
        self.h = cfg.simulation.timestep_s
        self.nstep = cfg.steps_per_sample
        self.sa, self.sb = plant.accel_a_adr, plant.accel_b_adr
        self.scale = (1.0 + cfg.sensor.gain_error) / plant.separation_m
        self.c = (1.0 + cfg.sensor.gain_error) * measured_coupling(plant, p.state0, p.ctrl0)
        # an open-loop current is the coil's: no ADCS in the amplifier then
        gain = 0.0 if p.world.scenario.open_loop is not None else float(p.gain)
        self.P, self.K, self.C0 = analog_step_coefficients(cfg, gain, p.filter, self.c,
                                                           self.h)
        self.nz = len(self.P)
        self.z = (0.0,) * self.nz
        self.advance, self.first = step_functions(self.P, self.K, self.C0)
        self.lim = cfg.servo.current_limit_a
        self.ivcm = plant.vcm_ctrl_adr
        self.i = float(p.ctrl0[self.ivcm])       # the coil current held now
        self.a_prev = None                         # a at the previous step's start
        self.s = 0.0                               # the servo's command
        self.changed = False                       # inputs or velocity changed at t_k
        self.i_first = self.i                      # the coil current at t_k

    def period(self) -> None:
        """Advance one servo period (``d`` holds a full forward at ``t_k``, old inputs)."""
        d, m, ms, h = self.d, self.m, self.ms, self.h
        c, scale = self.c, self.scale
        sa, sb, ivcm, lim, s = self.sa, self.sb, self.ivcm, self.lim, self.s
        # memoryviews: Python floats out and in, no numpy scalar per physics step
        sens, ctrl = memoryview(d.sensordata), memoryview(d.ctrl)
        forward, skip, rk4, vel = (mujoco.mj_forward, mujoco.mj_forwardSkip,
                                   mujoco.mj_RungeKutta, STAGE_VEL)
        advance = self.advance
        i = self.i
        a = (sens[sa] - sens[sb]) * scale + c * i
        sigma = 0.0 if self.a_prev is None else (a - self.a_prev) / h
        if self.changed:  # new frame drive, hammer force or an impulse: the value anew
            forward(m, d)
            a = (sens[sa] - sens[sb]) * scale + c * i
            self.changed = False
        z = self.z
        # the coil current at the sample instant, for the record
        i0 = self.first(z, a, sigma, s)
        self.i_first = min(max(i0, -lim), lim)
        for step in range(self.nstep):
            if step:
                forward(m, d)
                a_new = (sens[sa] - sens[sb]) * scale + c * i
                sigma = (a_new - a) / h
                a = a_new
            i, z = advance(z, a, sigma, s)
            if i > lim:
                i = lim
            elif i < -lim:
                i = -lim
            ctrl[ivcm] = i
            # step_from_forward, inlined: two C calls, no Python frame per step
            skip(ms, d, vel, 1)
            rk4(ms, d, 4)
        self.z, self.i, self.a_prev = z, i, a
        # the readings at the next sample instant, this period's inputs still held
        forward(m, d)


def _dot(coeffs, names) -> str:
    """``0.0 + k0*w0 + k1*w1 ...`` as Python source: summed from 0.0 left to right,
    the order of the batch's column loop (``0.0 +`` keeps a ``-0.0`` term's sign as
    there)."""
    return "(0.0" + "".join(f" + {k}*{w}" for k, w in zip(coeffs, names, strict=True)) + ")"


def step_functions(P, K, C0):
    """The step's arithmetic as two compiled Python functions of ``(z, a, sigma, s)``.

    ``advance(z, a, sigma, s) -> (i_mean, z')`` and ``first(z, a, sigma, s) -> i(t_n)``,
    ``z`` a tuple of the ``nz`` states: every product and sum of the column loops over
    ``P``, ``K``, ``C0`` in their order (bit-identical), without a loop, a list or a
    ``zip`` per physics step. The coefficients are closure cells, not literals.
    """
    nz = len(P)
    cols = [f"z{j}" for j in range(nz)] + ["a", "sigma", "s"]
    kn = [f"k{j}" for j in range(nz + 3)]
    cn = [f"c{j}" for j in range(nz + 3)]
    pn = [[f"p{r}_{j}" for j in range(nz + 3)] for r in range(nz)]
    unpack = f"    ({', '.join(cols[:nz])},) = z\n" if nz else ""
    rows = "".join(_dot(row, cols) + ", " for row in pn)
    src = (f"def make({', '.join(kn + cn + [n for row in pn for n in row])}):\n"
           f"  def advance(z, a, sigma, s):\n{unpack}"
           f"    return {_dot(kn, cols)}, ({rows})\n"
           f"  def first(z, a, sigma, s):\n{unpack}"
           f"    return {_dot(cn, cols)}\n"
           f"  return advance, first\n")
    scope: dict = {}
    exec(compile(src, "<analog step>", "exec"), scope)  # noqa: S102 - our own source
    return scope["make"](*K, *C0, *(x for row in P for x in row))


class AnalogWorld(DriveIO):
    """One world with the analog ADCS path, for :class:`~adcs_mj.simulation.engine.Engine`.

    A :class:`~adcs_mj.simulation.stepper.DriveIO` stepper with ``n_worlds = 1``
    (``(1,)`` measurements): the analog states as Python floats, the world on its own
    ``MjData`` (:class:`_AnalogDrive`).

    Parameters
    ----------
    preps : list of _Prepared
        The one world.
    channel : AccelerometerChannel
        The servo's channel (the position loop's readings; the analog path reads the
        pair itself).
    """

    def __init__(self, preps, channel):
        self.n_worlds = 1
        self.group = preps
        self.world = w = _AnalogDrive(preps[0], {})
        self.qpos, self.qvel = w.d.qpos[None, :], w.d.qvel[None, :]
        self.sens = w.d.sensordata[None, :]
        self.time = np.zeros(1)
        self.alive = np.ones(1, bool)
        # the pair is read at the period's end (the delay line is the channel's)
        self.bind_io(preps, channel, pass_through=channel.passthrough)
        self.drive, self.hammer = preps[0].drive, preps[0].hammer
        self._coil: list = []

    def world_signals(self, j: int) -> dict:
        """World j's own signals: ``coil_current_a``, the coil current (A) at each sample
        instant with the sample's command applied (the analog states' current at
        ``t_k``; the signal ``current_a`` is the servo's command ``s_k``)."""
        return {"coil_current_a": np.array(self._coil)}

    def impulse(self, j: int, imp) -> None:
        """A hammer tap: the plant's own impulse, on a scratch copy of the state."""
        w = self.world
        plant = w.plant
        m, d = plant.model, plant.data
        size = mujoco.mj_stateSize(m, FULLPHYSICS)
        buf = np.empty(size)
        mujoco.mj_getState(m, w.d, buf, FULLPHYSICS)
        mujoco.mj_setState(m, d, buf, FULLPHYSICS)
        plant.apply_hda_impulse(imp.amp, imp.axis, imp.at_m)
        mujoco.mj_getState(m, d, buf, FULLPHYSICS)
        # the readings in w.d stay those before the tap (the slope's), as no sensor saw it
        mujoco.mj_setState(m, w.d, buf, FULLPHYSICS)
        w.changed = True

    def command(self, k: int, current_a) -> None:
        w = self.world
        w.s = float(np.asarray(current_a, dtype=float).reshape(-1)[0])
        ctrl = w.d.ctrl
        if self.drive is not None:
            ctrl[list(w.plant.frame_ctrl_adr)] = self.drive[k]
            w.changed = True
        if self.hammer is not None:
            ctrl[list(w.plant.hammer_ctrl_adr)] = self.hammer[k]
            w.changed = True

    def advance(self) -> None:
        w = self.world
        if self.alive[0]:
            w.period()
        self._coil.append(w.i_first)
        self.time[0] = w.d.time
        if not self.pass_through:
            self.push_channel()

    def warned(self) -> str | None:
        return warning_text(self.world.d)


class AnalogBatch(BatchWorlds):
    """N worlds with the analog ADCS path on a :class:`mujoco.batch.Batch`, advanced
    together: per physics step one ``forward`` (the readings) and one ``step`` call
    over all worlds, the analog states as ``(N,)`` arrays.

    The same floating-point operations as :class:`_AnalogDrive`'s per world, in the
    same order (a state a world does not have is an exact zero that adds nothing):
    world i equals its single run bit for bit (tested). MuJoCo's reset of a world
    after a warning shows as its clock falling behind, as in the digital batch.
    """

    def __init__(self, preps, n_threads: int, channel):
        super().__init__(preps, n_threads, channel, pass_through=channel.passthrough)
        nw = len(preps)
        models: dict = {}
        drives = [_AnalogDrive(p, models, data=False) for p in preps]
        nz = max(len(w.P) for w in drives)
        # the coefficients per column of [z (padded to nz), a, sigma, s], (N,) each
        self.nz = nz

        def pad(row, n):  # a world's [z, a, sigma, s] coefficients on the padded columns
            return list(row[:n]) + [0.0] * (nz - n) + list(row[n:])

        self.K = np.array([pad(w.K, len(w.P)) for w in drives]).T.copy()
        self.C0 = np.array([pad(w.C0, len(w.P)) for w in drives]).T.copy()
        P = np.zeros((nz, nz + 3, nw))
        for j, w in enumerate(drives):
            for r, row in enumerate(w.P):
                P[r, :, j] = pad(row, len(w.P))
        # the step's arithmetic, the single world's with (N,) coefficient columns
        self.step_advance, self.step_first = step_functions(
            [list(P[r]) for r in range(nz)], list(self.K), list(self.C0))
        self.z = tuple(np.zeros(nw) for _ in range(nz))
        self.h = np.array([w.h for w in drives])
        self.scale = np.array([w.scale for w in drives])
        self.c = np.array([w.c for w in drives])
        self.lim = np.array([w.lim for w in drives])
        self.i = self.ctrl[:, self.ivcm].copy()  # the coil current held now, A
        self.a_prev = None
        self.s = np.zeros(nw)  # the servo's command, A
        self.changed = np.zeros(nw, bool)
        self.driven = np.array([p.drive is not None or p.hammer is not None for p in preps])
        self._coil: list = []

    def world_signals(self, j: int) -> dict:
        """As :meth:`AnalogWorld.world_signals`."""
        return {"coil_current_a": np.array([row[j] for row in self._coil])}

    def impulse(self, j: int, imp) -> None:
        super().impulse(j, imp)  # the readings stay those before the tap (the slope's)
        self.changed[j] = True

    def command(self, k: int, current_a) -> None:
        self.s = np.broadcast_to(np.asarray(current_a, dtype=float), self.s.shape).copy()
        ctrl = self.ctrl
        if self.drive is not None:
            ctrl[:, self.f0:self.f0 + self.nf] = self.drive[k]
        if self.hammer is not None:
            ctrl[:, self.h0:self.h0 + 3] = self.hammer[k]
        self.changed |= self.driven

    def _reading(self, i):
        """The pair's reading without the coil's share, ``(N,)`` rad/s^2."""
        return _reading(self.sens.T, self.sa, self.sb, self.scale) + self.c * i

    def _forward(self, ids) -> None:
        self.sensors(True)
        self.batch.forward(ids)

    def advance(self) -> None:
        ids = self.live_ids()
        h, lim, adv, step, acc = self.h, self.lim, self.step_advance, self.batch.step, ACC
        i, s, ctrl, ivcm = self.i, self.s, self.ctrl, self.ivcm
        with np.errstate(invalid="ignore", over="ignore"):  # a diverging world's NaN
            a = self._reading(i)
            sigma = np.zeros_like(a) if self.a_prev is None else (a - self.a_prev) / h
            if self.changed.any():  # new inputs or velocity: the value anew
                redo = self.changed if ids is None else self.changed & self.alive
                if redo.any():
                    self._forward(np.flatnonzero(redo))
                a = self._reading(i)
                self.changed[:] = False
            z = self.z
            # the coil current at the sample instant, for the record
            i0 = self.step_first(z, a, sigma, s)
            self._coil.append(np.minimum(np.maximum(i0, -lim), lim))
            self.sensors(True)
            for n in range(self.nstep):
                if n:  # the readings of the step before's closing forward pass
                    a_new = self._reading(i)
                    sigma = (a_new - a) / h
                    a = a_new
                i, z = adv(z, a, sigma, s)
                i = np.where(i > lim, lim, np.where(i < -lim, -lim, i))
                ctrl[:, ivcm] = i
                # mj_step, then mj_forward at the new state with this step's current
                # held: the next step's readings (and, after the last, the next sample
                # instant's) in the same call, one batch call per physics step
                step(ids, 1, acc)
        self.z, self.i, self.a_prev = z, i, a
        if not self.pass_through:
            self.push_channel()


def analog_stepper(preps, *, stepper=None, n_threads: int = 1):
    """The engine's stepper for a group of worlds with ``adcs.path = "analog"``.

    Returns
    -------
    callable
        ``stepper(preps, channel)``: one world on its ``MjData`` (:class:`AnalogWorld`),
        several on a batch of ``n_threads`` threads (:class:`AnalogBatch`).

    Raises
    ------
    ScenarioError
        For what the analog path cannot run: another stepper (a rack), an adaptive gain.
    """
    check_analog_run(rack=stepper is not None,
                     adaptive=any(p.extra.get("adaptive") for p in preps))
    if len(preps) == 1:
        return AnalogWorld
    return lambda group, channel: AnalogBatch(group, max(1, n_threads), channel)


def check_analog_run(*, rack: bool = False, adaptive: bool = False) -> None:
    """Refuse what a run with ``adcs.path = "analog"`` cannot model: a rack (another
    stepper), the adaptive gain. The engine calls it; so does a sweep's check of its
    rows, so that such a row is refused before any work, not in a worker.

    Raises
    ------
    ScenarioError
    """
    if rack:
        raise ScenarioError("adcs.path", "analog", "'digital' or 'decoupled' with this "
                            "stepper (a rack, also bench's, runs the digital ADCS paths "
                            "only)")
    if adaptive:
        raise ScenarioError("gain", "adaptive", "'opt' or a number with adcs.path = "
                            "'analog' (the self-calibrating gain adapts a digital path)")


class ScalarAsVector:
    """A one-drive controller (floats) under the batched interface of one world.

    The analog stepper presents ``(1,)`` arrays even for one drive; this hands the
    controller floats and its current back as a ``(1,)`` array, so the single-drive
    servo (or one's own controller) runs unchanged.
    """

    def __init__(self, controller):
        self._ctl = controller
        self.telemetry = tuple(getattr(controller, "telemetry", ()))

    def reset(self, *, target_tracks, n_worlds=None) -> None:
        self._ctl.reset(target_tracks=float(np.asarray(target_tracks).reshape(-1)[0]))

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        i = self._ctl.update(float(pes_tracks[0]), float(arm_velocity_rad_s[0]),
                             float(accel_a_m_s2[0]), float(accel_b_m_s2[0]))
        return np.array([float(i)])

    def per_sample_update(self):
        # its own update (the wrapped controller's fast variant would take floats)
        return self.update

    def retarget(self, worlds=None) -> None:
        self._ctl.retarget()

    def __getattr__(self, name):  # mode and the telemetry
        return getattr(self._ctl, name)
