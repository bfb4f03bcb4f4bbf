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

:meth:`Engine.run` is that one loop over a stepper
(:class:`~adcs_mj.simulation.stepper.Stepper`): one world on its ``MjData``
(:class:`~adcs_mj.simulation.worlds.OneWorld`), several on a :class:`mujoco.batch.Batch`
(:class:`~adcs_mj.simulation.worlds.BatchWorlds`), the analog ADCS path
(:mod:`adcs_mj.simulation.analog`) or a rack (:mod:`adcs_mj.simulation.rack`). World i
of a batch equals its single run bit for bit (tested). The divergence checks are
:mod:`adcs_mj.simulation.run_checks`, the signals :mod:`adcs_mj.simulation.signals`.
"""

from __future__ import annotations

import math
import operator
import warnings
from dataclasses import dataclass, field

import mujoco
import numpy as np

from adcs_mj.adcs_paths import path_strategy
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.controllers.gain import Gain
from adcs_mj.errors import ScenarioError
from adcs_mj.fault_table import check_faults_for_run
from adcs_mj.filter_value import Filter
from adcs_mj.physics.model import physics_model
from adcs_mj.physics.plant import DrivePlant, hammer_direction
from adcs_mj.physics.sensors import AccelerometerChannel
from adcs_mj.progress import Progress
from adcs_mj.simulation.results import SimulationResult, compute_metrics
from adcs_mj.simulation.run_checks import (  # noqa: F401 - re-exported (tests, users)
    BATCH_CHECK_GAIN_FACTOR,
    CHATTER_FRACTION,
    CHECK_EVERY_SAMPLES,
    DIVERGENCE_PES_TRACKS,
    GROWTH_FLOOR_TRACKS,
    GROWTH_RATIO,
    GROWTH_WINDOWS,
    UNSTABLE_RADIUS,
    LoopStabilityWarning,
    RunChecks,
    current_chatter,
    detent_pole_radius,
    divergence_limit_tracks,
    likely_divergence_cause,
    unstable_text,
)
from adcs_mj.simulation.scenarios import Scenario, check_for_drive, frame_acceleration
from adcs_mj.simulation.signals import (  # noqa: F401 - re-exported
    METRIC_SIGNALS,
    SIGNAL_SETS,
    RunSignals,
    adaptive_metrics,
)
from adcs_mj.simulation.stepper import (  # noqa: F401 - re-exported
    FULLPHYSICS,
    captured_mujoco_warnings,
    step_period,
)
from adcs_mj.simulation.worlds import BatchWorlds, OneWorld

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


#: The old names of the steppers and the adaptive metrics (kept for importers).
_OneWorld, _Worlds, _adaptive_metrics = OneWorld, BatchWorlds, adaptive_metrics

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
    return Gain.resolve(cfg, gain, text=True, adaptive=True, per_world=False).value


def is_adaptive(gain) -> bool:
    """Whether a gain option asks for the self-calibrating gain (``"adaptive"``)."""
    return Gain.asks_adaptive(gain)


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
            raise ScenarioError("contact_ms", imp.contact_s * 1e3,
                                f"a contact that ends within the run (the tap at "
                                f"{k * period:g} s, run length {scenario.duration_s:g} s)")
        out[k:k + len(f)] += np.outer(f, hammer_direction(imp.axis, imp.at_m))
    return out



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
            plant = DrivePlant.from_model(physics_model(cfg, frame, hammer=hammer), cfg)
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
    filt = Filter.resolve(cfg, world.filter).given  # checked here; the spec, as given
    n = sample_count(cfg, scn)
    t_s = np.arange(n) * cfg.servo.sample_period_s
    check_faults_for_run(cfg.sensor.faults, duration_s=scn.duration_s,  # never silent
                         period_s=cfg.servo.sample_period_s, open_loop=scn.open_loop is not None)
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
    state0 = np.empty(mujoco.mj_stateSize(m, FULLPHYSICS))
    mujoco.mj_getState(m, d, state0, FULLPHYSICS)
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
    if any(p.cfg.servo.kind != "source" for p in preps):  # another servo strategy
        from adcs_mj.controllers.servo_interface import make_servo

        return make_servo([p.cfg for p in preps], gains=[p.gain for p in preps],
                          filters=[p.filter for p in preps], batched=vector,
                          targets=[p.world.scenario.target_tracks for p in preps],
                          adaptive=adaptive.pop())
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


# -- the engine --------------------------------------------------------------------------
class Engine(RunChecks, RunSignals):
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
        :mod:`adcs_mj.simulation.rack`). It is a
        :class:`~adcs_mj.simulation.stepper.Stepper` with the batched interface
        (``(N,)`` measurements, ``n_worlds = N`` even for one drive, ``time``: each
        world's clock, s), and so are the channel and the default servo it is given.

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
        analog = path_strategy(preps[0].cfg.adcs.path).runs_in_amplifier
        if analog:  # the ADCS in the amplifier, per physics step (docs/compensators.md)
            from adcs_mj.simulation.analog import ScalarAsVector, analog_stepper

            stepper = analog_stepper(preps, stepper=stepper, n_threads=n_threads)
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
                    warnings.warn(unstable_text(p, self._radius[j]) + "; the run may diverge",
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
            self.stepper = OneWorld(preps[0], channel)
        else:
            self.stepper = BatchWorlds(preps, max(1, n_threads), channel)


    def run(self) -> list[tuple]:
        """Simulate; per world ``(SimulationResult, None)`` or ``(None, SimulationDiverged)``.

        One loop over the stepper's protocol for every stepper. One world of floats
        (``n_worlds is None``) logs through memoryviews of flat arrays, no numpy call
        per sample: the same loop, its logging specialised.
        """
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
        # logs, one row per sample (and world)
        qlog = np.empty((n, nw, nq))
        vlog = np.empty((n, nw, nv)) if full or single else None
        slog = np.empty((n, nw, ns)) if full else None
        alog, blog = np.empty((n, nw)), np.empty((n, nw))  # what the servo saw
        cur_log, mode_log = np.empty((n, nw)), np.empty((n, nw))
        tele = [(name, np.empty((n, nw))) for name in getattr(ctl, "telemetry", ())]
        qpos, qvel = sp.state()
        sens = sp.sens
        if single:
            # the logs written through memoryviews of flat arrays, from the MjData's own
            qv, vv = memoryview(qlog.reshape(-1)), memoryview(vlog.reshape(-1))
            sv = memoryview(slog.reshape(-1)) if full else None
            qmv, vmv, smv = memoryview(qpos), memoryview(qvel), memoryview(sens)
            av, bv = memoryview(alog.reshape(-1)), memoryview(blog.reshape(-1))
            iv, mv = memoryview(cur_log.reshape(-1)), memoryview(mode_log.reshape(-1))
            tv = [(name, memoryview(log.reshape(-1))) for name, log in tele]
            # two telemetry values (the drive servo's) in one attrgetter call, unrolled
            tele2 = len(tv) == 2
            if tele2:
                (_, tv0), (_, tv1) = tv
                tget = operator.attrgetter(*(name for name, _ in tv))
        measure, command, advance, impulse = sp.measure, sp.command, sp.advance, sp.impulse
        # a controller may name the bound method its update comes to for this run
        update = ctl.per_sample_update() if hasattr(ctl, "per_sample_update") else ctl.update
        errors: list = [None] * nw
        alive = np.ones(nw, bool)
        limit = np.array([divergence_limit_tracks(p.world.scenario) for p in preps])
        target0 = np.array([float(p.world.scenario.target_tracks) for p in preps])
        # new targets mid-run, by sample: [(world, target), ...]; a stepper that starts
        # them itself (a rack's queued requests, extra["queue"]) says which at each sample
        retargets: dict[int, list] = {}
        queued = getattr(sp, "due_targets", None)
        for j, p in enumerate(preps):
            # a seek starts from the track the last one went to (or from anywhere on the
            # way there, if it is cut short): its lost-track limit counts from both
            for key in ("targets", "queue"):
                prev = target0[j]
                for kt, tt in p.extra.get(key, ()):
                    if key == "targets":
                        retargets.setdefault(int(kt), []).append((j, float(tt)))
                    limit[j] = max(limit[j], DIVERGENCE_PES_TRACKS + abs(tt - target0[j]),
                                   DIVERGENCE_PES_TRACKS + abs(tt - prev))
                    prev = tt
        tlog = np.empty((n, nw)) if retargets or queued else None
        if tlog is not None and single:
            raise ScenarioError("targets", sorted(retargets),
                                "a batched stepper (new targets mid-run are not inlined "
                                "in the single-world loop)")
        self.start_checks(preps, tlog)
        with captured_mujoco_warnings() as self._warnings:
            k = 0
            while k < n:
                start, stop = k, min(n, k + CHECK_EVERY_SAMPLES)
                while k < stop:
                    if tlog is not None:
                        if k in retargets:
                            self._retarget(retargets[k])
                        if queued is not None and (due := queued(k)):
                            self._retarget(due)
                        tlog[k] = sp.target
                    if single:
                        qv[k * nq:(k + 1) * nq] = qmv
                        vv[k * nv:(k + 1) * nv] = vmv
                        if full:
                            sv[k * ns:(k + 1) * ns] = smv
                    else:
                        qlog[k] = qpos
                        if full:
                            vlog[k] = qvel
                            slog[k] = sens
                    pes, vel, a, b = measure()
                    if single:
                        av[k], bv[k] = a, b
                    else:
                        alog[k], blog[k] = a, b
                    if k in impulses:
                        for j, imp in impulses[k]:
                            impulse(j, imp)
                    i = update(pes, vel, a, b)
                    command(k, i)
                    if single:
                        iv[k], mv[k] = i, ctl.mode
                        if tele2:
                            tv0[k], tv1[k] = tget(ctl)
                        else:
                            for name, log in tv:
                                log[k] = getattr(ctl, name)
                    else:
                        cur_log[k], mode_log[k] = i, ctl.mode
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
                metrics = adaptive_metrics(p, signals, dict(tele)["adcs_gain"][:, j])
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
