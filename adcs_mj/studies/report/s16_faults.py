"""Section 16: accelerometer faults without ADCS, unsupervised and supervised, and the
supervisor's false-alarm census (prose: s16_faults.md; docs/faults.md)."""

from __future__ import annotations

import numpy as np

from adcs_mj.studies.report.core import Context, Section


def plot_fault_multiples(traces: dict):
    """Small multiples: one panel per fault kind, the PES of the three modes against time.

    Parameters
    ----------
    traces : dict
        ``{"time_s", "start_s", "kinds": {kind: {mode: pes or None}}}`` (modes ``off``,
        ``adcs``, ``supervised``; ``None``: the run diverged), as
        :func:`adcs_mj.studies.faults.fault_study` fills it.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from adcs_mj.viz.plots import _figure

    kinds = list(traces["kinds"])
    ncols = 4
    nrows = -(-len(kinds) // ncols)
    fig, axes = _figure(nrows, ncols, size=(11.0, 2.4 * nrows + 0.6), sharex=True)
    t_ms = 1e3 * traces["time_s"]
    styles = {"off": ("0.6", "ADCS off"), "adcs": ("tab:red", "ADCS, no supervisor"),
              "supervised": ("tab:blue", "ADCS, supervised")}
    for ax, kind in zip(axes.flat, kinds, strict=False):
        off = traces["kinds"][kind].get("off")
        lim = 1.6 * np.abs(off).max() if off is not None else 1.0
        for mode, (colour, label) in styles.items():
            pes = traces["kinds"][kind].get(mode)
            if pes is None:
                ax.text(0.02, 0.9, f"{label}: diverged", transform=ax.transAxes,
                        color=colour, fontsize=7)
                continue
            ax.plot(t_ms, pes, color=colour, lw=0.8, label=label)
        ax.axvline(1e3 * traces["start_s"], color="k", ls=":", lw=0.8)
        ax.set_ylim(-lim, lim)
        ax.set_title(kind.replace("_", " "), fontsize=9)
    for ax in axes.flat[len(kinds):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time (ms)")
    for ax in axes[:, 0]:
        ax.set_ylabel("PES (tracks)")
    axes.flat[0].legend(fontsize=7, loc="lower left")
    return fig


def _ms(s):
    return None if s is None else 1e3 * s


def run(ctx: Context) -> dict:
    """Every fault kind on sensor A in each scene, recovery, and the census."""
    from adcs_mj.studies.faults import (
        FAULT_SCENES,
        PEAK_RATIO,
        QUICK_SCENES,
        false_alarm_census,
        fault_study,
        recovery_study,
        target_summary,
    )

    quick, seed = ctx.settings.quick, ctx.settings.seed
    traces: dict = {}
    study = fault_study(ctx.cfg, scenes=QUICK_SCENES if quick else FAULT_SCENES, seed=seed,
                        traces=traces)
    recovery = recovery_study(ctx.cfg, seed=seed,
                              **({"kinds": ("stuck", "bias_step")} if quick else {}))
    census = false_alarm_census(ctx.cfg, quick=quick, seed=seed, rack=not quick)
    summary = target_summary(study, recovery, census)
    figs = [ctx.figure("faults", plot_fault_multiples(traces),
                       start_ms=1e3 * traces["start_s"])]
    cols = ["scene", "fault", "peak off", "peak ADCS", "peak supervised", "sigma off",
            "sigma ADCS", "sigma supervised", "peak ratio", "sigma ratio",
            "detected (ms)", "targets"]
    rows = [[r["scene"], r["kind"], r["off"]["peak_tracks"], r["adcs"]["peak_tracks"],
             r["supervised"]["peak_tracks"], r["off"]["sigma_tracks"],
             r["adcs"]["sigma_tracks"], r["supervised"]["sigma_tracks"], r["peak_ratio"],
             r["sigma_ratio"], _ms(r.get("detection_s")),
             "met" if r["meets"] else "missed"] for r in study]
    tables = [
        ctx.table("study", cols, rows, ratio=PEAK_RATIO),
        ctx.table("recovery", ["fault", "detected", "recovery (ms)", "target"],
                  [[r["kind"], r["detected"], 1e3 * r["recovery_s"],
                    "met" if r["meets"] else "missed"] for r in recovery]),
        ctx.table("census", ["run", "supervisor events", "bit for bit the unsupervised run"],
                  [[r["label"], r["events"], r["identical"]] for r in census]),
    ]
    missed = [f"{r['scene']} {r['kind']}" for r in study if not r["meets"]]
    text = ctx.prose(
        "text", cases=summary["cases"], ratio=PEAK_RATIO,
        never_worse=summary["never_worse_than_off"],
        worst_peak=summary["worst_peak_ratio"], worst_sigma=summary["worst_sigma_ratio"],
        detected=summary["abrupt_detected_within_2ms"], abrupt=summary["abrupt_cases"],
        recovered=summary["recovered_within_20ms"], recoveries=summary["recovery_cases"],
        worst_recovery_ms=1e3 * summary["worst_recovery_s"],
        identical=summary["census_identical"], census=summary["census_runs"],
        alarms=summary["census_false_alarms"],
        missed=", ".join(missed) if missed else "none")
    return {"text": text, "figures": figs, "tables": tables,
            "results": {"summary": summary, "study": study, "recovery": recovery,
                        "census": census}}


SECTION = Section(16, "faults",
                  "Accelerometer faults: without ADCS, unsupervised and supervised; "
                  "false alarms", run, "s16_faults.md")
