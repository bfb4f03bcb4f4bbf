"""``adcs-mj demo``: the main job in one command (``make demo``).

Prints a short summary of what the ADCS does for the configured drive -- the optimal
gain ``L_opt``, the stability margin (stability limit / ``L_opt``), the settle time
a seek saves, the reduction of the track error under 80 Hz frame vibration -- and
writes, under ``--out`` (default ``renders/``):

- ``windup.mp4``: the side-by-side wind-up video, the same seek without and with ADCS
  (:func:`adcs_mj.viz.video.render_windup`);
- ``windup_still.png``: one frame of it, shortly after the heads arrive;
- ``seek.png``, ``vibration_80hz.png``, ``root_locus.png``, ``error_surface.png``.

``--quick`` is a lighter run for tests (a small, short video; a shorter vibration run);
the default is the real demo.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from adcs_mj.config import DriveConfig, config_to_dict
from adcs_mj.errors import ScenarioError
from adcs_mj.jsonio import strict_json
from adcs_mj.provenance import package_versions
from adcs_mj.simulation.results import atomic_write

NAME = "demo"
HELP = "the main job: summary numbers, the side-by-side wind-up video and a few plots"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "demo"]

#: Frame vibration of the demo: 80 Hz along x, amplitude in g.
VIB_FREQ_HZ = 80.0
VIB_AMP_G = 0.5


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``--out DIR``, ``--tracks N``, ``--vib-filter``, ``--quick``, ``--seed``."""
    p.add_argument("--out", default="renders", metavar="DIR",
                   help="output directory for the video and the plots (default renders/)")
    p.add_argument("--tracks", type=float, default=400.0, metavar="N",
                   help="seek length of the wind-up video and the settle-time saving")
    p.add_argument("--vib-filter", default="lp400", choices=["none", "lp200", "lp400"],
                   help="ADCS sensor filter of the 80 Hz vibration run (default lp400, "
                        "the source's realistic case)")
    p.add_argument("--quick", action="store_true",
                   help="lighter run for tests: a small, short video and shorter runs")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed")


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
    from adcs_mj.viz import plots

    t0 = time.perf_counter()
    scn = scenarios.seek(tracks)  # validates --tracks before any work
    if vib_filter not in ("none", "lp200", "lp400"):
        raise ScenarioError("--vib-filter", vib_filter, "one of ['none', 'lp200', 'lp400']")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lopt = cfg.l_opt
    filt = cfg.sensor.filter
    _log(quiet, f"L_opt = {lopt:.5g}; stability limit of the {filt} loop ...")
    limit = stability_limit(cfg, filt)
    digital = sampled_stability_limit(cfg, filt)

    _log(quiet, f"{tracks:g}-track seek without and with ADCS (MuJoCo) ...")
    seek_runs = [Simulator(cfg, scn, gain=g, filter=filt, seed=seed).run() for g in (0.0, lopt)]
    settle = [r.metrics["settle_ms"] for r in seek_runs]
    if None in settle:
        raise ScenarioError("--tracks", tracks, "a seek that settles within the run "
                            f"({scn.duration_s * 1e3:.0f} ms)")

    _log(quiet, f"{VIB_FREQ_HZ:g} Hz frame x vibration without and with ADCS "
                f"({vib_filter}) ...")
    vscn = scenarios.vibration("x", VIB_FREQ_HZ, VIB_AMP_G, duration_s=0.2 if quick else None)
    vib_runs = [Simulator(cfg, vscn, gain=g, filter=vib_filter if g else "none",
                          seed=seed).run() for g in (0.0, lopt)]
    amp = [r.metrics["pes_amplitude_tracks"] for r in vib_runs]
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
        "vibration_plot": plots.plot_vibration(vib_runs, out=out / "vibration_80hz.png"),
        "root_locus_plot": plots.plot_root_locus(cfg, limits={filt: limit},
                                                 n_gains=120 if quick else 300,
                                                 out=out / "root_locus.png"),
        "error_surface_plot": plots.plot_error_surface(
            cfg, gains=None if not quick else [0.0, 2e-4, 4e-4, 6e-4, 8e-4, 1e-3],
            freqs_hz=None if not quick else [10.0, 50.0, 100.0, 150.0, 200.0],
            out=out / "error_surface.png"),
    }
    _log(quiet, "side-by-side wind-up video (headless OpenGL) ...")
    from adcs_mj.viz.video import render_still, render_windup

    vopts = {"width": 320, "height": 240, "slowmo": 10.0} if quick else {}
    arrival_s = (seek_runs[0].metrics["arrival_ms"] or 0.0) * 1e-3
    files["still"] = render_still(seek_runs, out / "windup_still.png",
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


def run(args: argparse.Namespace, cfg: DriveConfig) -> dict:
    """Run :func:`demo` with the command-line options."""
    return demo(cfg, args.out, tracks=args.tracks, vib_filter=args.vib_filter,
                quick=args.quick, seed=args.seed, quiet=args.quiet)


def summary(rec: dict) -> str:
    """The demo's short readable summary and where its files are."""
    from adcs_mj.viz.plots import FILTER_LABELS

    s, v, f = rec["seek"], rec["vibration"], rec["files"]
    return "\n".join([
        "adcs-mj demo: active disturbance compensation (ADCS) on the thesis drive",
        f"  optimal ADCS gain   L_opt = {rec['L_opt']:.5g} V/V (I_act / (K_t K_amp Q))",
        f"  stability margin    {rec['stability_margin']:.1f} x L_opt "
        f"(limit {rec['stability_limit']:.4g}, {FILTER_LABELS[rec['filter']]}, continuous loop; "
        f"{rec['digital_stability_margin']:.1f} x in the 20 kHz digital loop)",
        f"  {s['tracks']:g}-track seek     settles in {s['settle_ms_with']:.2f} ms with ADCS, "
        f"{s['settle_ms_without']:.2f} ms without: {s['settle_saved_ms']:.2f} ms saved",
        f"  {v['freq_hz']:g} Hz vibration    track error {v['amplitude_without_tracks']:.3g} -> "
        f"{v['amplitude_with_tracks']:.3g} tracks ({v['amp_g']:g} g, "
        f"{FILTER_LABELS[v['filter']]}): {v['reduction_factor']:.2f} x smaller",
        *([f"                      unfiltered ADCS: -> {v['amplitude_with_unfiltered_tracks']:.3g}"
           f" tracks, {v['unfiltered_reduction_factor']:.1f} x smaller"]
          if v["filter"] != "none" else []),
        f"  wrote {f['video']} (without | with ADCS, side by side)",
        f"        {f['still']}",
        "        " + ", ".join(Path(f[k]).name for k in ("seek_plot", "vibration_plot",
                                                        "root_locus_plot", "error_surface_plot",
                                                        "summary") if k in f)
        + f" in {rec['out']}",
        f"  ({rec['wall_time_s']:.0f} s; the full reproduction report: "
        "adcs-mj reproduce --out renders/report)",
    ])
