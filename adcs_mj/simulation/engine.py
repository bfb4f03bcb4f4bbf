"""The run kernel: N >= 1 drives, MuJoCo physics at its timestep, the servo at its rate.

Every simulation of the package runs here: the single-drive
:class:`~adcs_mj.simulation.simulator.Simulator` is one world of it, the batched
:class:`~adcs_mj.scale.batch.BatchSimulator` many. Per servo sample k
(``t_k = k T``, ``T = N h``; see ``docs/timing.md``):

1. log the state at ``t_k`` and take the measurements (:mod:`adcs_mj.physics.sensors`):
   track error and arm velocity at ``t_k``, the accelerometer pair as its channel
   delivers it (read at ``t_k - sensor.delay_s`` with the inputs then held);
2. apply an ideal hammer impulse due at this sample (a velocity jump no sensor sees);
3. evaluate the controller: the coil current ``u_k``;
4. hold ``u_k``, the frame drive and the hammer force for N physics steps, read the
   accelerometers at the sub-step the delay names, and end on a full ``mj_forward`` at
   ``t_{k+1}`` with the inputs still held, so that the next sample's readings (and
   logs) are those *at* ``t_{k+1}``.

One world advances on its own ``MjData`` (:class:`_OneWorld`); several on a
:class:`mujoco.batch.Batch`, one state row per world (:class:`_Worlds`). The two steppers
compute the same floating-point operations, so world i of a batch equals its single
run bit for bit (tested). Both run the physics-only model
(:func:`adcs_mj.physics.model.physics_model`).

Divergence is checked every :data:`CHECK_EVERY_SAMPLES` samples and at the end, the
same way for every world: a non-finite state, a MuJoCo warning, a track error beyond
:func:`divergence_limit_tracks` (reported at the first sample past it), a current
chattering between its limits while track following, and a track-error envelope that
keeps growing (:data:`GROWTH_WINDOWS`).
"""

from __future__ import annotations

import contextlib
import functools
import math
import operator
import re
import threading
import warnings
from dataclasses import dataclass, field

import mujoco
import mujoco.batch
import numpy as np

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.constants import MODE_DETENT, SATURATION_FRACTION
from adcs_mj.controllers.adcs import resolve_gain as _resolve_gain
from adcs_mj.errors import ScenarioError, SimulationDiverged
from adcs_mj.physics.model import physics_model, snubber_sensor_adr
from adcs_mj.physics.plant import DrivePlant, hammer_direction
from adcs_mj.physics.sensors import AccelerometerChannel, angular_acceleration, delay_split
from adcs_mj.progress import Progress
from adcs_mj.simulation.results import SimulationResult, compute_metrics
from adcs_mj.simulation.scenarios import Scenario, check_for_drive, frame_acceleration

__all__ = [
    "World",
    "Engine",
    "OpenLoopPlayer",
    "CHECK_EVERY_SAMPLES",
    "DIVERGENCE_PES_TRACKS",
    "GROWTH_WINDOWS",
    "SIGNAL_SETS",
    "METRIC_SIGNALS",
    "resolve_gain",
    "is_adaptive",
    "run_config",
    "sample_count",
    "divergence_limit_tracks",
    "likely_divergence_cause",
    "current_chatter",
]

#: A track error this many tracks beyond the seek length means the loop has lost the
#: track: unstable, or saturated by a disturbance it cannot hold (the coil current is
#: clipped, so an unstable loop shows as a bounded but huge oscillation, not as NaN).
DIVERGENCE_PES_TRACKS = 100.0
#: How many servo samples pass between two divergence checks.
CHECK_EVERY_SAMPLES = 200
#: An unstable loop that has not yet lost the track: the peak track error of this many
#: consecutive check windows (all track following) grows by at least
#: :data:`GROWTH_RATIO` each, up to at least :data:`GROWTH_FLOOR_TRACKS`. A transient
#: (shock, start-up, a seek's settling) grows for a window or two, then decays.
GROWTH_WINDOWS = 5
GROWTH_RATIO = 1.5
GROWTH_FLOOR_TRACKS = 1.0
#: Fraction of a check window's track-following samples in which the current flipping
#: sign at its limit means the loop is oscillating at the sample rate.
CHATTER_FRACTION = 0.25
#: A loop whose sampled poles reach this radius is unstable (round-off aside).
UNSTABLE_RADIUS = 1.0 + 1e-9


#: MuJoCo's time stamp in a warning's text ("... Time = 0.0012.").
_WARNING_TIME = re.compile(r"Time = ([0-9.eE+-]+?)\.?(?:\s|$)")
#: A batch checks the closed-form stability of worlds whose gain is above this many L_opt.
BATCH_CHECK_GAIN_FACTOR = 4.0


class LoopStabilityWarning(UserWarning):
    """A run's detent loop is unstable at its gain and filter (see ``docs/timing.md``)."""


@functools.lru_cache(maxsize=4096)
def detent_pole_radius(cfg: DriveConfig, gain: float, filter) -> float:
    """Largest ``|z|`` of the drive's sampled detent loop with ADCS (frame states left out).

    The closed form of :func:`adcs_mj.analytic.sampled_closed_loop_poles`, cached per
    drive, gain and filter: a run checks its own loop before it starts.
    """
    from adcs_mj.analytic import sampled_closed_loop_poles

    return float(np.abs(sampled_closed_loop_poles(cfg, gain, filter)).max())


#: What a run records: ``"all"`` (every signal) or ``"metrics"`` (only what
#: :func:`~adcs_mj.simulation.results.compute_metrics` needs).
SIGNAL_SETS = ("all", "metrics")
#: The signals kept with ``signals="metrics"``.
METRIC_SIGNALS = ("time_s", "pes_tracks", "current_a", "mode", "hda_theta_rad")

_FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)  # an int: pybind converts an enum per call
_NO_SENSORS = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
#: The ``MjData`` fields of a full-physics state (``mjSTATE_FULLPHYSICS``), as a batch
#: binds them.
_STATE_FIELDS = ("time", "qpos", "qvel", "act", "history", "mocap_pos", "mocap_quat",
                 "plugin_state")


# -- MuJoCo's own warnings ---------------------------------------------------------------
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


# -- a world and its set-up ------------------------------------------------------------
@dataclass(frozen=True)
class World:
    """One drive of a run: what it is, what happens to it, its compensation and seed.

    Attributes
    ----------
    cfg : DriveConfig
        The drive.
    scenario : Scenario
        What happens to it.
    gain : float, "opt" or "adaptive"
        ADCS gain L (``"opt"``: this drive's ``L_opt``; ``"adaptive"``: starts from
        ``L_opt`` and calibrates itself, :mod:`adcs_mj.controllers.adaptive`).
    filter : str, float or None
        ADCS sensor filter (``"none"``, ``"lp200"``, ``"lp400"`` or a corner in Hz);
        ``None`` (default) takes the configuration's ``sensor.filter``.
    seed : int
        Seed of the sensor-noise streams.
    """

    cfg: DriveConfig
    scenario: Scenario
    gain: float | str = "opt"
    filter: str | float | None = None
    seed: int = 0


def resolve_gain(cfg: DriveConfig, gain) -> float:
    """The ADCS gain L as a number: ``"opt"`` is the drive's ``L_opt``, ``0`` turns ADCS off.

    Accepts strings too (``"0.0004"``, as a command line gives them). ``"adaptive"``
    gives the gain an adaptive run starts from, the nominal ``L_opt``.

    Raises
    ------
    ScenarioError
        Naming ``gain`` if it is neither ``"opt"``, ``"adaptive"`` nor a finite number >= 0.
    """
    if is_adaptive(gain):
        gain = "opt"
    if isinstance(gain, str) and gain != "opt":
        try:
            gain = float(gain)
        except ValueError:
            raise ScenarioError("--gain", gain,
                                "'opt', 'adaptive', 0 or a finite number >= 0") from None
    return _resolve_gain(cfg, gain)


def is_adaptive(gain) -> bool:
    """Whether a gain option asks for the self-calibrating gain (``"adaptive"``)."""
    return isinstance(gain, str) and gain == "adaptive"


def run_config(cfg: DriveConfig, scenario: Scenario) -> DriveConfig:
    """The configuration a run uses: an open-loop current may exceed the servo's limit.

    The bang-bang amplitude of :func:`~adcs_mj.simulation.scenarios.windup` is let
    through the actuator by raising ``servo.current_limit_a`` to it; a scenario's
    ``snubbers`` (``"on"``/``"off"``) sets ``snubber.mode``.
    """
    if scenario.open_loop is not None:
        need = scenario.open_loop.amp_a
        if need > cfg.servo.current_limit_a:
            return with_overrides(cfg, {"servo.current_limit_a": need})
    # a scenario's snubber switch (shock --snubbers) overrides the drive's [snubber] mode
    if scenario.snubbers is not None and scenario.snubbers != cfg.snubber.mode:
        return with_overrides(cfg, {"snubber.mode": scenario.snubbers})
    return cfg


def sample_count(cfg: DriveConfig, scenario: Scenario) -> int:
    """Number of servo samples of a run, ``round(duration * rate)``.

    Raises
    ------
    ScenarioError
        If the run is shorter than one servo period.
    """
    n = int(round(scenario.duration_s * cfg.servo.sample_rate_hz))
    if n < 1:
        raise ScenarioError("duration_s", scenario.duration_s,
                            f"at least one servo period ({cfg.servo.sample_period_s:g} s)")
    # the library refuses what cannot fit, as the command line does (adcs_mj.budget)
    from adcs_mj.budget import (
        BYTES_PER_SAMPLE,
        MEMORY_SHARE,
        available_memory_bytes,
        human_bytes,
    )

    need, avail = n * BYTES_PER_SAMPLE, available_memory_bytes()
    if need > MEMORY_SHARE * avail:
        fits = MEMORY_SHARE * avail / BYTES_PER_SAMPLE / cfg.servo.sample_rate_hz
        raise ScenarioError("duration_s", scenario.duration_s,
                            f"a run that fits in memory: {human_bytes(need)} needed, "
                            f"{human_bytes(avail)} available (at most ~{fits:.3g} s of "
                            "simulated time)")
    return n


def _impulse_sample(cfg: DriveConfig, scenario: Scenario, imp, n_samples: int) -> int:
    """The servo sample a hammer tap starts at: the first at or after its time."""
    k = int(math.ceil(imp.time_s / cfg.servo.sample_period_s - 1e-9))
    if not 0 <= k < n_samples:
        raise ScenarioError("impulse time", imp.time_s,
                            f"a time within the run (0 to {scenario.duration_s:g} s)")
    return k


def _ideal_impulses(cfg: DriveConfig, scenario: Scenario, n_samples: int) -> dict[int, list]:
    """Ideal hammer impulses (contact 0) by the servo sample they are applied at."""
    out: dict[int, list] = {}
    for imp in scenario.impulses:
        k = _impulse_sample(cfg, scenario, imp, n_samples)
        if imp.contact_s == 0.0:
            out.setdefault(k, []).append(imp)
    return out


def _hammer_forces(cfg: DriveConfig, scenario: Scenario, n_samples: int) -> np.ndarray | None:
    """Controls of the hammer motors per sample, shape (n, 3); None if no finite-contact tap.

    Columns ``hammer_fx`` (N), ``hammer_fy`` (N), ``hammer_tz`` (N m): each tap's held
    half-sine (:meth:`~adcs_mj.simulation.scenarios.HDAImpulse.force_samples`) from its
    sample on, along :func:`~adcs_mj.physics.plant.hammer_direction`; taps add up.
    """
    taps = [imp for imp in scenario.impulses if imp.contact_s != 0.0]
    if not taps:
        return None
    period = cfg.servo.sample_period_s
    out = np.zeros((n_samples, 3))
    for imp in taps:
        k = _impulse_sample(cfg, scenario, imp, n_samples)
        f = imp.force_samples(period)
        if k + len(f) > n_samples:
            raise ScenarioError("--contact-ms", imp.contact_s * 1e3,
                                f"a contact that ends within the run (the tap at "
                                f"{k * period:g} s, run length {scenario.duration_s:g} s)")
        out[k:k + len(f)] += np.outer(f, hammer_direction(imp.axis, imp.at_m))
    return out


def divergence_limit_tracks(scenario: Scenario) -> float:
    """|PES| beyond which a run has lost the track (infinite open loop: the arm travels)."""
    if scenario.open_loop is not None:
        return math.inf
    if scenario.pes_limit_tracks is not None:  # a non-operating shock may throw the heads far
        return scenario.pes_limit_tracks
    return DIVERGENCE_PES_TRACKS + abs(float(scenario.target_tracks))


@dataclass
class _Prepared:
    """One world, resolved: run configuration, plant, time base, inputs, initial state."""

    index: int
    world: World
    cfg: DriveConfig
    gain: float
    filter: str | float
    plant: DrivePlant
    n_samples: int
    t_s: np.ndarray
    drive: np.ndarray | None
    impulses: dict
    hammer: np.ndarray | None
    state0: np.ndarray
    sens0: np.ndarray
    ctrl0: np.ndarray
    extra: dict = field(default_factory=dict)


class _PlantCache:
    """One physics-only plant per distinct drive, frame mode and hammer motors."""

    def __init__(self):
        self._plants: dict = {}

    def get(self, cfg: DriveConfig, frame: str, hammer: bool) -> DrivePlant:
        key = (cfg, frame, hammer)
        plant = self._plants.get(key)
        if plant is None:
            plant = DrivePlant.from_model(physics_model(cfg, frame, hammer=hammer))
            plant.cfg = cfg
            self._plants[key] = plant
        return plant


def _check_seed(name: str, seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ScenarioError(name, seed, "an integer >= 0")
    return int(seed)


def prepare(index: int, world: World, plants: _PlantCache) -> _Prepared:
    """Resolve one world: gain, filter, samples, inputs; reset its plant and record t = 0.

    The plant goes to its ``rest`` keyframe; a moving frame gets the initial velocity
    that makes a sine a pure sinusoid; ``mj_forward`` makes the readings valid at t = 0.
    """
    cfg = run_config(world.cfg, world.scenario)
    scn = check_for_drive(world.scenario, cfg)  # what the CLI checks, the library checks
    gain = resolve_gain(cfg, world.gain)
    filt = cfg.sensor.filter if world.filter is None else world.filter
    n = sample_count(cfg, scn)
    t_s = np.arange(n) * cfg.servo.sample_period_s
    hammer = _hammer_forces(cfg, scn, n)  # checked before any work
    impulses = _ideal_impulses(cfg, scn, n)
    # the hammer motors only when a tap needs them (they cost ~5-10 % per step)
    plant = plants.get(cfg, scn.frame, hammer is not None)
    m, d = plant.model, plant.data
    plant.reset()
    drive = None
    if scn.frame_motion:
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        dofs = list(plant.frame_dof_adr)
        # the force that gives the whole assembly the commanded acceleration
        drive = frame_acceleration(scn, t_s) * np.diag(full)[dofs][None, :]
        d.qvel[dofs] = sum(mo.initial_velocity() for mo in scn.frame_motion)
        mujoco.mj_forward(m, d)
    state0 = np.empty(mujoco.mj_stateSize(m, _FULLPHYSICS))
    mujoco.mj_getState(m, d, state0, _FULLPHYSICS)
    return _Prepared(index, world, cfg, gain, filt, plant, n, t_s, drive, impulses, hammer,
                     state0, d.sensordata.copy(), d.ctrl.copy(),
                     extra={"adaptive": is_adaptive(world.gain)})


# -- controllers the engine supplies -----------------------------------------------------
class OpenLoopPlayer:
    """Plays prescribed coil currents (the idealised bang-bang seek): no feedback.

    Parameters
    ----------
    current_a : ndarray, shape (n,) or (n, N)
        Current for every servo sample (and world), A.
    """

    telemetry = ()

    def __init__(self, current_a: np.ndarray):
        self._current = np.asarray(current_a, dtype=float)
        self._k = 0
        self._scalar = self._current.ndim == 1
        self.mode = -1.0 if self._scalar else np.full(self._current.shape[1], -1.0)

    def reset(self, *, target_tracks=0.0, n_worlds=None) -> None:
        """Restart the sequence."""
        self._k = 0

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        """The next sample's current, A."""
        i = self._current[self._k]
        self._k += 1
        return float(i) if self._scalar else i


def _default_controller(preps: list[_Prepared], *, vector: bool = False):
    from adcs_mj.controllers.adaptive import AdaptiveDriveServo
    from adcs_mj.controllers.servo import DriveServo

    adaptive = {bool(p.extra.get("adaptive")) for p in preps}
    if len(adaptive) > 1:
        raise ScenarioError("gain", [p.world.gain for p in preps],
                            "one kind of gain per batch group: all adaptive or none")
    cls = AdaptiveDriveServo if adaptive.pop() else DriveServo
    supervised = {p.cfg.adcs.supervisor for p in preps}
    if len(supervised) > 1:
        raise ScenarioError("adcs.supervisor", sorted(supervised),
                            "one supervisor setting per batch group")
    if supervised.pop() == "on":  # the feed watched and faded (docs/faults.md)
        if cls is AdaptiveDriveServo:
            raise ScenarioError("gain", "adaptive", "a fixed gain with adcs.supervisor = 'on'")
        from adcs_mj.controllers.supervisor import SupervisedDriveServo as cls
    if len(preps) == 1 and not vector:
        p = preps[0]
        return cls(p.cfg, gain=p.gain, filter=p.filter)
    return cls.for_worlds([p.cfg for p in preps], gain=[p.gain for p in preps],
                          filter=[p.filter for p in preps])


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
        ``d`` holds a full forward at this state (RK4 only): the first step redoes only
        the acceleration stage with the new controls, bit-identical to ``mj_step``.
    push : callable
        Hands the readings in ``d.sensordata`` to the accelerometer channel.
    push_at_end : bool
        Whether readings taken at the period's end are pushed (not when the servo reads
        MuJoCo's buffer directly).
    """
    done = 0
    if reuse_forward:
        mujoco.mj_forwardSkip(ms, d, _STAGE_VEL, 1)
        mujoco.mj_RungeKutta(ms, d, 4)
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


# -- steppers: one world on its MjData, many on a batch -------------------------------------
class _OneWorld:
    """One world on its own ``MjData``; measurements as Python floats."""

    def __init__(self, p: _Prepared, channel: AccelerometerChannel):
        plant = p.plant
        self.plant = plant
        self.m, self.d = plant.model, plant.data
        m, d = self.m, self.d
        # the steps between two readings run on a copy without the sensor stage (a fifth
        # of a step's work); the same MjData serves both (same layout)
        ms = getattr(plant, "_stepping_model", None)
        if ms is None:
            ms = m.__copy__()
            ms.opt.disableflags |= _NO_SENSORS
            plant._stepping_model = ms
        self.ms = ms
        # reusing the sample's forward as the first stage holds for RK4 only
        self.rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        mujoco.mj_setState(m, d, p.state0, _FULLPHYSICS)
        d.ctrl[:] = p.ctrl0
        mujoco.mj_forward(m, d)
        self.n_worlds = None
        self.nstep = p.cfg.steps_per_sample
        self.read_after = self.nstep - delay_split(p.cfg)[1]
        self.channel = channel
        # no delay line, gain error or noise, read at the sample: take MuJoCo's buffer
        self.pass_through = channel.passthrough and self.read_after == self.nstep
        sd, sa, sb = d.sensordata, plant.accel_a_adr, plant.accel_b_adr
        # component 1 of each accelerometer: the in-plane axis across its sensing axis
        channel.reset(sd[sa], sd[sb], sd[sa + 1], sd[sb + 1])
        self.perp = channel.needs_transverse
        self.qmv, self.vmv = memoryview(d.qpos), memoryview(d.qvel)
        self.smv, self.cmv = memoryview(d.sensordata), memoryview(d.ctrl)
        self.ia, self.iv = plant.arm_qpos_adr, plant.arm_dof_adr
        self.sa, self.sb = plant.accel_a_adr, plant.accel_b_adr
        self.ivcm = plant.vcm_ctrl_adr
        self.ktpd = p.cfg.servo.tracks_per_rad
        self.target = float(p.world.scenario.target_tracks)
        self.fresh = True  # d holds a full forward at the current state and time
        self.drive = p.drive
        if p.drive is not None:
            f0, nf = plant.frame_ctrl_adr[0], len(plant.frame_ctrl_adr)
            if tuple(plant.frame_ctrl_adr) != tuple(range(f0, f0 + nf)):
                raise RuntimeError("the frame motors' controls must be contiguous")
            self.dmv = memoryview(np.ascontiguousarray(p.drive, dtype=float).reshape(-1))
            self.f0, self.f1, self.nf = f0, f0 + nf, nf
        self.hammer = p.hammer
        if p.hammer is not None:
            h0 = plant.hammer_ctrl_adr[0]
            if tuple(plant.hammer_ctrl_adr) != (h0, h0 + 1, h0 + 2):
                raise RuntimeError("the hammer motors' controls must be contiguous")
            self.hmv = memoryview(np.ascontiguousarray(p.hammer, dtype=float).reshape(-1))
            self.h0, self.h1 = h0, h0 + 3

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.d.qpos, self.d.qvel

    def measure(self):
        q, s = self.qmv, self.smv
        pes = self.ktpd * q[self.ia] - self.target
        if self.pass_through:
            return pes, self.vmv[self.iv], s[self.sa], s[self.sb]
        a, b = self.channel.measure()
        return pes, self.vmv[self.iv], a, b

    def impulse(self, j: int, imp) -> None:
        self.plant.apply_hda_impulse(imp.amp, imp.axis, imp.at_m)
        self.fresh = False  # the velocity stage no longer matches qvel

    def command(self, k: int, current_a) -> None:
        cmv = self.cmv
        cmv[self.ivcm] = current_a
        if self.drive is not None:
            nf = self.nf
            cmv[self.f0:self.f1] = self.dmv[k * nf:(k + 1) * nf]
        if self.hammer is not None:
            cmv[self.h0:self.h1] = self.hmv[k * 3:k * 3 + 3]

    def advance(self) -> None:
        step_period(self.m, self.ms, self.d, self.nstep, self.read_after,
                    reuse_forward=self.fresh and self.rk4, push=self._push,
                    push_at_end=not self.pass_through)
        self.fresh = self.rk4

    def _push(self) -> None:
        s, sa, sb = self.smv, self.sa, self.sb
        if self.perp:
            self.channel.push(s[sa], s[sb], s[sa + 1], s[sb + 1])
        else:
            self.channel.push(s[sa], s[sb])

    def warned(self) -> str | None:
        if self.d.warning.number.any():
            return "MuJoCo warned " + ", ".join(f"{n} x{c}" for n, c in self.plant.warnings())
        return None

class _Worlds:
    """Many worlds on a :class:`mujoco.batch.Batch`; measurements as ``(N,)`` arrays.

    Each world is a state row of the batch (time, positions, velocities, controls and
    the solver's warm start), stepped by the ``mj_step`` calls of :func:`step_period`
    and read by an ``mj_forward`` at the sample: the single world's operations, bit for
    bit. The steps between readings run with the sensor stage switched off on the
    batch's private model copies (their flags are read live); it is switched on for
    the forward pass that takes the readings. The batch shares one ``MjData`` per
    thread (a persistent one per world would cost MuJoCo's 13 MB arena each, and saves
    nothing with RK4, whose every step begins with a full forward pass).
    """

    def __init__(self, group: list[_Prepared], n_threads: int,
                 channel: AccelerometerChannel):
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
        self.nstep = first.cfg.steps_per_sample
        self.read_after = self.nstep - delay_split(first.cfg)[1]
        self.ia, self.iv = plant0.arm_qpos_adr, plant0.arm_dof_adr
        self.sa, self.sb = plant0.accel_a_adr, plant0.accel_b_adr
        self.ivcm = plant0.vcm_ctrl_adr
        self.ktpd = np.array([p.cfg.servo.tracks_per_rad for p in group])
        self.target = np.array([float(p.world.scenario.target_tracks) for p in group])
        # live (N, ...) views of the batch's state rows, and its readings after each call
        self.qpos, self.qvel, self.ctrl = (batch.bind(f) for f in ("qpos", "qvel", "ctrl"))
        self.time = batch.bind("time")  # s; MuJoCo's reset of a world sets its clock back
        self._scratch = mujoco.MjData(m0)
        self._rows = [(f, batch.bind(f)) for f in _STATE_FIELDS
                      if np.size(getattr(self._scratch, f))]
        for j, p in enumerate(group):
            self._set_state(j, p.state0)
        self.ctrl[:] = np.stack([p.ctrl0 for p in group])
        # bound before the first call: a derived field is filled by the calls after it
        self.sens = batch.bind("sensordata")
        self.batch.forward()
        self.channel = channel
        self.pass_through = channel.passthrough and self.read_after == self.nstep
        sa, sb = self.sa, self.sb
        channel.reset(*(self.sens[:, i].copy() for i in (sa, sb, sa + 1, sb + 1)))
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
        mujoco.mj_setState(self.models[0], d, state, _FULLPHYSICS)
        for f, row in self._rows:
            row[j] = getattr(d, f)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.qpos, self.qvel

    def measure(self):
        pes = self.ktpd * self.qpos[:, self.ia] - self.target
        if self.pass_through:  # the ideal channel: MuJoCo's readings at the sample
            return pes, self.qvel[:, self.iv], self.sens[:, self.sa], self.sens[:, self.sb]
        a, b = self.channel.measure()
        return pes, self.qvel[:, self.iv], a, b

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

    def _sensors(self, on: bool) -> None:
        for mdl in self.models:
            if on:
                mdl.opt.disableflags &= ~_NO_SENSORS
            else:
                mdl.opt.disableflags |= _NO_SENSORS

    def _steps_then_read(self, nstep: int, ids) -> None:
        self._sensors(False)
        self.batch.step(ids, nstep=nstep)
        self._sensors(True)
        self.batch.forward(ids)

    def advance(self) -> None:
        # a world that has diverged stops: its last state stays, finite, for the logs
        ids = None if self.alive.all() else np.flatnonzero(self.alive)
        nstep, read = self.nstep, self.read_after
        self._steps_then_read(read, ids)
        if read < nstep:
            self._push(self.sens)
            self._steps_then_read(nstep - read, ids)
        elif not self.pass_through:
            self._push(self.sens)

    def _push(self, sens: np.ndarray) -> None:
        sa, sb = self.sa, self.sb
        self.channel.push(*(sens[:, i].copy() for i in (sa, sb, sa + 1, sb + 1)))

    def warned(self) -> str | None:
        return None  # per world: a reset clock (see Engine._check)


# -- the engine --------------------------------------------------------------------------
class Engine:
    """Advance one group of compatible worlds through their runs (the one per-sample loop).

    Parameters
    ----------
    preps : list of _Prepared
        Worlds sharing a time base (rate, steps per sample, samples), a frame mode, a
        control layout, the accelerometer delay, and open or closed loop.
    controller : object, optional
        A :class:`~adcs_mj.controllers.protocol.Controller` (one world only); default the
        drive's servo with ADCS (or the scenario's open-loop current).
    n_threads : int
        Threads of a batch of several worlds (the caller's included).
    signals : {"all", "metrics"}
    on_diverge : {"raise", "record"}
        A diverging world raises :class:`SimulationDiverged`, or is recorded while the
        others go on.
    name_worlds : bool
        Name the world (its index in the batch) in a raised divergence.
    progress : Progress, optional
    stepper : callable, optional
        ``stepper(preps, channel)`` returns the stepper to use instead of one world on
        its ``MjData`` or many on a batch (a rack: N drives in one ``MjData``,
        :mod:`adcs_mj.simulation.rack`). It follows the batched stepper's interface
        (``(N,)`` measurements, ``n_worlds = N`` even for one drive, ``time``: each
        world's clock, s), and so do the
        channel and the default servo it is given.

    Notes
    -----
    A world whose ``extra["targets"]`` holds ``((k, target_tracks), ...)`` (sample
    indices increasing) gets a new target at each sample k, before its measurements:
    the stepper's ``target`` changes and the controller's ``retarget`` re-enters seek
    mode. Its track error, checks and signals then follow the target in effect at each
    sample (signal ``target_tracks``). A stepper with ``due_targets(k)`` starts targets
    itself (a rack's queued requests, ``extra["queue"]``): it returns the
    ``[(world, target), ...]`` to start at sample k, handled the same way.
    """

    def __init__(self, preps: list[_Prepared], *, controller=None, n_threads: int = 1,
                 signals: str = "all", on_diverge: str = "raise", name_worlds: bool = False,
                 progress: Progress | None = None, stepper=None):
        self.preps = preps
        self.name_worlds = name_worlds
        self.signals = signals
        self.on_diverge = on_diverge
        self.progress = progress
        seeds = [int(p.world.seed) for p in preps]
        analog = preps[0].cfg.adcs.path == "analog"
        if analog:  # the ADCS in the amplifier, per physics step (docs/compensators.md)
            from adcs_mj.simulation.analog import ScalarAsVector, analog_stepper

            stepper = analog_stepper(preps, stepper=stepper)
        scalar = len(preps) == 1 and stepper is None
        channel = AccelerometerChannel(preps[0].cfg if scalar else [p.cfg for p in preps],
                                       seeds[0] if scalar else seeds)
        scn0 = preps[0].world.scenario
        if scn0.open_loop is not None:
            cur = [p.world.scenario.open_loop.current(p.t_s) for p in preps]
            self.ctl = OpenLoopPlayer(cur[0] if len(preps) == 1
                                      else np.ascontiguousarray(np.column_stack(cur)))
            self.controller_name = "OpenLoopController"
        elif controller is not None:
            self.ctl = ScalarAsVector(controller) if analog else controller
            self.controller_name = type(controller).__name__
        else:
            self.ctl = _default_controller(preps, vector=not scalar)
            self.controller_name = type(self.ctl).__name__
        # the drive's own servo: its detent loop is known in closed form, so a gain above
        # the digital stability limit is said before the run, not found after it
        self._radius = np.ones(len(preps))
        if self.controller_name in ("DriveServo", "AdaptiveDriveServo", "SupervisedDriveServo"):
            for j, p in enumerate(preps):
                # ~30 ms a drive: a batch (Monte Carlo of many drives) checks only gains
                # near the lowest digital limit (8.3 L_opt unfiltered), one drive always
                if len(preps) > 1 and p.gain < BATCH_CHECK_GAIN_FACTOR * p.cfg.l_opt:
                    continue
                try:
                    self._radius[j] = detent_pole_radius(p.cfg, float(p.gain), p.filter)
                except (ValueError, np.linalg.LinAlgError):  # no closed form: say nothing
                    continue
                if self._radius[j] >= UNSTABLE_RADIUS:
                    warnings.warn(_unstable_text(p, self._radius[j]) + "; the run may diverge",
                                  LoopStabilityWarning, stacklevel=3)
                elif p.extra.get("adaptive"):  # the adaptation's bound, at the true sensor
                    lmax = float(np.broadcast_to(self.ctl.max_gain, (len(preps),))[j])
                    r = detent_pole_radius(p.cfg, lmax, p.filter)
                    if r >= UNSTABLE_RADIUS:
                        warnings.warn(f"the adaptive gain's bound L_max = {lmax:.4g} is beyond "
                                      f"the loop's stability limit (|z| = {r:.6g}); the run "
                                      "may diverge if it gets there",
                                      LoopStabilityWarning, stacklevel=3)
        if stepper is not None:
            self.stepper = stepper(preps, channel)
        elif len(preps) == 1:
            self.stepper = _OneWorld(preps[0], channel)
        else:
            self.stepper = _Worlds(preps, max(1, n_threads), channel)

    def run(self) -> list[tuple]:
        """Simulate; per world ``(SimulationResult, None)`` or ``(None, SimulationDiverged)``."""
        preps, sp = self.preps, self.stepper
        nw, n = len(preps), preps[0].n_samples
        single = sp.n_worlds is None
        m0 = preps[0].plant.model
        nq, nv, ns = m0.nq, m0.nv, m0.nsensordata
        ctl = self.ctl
        ctl.reset(target_tracks=sp.target, n_worlds=sp.n_worlds)
        impulses: dict[int, list] = {}
        for j, p in enumerate(preps):
            for k, imps in p.impulses.items():
                impulses.setdefault(k, []).extend((j, imp) for imp in imps)

        full = self.signals == "all"
        # logs, one row per sample (and world); the single world writes through
        # memoryviews of flat arrays (no numpy call per sample)
        qlog = np.empty((n, nw, nq))
        vlog = np.empty((n, nw, nv)) if full or single else None
        slog = np.empty((n, nw, ns)) if full else None
        alog, blog = np.empty((n, nw)), np.empty((n, nw))  # what the servo saw
        cur_log, mode_log = np.empty((n, nw)), np.empty((n, nw))
        tele = [(name, np.empty((n, nw))) for name in getattr(ctl, "telemetry", ())]
        qpos, qvel = sp.state()
        if single:
            qv, vv = memoryview(qlog.reshape(-1)), memoryview(vlog.reshape(-1))
            sv = memoryview(slog.reshape(-1)) if full else None
            av, bv = memoryview(alog.reshape(-1)), memoryview(blog.reshape(-1))
            iv, mv = memoryview(cur_log.reshape(-1)), memoryview(mode_log.reshape(-1))
            tv = [(name, memoryview(log.reshape(-1))) for name, log in tele]
            # two telemetry values (the drive servo's) in one attrgetter call, unrolled
            tele2 = len(tv) == 2
            if tele2:
                (_, tv0), (_, tv1) = tv
                tget = operator.attrgetter(*(name for name, _ in tv))
            qmv, vmv, smv, cmv = sp.qmv, sp.vmv, sp.smv, sp.cmv
            ktpd, target, ia, iav = sp.ktpd, sp.target, sp.ia, sp.iv
            sa, sb, ivcm = sp.sa, sp.sb, sp.ivcm
            raw, chan_measure = sp.pass_through, sp.channel.measure
            # a period with the readings at its end and nothing to hand the channel
            inline = raw and sp.read_after == sp.nstep and sp.rk4
            m, ms, d, nstep = sp.m, sp.ms, sp.d, sp.nstep
            rest = nstep - 1  # the period's steps after the first
            fwd_skip, rk4, step, fwd = (mujoco.mj_forwardSkip, mujoco.mj_RungeKutta,
                                        mujoco.mj_step, mujoco.mj_forward)
            drive, hammer = sp.drive, sp.hammer
            if drive is not None:
                dmv, f0, f1, nf = sp.dmv, sp.f0, sp.f1, sp.nf
            if hammer is not None:
                hmv, h0, h1 = sp.hmv, sp.h0, sp.h1
        sens = None if single else sp.sens
        measure, command, advance = sp.measure, sp.command, sp.advance
        # a controller may name the bound method its update comes to for this run
        update = ctl.per_sample_update() if hasattr(ctl, "per_sample_update") else ctl.update
        self._saturated = np.zeros(nw, bool)
        self._peaks: list[np.ndarray] = []
        # per-world constants of the checks
        self._lim = np.array([p.cfg.servo.current_limit_a for p in preps])
        self._ktpd = np.array([p.cfg.servo.tracks_per_rad for p in preps])
        self._target = np.array([float(p.world.scenario.target_tracks) for p in preps])
        self._period = np.array([p.cfg.servo.sample_period_s for p in preps])
        errors: list = [None] * nw
        alive = np.ones(nw, bool)
        limit = np.array([divergence_limit_tracks(p.world.scenario) for p in preps])
        # new targets mid-run, by sample: [(world, target), ...]; a stepper that starts
        # them itself (a rack's queued requests, extra["queue"]) says which at each sample
        retargets: dict[int, list] = {}
        queued = getattr(sp, "due_targets", None)
        for j, p in enumerate(preps):
            # a seek starts from the track the last one went to (or from anywhere on the
            # way there, if it is cut short): its lost-track limit counts from both
            prev = self._target[j]
            for kt, tt in p.extra.get("targets", ()):
                retargets.setdefault(int(kt), []).append((j, float(tt)))
                limit[j] = max(limit[j], DIVERGENCE_PES_TRACKS + abs(tt - self._target[j]),
                               DIVERGENCE_PES_TRACKS + abs(tt - prev))
                prev = tt
            prev = self._target[j]
            for _, tt in p.extra.get("queue", ()):
                limit[j] = max(limit[j], DIVERGENCE_PES_TRACKS + abs(tt - self._target[j]),
                               DIVERGENCE_PES_TRACKS + abs(tt - prev))
                prev = tt
        self._tlog = np.empty((n, nw)) if retargets or queued else None
        if (retargets or queued) and single:
            raise ScenarioError("targets", sorted(retargets),
                                "a batched stepper (new targets mid-run are not inlined "
                                "in the single-world loop)")
        with captured_mujoco_warnings() as self._warnings:
            k = 0
            while k < n:
                start, stop = k, min(n, k + CHECK_EVERY_SAMPLES)
                if single:
                    # the hot path of every single-drive run: floats through memoryviews,
                    # the stepper's measure/command inlined (its advance is one call)
                    while k < stop:
                        qv[k * nq:(k + 1) * nq] = qmv
                        vv[k * nv:(k + 1) * nv] = vmv
                        if full:
                            sv[k * ns:(k + 1) * ns] = smv
                        pes = ktpd * qmv[ia] - target
                        vel = vmv[iav]
                        if raw:
                            a, b = smv[sa], smv[sb]
                        else:
                            a, b = chan_measure()
                        av[k], bv[k] = a, b
                        if k in impulses:
                            for j, imp in impulses[k]:
                                sp.impulse(j, imp)
                        i = update(pes, vel, a, b)
                        cmv[ivcm] = i
                        if drive is not None:
                            cmv[f0:f1] = dmv[k * nf:(k + 1) * nf]
                        if hammer is not None:
                            cmv[h0:h1] = hmv[k * 3:k * 3 + 3]
                        iv[k] = i
                        mv[k] = ctl.mode
                        if tele2:
                            tv0[k], tv1[k] = tget(ctl)
                        else:
                            for name, log in tv:
                                log[k] = getattr(ctl, name)
                        if inline and sp.fresh:  # the common period, inlined (see advance)
                            fwd_skip(ms, d, _STAGE_VEL, 1)
                            rk4(ms, d, 4)
                            if rest:
                                step(ms, d, rest)
                            fwd(m, d)
                        else:
                            advance()
                        k += 1
                else:
                    while k < stop:
                        if k in retargets:
                            self._retarget(retargets[k])
                        if queued is not None and (due := queued(k)):
                            self._retarget(due)
                        if self._tlog is not None:
                            self._tlog[k] = sp.target
                        qlog[k] = qpos
                        if full:
                            vlog[k] = qvel
                        if full:
                            slog[k] = sens
                        pes, vel, a, b = measure()
                        alog[k], blog[k] = a, b
                        if k in impulses:
                            for j, imp in impulses[k]:
                                sp.impulse(j, imp)
                        i = update(pes, vel, a, b)
                        command(k, i)
                        cur_log[k] = i
                        mode_log[k] = ctl.mode
                        for name, log in tele:
                            log[k] = getattr(ctl, name)
                        advance()
                        k += 1
                self._check(start, stop, qlog, cur_log, mode_log, limit, alive, errors)
                if not single:
                    sp.alive[:] = alive
                if self.progress is not None:
                    self.progress.advance(stop - start)
            self._check_unstable(n, qlog, alive, errors)
        out = []
        for j, p in enumerate(preps):
            if errors[j] is not None:
                out.append((None, errors[j]))
                continue
            signals = self._signals(j, p, qlog, vlog, slog, alog, blog, cur_log, mode_log,
                                    tele)
            if p.extra.get("adaptive"):
                metrics = _adaptive_metrics(p, signals, dict(tele)["adcs_gain"][:, j])
            else:
                metrics = compute_metrics(signals, p.world.scenario)
            if p.cfg.sensor.faults or p.cfg.adcs.supervisor == "on":
                from adcs_mj.simulation.fault_metrics import fault_metrics

                metrics.update(fault_metrics(p.cfg, p.t_s, signals["pes_tracks"],
                                             {name: log[:, j] for name, log in tele}))
            # array-valued results (a spectrum) go to the npz, not into the JSON record
            arrays = {k: v for k, v in metrics.items() if isinstance(v, np.ndarray)}
            metrics = {k: v for k, v in metrics.items() if k not in arrays}
            out.append((SimulationResult(p.cfg, p.world.scenario, p.gain, p.filter,
                                         int(p.world.seed), signals, metrics,
                                         controller_name=self.controller_name,
                                         arrays=arrays), None))
        return out

    def _retarget(self, due: list) -> None:
        """New targets due at this sample: the stepper measures against them, the
        controller re-enters seek mode for those worlds."""
        worlds = np.array([j for j, _ in due])
        target = self.stepper.target.copy()  # a fresh array: logs keep their own copies
        target[worlds] = [t for _, t in due]
        self.stepper.target = target
        self.ctl.retarget(worlds)

    # -- checks -------------------------------------------------------------------
    def _check(self, start, stop, qlog, cur_log, mode_log, limit, alive, errors) -> None:
        """Divergence per world over the window ``[start, stop)`` and the state after it.

        In order: track following at the current limit marks the world saturated (for
        the diagnosis); a non-finite state, a MuJoCo warning (one world: its counters;
        many: MuJoCo answers a bad acceleration by resetting the world, which shows as its
        clock falling behind), a lost track (|PES| beyond
        :func:`divergence_limit_tracks`, timed at the first sample past it), a current
        chattering between its limits, and a growing track-error envelope diverge.
        """
        sp, preps = self.stepper, self.preps
        cur, mode = cur_log[start:stop], mode_log[start:stop]
        lim, ktpd, target, period = self._lim, self._ktpd, self._target, self._period
        detent = mode == MODE_DETENT
        self._saturated |= np.any((np.abs(cur) >= SATURATION_FRACTION * lim) & detent, axis=0)
        qpos, qvel = sp.state()
        qpos, qvel = np.atleast_2d(qpos), np.atleast_2d(qvel)
        ia = preps[0].plant.arm_qpos_adr
        finite = np.all(np.isfinite(qpos), axis=1) & np.all(np.isfinite(qvel), axis=1)
        t_win = t_end = target
        if self._tlog is not None:  # targets change mid-run: the one in effect per sample
            t_win, t_end = self._tlog[start:stop], sp.target
        with np.errstate(invalid="ignore"):
            pes_win = np.abs(ktpd * qlog[start:stop, :, ia] - t_win)
            pes_end = np.abs(ktpd * qpos[:, ia] - t_end)
            peak = np.where(detent.all(axis=0), pes_win.max(axis=0), np.nan)
        self._peaks.append(peak)
        warned = sp.warned()
        if sp.n_worlds is None:
            reset = np.zeros(1, bool)
        else:
            reset = finite & (sp.time < (stop - 0.5) * period)
        for j in np.flatnonzero(alive):
            what, t = None, stop * float(period[j])
            over = np.flatnonzero(~(pes_win[:, j] <= limit[j]))
            if not finite[j]:
                what = "the state became non-finite"
                bad = np.flatnonzero(~np.all(np.isfinite(qlog[start:stop, j]), axis=1))
                if bad.size:  # the first logged sample that was
                    t = (start + int(bad[0])) * float(period[j])
            elif warned is not None or reset[j]:
                text = self._warning_text()
                if warned is not None:
                    what = warned + (f" ({text})" if text else "")
                else:
                    what = ("MuJoCo reset the world after a warning ("
                            + (text or "non-finite or huge state") + ")")
                when = _WARNING_TIME.search(text)
                if when:  # MuJoCo's own time stamp of the first warning
                    t = float(when.group(1))
            elif over.size or not pes_end[j] <= limit[j]:
                if over.size:
                    t = (start + int(over[0])) * float(period[j])
                    value = pes_win[over[0], j]
                else:
                    value = pes_end[j]
                what = f"the track error reached {value:.3g} tracks"
            else:
                what = current_chatter(cur[:, j], mode[:, j], float(lim[j]))
                if what is not None:
                    flips = _chatter_samples(cur[:, j], mode[:, j], float(lim[j]))
                    t = (start + 1 + int(flips[0])) * float(period[j])
                else:
                    what = self._growth(j)
                    if what is not None:
                        big = np.flatnonzero(pes_win[:, j] >= GROWTH_FLOOR_TRACKS)
                        t = (start + int(big[0])) * float(period[j])
            if what is None:
                continue
            p = preps[j]
            cause = likely_divergence_cause(p.cfg, p.gain, p.filter,
                                            saturated=bool(self._saturated[j]))
            err = SimulationDiverged(t, f"{what}; {cause}")
            self._diverged(j, err, errors, alive)

    def _check_unstable(self, n, qlog, alive, errors) -> None:
        """At the end of a run: an unstable loop whose error left the settle band diverged.

        Slightly beyond its limit a loop grows by a few percent per check window, too
        slowly for the window checks; its closed-form poles tell it for certain.
        """
        for j in np.flatnonzero(alive & (self._radius >= UNSTABLE_RADIUS)):
            p = self.preps[j]
            with np.errstate(invalid="ignore"):
                target = self._target[j] if self._tlog is None else self._tlog[:, j]
                pes = np.abs(self._ktpd[j] * qlog[:, j, p.plant.arm_qpos_adr] - target)
            tail = pes[-min(n, CHECK_EVERY_SAMPLES):]
            if not tail.max() > p.world.scenario.settle_tracks:
                continue
            k = int(np.argmax(pes))
            err = SimulationDiverged(
                k * float(self._period[j]),
                f"{_unstable_text(p, self._radius[j])}: the track error reached "
                f"{pes[k]:.3g} tracks and would keep growing")
            self._diverged(j, err, errors, alive)

    def _diverged(self, j: int, err: SimulationDiverged, errors: list,
                  alive: np.ndarray) -> None:
        """World j diverged: raise (naming the world in a batch), or record it and stop it."""
        if self.on_diverge == "raise":
            if not self.name_worlds:
                raise err
            raise SimulationDiverged(err.time_s, f"world {self.preps[j].index}: {err.cause}")
        errors[j] = err
        alive[j] = False

    def _warning_text(self) -> str:
        """MuJoCo's captured warnings, the first few, for a message."""
        found = list(dict.fromkeys(getattr(self, "_warnings", [])))
        more = f" and {len(found) - 3} more" if len(found) > 3 else ""
        return "; ".join(found[:3]) + more

    def _growth(self, j: int) -> str | None:
        peaks = [p[j] for p in self._peaks[-(GROWTH_WINDOWS + 1):]]
        if len(peaks) < GROWTH_WINDOWS + 1 or not np.all(np.isfinite(peaks)):
            return None
        if peaks[-1] < GROWTH_FLOOR_TRACKS:
            return None
        ratios = np.array(peaks[1:]) / np.maximum(np.array(peaks[:-1]), 1e-300)
        if np.all(ratios >= GROWTH_RATIO):
            return (f"the track error's envelope grew {float(np.prod(ratios)):.3g}-fold over "
                    f"the last {GROWTH_WINDOWS} check windows to {peaks[-1]:.3g} tracks "
                    "(the loop is unstable)")
        return None

    # -- signals ------------------------------------------------------------------
    def _signals(self, j, p, qlog, vlog, slog, alog, blog, cur_log, mode_log, tele):
        """The named signals of world j (see :class:`SimulationResult`)."""
        plant = p.plant
        scn = p.world.scenario
        ktpd = p.cfg.servo.tracks_per_rad
        target = float(scn.target_tracks) if self._tlog is None else self._tlog[:, j].copy()
        q = qlog[:, j]
        out = {"time_s": p.t_s.copy(),
               "pes_tracks": ktpd * q[:, plant.arm_qpos_adr] - target,
               "current_a": cur_log[:, j].copy(), "mode": mode_log[:, j].copy(),
               "hda_theta_rad": q[:, plant.hda_qpos_adr[2]].copy()}
        if self._tlog is not None:
            out["target_tracks"] = target
        if self.signals != "all":
            return out
        v, s = vlog[:, j], slog[:, j]
        hx, hy, _ = plant.hda_qpos_adr
        out.update({
            "hda_x_m": q[:, hx].copy(),
            "hda_y_m": q[:, hy].copy(),
            "arm_angle_rad": q[:, plant.arm_qpos_adr].copy(),
            "arm_velocity_rad_s": v[:, plant.arm_dof_adr].copy(),
            # what the servo saw (delay, gain error, noise), and MuJoCo's own readings
            "accel_a_m_s2": alog[:, j].copy(),
            "accel_b_m_s2": blog[:, j].copy(),
            "accel_a_true_m_s2": s[:, plant.accel_a_adr].copy(),
            "accel_b_true_m_s2": s[:, plant.accel_b_adr].copy(),
            # across each sensing axis, in the plane (what a transverse sensitivity reads)
            "accel_a_perp_m_s2": s[:, plant.accel_a_adr + 1].copy(),
            "accel_b_perp_m_s2": s[:, plant.accel_b_adr + 1].copy(),
        })
        out["hda_theta_dd_sensed_rad_s2"] = angular_acceleration(
            out["accel_a_m_s2"], out["accel_b_m_s2"], plant.separation_m)
        n = len(q)
        if plant.frame_qpos_adr:
            fq = list(plant.frame_qpos_adr)
            out["frame_x_m"], out["frame_y_m"], out["frame_theta_rad"] = q[:, fq].T.copy()
        else:
            out["frame_x_m"] = out["frame_y_m"] = out["frame_theta_rad"] = np.zeros(n)
        a, w = plant.frame_acc_adr, plant.frame_angacc_adr
        out["frame_accel_sensed"] = np.column_stack([s[:, a], s[:, a + 1], s[:, w + 2]])
        snub = snubber_sensor_adr(plant.model)
        if snub is not None:  # the stops' forces (N, N, N m), for the shock metrics
            out["snubber_force"] = s[:, snub].copy()
        out["qpos"] = q.copy()
        own = getattr(self.stepper, "world_signals", None)
        if own is not None:  # a stepper's own signals (the analog path's coil current)
            out.update(own(j))
        for name, log in tele:
            out[f"ctl_{name}"] = log[:, j].copy()
        out["frame_accel_cmd"] = (frame_acceleration(scn, p.t_s) if p.drive is not None
                                  else np.zeros((n, 3)))
        return out


def _adaptive_metrics(p: _Prepared, signals: dict, gain_trace: np.ndarray) -> dict:
    """An adaptive run's metrics: the steady ones over its last
    :data:`~adcs_mj.controllers.adaptive.STEADY_WINDOW_S`, then the gain's."""
    from dataclasses import replace

    from adcs_mj.controllers.adaptive import STEADY_WINDOW_S, adaptation_metrics

    scn = p.world.scenario
    if scn.steady_from_s is not None:
        last = max(scn.steady_from_s, scn.duration_s - STEADY_WINDOW_S)
        scn = replace(scn, steady_from_s=last)
    out = compute_metrics(signals, scn)
    out.update(adaptation_metrics(p.t_s, gain_trace, p.cfg, p.gain))
    return out


# -- diagnosis ---------------------------------------------------------------------------
def current_chatter(current_a: np.ndarray, mode: np.ndarray, limit_a: float) -> str | None:
    """Detect an unstable loop that the current limit keeps on track.

    A digital loop that goes unstable through a pole near z = -1 flips the coil current
    between its limits every sample; the clipped current moves the arm only hundredths
    of a track, so the track error alone never shows it.

    Parameters
    ----------
    current_a, mode : ndarray
        Commanded current (A) and controller mode over a window of samples.
    limit_a : float
        Current limit, A.

    Returns
    -------
    str or None
        A description of the chatter, or None if there is none.
    """
    if len(current_a) < 2:
        return None
    detent = mode[1:] == MODE_DETENT
    if not detent.any():
        return None
    frac = len(_chatter_samples(current_a, mode, limit_a)) / np.count_nonzero(detent)
    if frac < CHATTER_FRACTION:
        return None
    return (f"the coil current flipped between its +-{limit_a:g} A limits in {frac:.0%} of "
            "the track-following samples (an oscillation at the sample rate)")


def _unstable_text(p: _Prepared, radius: float) -> str:
    fold_s = p.cfg.servo.sample_period_s / math.log(radius)
    return (f"the detent loop is unstable at L = {float(p.gain):.4g} with filter "
            f"{p.filter!r} (a sampled pole at |z| = {radius:.6g}: the error e-folds every "
            f"{fold_s * 1e3:.3g} ms)")


def _chatter_samples(current_a: np.ndarray, mode: np.ndarray, limit_a: float) -> np.ndarray:
    """Indices ``i`` (into ``current_a[1:]``) of track-following samples whose current
    is at its limit with the sign opposite to the sample before."""
    detent = mode[1:] == MODE_DETENT
    at_limit = np.abs(current_a[1:]) >= SATURATION_FRACTION * limit_a
    flips = np.sign(current_a[1:]) != np.sign(current_a[:-1])
    return np.flatnonzero(detent & at_limit & flips)


def likely_divergence_cause(cfg: DriveConfig, gain: float, filter, *,
                            saturated: bool = False) -> str:
    """Why a run probably diverged, in words for :class:`SimulationDiverged`.

    The position loop unstable by itself (L = 0); a gain above the digital loop's
    stability limit; else, if the current sat at its limit while track following, a
    disturbance larger than the actuator can hold; else the timestep or sample rate.
    """
    from adcs_mj.analytic import sampled_closed_loop_poles, sampled_stability_limit

    try:
        servo_alone = float(np.abs(sampled_closed_loop_poles(cfg, 0.0, filter)).max())
    except Exception:  # noqa: BLE001 - the diagnosis must not hide the divergence
        servo_alone = None
    if servo_alone is not None and servo_alone > 1.0:
        return ("the position loop itself is unstable (a pole at |z| = "
                f"{servo_alone:.4g} with L = 0): check servo.detent_lead_num, "
                "servo.detent_lead_den and servo.detent_gain")
    try:
        # the digital loop's limit: unfiltered it is ~4x below the continuous one
        limit = sampled_stability_limit(cfg, filter)
    except Exception:  # noqa: BLE001 - the diagnosis must not hide the divergence
        limit = None
    if limit is not None and gain >= limit:
        return (f"the ADCS gain L = {gain:.4g} is above the digital loop's stability "
                f"limit {limit:.4g} for filter {filter!r} at "
                f"{cfg.servo.sample_rate_hz:g} Hz")
    if saturated:
        return (f"the servo saturated at its {cfg.servo.current_limit_a:g} A current limit "
                "while track following: the disturbance is larger than the actuator can "
                "hold (servo.current_limit_a)")
    return (f"the loop or integration is unstable at timestep "
            f"{cfg.simulation.timestep_s:g} s and sample rate "
            f"{cfg.servo.sample_rate_hz:g} Hz (try a smaller timestep or a lower gain)")
