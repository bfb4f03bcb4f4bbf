"""``adcs-mj reproduce --out DIR``: every analysis of the source, regenerated as a report.

Writes ``DIR/index.md``, a self-contained ``DIR/index.html``, ``DIR/results.json`` and
the figures (see :mod:`adcs_mj.studies.report`). ``--only 5`` or ``--only 2,8`` regenerates
some sections and keeps the others of an existing report of the same drive and setting;
``--quick`` is a reduced setting for previews and tests.
"""

from __future__ import annotations

import argparse

from adcs_mj.config import DriveConfig

NAME = "reproduce"
HELP = "regenerate every analysis of the source (figures, tables) into DIR/index.md and .html"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "outputs"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``--out DIR``, ``--only N[,M]``, ``--quick``, ``--seed N``."""
    from adcs_mj.studies.report import ANALYSES  # the registry's sections, for the help

    p.add_argument("--out", default="renders/report", metavar="DIR",
                   help="output directory (default renders/report)")
    p.add_argument("--only", default=None, metavar="N[,M]",
                   help=f"regenerate only these analyses (1-{max(ANALYSES)}), keeping the "
                        "others")
    p.add_argument("--quick", action="store_true",
                   help="reduced setting: coarser grids, fewer and shorter MuJoCo runs")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of the seek mix and the simulations")


def outputs(args: argparse.Namespace) -> list:
    """The report's folder and its index and results files."""
    from adcs_mj.cli._outputs import dir_output

    return [dir_output("--out", args.out, "index.md", "index.html", "results.json")]


def run(args: argparse.Namespace, cfg: DriveConfig) -> dict:
    """Build the report; return where it is and its headline numbers."""
    from adcs_mj.studies.report import ANALYSES, build_report, parse_only

    numbers = parse_only(args.only)
    rep = build_report(cfg, args.out, only=numbers, quick=args.quick, seed=args.seed,
                       quiet=args.quiet, config_path=args.config)
    secs = rep["sections"]
    figures = [f"{args.out}/{fg['file']}" for s in secs.values() for fg in s["figures"]]
    return {
        "out": str(args.out),
        "index_md": rep["paths"]["index.md"],
        "index_html": rep["paths"]["index.html"],
        "results_json": rep["paths"]["results.json"],
        "sections": {k: {"title": v["title"], "wall_time_s": v.get("wall_time_s")}
                     for k, v in secs.items()},
        "regenerated": numbers,
        "n_analyses": len(ANALYSES),
        "figures": figures,
        "quick": bool(args.quick),
        "seed": args.seed,
        "wall_time_s": rep["wall_time_s"],
    }


def summary(rec: dict) -> str:
    """Where the report is and what was regenerated."""
    lines = [f"reproduction report in {rec['out']}  ({'quick' if rec['quick'] else 'full'} "
             f"setting, regenerated sections {','.join(str(n) for n in rec['regenerated'])} "
             f"in {rec['wall_time_s']:.1f} s)"]
    for k, v in rec["sections"].items():
        t = v.get("wall_time_s")
        lines.append(f"  {k}. {v['title']}" + ("" if t is None else f"  [{t:.1f} s]"))
    lines += [f"  open {rec['index_html']} (self-contained) or {rec['index_md']}",
              f"  numbers: {rec['results_json']}"]
    return "\n".join(lines)
