"""Videos of simulated runs: simulate the scenario (alone, or without | with ADCS), then
hand the results to :mod:`adcs_mj.viz.video`, which draws and encodes the frames.

- :func:`render_runs` -- any scenario, one run at ``gain`` or the
  :class:`~adcs_mj.studies.pairs.AdcsPair` side by side (``adcs-mj render``);
- :func:`render_windup` -- a servo seek's wind-up, the demo's video.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from adcs_mj.config import DriveConfig
from adcs_mj.studies.pairs import run_pair, simulator_runner
from adcs_mj.viz.video import DEFAULT_FPS, DEFAULT_HEIGHT, DEFAULT_WIDTH

__all__ = ["RenderedRuns", "render_runs", "render_windup", "render_rack"]


class RenderedRuns(NamedTuple):
    """What :func:`render_runs` made.

    Attributes
    ----------
    path : Path
        The video (its ``.json`` sidecar is beside it).
    runs : list of SimulationResult
        The runs shown, left to right.
    plan : VideoPlan
        Span, slow motion, frames and exaggeration the video shows.
    """

    path: Path
    runs: list
    plan: object


def render_runs(cfg: DriveConfig, scenario, out_path, *, compare: bool = True, gain="opt",
                filter=None, seed: int = 0, slowmo: float | None = None,
                exaggerate: float | None = None, head_exaggerate: float | None = None,
                width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT,
                fps: float = DEFAULT_FPS, camera="auto", quiet: bool = False) -> RenderedRuns:
    """Simulate ``scenario`` and render it as an H.264 MP4.

    Parameters
    ----------
    cfg : DriveConfig
    scenario : Scenario
        What is simulated.
    out_path : str or Path
        ``.mp4`` file, written atomically.
    compare : bool
        Simulate without ADCS (L = 0) and with L = ``gain`` and show them side by side
        (:func:`adcs_mj.viz.video.render_comparison`); else only the run at ``gain``
        (:func:`adcs_mj.viz.video.render_result`).
    gain : "opt" or float
        ADCS gain of the (second) run, V/V.
    filter : str or None
        Sensor filter (``None``: ``cfg.sensor.filter``).
    seed : int
        Seed of the simulations.
    slowmo, exaggerate, head_exaggerate, width, height, fps, camera
        As in :func:`adcs_mj.viz.video.render_result`.
    quiet : bool
        No progress on stderr.

    Returns
    -------
    RenderedRuns

    Raises
    ------
    OptionError
        For a bad video option (checked before anything is simulated where possible).
    RenderBackendError
        If no headless OpenGL back-end works.
    """
    from adcs_mj.viz import video

    filt = cfg.sensor.filter if filter is None else filter
    runner = simulator_runner(cfg, seed=seed, quiet=quiet)
    if compare:
        runs = list(run_pair(cfg, scenario, gain=gain, filter=filt, runner=runner))
    else:
        runs = [runner(scenario, gain, filt)]
    opts = dict(exaggerate=exaggerate, head_exaggerate=head_exaggerate, slowmo=slowmo, fps=fps)
    plan = video.video_plan(runs, **opts)
    render_opts = dict(opts, width=width, height=height, camera=camera, quiet=quiet)
    if compare:
        path = video.render_comparison(runs, None, out_path, **render_opts)
    else:
        path = video.render_result(runs[0], out_path, **render_opts)
    return RenderedRuns(Path(path), runs, plan)


def render_windup(cfg: DriveConfig, tracks: float, out_path, *, compare: bool = True,
                  slowmo: float | None = None, exaggerate: float | None = None,
                  head_exaggerate: float | None = None, gain="opt", filter: str = "none",
                  frame: str = "rigid", width: int = DEFAULT_WIDTH,
                  height: int = DEFAULT_HEIGHT, fps: float = DEFAULT_FPS, camera="auto",
                  duration_s: float | None = None, seed: int = 0,
                  quiet: bool = False) -> Path:
    """Simulate a servo seek of ``tracks`` and render the HDA's wind-up.

    With ``compare`` the seek is simulated twice, without ADCS (L = 0) and with
    L = ``gain``, and rendered side by side; otherwise only the run with ``gain``.

    Parameters
    ----------
    cfg : DriveConfig
    tracks : float
        Seek length, tracks (:func:`adcs_mj.simulation.scenarios.seek`).
    gain : "opt" or float
        ADCS gain of the (second) run, V/V.
    filter : {"none", "lp200", "lp400"}
        ADCS sensor filter.
    frame : {"rigid", "mounted"}
        The frame bolted to a plate, or on its joints.
    duration_s : float, optional
        Simulated time of the seek, s (default: the scenario's, seek plus 30 ms).
    seed : int
        Random seed of the simulations.
    Other options as in :func:`adcs_mj.viz.video.render_result`.

    Returns
    -------
    Path
    """
    from adcs_mj.simulation import scenarios

    scn = scenarios.seek(tracks, frame=frame, duration_s=duration_s)
    return render_runs(cfg, scn, out_path, compare=compare, gain=gain, filter=filter,
                       seed=seed, slowmo=slowmo, exaggerate=exaggerate,
                       head_exaggerate=head_exaggerate, width=width, height=height, fps=fps,
                       camera=camera, quiet=quiet).path


def render_rack(cfg: DriveConfig, rack, out_path, *, workload: str = "idle-victim",
                victim: int = 0, seek_rate_hz: float = 100.0, max_tracks: int = 1000,
                duration_s: float = 0.1, gain="opt", filter=None, seed: int = 0,
                write_fault_tracks: float = 0.15, exaggerate=None, head_exaggerate=None,
                cage_exaggerate=None, slowmo=None, width: int = 640, height: int = 360,
                fps: float = DEFAULT_FPS, runs=None, quiet: bool = False):
    """Simulate a rack without ADCS (L = 0) and with L = ``gain``, and render the two
    side by side (:func:`adcs_mj.viz.rack_video.render_rack_comparison`).

    Parameters
    ----------
    cfg : DriveConfig
        Every drive of the rack.
    rack : RackConfig
    out_path : str or Path
        ``.mp4`` (with a ``.json`` sidecar holding every run's record).
    workload, victim, seek_rate_hz, max_tracks, duration_s, seed
        The requests (:func:`adcs_mj.simulation.rack.workload_targets`; Hz, tracks, s).
    gain : "opt" or float
        ADCS gain of the second panel, V/V.
    filter : str or None
        Sensor filter (``None``: the configuration's).
    write_fault_tracks : float
        The victim's heads are drawn red beyond it, tracks.
    runs : (list, list), optional
        Already simulated runs (signals ``"all"``) of the same requests, without and
        with ADCS: rendered as they are.
    Other options as in :func:`adcs_mj.viz.rack_video.render_rack_comparison`.

    Returns
    -------
    (Path, dict, runs)
        The video, what it shows, and the two runs (per-drive results).
    """
    from adcs_mj.physics.rack import rack_to_dict
    from adcs_mj.simulation.rack import run_rack, workload_targets
    from adcs_mj.viz.rack_video import render_rack_comparison

    if runs is None:
        sched = workload_targets(workload, rack.drives, seek_rate_hz=seek_rate_hz,
                                 max_tracks=max_tracks, duration_s=duration_s,
                                 sample_rate_hz=cfg.servo.sample_rate_hz, seed=seed,
                                 victim=victim)
        runs = [run_rack(cfg, rack, duration_s=duration_s, targets=sched, gain=g,
                         filter=filter, seed=seed) for g in (0.0, gain)]
    g = runs[1][0].gain
    lopt = cfg.l_opt
    name = "L_opt" if abs(g - lopt) <= 1e-12 * lopt else f"{g / lopt:.3g} L_opt"
    labels = ("without ADCS (L = 0)", f"with ADCS (L = {name})")
    sidecar = {"rack": rack_to_dict(rack),
               "workload": workload, "seek_rate_hz": seek_rate_hz, "max_tracks": max_tracks,
               "seed": seed,
               "runs": [[r.record() for r in run] for run in runs]}
    path, rec = render_rack_comparison(
        runs, rack, out_path, labels=labels, victim=victim,
        write_fault_tracks=write_fault_tracks, exaggerate=exaggerate,
        head_exaggerate=head_exaggerate, cage_exaggerate=cage_exaggerate, slowmo=slowmo,
        fps=fps, width=width, height=height, quiet=quiet, sidecar=sidecar)
    return Path(path), rec, runs
