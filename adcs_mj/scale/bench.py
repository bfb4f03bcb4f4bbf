"""The step-cost benchmark: bare MuJoCo, the controlled Simulator, the batched engine.

Measured in one run on one drive and one scenario (default: the shipped drive under
80 Hz, 0.5 g frame x vibration with ADCS at ``L_opt`` and no filter -- servo, ADCS and
frame drive all active), each as wall-clock microseconds per physics step:

``raw_step_us``
    ``mj_step(m, d, N)`` called once per servo sample (N = physics steps per sample)
    on the model the engine runs (the physics-only model,
    :func:`adcs_mj.physics.model.physics_model`), from the run's initial state,
    nothing else in the loop: the floor any controlled simulation in Python stands on.
    The controls are held at the controlled run's last commands (coil current,
    frame drive): MuJoCo's step is measurably (~5 %) cheaper with every control at
    zero, which would charge the physics' own extra work to the controller.
    ``raw_zero_input_step_us`` is the same loop with zero controls, for reference.
``controlled_step_us``
    ``Simulator(...).run()`` -- readings at every sample instant, servo, ADCS, frame
    drive, logging, divergence checks, signals and metrics -- over the same simulated
    time.
``rack_drive_step_us``
    A rack of :data:`RACK_DRIVES` drives in one world (compliant cage, every servo
    track following), wall time per drive per physics step; ``rack_ratio`` against
    ``controlled_step_us`` (1 if the cost grows linearly with the drives).
``random_step_us``
    The controlled Simulator under ``rv-enterprise`` random rotational vibration of
    the same length (``random_ratio`` against ``raw_step_us``): a random drive costs
    what a sine does.
``analog_step_us``
    The controlled Simulator with ``adcs.path = "analog"`` (the ADCS in the amplifier,
    read and integrated every physics step, :mod:`adcs_mj.simulation.analog`) over the
    same simulated time, interleaved with the raw loop; ``analog_ratio`` against
    ``raw_step_us`` (target <= 1.3) and ``analog_ratio_paired``.
``analog_batched_world_step_us``
    ``BatchSimulator`` with ``worlds`` analog drives (gains as the batched run's) on
    ``threads`` threads, wall time per world per physics step, its worlds advanced
    together; ``analog_batched_ratio`` against ``raw_step_us`` (target <= 0.65) and
    ``analog_batched_ratio_paired`` against a raw run taken beside each repeat.
``batched_world_step_us``
    ``BatchSimulator`` with ``worlds`` drives (the gain swept from 0 to ``L_opt``, so
    no two worlds are alike) on ``threads`` threads, wall time per world per
    physics step, on the same physics-only model: its gain over ``raw_step_us`` is the
    threads'. ``raw_render_model_step_us`` is the raw loop on the full model with its
    visual geoms (what rendering compiles), for reference.
``raw_parallel_world_step_us``
    What the machine's cores give the bare physics, for the batched figure: ``threads``
    times the bare loop's samples (as ``raw_step_us``), shared out in chunks to
    ``threads`` Python threads running at once (``min(threads, worlds)``: what the batch
    can keep busy), each on its own ``MjData`` (MuJoCo releases the GIL inside each
    call), wall time per physics step per thread, taken beside each batched repeat. On
    cores that do not slow each other down it is ``raw_step_us / threads``; shared
    caches, or a host that runs two virtual CPUs on one physical core, raise it.
    ``raw_parallel_ratio`` is its ratio to the raw run taken beside it (the median over
    the batched repeats: the best ``batched_ratio`` these cores allow an engine that
    does the raw loop's work), and ``batched_vs_raw_parallel`` the batched engine's
    paired ratio to it (about 1: the engine adds about nothing to the bare physics; a little
    below 1 is possible, since its steps between readings skip the sensor stage).

Ratios: ``controlled_ratio = controlled / raw``, ``batched_ratio = batched / raw``
(of the medians), and ``*_ratio_paired``, the median of each repeat's ratio to the raw
run taken beside it (steadier on a machine whose speed drifts).
Each figure is the median of its repeats; the single-world repeats are interleaved
(raw, controlled, raw, ...) so that other load on the machine hits both alike. Set-up
(model compilation) is outside every timing.

``render_frame_ms``
    One frame of the demo's side-by-side wind-up video (640 x 480, the 400-track seek
    without | with ADCS), from :func:`render_frame_bench`: ``render_scene_ms`` (MuJoCo's
    3-D views with their insets), ``render_overlay_ms`` (PES strip, labels, compositing)
    and ``render_encode_ms`` (ffmpeg's libx264 CPU per frame), which it is the sum of.

This is a benchmark, not a test: the machine's load moves the figures by tens of
percent; the tests check only that the report is complete and self-consistent.
"""

from __future__ import annotations

import os
import statistics
import threading
import time

import mujoco
import numpy as np

from adcs_mj.adcs_paths import path_strategy
from adcs_mj.config import DriveConfig, default_config, with_overrides
from adcs_mj.errors import OptionError
from adcs_mj.provenance import machine_info, package_versions
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.analog import check_analog_run
from adcs_mj.simulation.engine import sample_count
from adcs_mj.simulation.simulator import Simulator

#: Drives in the rack benchmark.
RACK_DRIVES = 8

__all__ = ["run_bench", "BENCH_KEYS", "bench_scenario", "render_frame_bench", "RENDER_KEYS"]

#: Keys every report has (besides the per-repeat lists ``*_samples_us``).
BENCH_KEYS = ("raw_step_us", "controlled_step_us", "controlled_ratio",
              "batched_world_step_us", "batched_ratio", "raw_parallel_world_step_us",
              "raw_parallel_ratio", "batched_vs_raw_parallel", "worlds", "threads",
              "duration_s", "timestep_s", "steps_per_sample", "sample_rate_hz", "repeats",
              "batched_repeats", "scenario", "machine", "versions", "bench_wall_s",
              "analog_step_us", "analog_ratio", "analog_batched_world_step_us",
              "analog_batched_ratio")


def bench_scenario(duration_s: float) -> scenarios.Scenario:
    """The benchmark's scenario: 80 Hz, 0.5 g frame x vibration for ``duration_s``."""
    return scenarios.vibration("x", 80.0, 0.5, duration_s=duration_s)


def _positive_int(option: str, value, least: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise OptionError(option, value, f"an integer >= {least}")
    return int(value)


def _bare_data(sim: Simulator, m: mujoco.MjModel, ctrl: np.ndarray) -> mujoco.MjData:
    """A fresh ``MjData`` of ``m`` at the run's initial state, its controls held at ``ctrl``."""
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, sim._prep.state0, mujoco.mjtState.mjSTATE_FULLPHYSICS.value)
    d.ctrl[:] = ctrl
    return d


def _raw_once(sim: Simulator, ctrl: np.ndarray, model: mujoco.MjModel | None = None) -> float:
    """Seconds for the bare ``mj_step(m, d, N)`` loop over the run's samples."""
    m = sim.plant.model if model is None else model
    d = _bare_data(sim, m, ctrl)
    nstep, step = sim.cfg.steps_per_sample, mujoco.mj_step
    t0 = time.perf_counter()
    for _ in range(sim.n_samples):
        step(m, d, nstep)
    return time.perf_counter() - t0


def _raw_parallel_once(sim: Simulator, ctrl: np.ndarray, threads: int,
                       chunk: int = 50) -> float:
    """Seconds of wall time for ``threads`` x the bare loop's samples (:func:`_raw_once`),
    shared out in chunks of ``chunk`` samples to ``threads`` threads running at once.

    Each thread steps its own ``MjData`` (a chunk in one ``mj_step`` call) and takes
    the next chunk as it finishes one, as the batch's threads take worlds: a core that
    runs slower does less of the work instead of holding the others up.
    """
    m = sim.plant.model
    datas = [_bare_data(sim, m, ctrl) for _ in range(threads)]
    nstep, step = sim.cfg.steps_per_sample, mujoco.mj_step
    chunks = iter(range(0, threads * sim.n_samples, chunk))
    total = threads * sim.n_samples
    lock = threading.Lock()
    ready = threading.Barrier(threads + 1)

    def loop(d: mujoco.MjData) -> None:
        ready.wait()
        while True:
            with lock:
                first = next(chunks, None)
            if first is None:
                return
            # one call a chunk: MuJoCo releases the GIL inside it, and the threads
            # would otherwise queue for the GIL between short calls
            step(m, d, nstep * min(chunk, total - first))

    failed: list[BaseException] = []

    def guarded(d: mujoco.MjData) -> None:
        try:
            loop(d)
        except BaseException as exc:  # a timing of failed work would be wrong: say so
            failed.append(exc)

    workers = [threading.Thread(target=guarded, args=(d,), daemon=True) for d in datas]
    for w in workers:
        w.start()
    ready.wait()
    t0 = time.perf_counter()
    for w in workers:
        w.join()
    wall = time.perf_counter() - t0
    if failed:
        raise failed[0]
    return wall


def _controlled_once(sim: Simulator) -> float:
    t0 = time.perf_counter()
    sim.run()
    return time.perf_counter() - t0


def run_bench(cfg: DriveConfig | None = None, *, duration_s: float = 0.1, worlds: int = 256,
              threads: int | None = None, repeats: int = 5, batched_repeats: int = 3,
              quiet: bool = True, render_frames: int = 6, score: bool | None = None) -> dict:
    """Measure the three step costs and their ratios (see the module docstring).

    Parameters
    ----------
    cfg : DriveConfig, optional
        The drive; default the shipped one.
    duration_s : float
        Simulated time of every run, s.
    worlds : int
        Drives in the batched run.
    threads : int, optional
        Threads of the batched run; default ``os.cpu_count()``.
    repeats : int
        Repeats of the raw and controlled runs (median reported).
    batched_repeats : int
        Repeats of the batched run (each costs ``worlds`` times a controlled run).
    quiet : bool
        No progress on stderr.
    render_frames : int
        Video frames timed by :func:`render_frame_bench` (0: not measured, the
        :data:`RENDER_KEYS` are ``None``).
    score : bool, optional
        Time the IEEJ 2022 benchmark's engines
        (:func:`adcs_mj.benchmarks.ieej_2022.bench.score_bench`); default: when
        ``duration_s >= 0.1`` (not for smoke runs). Not measured: its keys are ``None``.

    Returns
    -------
    dict
        :data:`BENCH_KEYS` plus ``raw_samples_us``, ``controlled_samples_us``,
        ``batched_samples_us``, ``raw_parallel_samples_us`` and
        ``raw_beside_batched_samples_us`` (every repeat) and ``physics_steps``; and
        :data:`RENDER_KEYS` with the other keys of :func:`render_frame_bench`.
    """
    from adcs_mj.benchmarks.ieej_2022.bench import score_bench
    from adcs_mj.physics.model import build_model
    from adcs_mj.progress import Progress
    from adcs_mj.scale.batch import BatchSimulator, World

    wall0 = time.perf_counter()
    cfg = cfg or default_config()
    if path_strategy(cfg.adcs.path).runs_in_amplifier:  # before timing: its rack refuses it
        check_analog_run(rack=True)
    repeats = _positive_int("repeats", repeats)
    batched_repeats = _positive_int("batched_repeats", batched_repeats)
    worlds = _positive_int("worlds", worlds)
    threads = _positive_int("threads", (os.cpu_count() or 1) if threads is None else threads)
    scn = bench_scenario(duration_s)
    n = sample_count(cfg, scn)
    steps = n * cfg.steps_per_sample

    # the units cost very differently: a raw pass is three bare runs (~0.95 of a
    # controlled run each), a batched repeat ~0.6 x worlds / threads controlled runs; the
    # ETA counted them as equals and was 15x off once the batched repeats began
    # (+ the raw run and the bare loops on every thread beside each batched repeat)
    w_raw, w_bat = 3 * 0.95, 0.6 * worlds / threads + 0.95 * 2
    # the analog path: ~2.5 controlled runs a drive, its batch ~0.7 x worlds / threads
    w_ana, w_abat = 2.5, 0.7 * worlds / threads + 0.95
    progress = Progress("bench", total=repeats * (w_raw + 1.0 + w_ana)
                        + batched_repeats * (w_bat + w_abat), quiet=quiet, min_interval_s=0.0)
    sim = Simulator(cfg, scn, gain="opt")
    _controlled_once(sim)  # warm caches and imports outside the timings
    # MuJoCo's step costs ~5 % less with all controls at zero than with the motors
    # driven; the raw loop holds the controlled run's last commands so that both do
    # the same physics work (the zero-input figure is reported too)
    held = sim.plant.data.ctrl.copy()
    zero = np.zeros_like(held)
    render_model = build_model(cfg, frame=scn.frame, scene=False, hammer=False)
    # random rotational vibration of the same length: its drive is a precomputed sequence
    from adcs_mj.simulation.random_vibration import random_vibration

    rnd = Simulator(cfg, random_vibration("rv-enterprise", duration_s=scn.duration_s,
                                          discard_s=0.0,
                                          sample_rate_hz=cfg.servo.sample_rate_hz), gain="opt")
    _controlled_once(rnd)
    # the analog ADCS path on the same drive and scenario (its own physics-rate loop)
    acfg = with_overrides(cfg, {"adcs.path": "analog"})
    ana = Simulator(acfg, scn, gain="opt")
    _controlled_once(ana)
    raw, raw0, rawp, ctl, rnd_us, ana_us = [], [], [], [], [], []
    for _ in range(repeats):
        raw.append(_raw_once(sim, held) / steps * 1e6)
        raw0.append(_raw_once(sim, zero) / steps * 1e6)
        rawp.append(_raw_once(sim, held, render_model) / steps * 1e6)
        progress.advance(w_raw, note="raw")
        ctl.append(_controlled_once(sim) / steps * 1e6)
        rnd_us.append(_controlled_once(rnd) / (rnd.n_samples * cfg.steps_per_sample) * 1e6)
        ana_us.append(_controlled_once(ana) / steps * 1e6)
        progress.advance(1.0 + w_ana, note="controlled")

    gains = np.linspace(0.0, cfg.l_opt, worlds) if worlds > 1 else np.array([cfg.l_opt])
    batch = BatchSimulator([World(cfg, scn, gain=float(g)) for g in gains], threads=threads,
                           signals="metrics")
    abatch = BatchSimulator([World(acfg, scn, gain=float(g)) for g in gains],
                            threads=threads, signals="metrics")
    bat = []
    # a rack of 8 drives in one world (issue 11's scale figure), per drive and physics step
    from adcs_mj.physics.rack import RackConfig
    from adcs_mj.simulation.rack import run_rack

    rack = RackConfig().with_drives(RACK_DRIVES)
    run_rack(cfg, rack, duration_s=scn.duration_s, signals="metrics")  # warm
    rack_us = []
    for _ in range(batched_repeats):
        t0 = time.perf_counter()
        run_rack(cfg, rack, duration_s=scn.duration_s, signals="metrics")
        rack_us.append((time.perf_counter() - t0) / (steps * RACK_DRIVES) * 1e6)
    raw_b = []  # a raw run beside each batched one, for the paired ratio
    par = []  # and the bare loops on every thread at once: what the cores give
    busy = min(threads, worlds)  # the threads the batch can keep busy (a world each at most)
    for _ in range(batched_repeats):
        raw_b.append(_raw_once(sim, held) / steps * 1e6)
        par.append(_raw_parallel_once(sim, held, busy) / (busy * steps) * 1e6)
        t0 = time.perf_counter()
        out = batch.run()
        bat.append((time.perf_counter() - t0) / out.physics_steps * 1e6)
        progress.advance(w_bat, note=f"batched, {worlds} worlds")
    abat, raw_a = [], []  # the analog batch, and a raw run beside each repeat
    for _ in range(batched_repeats):
        raw_a.append(_raw_once(sim, held) / steps * 1e6)
        t0 = time.perf_counter()
        out = abatch.run()
        abat.append((time.perf_counter() - t0) / out.physics_steps * 1e6)
        progress.advance(w_abat, note=f"analog batched, {worlds} worlds")
    progress.finish()

    raw_us, ctl_us, bat_us = (statistics.median(x) for x in (raw, ctl, bat))
    return {
        "raw_step_us": raw_us,
        "raw_zero_input_step_us": statistics.median(raw0),
        # kept for scripts: the raw loop now runs on the physics-only model itself
        "raw_physics_model_step_us": raw_us,
        "raw_render_model_step_us": statistics.median(rawp),
        "raw_held_ctrl": held.tolist(),
        "controlled_step_us": ctl_us,
        "controlled_ratio": ctl_us / raw_us,
        # the median of each repeat's own ratio: a shared or throttled machine drifts
        # between repeats, and a pair taken side by side sees the same machine
        "controlled_ratio_paired": statistics.median(c / r for c, r in zip(ctl, raw,
                                                                            strict=True)),
        "batched_ratio_paired": statistics.median(b / r for b, r in zip(bat, raw_b,
                                                                         strict=True)),
        "raw_parallel_world_step_us": statistics.median(par),
        "raw_parallel_threads": busy,
        "raw_parallel_ratio": statistics.median(c / r for c, r in zip(par, raw_b,
                                                                          strict=True)),
        "batched_vs_raw_parallel": statistics.median(b / c for b, c in zip(bat, par, strict=True)),
        "rack_drive_step_us": statistics.median(rack_us),
        "rack_drives": RACK_DRIVES,
        # against one controlled drive's step: the rack's cost should grow linearly in N
        "rack_ratio": statistics.median(rack_us) / ctl_us,
        "random_step_us": statistics.median(rnd_us),
        "random_ratio": statistics.median(rnd_us) / raw_us,
        "random_samples_us": rnd_us,
        "batched_world_step_us": bat_us,
        "batched_ratio": bat_us / raw_us,
        "analog_step_us": statistics.median(ana_us),
        "analog_ratio": statistics.median(ana_us) / raw_us,
        "analog_ratio_paired": statistics.median(a / r for a, r in zip(ana_us, raw,
                                                                        strict=True)),
        "analog_samples_us": ana_us,
        "analog_batched_world_step_us": statistics.median(abat),
        "analog_batched_ratio": statistics.median(abat) / raw_us,
        "analog_batched_ratio_paired": statistics.median(
            a / r for a, r in zip(abat, raw_a, strict=True)),
        "analog_batched_samples_us": abat,
        "raw_beside_analog_batched_samples_us": raw_a,
        "worlds": worlds,
        "threads": threads,
        "duration_s": scn.duration_s,
        "timestep_s": cfg.simulation.timestep_s,
        "integrator": cfg.simulation.integrator,
        "steps_per_sample": cfg.steps_per_sample,
        "sample_rate_hz": cfg.servo.sample_rate_hz,
        "physics_steps": steps,
        "repeats": repeats,
        "batched_repeats": batched_repeats,
        "raw_samples_us": raw,
        "raw_render_model_samples_us": rawp,
        "controlled_samples_us": ctl,
        "batched_samples_us": bat,
        "raw_parallel_samples_us": par,
        "raw_beside_batched_samples_us": raw_b,
        "scenario": {"name": scn.name, **scn.options, "gain": "opt", "filter": "none"},
        **render_frame_bench(cfg, frames=render_frames, quiet=quiet),
        **score_bench(duration_s >= 0.1 if score is None else score, quiet=quiet),
        "machine": machine_info(),
        "versions": package_versions(),
        "bench_wall_s": time.perf_counter() - wall0,
    }


#: Keys of the per-frame video cost (:func:`render_frame_bench`) in every report.
RENDER_KEYS = ("render_frame_ms", "render_scene_ms", "render_overlay_ms", "render_encode_ms",
               "render_frames", "render_size", "render_backend")


def _children_cpu_s() -> float:
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def render_frame_bench(cfg: DriveConfig | None = None, *, frames: int = 6,
                       width: int | None = None, height: int | None = None,
                       quiet: bool = True) -> dict:
    """Cost of one frame of the demo's wind-up video, and of its three parts.

    The frames are those of ``adcs-mj demo``'s video -- the 400-track seek without and
    with ADCS (``L_opt``, the configured filter), side by side, 640 x 480 by default --
    taken evenly over the video, after one untimed frame (shader compilation, caches).

    Parameters
    ----------
    cfg : DriveConfig, optional
    frames : int
        Frames timed (>= 2; 0 measures nothing and returns ``None`` for every key).
    width, height : int, optional
        Frame size, pixels (default the videos' 640 x 480).
    quiet : bool
        No progress on stderr.

    Returns
    -------
    dict
        ``render_scene_ms``: median wall time of MuJoCo's 3-D views (both panels, each
        with its inset); ``render_overlay_ms``: median of the rest of a frame (PES strip,
        text, compositing); ``render_encode_ms``: ffmpeg's CPU time per added frame
        (libx264, from two encodes of 1 and ``frames`` frames; ffmpeg runs in its own
        process beside the drawing); ``render_frame_ms``: their sum. Also
        ``render_frames``, ``render_size`` ``[width, height]``, ``render_backend``, the
        per-frame lists ``render_scene_samples_ms`` and ``render_overlay_samples_ms``,
        and ``render_error`` (``None``, or why nothing could be rendered: then the
        figures are ``None``).
    """
    import tempfile
    from pathlib import Path

    from adcs_mj.errors import RenderBackendError
    from adcs_mj.progress import Progress
    from adcs_mj.viz import video
    from adcs_mj.viz.encoder import VideoEncoder
    from adcs_mj.viz.gl import select_backend

    width = video.DEFAULT_WIDTH if width is None else width
    height = video.DEFAULT_HEIGHT if height is None else height
    frames = _positive_int("render_frames", frames, least=0)
    rec = {k: None for k in RENDER_KEYS}
    rec.update(render_frames=frames, render_size=[width, height], render_error=None,
               render_scene_samples_ms=[], render_overlay_samples_ms=[])
    if frames == 0:
        return rec
    if frames < 2:
        raise OptionError("render_frames", frames, "0 (not measured) or at least 2")
    cfg = cfg or default_config()
    try:
        rec["render_backend"] = select_backend()
    except RenderBackendError as exc:
        rec["render_error"] = str(exc)
        return rec
    Progress("bench", quiet=quiet).log(
        f"per-frame cost of the demo video: {frames} frames of {width}x{height}")
    scn = scenarios.seek(400.0)
    runs = [Simulator(cfg, scn, gain=g, filter=cfg.sensor.filter).run() for g in (0.0, "opt")]
    comp = video._Composer(runs, [video._default_label(r) for r in runs], exaggerate=None,
                           head_exaggerate=None, slowmo=None, width=width, height=height,
                           fps=video.DEFAULT_FPS, camera="auto", duration_s=None)
    try:
        times = comp.t_frames[np.linspace(0, len(comp.t_frames) - 1, frames).round()
                              .astype(int)]
        comp.frame(float(times[0]))  # untimed: shaders, fonts, caches
        images, scene, overlay = [], [], []
        for t in times:
            timings = {}
            t0 = time.perf_counter()
            images.append(comp.frame(float(t), timings))
            total = time.perf_counter() - t0
            scene.append(timings["scene_s"] * 1e3)
            overlay.append((total - timings["scene_s"]) * 1e3)
    finally:
        comp.close()
    cpu = []
    with tempfile.TemporaryDirectory(prefix="adcs-mj-bench-") as tmp:
        for n in (1, frames):
            c0 = _children_cpu_s()
            with VideoEncoder(Path(tmp) / f"{n}.mp4", width, height,
                                video.DEFAULT_FPS) as enc:
                for img in images[:n]:
                    enc.add(img)
            cpu.append(_children_cpu_s() - c0)
    encode_ms = max(0.0, (cpu[1] - cpu[0]) / (frames - 1) * 1e3)
    scene_ms, overlay_ms = statistics.median(scene), statistics.median(overlay)
    rec.update(render_scene_ms=scene_ms, render_overlay_ms=overlay_ms,
               render_encode_ms=encode_ms, render_frame_ms=scene_ms + overlay_ms + encode_ms,
               render_scene_samples_ms=scene, render_overlay_samples_ms=overlay)
    return rec
