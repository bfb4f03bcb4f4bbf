"""``adcs-mj demo``: the main job in one command (``make demo``).

Parses the options, runs :func:`adcs_mj.studies.demo.demo` and prints its short
summary: the optimal gain ``L_opt``, the stability margin, the settle time a seek saves,
the reduction of the track error under 80 Hz frame vibration, and the files written
under ``--out`` (default ``renders/``): ``windup.mp4``, ``windup_still.png``,
``seek.png``, ``vibration_80hz.png``, ``root_locus.png``, ``error_surface.png`` and
``demo.json``.

``--quick`` is a lighter run for tests (a small, short video; a shorter vibration run);
the default is the real demo.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from adcs_mj.config import DriveConfig
from adcs_mj.constants import FILTER_NAMES
from adcs_mj.studies.demo import VIB_AMP_G, VIB_FREQ_HZ, demo

NAME = "demo"
HELP = "the main job: summary numbers, the side-by-side wind-up video and a few plots"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "outputs", "VIB_FREQ_HZ",
           "VIB_AMP_G"]

#: The files ``demo`` writes in ``--out`` (module docstring).
FILES = ("windup.mp4", "windup.json", "windup_still.png", "seek.png", "vibration_80hz.png",
         "root_locus.png", "error_surface.png", "demo.json")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``--out DIR``, ``--tracks N``, ``--vib-filter``, ``--quick``, ``--seed``."""
    p.add_argument("--out", default="renders", metavar="DIR",
                   help="output directory for the video and the plots (default renders/)")
    p.add_argument("--tracks", type=float, default=400.0, metavar="N",
                   help="seek length of the wind-up video and the settle-time saving")
    p.add_argument("--vib-filter", default="lp400", choices=list(FILTER_NAMES),
                   help="ADCS sensor filter of the 80 Hz vibration run (default lp400, "
                        "the source's realistic case)")
    p.add_argument("--quick", action="store_true",
                   help="lighter run for tests: a small, short video and shorter runs")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed")


def outputs(args: argparse.Namespace) -> list:
    """The output folder and the files written in it."""
    from adcs_mj.cli._outputs import dir_output

    return [dir_output("--out", args.out, *FILES)]


def run(args: argparse.Namespace, cfg: DriveConfig) -> dict:
    """Run :func:`demo` with the command-line options."""
    from adcs_mj.simulation.scenarios import check_for_drive, seek

    check_for_drive(seek(args.tracks), cfg)  # before the analyses, not after them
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
