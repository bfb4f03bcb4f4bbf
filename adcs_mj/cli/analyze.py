"""``adcs-mj analyze``: the analytic model in continuous time (detent mode, ADCS closed loop).

Parses the common options, runs :func:`adcs_mj.studies.analysis.analysis_report` and
prints its summary (or the JSON with ``--json``); progress goes to stderr unless
``--quiet``.
"""

from __future__ import annotations

import argparse

from adcs_mj.config import DriveConfig
from adcs_mj.studies.analysis import FREQS_HZ, GAIN_ERRORS, analysis_report

NAME = "analyze"
HELP = "analytic model: stability limits, poles, optimal gains and improvement factors"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "FREQS_HZ", "GAIN_ERRORS"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``analyze`` has only the common options (``--config``, ``--json``, ``--quiet``)."""


def run(args: argparse.Namespace, cfg: DriveConfig) -> dict:
    """Compute the report (see :func:`adcs_mj.studies.analysis.analysis_report`)."""
    return analysis_report(cfg, quiet=args.quiet)


def _fmt(x) -> str:
    return "unbounded" if x is None else f"{x:.4g}"


def summary(result: dict) -> str:
    """A readable summary of :func:`analysis_report`'s result."""
    lopt = result["L_opt"]
    lines = [f"L_opt = {lopt:.5g} V/V  (I_act / (K_t K_amp Q))", "",
             "Stability limit of L (root-locus crossing):"]
    for name, f in result["filters"].items():
        lim = f["stability_limit"]
        rel = "" if lim is None else f"  = {f['stability_limit_over_L_opt']:.4g} L_opt"
        dig = f["sampled_stability_limit"]
        rel += "" if dig is None else (f";  digital servo: {_fmt(dig)} = {dig / lopt:.4g} L_opt")
        lines.append(f"  {name:6s} {_fmt(lim)}{rel}")
    lines += ["", "Improvement factor at L_opt, frame x vibration (error L=0 / error L_opt):"]
    show = (10.0, 50.0, 100.0, 200.0)
    lines.append("  filter " + "".join(f"{h:>10.0f} Hz" for h in show))
    for name, f in result["filters"].items():
        table = dict((h, v) for h, v in f["improvement_at_Lopt_hz"])
        cells = "".join(f"{('exact' if table[h] is None else f'{table[h]:.3g}'):>13s}"
                        for h in show)
        lines.append(f"  {name:6s} {cells}")
    s = result["sampled"]
    table = dict((h, v) for h, v in s["improvement_at_Lopt_hz"])
    lines.append(f"  sampled at {s['sample_rate_hz']:g} Hz, unfiltered: "
                 + ", ".join(f"{table[h]:.3g} at {h:g} Hz" for h in show))
    lines += ["", "Gain error e (L = (1+e) L_opt, unfiltered): improvement factor"]
    lines.append("  " + ", ".join(f"{e:.0%}: {_fmt(v)}" for e, v in
                                  result["gain_error_improvement"][1::2]))
    paths = result.get("adcs_paths")
    if paths:
        lines += ["", "Digital stability limit by ADCS path (L / L_opt; continuous loop for "
                  "reference):"]
        for name in paths["digital"]:
            lines.append(f"  {name:6s} digital {_fmt(paths['digital'][name]['over_L_opt'])}, "
                         f"decoupled {_fmt(paths['decoupled'][name]['over_L_opt'])}, "
                         f"continuous {_fmt(paths['continuous'][name]['over_L_opt'])}")
        lines.append("  decoupled, unfiltered, vs its coupling-coefficient error: "
                     + ", ".join(f"{e:+.0%}: {_fmt(v)}"
                                 for e, v in paths["decoupled_coupling_error"]))
    analog = result.get("analog_paths")
    if analog:
        lines += ["", "Analog ADCS path (continuous ADCS and current loop, digital servo; "
                  "unfiltered) by current-loop bandwidth:"]
        for label, row in analog.items():
            name = "ideal" if row["current_loop_bandwidth_hz"] is None else f"{label} Hz"
            impr = row["improvement_80hz"]
            lines.append(f"  {name:9s} limit {_fmt(row['over_L_opt'])} L_opt, 80 Hz "
                         f"improvement at L_opt {'exact' if impr is None else f'{impr:.4g}'}")
    rv = result.get("random_vibration")
    if rv:
        lines += ["", "Random vibration, PES sigma (sampled loop, unfiltered; +- the relative "
                  "standard error of a 4 s record):"]
        for name, r in rv.items():
            lines.append(f"  {name:13s} {r['input_rms']:.4g} rms on {r['axis']}: "
                         f"{r['L0']['sigma_tracks']:.4g} tracks at L = 0 "
                         f"(+-{r['L0']['relative_standard_error']:.1%}), "
                         f"{r['Lopt']['sigma_tracks']:.4g} at L_opt "
                         f"(+-{r['Lopt']['relative_standard_error']:.1%}): "
                         f"{r['improvement']:.3g} x")
    lines += ["", "Mount modes:"]
    for m in result["modes"]:
        lines.append(f"  {m['damped_freq_hz']:7.2f} Hz damped ({m['natural_freq_hz']:.2f} Hz "
                     f"natural), zeta {m['damping_ratio']:.3f}, mostly {m['dominant_dof']}")
    return "\n".join(lines)
