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

The stepper has the batched interface (``(N,)`` measurements, ``n_worlds = N`` even for
one drive) and advances each world with Python floats on its own ``MjData``, in the
same operations whether it runs alone or in a batch: world i of a batch equals its
single run bit for bit.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from scipy.linalg import expm

from adcs_mj.accel_pair import angular_acceleration
from adcs_mj.analytic.loop import resolve_filter
from adcs_mj.errors import ScenarioError

__all__ = ["AnalogWorlds", "ScalarAsVector", "analog_step_coefficients", "analog_stepper",
           "check_analog_run", "measured_coupling"]

_FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)  # an int: pybind converts an enum per call
_NO_SENSORS = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)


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


def _reading(sens, sa: int, sb: int, scale: float) -> float:
    """The pair's measured angular acceleration, rad/s^2 (``scale = (1 + e) / s``)."""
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
    mujoco.mj_setState(m, d, state0, _FULLPHYSICS)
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

    def __init__(self, p, models: dict):
        plant = p.plant
        m = plant.model
        ms = models.get(id(m))
        if ms is None:
            ms = m.__copy__()
            ms.opt.disableflags |= _NO_SENSORS
            models[id(m)] = ms
        self.m, self.ms = m, ms
        self.d = mujoco.MjData(m)
        self.plant = plant
        mujoco.mj_setState(m, self.d, p.state0, _FULLPHYSICS)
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
        self.z = [0.0] * self.nz
        self.lim = cfg.servo.current_limit_a
        self.ivcm = plant.vcm_ctrl_adr
        self.i = float(self.d.ctrl[self.ivcm])   # the coil current held now
        self.a_prev = None                         # a at the previous step's start
        self.s = 0.0                               # the servo's command
        self.changed = False                       # inputs or velocity changed at t_k
        self.i_first = self.i                      # the coil current at t_k

    def period(self) -> None:
        """Advance one servo period (``d`` holds a full forward at ``t_k``, old inputs)."""
        d, m, ms, h = self.d, self.m, self.ms, self.h
        P, K, c, scale = self.P, self.K, self.c, self.scale
        sa, sb, ivcm, lim, s = self.sa, self.sb, self.ivcm, self.lim, self.s
        sens, ctrl = d.sensordata, d.ctrl
        i = self.i
        a = _reading(sens, sa, sb, scale) + c * i
        sigma = 0.0 if self.a_prev is None else (a - self.a_prev) / h
        if self.changed:  # new frame drive, hammer force or an impulse: the value anew
            mujoco.mj_forward(m, d)
            a = _reading(sens, sa, sb, scale) + c * i
            self.changed = False
        z = self.z
        for step in range(self.nstep):
            if step:
                mujoco.mj_forward(m, d)
                a_new = _reading(sens, sa, sb, scale) + c * i
                sigma = (a_new - a) / h
                a = a_new
            w = z + [a, sigma, s]
            if not step:  # the coil current at the sample instant, for the record
                i0 = 0.0
                for kc, wv in zip(self.C0, w, strict=True):
                    i0 += kc * wv
                self.i_first = min(max(i0, -lim), lim)
            i = 0.0
            for kc, wv in zip(K, w, strict=True):
                i += kc * wv
            z = [sum(pc * wv for pc, wv in zip(row, w, strict=True)) for row in P]
            if i > lim:
                i = lim
            elif i < -lim:
                i = -lim
            ctrl[ivcm] = i
            mujoco.mj_forwardSkip(ms, d, _STAGE_VEL, 1)
            mujoco.mj_RungeKutta(ms, d, 4)
        self.z, self.i, self.a_prev = z, i, a
        # the readings at the next sample instant, this period's inputs still held
        mujoco.mj_forward(m, d)


class AnalogWorlds:
    """N >= 1 worlds with the analog ADCS path, for :class:`~adcs_mj.simulation.engine.Engine`.

    Follows the batched stepper's interface (see the engine's ``stepper`` parameter):
    ``n_worlds = N``, ``(N,)`` measurements, ``state()``, ``sens``, ``time`` (each
    world's clock, s), ``command``, ``impulse``, ``advance``, ``warned``.

    Parameters
    ----------
    preps : list of _Prepared
        Worlds of one group (same time base, frame mode, control layout).
    channel : AccelerometerChannel
        The servo's channel (the position loop's readings; the analog path reads the
        pair itself).
    """

    def __init__(self, preps, channel):
        models: dict = {}
        self.group = preps
        self.worlds = [_AnalogDrive(p, models) for p in preps]
        first = preps[0]
        plant0 = first.plant
        nw = len(preps)
        self.n_worlds = nw
        self.nstep = first.cfg.steps_per_sample
        m0 = plant0.model
        self.qpos = np.empty((nw, m0.nq))
        self.qvel = np.empty((nw, m0.nv))
        self.sens = np.empty((nw, m0.nsensordata))
        self.time = np.zeros(nw)
        self.alive = np.ones(nw, bool)
        self.ia, self.iv = plant0.arm_qpos_adr, plant0.arm_dof_adr
        self.sa, self.sb = plant0.accel_a_adr, plant0.accel_b_adr
        self.ktpd = np.array([p.cfg.servo.tracks_per_rad for p in preps])
        self.target = np.array([float(p.world.scenario.target_tracks) for p in preps])
        self._copy_out()
        self.channel = channel
        self.pass_through = channel.passthrough
        sa, sb = self.sa, self.sb
        channel.reset(*(self.sens[:, i].copy() for i in (sa, sb, sa + 1, sb + 1)))
        self.drive = [p.drive for p in preps]
        self.hammer = [p.hammer for p in preps]
        self._warned = np.zeros(nw, bool)
        self._coil: list = []

    def world_signals(self, j: int) -> dict:
        """World j's own signals: ``coil_current_a``, the coil current (A) at each sample
        instant with the sample's command applied (the analog states' current at
        ``t_k``; the signal ``current_a`` is the servo's command ``s_k``)."""
        return {"coil_current_a": np.array([row[j] for row in self._coil])}

    def _copy_out(self) -> None:
        for j, w in enumerate(self.worlds):
            d = w.d
            self.qpos[j] = d.qpos
            self.qvel[j] = d.qvel
            self.sens[j] = d.sensordata
            self.time[j] = d.time

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.qpos, self.qvel

    def measure(self):
        pes = self.ktpd * self.qpos[:, self.ia] - self.target
        if self.pass_through:
            return pes, self.qvel[:, self.iv].copy(), self.sens[:, self.sa].copy(), \
                self.sens[:, self.sb].copy()
        a, b = self.channel.measure()
        return pes, self.qvel[:, self.iv].copy(), a, b

    def impulse(self, j: int, imp) -> None:
        """A hammer tap on world j: the plant's own impulse, on a scratch copy of the state."""
        w = self.worlds[j]
        plant = w.plant
        m, d = plant.model, plant.data
        size = mujoco.mj_stateSize(m, _FULLPHYSICS)
        buf = np.empty(size)
        mujoco.mj_getState(m, w.d, buf, _FULLPHYSICS)
        mujoco.mj_setState(m, d, buf, _FULLPHYSICS)
        plant.apply_hda_impulse(imp.amp, imp.axis, imp.at_m)
        mujoco.mj_getState(m, d, buf, _FULLPHYSICS)
        # the readings in w.d stay those before the tap (the slope's), as no sensor saw it
        mujoco.mj_setState(m, w.d, buf, _FULLPHYSICS)
        w.changed = True

    def command(self, k: int, current_a) -> None:
        cur = np.broadcast_to(np.asarray(current_a, dtype=float), (self.n_worlds,))
        for j, w in enumerate(self.worlds):
            w.s = float(cur[j])
            ctrl = w.d.ctrl
            drive, hammer = self.drive[j], self.hammer[j]
            if drive is not None:
                f = w.plant.frame_ctrl_adr
                ctrl[list(f)] = drive[k]
                w.changed = True
            if hammer is not None:
                ctrl[list(w.plant.hammer_ctrl_adr)] = hammer[k]
                w.changed = True

    def advance(self) -> None:
        for j, w in enumerate(self.worlds):
            if self.alive[j]:
                w.period()
                if w.d.warning.number.any():
                    self._warned[j] = True
        self._coil.append([w.i_first for w in self.worlds])
        self._copy_out()
        # a world MuJoCo warned about shows as a clock behind (the engine's reset check)
        if self.n_worlds > 1 and self._warned.any():
            self.time[self._warned] = -1.0
        if not self.pass_through:
            sa, sb = self.sa, self.sb
            self.channel.push(*(self.sens[:, i].copy() for i in (sa, sb, sa + 1, sb + 1)))

    def warned(self) -> str | None:
        if self.n_worlds == 1 and self._warned[0]:
            w = self.worlds[0]
            counts = [(mujoco.mjtWarning(i).name, int(x.number))
                      for i, x in enumerate(w.d.warning) if x.number]
            return "MuJoCo warned " + ", ".join(f"{n} x{c}" for n, c in counts)
        return None


def analog_stepper(preps, *, stepper=None):
    """The engine's stepper for a group of worlds with ``adcs.path = "analog"``.

    Raises
    ------
    ScenarioError
        For what the analog path cannot run: another stepper (a rack), an adaptive gain.
    """
    check_analog_run(rack=stepper is not None,
                     adaptive=any(p.extra.get("adaptive") for p in preps))
    return AnalogWorlds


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
