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

__all__ = ["RenderedRuns", "render_runs", "render_windup"]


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
