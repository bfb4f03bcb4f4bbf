"""The batched engine: N drives simulated together, world by world equal to the Simulator.

Each world is what one :class:`~adcs_mj.simulation.simulator.Simulator` run takes -- a
drive configuration, a scenario, an ADCS gain, a sensor filter and a seed -- and the
batch returns, for world i, the signals and metrics that
``Simulator(cfg_i, scenario_i, gain=gain_i, filter=filter_i, seed=seed_i).run()``
returns, bit for bit (tested): both are views of one run kernel,
:class:`adcs_mj.simulation.engine.Engine`.

How
---
Worlds that can share a time base (same frame mode, servo rate, physics steps per
sample, number of samples and accelerometer delay) and a controller (same shared
sensor fields, all closed loop or all open loop) form a *group*. Per servo sample a
group evaluates the servo and ADCS for all worlds at once in numpy
(:meth:`adcs_mj.controllers.servo.DriveServo.for_worlds`) and advances every world's
physics in C on a :class:`mujoco.batch.Batch` (one ``MjData`` per world, stepped on
``threads`` threads including the caller's), each world with its own ``MjModel`` (the
parameters differ), on the physics-only model
(:func:`adcs_mj.physics.model.physics_model`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from adcs_mj.errors import ScenarioError
from adcs_mj.physics.model import physics_model
from adcs_mj.progress import Progress
from adcs_mj.simulation.engine import (
    METRIC_SIGNALS,
    SIGNAL_SETS,
    Engine,
    World,
    _check_seed,
    _PlantCache,
    _Prepared,
    prepare,
)
from adcs_mj.simulation.results import SimulationResult

__all__ = ["World", "BatchResult", "BatchSimulator", "simulate_batch", "physics_model",
           "SIGNAL_SETS", "METRIC_SIGNALS"]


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
        Threads of the batch (the caller's included).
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


def _check_world(i: int, w) -> World:
    if not isinstance(w, World):
        raise ScenarioError(f"worlds[{i}]", w, "a World(cfg, scenario, gain, filter, seed)")
    _check_seed(f"worlds[{i}].seed", w.seed)
    return w


class BatchSimulator:
    """Simulate many drives together (see the module docstring).

    Parameters
    ----------
    worlds : sequence of World
        The drives.
    threads : int, optional
        Threads of the batch; default ``os.cpu_count()``. 1 runs the physics on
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
        plants = _PlantCache()
        self._prepared = [prepare(i, w, plants) for i, w in enumerate(worlds)]
        self.groups = _group(self._prepared)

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
        for group in self.groups:
            g_wall0 = time.perf_counter()
            out = Engine(group, n_threads=self.threads, signals=self.signals,
                         on_diverge=self.on_diverge, name_worlds=True,
                         progress=progress).run()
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
    # one batch needs one control layout: worlds with and without hammer motors apart
    return (p.world.scenario.frame, p.hammer is not None, p.cfg.servo.sample_rate_hz,
            p.cfg.steps_per_sample, p.n_samples, p.world.scenario.open_loop is not None,
            s.delay_s, s.gain_v_per_rad_s2, s.separation_m, s.filter_damping_ratio,
            p.cfg.adcs.path, bool(p.extra.get("adaptive")), p.cfg.adcs.supervisor,
            p.cfg.servo.kind, p.cfg.servo.controller_file)  # one servo strategy a batch


def _group(prepared: list[_Prepared]) -> list[list[_Prepared]]:
    """Worlds that share a time base and a controller, in order of first appearance."""
    groups: dict = {}
    for p in prepared:
        groups.setdefault(_group_key(p), []).append(p)
    return list(groups.values())


def simulate_batch(worlds: Sequence[World], **kwargs) -> BatchResult:
    """Shorthand for ``BatchSimulator(worlds, **kwargs).run()``."""
    return BatchSimulator(worlds, **kwargs).run()
