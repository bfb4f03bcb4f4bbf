"""``adcs-mj score ieej-2022``: a public benchmark, scored as its authors score it.

``--config`` names the benchmark's drive file (default: the shipped
``models/ieej_2022.toml``); see ``docs/ieej_2022.md``.
"""

from __future__ import annotations

import argparse

from adcs_mj.errors import OptionError

NAME = "score"
HELP = ("score a public benchmark: the IEEJ 2022 HDD benchmark's nine cases (3 sigma of "
        "the head position in percent of track, PZT stroke, stability)")

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "outputs", "load_run_config",
           "exit_status", "BENCHMARKS"]

#: Benchmarks this command scores.
BENCHMARKS = ("ieej-2022",)


def _case(text: str):
    if text == "all":
        return "all"
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--case = {text!r} is not allowed: expected a case number (1..9) or 'all'"
        ) from None


#: ``--config`` of score names the benchmark's drive file, not a thesis-drive file
CONFIG_HELP = "the benchmark's drive file (default: models/ieej_2022.toml)"


def add_arguments(p) -> None:
    p.add_argument("benchmark", choices=BENCHMARKS, help="the benchmark (ieej-2022)")
    p.add_argument("--case", type=_case, default="all", metavar="N|all",
                   help="the case to score, 1..9, or all (default: all, on every core)")
    p.add_argument("--controller", default="baseline", metavar="baseline|FILE.npz",
                   help="the servo: the benchmark's baseline (default) or an .npz in its "
                        "layout (Cd_vcm_A ... Fm_pzt_D)")
    p.add_argument("--adcs", default="off", choices=("off", "ideal", "accelerometer"),
                   help="feed the base's angular acceleration forward: off (default), "
                        "ideal (the true one), accelerometer (the measured pair)")
    p.add_argument("--engine", default="linear", choices=("linear", "mujoco"),
                   help="linear (exact, default) or mujoco (RV as the base's rotation)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="write case{N}.npz (scored time series) and ieej_2022.png there")
    p.add_argument("--sensor-config", metavar="FILE.toml", default=None,
                   help="a drive file whose [sensor] is the accelerometer chain of --adcs "
                        "accelerometer (default: the sheet of docs/sensors.md)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes for several cases (default: every core)")


def load_run_config(args):
    """The benchmark drive (``--config``, default the shipped one), validated."""
    from adcs_mj.benchmarks.ieej_2022.drive import load_benchmark_drive

    return load_benchmark_drive(args.config)


def outputs(args) -> list:
    from adcs_mj.cli._outputs import dir_output

    if args.out is None:
        return []
    cases = range(1, 10) if args.case == "all" else [args.case]
    return [dir_output("--out", args.out, "ieej_2022.png",
                       *(f"case{c}.npz" for c in cases))]


def run(args, drive) -> dict:
    from adcs_mj.benchmarks.ieej_2022.runner import score_benchmark

    if args.workers is not None and args.workers < 1:
        raise OptionError("workers", args.workers, "an integer >= 1")
    if args.sensor_config is not None and args.adcs != "accelerometer":
        raise OptionError("--sensor-config", args.sensor_config, "given with --adcs "
                          "accelerometer only (the chain the measured pair goes through)")
    return score_benchmark(drive.source, cases=args.case, controller=args.controller,
                           adcs=args.adcs, engine=args.engine, out_dir=args.out,
                           workers=args.workers, quiet=args.quiet,
                           sensor_file=args.sensor_config)


def summary(rec: dict) -> str:
    published = {p["case"]: p for p in rec.get("published", [])}
    lines = [f"IEEJ 2022 HDD benchmark: engine {rec['engine']}, ADCS {rec['adcs']}, "
             f"controller {rec['controller']}",
             "  case   3 sigma %Tp (published)   RV alone   max|y_pzt| nm (published)  stable"]
    for s in rec["cases"]:
        p = published.get(s["case"])
        if not s["stable"]:
            lines.append(f"  {s['case']:>4}   UNSTABLE: the loop's spectral radius is "
                         f"{s['spectral_radius']:.6g} >= 1 (not simulated)")
            continue
        lines.append(
            f"  {s['case']:>4}   {s['three_sigma_percent_track']:8.4f} "
            f"({p['three_sigma_percent_track'] if p else float('nan'):6.2f})      "
            f"{s['rv_only_three_sigma_percent_track']:7.4f}   "
            f"{s['pzt_stroke_max_nm']:8.3f} ({p['pzt_stroke_max_nm'] if p else float('nan'):6.2f})"
            f"{'' if s['pzt_stroke_ok'] else ' OVER LIMIT'}       "
            f"{'yes' if s['stable'] else 'NO'}")
    worst = rec["worst_three_sigma_percent_track"]
    lines.append(f"  worst: case {rec['worst_case']}, "
                 + ("unstable" if worst is None else f"{worst:.4f} % of track")
                 + f"; {rec['wall_s']:.1f} s wall")
    if "out" in rec:
        lines.append(f"  wrote {rec['out']['plot']} and {len(rec['out']['cases_npz'])} npz")
    return "\n".join(lines)


def exit_status(rec: dict) -> int:
    """1 when a case's loop is unstable (its record is still printed), else 0."""
    return 0 if rec["all_stable"] else 1
