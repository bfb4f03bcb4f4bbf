"""The batched engine: N drives simulated together, world by world equal to the Simulator.

Each world is what one :class:`~adcs_mj.simulation.simulator.Simulator` run takes -- a
drive configuration, a scenario, an ADCS gain, a sensor filter and a seed -- and the
batch returns, for world i, the signals and metrics that
``Simulator(cfg_i, scenario_i, gain=gain_i, filter=filter_i, seed=seed_i).run()``
returns, bit for bit (tested).

How
---
Worlds that can share a time base (same frame mode, servo rate, physics steps per
sample and number of samples) and a controller (same shared sensor fields, all closed
loop or all open loop) form a *group*. Per servo sample, a group

1. reads every world's measurements from the state array (track error, arm velocity,
   and the accelerometers MuJoCo computed inside the last physics step, i.e. at
   ``t_k - h``: the timing contract of ``docs/timing.md``);
2. evaluates the servo and ADCS for all worlds at once in numpy
   (:meth:`adcs_mj.controllers.servo.DriveServo.for_worlds`: one ``(N,)`` array per
   signal, per-world gains, filters, seeds, actuator and servo constants);
3. holds each world's coil current, frame drive and hammer force (a finite-contact tap)
   for N physics steps, advanced in C
   across all worlds by :class:`mujoco.rollout.Rollout` -- a thread pool kept for the
   whole run, each world with its own ``MjModel`` (the parameters differ).

Physics runs on a physics-only copy of the drive model (:func:`physics_model`): the
mechanism file without the scene (no lights, textures, cameras: it compiles ten times
faster) and without its visual geoms, whose poses MuJoCo would otherwise recompute
in every RK4 stage; with no geoms, joint limits or equality constraints left, the
constraint stage is switched off too. The bodies, inertials, joints, tendons,
actuators and sensors are the Simulator's, and so are the numbers (bit for bit,
tested); a physics step costs ~20 % less.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import mujoco
import mujoco.rollout
import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.constants import MODE_DETENT, SATURATION_FRACTION
from adcs_mj.errors import ScenarioError, SimulationDiverged
from adcs_mj.physics.model import build_spec
from adcs_mj.physics.plant import DrivePlant
from adcs_mj.progress import Progress
from adcs_mj.simulation.results import SimulationResult, compute_metrics
from adcs_mj.simulation.scenarios import Scenario
from adcs_mj.simulation.simulator import (
    CHECK_EVERY_SAMPLES,
    assemble_signals,
    current_chatter,
    divergence_limit_tracks,
    hammer_forces,
    impulse_schedule,
    likely_divergence_cause,
    resolve_gain,
    run_config,
    sample_count,
    set_initial_state,
)

__all__ = ["World", "BatchResult", "BatchSimulator", "simulate_batch", "physics_model",
           "SIGNAL_SETS", "METRIC_SIGNALS"]

#: What a batch records: ``"all"`` (every signal of the Simulator) or ``"metrics"``
#: (only what :func:`~adcs_mj.simulation.results.compute_metrics` needs).
SIGNAL_SETS = ("all", "metrics")
#: The signals kept with ``signals="metrics"``.
METRIC_SIGNALS = ("time_s", "pes_tracks", "current_a", "mode", "hda_theta_rad")

_FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS.value


def physics_model(cfg: DriveConfig, frame: str, *, hammer: bool = False) -> mujoco.MjModel:
    """The drive's model for physics alone (see the module docstring).

    Parameters
    ----------
    cfg : DriveConfig
    frame : {"rigid", "mounted"}
    hammer : bool
        Keep the hammer motors (only worlds with a finite-contact tap need them).

    Returns
    -------
    mujoco.MjModel
        No geoms; ``mjDSBL_CONSTRAINT`` set when nothing could make a constraint
        (no geoms to touch, no limited joint or tendon, no equality).
    """
    spec = build_spec(cfg, frame=frame, scene=False, hammer=hammer)
    for geom in list(spec.geoms):
        spec.delete(geom)
    model = spec.compile()
    if (model.ngeom == 0 and model.neq == 0 and not np.any(model.jnt_limited)
            and not np.any(model.tendon_limited)):
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    return model


@dataclass(frozen=True)
class World:
    """One drive of a batch: the arguments of one Simulator run.

    Attributes
    ----------
    cfg : DriveConfig
        The drive.
    scenario : Scenario
        What happens to it.
    gain : float or "opt"
        ADCS gain L (``"opt"``: this drive's ``L_opt``).
    filter : str or float
        ADCS sensor filter (``"none"``, ``"lp200"``, ``"lp400"`` or a corner in Hz).
    seed : int
        Seed of the sensor-noise streams.
    """

    cfg: DriveConfig
    scenario: Scenario
    gain: float | str = "opt"
    filter: str | float = "none"
    seed: int = 0


@dataclass(frozen=True)
class BatchResult:
    """What a batch produced, in the order of its worlds.

    Attributes
    ----------
    results : list of SimulationResult or None
        World i's result (``None`` if it diverged and divergences were recorded).
    errors : list of SimulationDiverged or None
        World i's divergence (``None`` if it finished).
    wall_time_s : float
        Wall-clock time of the whole batch, s.
    threads : int
        Threads of the rollout pool.
    physics_steps : int
        Physics steps simulated, summed over worlds.
    """

    results: list
    errors: list
    wall_time_s: float
    threads: int
    physics_steps: int = 0

    @property
    def metrics(self) -> list:
        """Metrics per world (``None`` for a diverged world)."""
        return [None if r is None else r.metrics for r in self.results]


@dataclass
class _Prepared:
    """One world, resolved: its run configuration, plant, time base and initial state."""

    index: int
    world: World
    cfg: DriveConfig
    gain: float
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


def _check_world(i: int, w) -> World:
    if not isinstance(w, World):
        raise ScenarioError(f"worlds[{i}]", w, "a World(cfg, scenario, gain, filter, seed)")
    if isinstance(w.seed, bool) or not isinstance(w.seed, (int, np.integer)) or w.seed < 0:
        raise ScenarioError(f"worlds[{i}].seed", w.seed, "an integer >= 0")
    return w


class BatchSimulator:
    """Simulate many drives together (see the module docstring).

    Parameters
    ----------
    worlds : sequence of World
        The drives.
    threads : int, optional
        Threads of the rollout pool; default ``os.cpu_count()``. 1 runs the physics on
        the calling thread.
    signals : {"all", "metrics"}
        Record every signal of the Simulator (memory: ~260 bytes per world and sample),
        or only those the metrics need (~40 bytes).
    on_diverge : {"raise", "record"}
        A diverging world raises :class:`SimulationDiverged` (naming the world), or is
        recorded in :attr:`BatchResult.errors` while the others go on.
    quiet : bool
        No progress on stderr.

    Examples
    --------
    >>> from adcs_mj.config import default_config
    >>> from adcs_mj.simulation import scenarios
    >>> cfg = default_config()
    >>> vib = scenarios.vibration("x", 80.0, 0.5, duration_s=0.02)
    >>> out = BatchSimulator([World(cfg, vib, gain=g) for g in (0.0, "opt")],
    ...                      signals="metrics").run()
    >>> [round(m["pes_peak_tracks"], 3) > 0 for m in out.metrics]
    [True, True]
    """

    def __init__(self, worlds: Sequence[World], *, threads: int | None = None,
                 signals: str = "all", on_diverge: str = "raise", quiet: bool = True):
        worlds = [_check_world(i, w) for i, w in enumerate(worlds)]
        if not worlds:
            raise ScenarioError("worlds", [], "at least one World")
        if signals not in SIGNAL_SETS:
            raise ScenarioError("signals", signals, f"one of {list(SIGNAL_SETS)}")
        if on_diverge not in ("raise", "record"):
            raise ScenarioError("on_diverge", on_diverge, "one of ['raise', 'record']")
        if threads is None:
            threads = os.cpu_count() or 1
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) \
                or threads < 1:
            raise ScenarioError("threads", threads, "an integer >= 1")
        self.worlds = worlds
        self.threads = int(threads)
        self.signals = signals
        self.on_diverge = on_diverge
        self.quiet = quiet
        self._plants: dict = {}
        self._prepared = [self._prepare(i, w) for i, w in enumerate(worlds)]
        self.groups = _group(self._prepared)

    # -- set-up -----------------------------------------------------------------
    def _plant(self, cfg: DriveConfig, frame: str, hammer: bool) -> DrivePlant:
        """One plant (model + scratch data) per distinct drive, frame mode and hammer."""
        key = (cfg, frame, hammer)
        plant = self._plants.get(key)
        if plant is None:
            plant = DrivePlant.from_model(physics_model(cfg, frame, hammer=hammer))
            plant.cfg = cfg
            self._plants[key] = plant
        return plant

    def _prepare(self, i: int, w: World) -> _Prepared:
        cfg = run_config(w.cfg, w.scenario)
        gain = resolve_gain(cfg, w.gain)
        n = sample_count(cfg, w.scenario)
        t_s = np.arange(n) * cfg.servo.sample_period_s
        hammer = hammer_forces(cfg, w.scenario, n)
        # like the Simulator: the hammer motors only for a finite-contact tap
        plant = self._plant(cfg, w.scenario.frame, hammer is not None)
        drive = set_initial_state(plant, w.scenario, t_s)
        impulses = impulse_schedule(cfg, w.scenario, n)
        m, d = plant.model, plant.data
        state0 = np.empty(mujoco.mj_stateSize(m, _FULLPHYSICS))
        mujoco.mj_getState(m, d, state0, _FULLPHYSICS)
        return _Prepared(i, w, cfg, gain, plant, n, t_s, drive, impulses, hammer, state0,
                         d.sensordata.copy(), d.ctrl.copy())

    # -- the run ----------------------------------------------------------------
    def run(self) -> BatchResult:
        """Simulate every group; results in the order of the worlds.

        Raises
        ------
        SimulationDiverged
            With ``on_diverge="raise"``, at the first world that diverges (named).
        """
        wall0 = time.perf_counter()
        results: list = [None] * len(self.worlds)
        errors: list = [None] * len(self.worlds)
        steps = 0
        total = sum(p.n_samples for g in self.groups for p in g[:1])
        progress = Progress("batch", total=total, quiet=self.quiet, min_interval_s=1.0)
        nthread = 0 if self.threads == 1 else self.threads
        with mujoco.rollout.Rollout(nthread=nthread) as pool:
            for group in self.groups:
                g_wall0 = time.perf_counter()
                out = _GroupRun(group, pool, max(1, nthread), self.signals, self.on_diverge,
                                progress).run()
                share = (time.perf_counter() - g_wall0) / len(group)
                for prep, (res, err) in zip(group, out, strict=True):
                    if res is not None:
                        res = _with_wall_time(res, share)
                    results[prep.index], errors[prep.index] = res, err
                steps += sum(p.n_samples * p.cfg.steps_per_sample for p in group)
        progress.finish()
        return BatchResult(results, errors, time.perf_counter() - wall0, self.threads, steps)


def _with_wall_time(res: SimulationResult, wall_s: float) -> SimulationResult:
    return replace(res, wall_time_s=wall_s)


def _group_key(p: _Prepared):
    s = p.cfg.sensor
    # one rollout needs one control layout: worlds with and without hammer motors apart
    return (p.world.scenario.frame, p.hammer is not None, p.cfg.servo.sample_rate_hz,
            p.cfg.steps_per_sample, p.n_samples, p.world.scenario.open_loop is not None,
            s.gain_v_per_rad_s2, s.separation_m, s.filter_damping_ratio, s.noise_rms_g)


def _group(prepared: list[_Prepared]) -> list[list[_Prepared]]:
    """Worlds that share a time base and a controller, in order of first appearance."""
    groups: dict = {}
    for p in prepared:
        groups.setdefault(_group_key(p), []).append(p)
    return list(groups.values())


class _BatchedOpenLoop:
    """The played bang-bang currents of open-loop worlds, one column per world."""

    telemetry = ()

    def __init__(self, current_a: np.ndarray):
        self._current = current_a  # (n, N)
        self._k = 0
        self.mode = np.full(current_a.shape[1], -1.0)

    def reset(self, *, target_tracks=0.0, n_worlds=None) -> None:
        self._k = 0

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        i = self._current[self._k]
        self._k += 1
        return i


class _GroupRun:
    """The per-sample loop of one group of compatible worlds."""

    def __init__(self, group: list[_Prepared], pool, n_data: int, signals: str,
                 on_diverge: str, progress: Progress):
        self.group = group
        self.pool = pool
        self.signals = signals
        self.on_diverge = on_diverge
        self.progress = progress
        first = group[0]
        self.plant0 = first.plant
        self.models = [p.plant.model for p in group]
        self.datas = [mujoco.MjData(self.models[0]) for _ in range(n_data)]
        if first.world.scenario.open_loop is not None:
            cur = np.column_stack([p.world.scenario.open_loop.current(p.t_s) for p in group])
            self.ctl = _BatchedOpenLoop(np.ascontiguousarray(cur, dtype=float))
            self.controller_name = "OpenLoopController"
        else:
            from adcs_mj.controllers.servo import DriveServo

            self.ctl = DriveServo.for_worlds([p.cfg for p in group],
                                             gain=[p.gain for p in group],
                                             filter=[p.world.filter for p in group],
                                             seed=[int(p.world.seed) for p in group])
            self.controller_name = "DriveServo"

    def run(self) -> list[tuple]:
        group, plant0 = self.group, self.plant0
        nw, n = len(group), group[0].n_samples
        m0 = self.models[0]
        nq, nv, ns = m0.nq, m0.nv, m0.nsensordata
        nstep = group[0].cfg.steps_per_sample
        # a FULLPHYSICS state is [time, qpos, qvel, ...] (mjtState bit order)
        q0 = mujoco.mj_stateSize(m0, mujoco.mjtState.mjSTATE_TIME.value)
        v0 = q0 + mujoco.mj_stateSize(m0, mujoco.mjtState.mjSTATE_QPOS.value)
        ia, iv = q0 + plant0.arm_qpos_adr, v0 + plant0.arm_dof_adr
        it = q0 + plant0.hda_qpos_adr[2]
        sa, sb = plant0.accel_a_adr, plant0.accel_b_adr
        ivcm = plant0.vcm_ctrl_adr
        ktpd = np.array([p.cfg.servo.tracks_per_rad for p in group])
        target = np.array([float(p.world.scenario.target_tracks) for p in group])
        limit = np.array([divergence_limit_tracks(p.world.scenario) for p in group])

        state = np.ascontiguousarray(np.stack([p.state0 for p in group]))
        state0 = state.copy()
        sens = np.ascontiguousarray(np.stack([p.sens0 for p in group]))
        ctrl = np.ascontiguousarray(np.repeat(np.stack([p.ctrl0 for p in group])[:, None, :],
                                              nstep, axis=1))
        ctrl0 = ctrl.copy()
        out_state = np.empty((nw, nstep, state.shape[1]))
        out_sens = np.empty((nw, nstep, ns))
        driven = [j for j, p in enumerate(group) if p.drive is not None]
        if driven:
            f0, nf = plant0.frame_ctrl_adr[0], len(plant0.frame_ctrl_adr)
            drive = np.zeros((n, nw, nf))
            for j in driven:
                drive[:, j, :] = group[j].drive
        # finite-contact hammer taps: the hammer motors' controls, like the frame drive
        tapped = [j for j, p in enumerate(group) if p.hammer is not None]
        if tapped:
            h0 = plant0.hammer_ctrl_adr[0]
            hammer = np.zeros((n, nw, 3))
            for j in tapped:
                hammer[:, j, :] = group[j].hammer
        impulses: dict[int, list] = {}
        for j, p in enumerate(group):
            for k, imps in p.impulses.items():
                impulses.setdefault(k, []).extend((j, imp) for imp in imps)

        ctl = self.ctl
        ctl.reset(target_tracks=target, n_worlds=nw)
        full = self.signals == "all"
        if full:
            qlog, vlog = np.empty((n, nw, nq)), np.empty((n, nw, nv))
            slog = np.empty((n, nw, ns))
        else:
            alog, tlog = np.empty((n, nw)), np.empty((n, nw))
        cur_log, mode_log = np.empty((n, nw)), np.empty((n, nw))
        tele = [(name, np.empty((n, nw))) for name in getattr(ctl, "telemetry", ())]
        alive = np.ones(nw, bool)
        errors: list = [None] * nw
        self.saturated = np.zeros(nw, bool)
        self.current_limit_a = np.array([p.cfg.servo.current_limit_a for p in group])
        rollout = self.pool.rollout
        models, datas = self.models, self.datas
        qpos, qvel = state[:, q0:v0], state[:, v0:v0 + nv]
        k = 0
        while k < n:
            start, stop = k, min(n, k + CHECK_EVERY_SAMPLES)
            while k < stop:
                if full:
                    qlog[k], vlog[k], slog[k] = qpos, qvel, sens
                else:
                    alog[k], tlog[k] = state[:, ia], state[:, it]
                if k in impulses:
                    for j, imp in impulses[k]:
                        self._impulse(j, state, imp)
                i = ctl.update(ktpd * state[:, ia] - target, state[:, iv], sens[:, sa],
                               sens[:, sb])
                ctrl[:, :, ivcm] = i[:, None]
                if driven:
                    ctrl[:, :, f0:f0 + nf] = drive[k][:, None, :]
                if tapped:
                    ctrl[:, :, h0:h0 + 3] = hammer[k][:, None, :]
                cur_log[k] = i
                mode_log[k] = ctl.mode
                for name, log in tele:
                    log[k] = getattr(ctl, name)
                if not alive.all():
                    ctrl[~alive] = ctrl0[~alive]
                rollout(models, datas, state, ctrl, nstep=nstep, skip_checks=True,
                        state=out_state, sensordata=out_sens)
                state[:] = out_state[:, -1]
                sens[:] = out_sens[:, -1]
                if not alive.all():
                    state[~alive] = state0[~alive]
                k += 1
            lo = max(0, stop - CHECK_EVERY_SAMPLES)  # the Simulator's window
            self._check(state, ktpd, target, limit, alive, errors, ia, k,
                        cur_log[lo:stop], mode_log[lo:stop])
            self.progress.advance(stop - start)
        out = []
        for j, p in enumerate(group):
            if errors[j] is not None:
                out.append((None, errors[j]))
                continue
            if full:
                tel = {name: log[:, j].copy() for name, log in tele}
                signals = assemble_signals(p.plant, p.world.scenario, p.t_s,
                                           qlog[:, j].copy(), vlog[:, j].copy(),
                                           slog[:, j].copy(), cur_log[:, j].copy(),
                                           mode_log[:, j].copy(), p.drive, tel)
            else:
                signals = {"time_s": p.t_s.copy(),
                           "pes_tracks": ktpd[j] * alog[:, j] - target[j],
                           "current_a": cur_log[:, j].copy(), "mode": mode_log[:, j].copy(),
                           "hda_theta_rad": tlog[:, j].copy()}
            metrics = compute_metrics(signals, p.world.scenario)
            out.append((SimulationResult(p.cfg, p.world.scenario, p.gain, p.world.filter,
                                         int(p.world.seed), signals, metrics,
                                         controller_name=self.controller_name), None))
        return out

    def _impulse(self, j: int, state: np.ndarray, imp) -> None:
        """A hammer tap on world j: the plant's own impulse on a scratch copy of the state."""
        p = self.group[j]
        m, d = p.plant.model, p.plant.data
        mujoco.mj_setState(m, d, state[j], _FULLPHYSICS)
        p.plant.apply_hda_impulse(imp.amp, imp.axis, imp.at_m)
        mujoco.mj_getState(m, d, state[j], _FULLPHYSICS)

    def _check(self, state, ktpd, target, limit, alive, errors, ia, k, cur, mode) -> None:
        """Divergence per world, as the Simulator checks it after every window of samples.

        In the Simulator's order: track following at the current limit marks the world
        saturated (for the diagnosis); a non-finite state or a lost track (``|PES|``
        beyond :func:`~adcs_mj.simulation.simulator.divergence_limit_tracks`) diverges;
        so does a current chattering between its limits while track following
        (:func:`~adcs_mj.simulation.simulator.current_chatter`). MuJoCo's own warnings
        cannot be read per world -- the rollout clears them in its scratch data for
        every world -- but MuJoCo answers them by resetting the world, which shows as
        its clock falling behind ``t_k``.
        """
        lim = self.current_limit_a
        at_limit = np.abs(cur) >= SATURATION_FRACTION * lim
        self.saturated |= np.any(at_limit & (mode == MODE_DETENT), axis=0)
        finite = np.all(np.isfinite(state), axis=1)
        with np.errstate(invalid="ignore"):
            pes = np.abs(ktpd * state[:, ia] - target)
        lost = ~(pes <= limit) & finite
        period = np.array([p.cfg.servo.sample_period_s for p in self.group])
        reset = finite & (state[:, 0] < (k - 0.5) * period)
        for j in np.flatnonzero(alive):
            what = None
            if not finite[j]:
                what = "the state became non-finite"
            elif reset[j]:
                what = "MuJoCo reset the world after a warning (non-finite or huge state)"
            elif lost[j]:
                what = f"the track error reached {pes[j]:.3g} tracks"
            else:
                what = current_chatter(cur[:, j], mode[:, j], float(lim[j]))
            if what is None:
                continue
            p = self.group[j]
            cause = likely_divergence_cause(p.cfg, p.gain, p.world.filter,
                                            saturated=bool(self.saturated[j]))
            t = float(state[j, 0]) if finite[j] and not reset[j] else float(k * period[j])
            err = SimulationDiverged(t, f"{what}; {cause}")
            if self.on_diverge == "raise":
                raise SimulationDiverged(err.time_s, f"world {p.index}: {err.cause}")
            errors[j] = err
            alive[j] = False


def simulate_batch(worlds: Sequence[World], **kwargs) -> BatchResult:
    """Shorthand for ``BatchSimulator(worlds, **kwargs).run()``."""
    return BatchSimulator(worlds, **kwargs).run()
