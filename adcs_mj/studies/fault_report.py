"""The report section on accelerometer faults (``docs/faults.md``).

For each fault kind: the PES without ADCS, with ADCS and no supervisor, and with the
supervisor, as small multiples (80 Hz frame vibration) and a table over the scenes of
:data:`~adcs_mj.studies.faults.FAULT_SCENES` (peak, sigma, detection time); the
recovery after a fault with an end; and the false-alarm census over the registry.

:func:`fault_section` builds the section in the report's format (``number``, ``key``,
``title``, ``text``, ``figures``, ``tables``, ``results``, ``command``) from the report's
context. It is not numbered among :data:`adcs_mj.studies.report.ANALYSES` (that would
renumber the report's ``--only`` range); :func:`write_fault_report` writes it as a
report of its own (``scripts/fault_targets.py --report DIR``).
"""

from __future__ import annotations

import numpy as np

from adcs_mj.physics.faults import FAULT_KINDS

__all__ = ["SECTION", "fault_section", "write_fault_report", "plot_fault_multiples",
           "fault_traces"]

#: The section's number, key and title.
SECTION = (15, "faults",
           "Accelerometer faults: without ADCS, unsupervised and supervised; false alarms")
#: The command that regenerates it.
COMMAND = "python scripts/fault_targets.py --report DIR"


def fault_traces(cfg, *, kinds=FAULT_KINDS, duration_s: float = 0.1, start_s: float = 0.05,
                 seed: int = 0) -> dict:
    """PES traces per kind and mode under 80 Hz, 0.5 g frame x vibration.

    Returns
    -------
    dict
        ``{"time_s": ndarray, "start_s": float, "kinds": {kind: {mode: pes or None}}}``
        (``None``: the run diverged).
    """
    from adcs_mj.config import with_overrides
    from adcs_mj.errors import SimulationDiverged
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator
    from adcs_mj.studies.faults import MODES

    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=duration_s)
    out: dict = {"start_s": start_s, "kinds": {}}
    for kind in kinds:
        row = {"sensor": "a", "kind": kind, "start_s": start_s}
        faulty = with_overrides(cfg, {"sensor.faults": [row]})
        traces = {}
        for mode in MODES:
            c = with_overrides(faulty, {"adcs.supervisor":
                                        "on" if mode == "supervised" else "off"})
            try:
                res = Simulator(c, scn, gain=0.0 if mode == "off" else "opt", seed=seed,
                                quiet=True).run()
            except SimulationDiverged:
                traces[mode] = None
                continue
            out["time_s"] = res.signals["time_s"]
            traces[mode] = res.signals["pes_tracks"]
        out["kinds"][kind] = traces
    return out


def plot_fault_multiples(traces: dict):
    """Small multiples: one panel per kind, PES of the three modes against time.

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


def _fmt_ms(s):
    return None if s is None else 1e3 * s


def fault_section(ctx) -> dict:
    """The section (``ctx``: the report's context, its ``cfg``, ``settings``, ``figure``)."""
    from adcs_mj.jsonio import to_jsonable
    from adcs_mj.studies.faults import (
        FAULT_SCENES,
        PEAK_RATIO,
        false_alarm_census,
        fault_study,
        recovery_study,
        target_summary,
    )
    from adcs_mj.studies.report import _table

    quick, seed = ctx.settings.quick, ctx.settings.seed
    number, key, title = SECTION
    scenes = FAULT_SCENES[:1] if quick else FAULT_SCENES
    study = fault_study(ctx.cfg, scenes=scenes, seed=seed)
    recovery = recovery_study(ctx.cfg, seed=seed)
    census = false_alarm_census(ctx.cfg, quick=quick, seed=seed, rack=not quick)
    summary = target_summary(study, recovery, census)
    traces = fault_traces(ctx.cfg, seed=seed)
    figs = [ctx.figure(number, "faults", plot_fault_multiples(traces),
                       "PES per fault kind (sensor A, from 50 ms, 0.5 g 80 Hz frame x "
                       "vibration): ADCS off, ADCS without supervisor, ADCS supervised.")]
    cols = ["scene", "fault", "peak off", "peak ADCS", "peak supervised", "sigma off",
            "sigma ADCS", "sigma supervised", "peak ratio", "sigma ratio",
            "detected (ms)", "targets"]
    rows = [[r["scene"], r["kind"], r["off"]["peak_tracks"], r["adcs"]["peak_tracks"],
             r["supervised"]["peak_tracks"], r["off"]["sigma_tracks"],
             r["adcs"]["sigma_tracks"], r["supervised"]["sigma_tracks"], r["peak_ratio"],
             r["sigma_ratio"], _fmt_ms(r.get("detection_s")),
             "met" if r["meets"] else "missed"] for r in study]
    tables = [
        _table("Each fault kind on sensor A (default parameters): PES peak after the fault "
               "(after arrival for the seek) and sigma over the last 0.1 s, tracks", cols,
               rows, f"Ratios: supervised / off (target <= {PEAK_RATIO:g}); detection "
               "after the fault's start (target <= 2 ms for stuck, dropout, rail, gain "
               "step, bias step). Peak and sigma 'inf': the run diverged."),
        _table("Recovery: a 20 ms fault under 80 Hz vibration, time from its end to full "
               "gain (target <= 20 ms)", ["fault", "detected", "recovery (ms)", "target"],
               [[r["kind"], r["detected"], 1e3 * r["recovery_s"],
                 "met" if r["meets"] else "missed"] for r in recovery]),
        _table("False-alarm census: healthy sensors, supervisor off and on",
               ["run", "supervisor events", "bit for bit the unsupervised run"],
               [[r["label"], r["events"], r["identical"]] for r in census]),
    ]
    missed = [f"{r['scene']} {r['kind']}" for r in study if not r["meets"]]
    text = (f"Over {summary['cases']} fault runs the supervised PES is never worse than "
            f"without ADCS by more than {PEAK_RATIO:g}x in {summary['never_worse_than_off']}"
            f" (worst peak ratio {summary['worst_peak_ratio']:.3g}, sigma ratio "
            f"{summary['worst_sigma_ratio']:.3g}); {summary['abrupt_detected_within_2ms']} "
            f"of {summary['abrupt_cases']} abrupt faults are detected within 2 ms; "
            f"{summary['recovered_within_20ms']} of {summary['recovery_cases']} recover "
            f"within 20 ms (worst {1e3 * summary['worst_recovery_s']:.3g} ms). With healthy "
            f"sensors {summary['census_identical']} of {summary['census_runs']} census runs "
            f"equal the unsupervised run bit for bit ({summary['census_false_alarms']} with "
            "a supervisor event). Missed: " + (", ".join(missed) if missed else "none")
            + ". A gain step of one sensor leaves a feed still better than none; the "
            "supervisor keeps it unless a jump at the step shows it (docs/faults.md).")
    return {"number": number, "key": key, "title": title, "text": text, "figures": figs,
            "tables": tables, "command": COMMAND,
            "results": to_jsonable({"summary": summary, "study": study,
                                    "recovery": recovery, "census": census})}


def write_fault_report(cfg, out_dir, *, quick: bool = False, seed: int = 0,
                       quiet: bool = True) -> dict:
    """The section as a report of its own in ``out_dir`` (``index.md``, ``index.html``,
    ``results.json``, the figure), with the configuration, seed and versions."""
    import time
    from pathlib import Path

    import adcs_mj
    from adcs_mj.config import config_to_dict
    from adcs_mj.progress import Progress
    from adcs_mj.provenance import machine_info, package_versions
    from adcs_mj.studies.report import ReportSettings, _config_hash, _Context
    from adcs_mj.viz.report import write_report

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    settings = ReportSettings(quick=bool(quick), seed=int(seed))
    ctx = _Context(cfg, out_dir, settings, quiet, COMMAND,
                   Progress("faults", total=1, quiet=quiet, min_interval_s=0.0))
    t0 = time.perf_counter()
    sec = fault_section(ctx)
    sec["wall_time_s"] = time.perf_counter() - t0
    report = {"command": COMMAND + (" --quick" if quick else ""),
              "settings": {"quick": settings.quick, "seed": settings.seed},
              "l_opt": cfg.l_opt, "config_path": None, "config_sha256": _config_hash(cfg),
              "config": config_to_dict(cfg),
              "versions": {"adcs_mj": adcs_mj.__version__, **package_versions()},
              "machine": machine_info(), "wall_time_s": sec["wall_time_s"],
              "sections": {str(sec["number"]): sec}}
    report["paths"] = write_report(report, out_dir)
    return report
