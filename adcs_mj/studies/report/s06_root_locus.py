"""Section 6: the root locus, stability limits and poles at L = 0 and L_opt (prose:
s06_root_locus.md)."""

from __future__ import annotations

import math

import numpy as np

from adcs_mj.analytic.discrete import sampled_stability_limit
from adcs_mj.constants import FILTER_NAMES, SATURATION_FRACTION
from adcs_mj.studies.report.core import HAMMER_IMPULSE_N_M_S, Context, Section, ratio
from adcs_mj.viz import plots


def _stability_probe(ctx: Context, gain: float, filter: str) -> dict:
    """Run MuJoCo track following after a small HDA tap at ``gain``: stable or not.

    Returns
    -------
    dict
        ``gain``, ``filter``, ``verdict`` (``"stable"``, ``"growing"``, ``"limit cycle"``:
        the coil current saturates, as a loop unstable at the sample rate does, or
        ``"diverged"``), ``growth`` (peak track error over the last third of the run /
        peak over the middle third; below 1 the error decays), ``diverged_at_s``.
    """
    import warnings

    from adcs_mj.errors import SimulationDiverged
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.engine import LoopStabilityWarning

    scn = scenarios.impulse("theta", HAMMER_IMPULSE_N_M_S, duration_s=0.15,
                              contact_ms=0.0)  # ideal: the probe must not saturate
    out = {"gain": gain, "filter": filter, "growth": None, "diverged_at_s": None}
    try:
        with warnings.catch_warnings():
            # probing beyond the limit is the point: the report states the verdict itself
            warnings.simplefilter("ignore", LoopStabilityWarning)
            res = ctx.sim(("probe",), scn, gain=gain, filter=filter)
    except SimulationDiverged as exc:
        return {**out, "verdict": "diverged", "diverged_at_s": exc.time_s}
    pes = np.abs(res.signals["pes_tracks"])
    n = len(pes)
    growth = float(pes[2 * n // 3:].max() / pes[n // 3:2 * n // 3].max())
    limit_a = ctx.cfg.servo.current_limit_a
    saturated = np.abs(res.signals["current_a"]).max() >= SATURATION_FRACTION * limit_a
    verdict = "limit cycle" if saturated else ("growing" if growth >= 1.0 else "stable")
    return {**out, "verdict": verdict, "growth": growth}


def _poles_text(poles) -> str:
    """Poles as ``re +- j im`` (one entry per conjugate pair), rad/s."""
    items = []
    for p in poles:
        if p.imag < -1e-9:
            continue
        items.append(f"{p.real:.1f}" if abs(p.imag) <= 1e-9 else
                     f"{p.real:.1f} \u00b1 {p.imag:.1f}j")
    return "; ".join(items)


def run(ctx: Context) -> dict:
    """Continuous and digital stability limits, poles, and MuJoCo runs bracketing them."""
    from adcs_mj.analytic import closed_loop_poles, stability_limit

    cfg, prose = ctx.cfg, ctx.prose
    lopt = cfg.l_opt
    limits = {name: stability_limit(cfg, name) for name in FILTER_NAMES}
    sampled = {name: sampled_stability_limit(cfg, name) for name in FILTER_NAMES}
    fig = plots.plot_root_locus(cfg, limits=limits, n_gains=ctx.settings.root_locus_points)
    figs = [ctx.figure("root_locus", fig)]
    rows, prow, results = [], [], {}
    for name in FILTER_NAMES:
        p0, p1 = closed_loop_poles(cfg, 0.0, name), closed_loop_poles(cfg, lopt, name)
        rows.append([plots.FILTER_LABELS[name], limits[name], ratio(limits[name], lopt),
                     sampled[name], ratio(sampled[name], lopt)])
        prow.append([plots.FILTER_LABELS[name], _poles_text(p0), _poles_text(p1)])
        results[name] = {"stability_limit": limits[name],
                         "stability_limit_over_L_opt": ratio(limits[name], lopt),
                         "sampled_stability_limit": sampled[name],
                         "poles_L0": p0, "poles_Lopt": p1}
    probes = []
    for name in (("none",) if ctx.settings.quick else FILTER_NAMES):
        if not math.isfinite(sampled[name]):
            continue  # stable at every gain searched: nothing to bracket
        for factor in (0.9, 1.1):
            pr = _stability_probe(ctx, factor * sampled[name], name)
            probes.append([plots.FILTER_LABELS[name], factor, pr["gain"],
                           pr["verdict"] if pr["diverged_at_s"] is None else
                           prose("cell.diverged", ms=pr["diverged_at_s"] * 1e3), pr["growth"]])
            results[name].setdefault("mujoco_probes", []).append(pr)
    tables = [
        ctx.table("limits", ["filter", "limit (continuous), V/V", "/ L_opt",
                             "limit (digital 20 kHz), V/V", "/ L_opt"], rows),
        ctx.table("probes", ["filter", "L / digital limit", "L, V/V", "MuJoCo", "error growth"],
                  probes),
        ctx.table("poles", ["filter", "L = 0", "L = L_opt"], prow),
    ]
    continuous = ", ".join(prose("item.continuous", margin=ratio(limits[k], lopt),
                                 filter=plots.FILTER_LABELS[k]) for k in FILTER_NAMES)
    digital = ", ".join(prose("item.digital", margin=ratio(sampled[k], lopt))
                        for k in FILTER_NAMES)
    text = prose("text", continuous=continuous, digital=digital)
    return {"text": text, "figures": figs, "tables": tables, "results": results}


SECTION = Section(6, "root_locus", "Root locus: stability limit and poles at L = 0 and L = L_opt",
                  run, "s06_root_locus.md")
