"""The demo: what the ADCS does for the configured drive, in numbers, plots and a video.

:func:`demo` computes the optimal gain ``L_opt``, the stability margin (stability limit
/ ``L_opt``, continuous and of the 20 kHz digital loop), the settle time a seek saves
and the reduction of the track error under 80 Hz frame vibration, and writes into
``out_dir``:

- ``windup.mp4``: the side-by-side wind-up video, the same seek without and with ADCS
  (:func:`adcs_mj.studies.videos.render_windup`), and its ``windup.json`` sidecar;
- ``windup_still.png``: one frame of it, shortly after the heads arrive;
- ``seek.png``, ``vibration_80hz.png``, ``root_locus.png``, ``error_surface.png``;
- ``demo.json``: the numbers with the configuration, seed and versions.

``adcs-mj demo`` (:mod:`adcs_mj.cli.demo`) runs it and prints the summary.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from adcs_mj.config import DriveConfig, config_to_dict
from adcs_mj.constants import FILTER_NAMES
from adcs_mj.errors import ScenarioError
from adcs_mj.jsonio import strict_json
from adcs_mj.provenance import package_versions
from adcs_mj.simulation.results import atomic_write

__all__ = ["demo", "VIB_FREQ_HZ", "VIB_AMP_G"]

#: Frame vibration of the demo: 80 Hz along x, amplitude in g.
VIB_FREQ_HZ = 80.0
VIB_AMP_G = 0.5


def _log(quiet: bool, msg: str) -> None:
    if not quiet:
        sys.stderr.write(f"[demo] {msg}\n")
        sys.stderr.flush()


def demo(cfg: DriveConfig, out_dir, *, tracks: float = 400.0, vib_filter: str = "lp400",
         quick: bool = False, seed: int = 0, quiet: bool = False) -> dict:
    """Compute the demo's numbers, write its plots and the wind-up video.

    Parameters
    ----------
    cfg : DriveConfig
        The drive; ADCS runs use ``L_opt`` and the configured sensor filter
        (``cfg.sensor.filter``) except the vibration run, which uses ``vib_filter``.
    out_dir : str or Path
        Created if missing.
    tracks : float
        Seek length, tracks.
    vib_filter : {"none", "lp200", "lp400"}
        Sensor filter of the vibration run.
    quick : bool
        Small, short video (320 x 240, slow motion x 10) and a 0.2 s vibration run.
    seed : int
    quiet : bool
        No progress on stderr.

    Returns
    -------
    dict
        JSON-able: ``L_opt``, ``stability_limit``, ``stability_margin`` (continuous
        loop, configured filter), ``digital_stability_margin`` (the 20 kHz loop the
        simulator runs), ``seek`` (settle times without and with ADCS and the saving,
        ms), ``vibration`` (MuJoCo track-error amplitudes and the reduction factor, with
        the sampled analytic loop's), ``files`` and ``wall_time_s``.

    Raises
    ------
    RenderBackendError
        If no headless OpenGL back-end works (the plots are written before).
    """
    from adcs_mj.analytic import (
        sampled_stability_limit,
        sampled_track_error_response,
        stability_limit,
    )
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator
    from adcs_mj.studies.pairs import run_pair
    from adcs_mj.viz import plots

    t0 = time.perf_counter()
    scn = scenarios.seek(tracks)  # validates the seek length before any work
    if vib_filter not in FILTER_NAMES:
        raise ScenarioError("vib_filter", vib_filter, f"one of {list(FILTER_NAMES)}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lopt = cfg.l_opt
    filt = cfg.sensor.filter
    _log(quiet, f"L_opt = {lopt:.5g}; stability limit of the {filt} loop ...")
    limit = stability_limit(cfg, filt)
    digital = sampled_stability_limit(cfg, filt)

    _log(quiet, f"{tracks:g}-track seek without and with ADCS (MuJoCo) ...")
    seek_runs = run_pair(cfg, scn, gain=lopt, filter=filt, seed=seed)
    settle = seek_runs.metric("settle_ms")
    if None in settle:
        raise ScenarioError("tracks", tracks, "a seek that settles within the run "
                            f"({scn.duration_s * 1e3:.0f} ms)")

    _log(quiet, f"{VIB_FREQ_HZ:g} Hz frame x vibration without and with ADCS "
                f"({vib_filter}) ...")
    vscn = scenarios.vibration("x", VIB_FREQ_HZ, VIB_AMP_G, duration_s=0.2 if quick else None)
    vib_runs = run_pair(cfg, vscn, gain=lopt, filter=vib_filter, seed=seed)
    amp = vib_runs.metric("pes_amplitude_tracks")
    # the unfiltered ADCS path too, unless that is the one just run
    if vib_filter != "none":
        amp_unfiltered = Simulator(cfg, vscn, gain=lopt, filter="none",
                                   seed=seed).run().metrics["pes_amplitude_tracks"]
    else:
        amp_unfiltered = amp[1]
    an = [abs(sampled_track_error_response(cfg, g, f, [VIB_FREQ_HZ])[0])
          for g, f in ((0.0, "none"), (lopt, vib_filter))]

    _log(quiet, "plots ...")
    files = {
        "seek_plot": plots.plot_seeks([(f"{tracks:g}-track seek", *seek_runs)],
                                      out=out / "seek.png"),
        "vibration_plot": plots.plot_vibration(list(vib_runs), out=out / "vibration_80hz.png"),
        "root_locus_plot": plots.plot_root_locus(cfg, limits={filt: limit},
                                                 n_gains=120 if quick else 300,
                                                 out=out / "root_locus.png"),
        "error_surface_plot": plots.plot_error_surface(
            cfg, gains=None if not quick else [0.0, 2e-4, 4e-4, 6e-4, 8e-4, 1e-3],
            freqs_hz=None if not quick else [10.0, 50.0, 100.0, 150.0, 200.0],
            out=out / "error_surface.png"),
    }
    _log(quiet, "side-by-side wind-up video (headless OpenGL) ...")
    from adcs_mj.studies.videos import render_windup
    from adcs_mj.viz.video import render_still

    vopts = {"width": 320, "height": 240, "slowmo": 10.0} if quick else {}
    arrival_s = (seek_runs[0].metrics["arrival_ms"] or 0.0) * 1e-3
    files["still"] = render_still(list(seek_runs), out / "windup_still.png",
                                  t_s=arrival_s + 0.004,
                                  **({k: vopts[k] for k in ("width", "height")} if quick else {}))
    files["video"] = render_windup(cfg, tracks, out / "windup.mp4", compare=True, gain="opt",
                                   filter=filt, seed=seed, quiet=quiet, **vopts)
    record = {
        "L_opt": lopt,
        "filter": filt,
        "stability_limit": limit,
        "stability_margin": limit / lopt,
        "digital_stability_limit": digital,
        "digital_stability_margin": digital / lopt,
        "seek": {"tracks": tracks, "settle_ms_without": settle[0], "settle_ms_with": settle[1],
                 "settle_saved_ms": settle[0] - settle[1],
                 "arrival_ms_without": seek_runs[0].metrics["arrival_ms"],
                 "arrival_ms_with": seek_runs[1].metrics["arrival_ms"],
                 "peak_after_arrival_tracks_without":
                     seek_runs[0].metrics["pes_peak_after_arrival_tracks"],
                 "peak_after_arrival_tracks_with":
                     seek_runs[1].metrics["pes_peak_after_arrival_tracks"]},
        "vibration": {"freq_hz": VIB_FREQ_HZ, "axis": "x", "amp_g": VIB_AMP_G,
                      "filter": vib_filter, "amplitude_without_tracks": amp[0],
                      "amplitude_with_tracks": amp[1], "reduction_factor": amp[0] / amp[1],
                      "amplitude_with_unfiltered_tracks": amp_unfiltered,
                      "unfiltered_reduction_factor": amp[0] / amp_unfiltered,
                      "analytic_sampled_reduction_factor": an[0] / an[1]},
        "out": str(out),
        "files": {k: str(v) for k, v in files.items()},
        "quick": bool(quick),
        "seed": seed,
        "config": config_to_dict(cfg),
        "versions": package_versions(),
        "wall_time_s": time.perf_counter() - t0,
    }
    # the numbers, with the configuration, seed and versions that produced them
    files["summary"] = out / "demo.json"
    record["files"]["summary"] = str(files["summary"])

    def write(tmp):
        with open(tmp, "w") as fh:
            fh.write(strict_json(record, indent=1) + "\n")

    atomic_write(files["summary"], write)
    return record
