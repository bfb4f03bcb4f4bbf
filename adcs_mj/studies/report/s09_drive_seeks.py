"""Section 9: seeks on the rigidly bolted drive, the seek mix and the hammer impulse
(prose: s09_drive_seeks.md)."""

from __future__ import annotations

import math

import numpy as np

from adcs_mj.studies.references import hda_impulse_analytic
from adcs_mj.studies.report.core import (
    HAMMER_IMPULSE_N_M_S,
    SEEK_COLUMNS,
    Context,
    Section,
    ratio,
    seek_rows,
)
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """Three seeks and a seek mix without and with ADCS; hammer taps against the
    sampled analytic loop."""
    from adcs_mj.simulation import scenarios
    from adcs_mj.studies.seek_stats import seek_mix, seek_stats

    cfg, st, prose = ctx.cfg, ctx.settings, ctx.prose
    lopt = cfg.l_opt
    pairs, rows, seeks = [], [], {}
    for n in (400, 440, 1300):
        scn = scenarios.seek(n)
        a, b = ctx.pair(("seek", n), scn, gain=lopt)
        pairs.append((f"{n} tracks", a, b))
        rows += seek_rows([(f"{n} tracks, without ADCS", a), (f"{n} tracks, with ADCS", b)])
        seeks[str(n)] = {"without": a.metrics, "with": b.metrics,
                         "settle_saved_ms": a.metrics["settle_ms"] - b.metrics["settle_ms"]}
    figs = [ctx.figure("seeks", plots.plot_seeks(pairs))]
    ctx.progress.log("  seeks done; seek mix")
    lengths = seek_mix(st.seek_mix_size, 2000, st.seed)
    mix = seek_stats(cfg, lengths, gain=lopt, seed=st.seed)
    mix_rows = [["mean seek time (settle), ms", mix["mean_settle_ms"]["without"],
                 mix["mean_settle_ms"]["with"], mix["improvement_pct"]]]
    # hammer tap on the HDA, MuJoCo and the sampled analytic loop: a finite contact (the
    # accelerometers see the force) and, for contrast, the ideal impulse (they do not)
    contact_ms = scenarios.HAMMER_CONTACT_MS
    irows, ires, shown = [], {}, []
    for c in (contact_ms, 0.0):
        scn = scenarios.impulse("theta", HAMMER_IMPULSE_N_M_S, contact_ms=c)
        k0 = int(math.ceil(scn.impulses[0].time_s / cfg.servo.sample_period_s - 1e-9))
        what = f"{c:g} ms contact" if c else "ideal impulse"
        pair = []
        runs = ctx.pair(("impulse", c), scn, gain=lopt)
        for label, g, res in zip(("without ADCS", "with ADCS"), (0.0, lopt), runs, strict=True):
            an = hda_impulse_analytic(cfg, g, "none", HAMMER_IMPULSE_N_M_S, k0,
                                      len(res.signals["time_s"]), contact_s=c * 1e-3)
            pk_an, pk_mj = float(np.max(np.abs(an))), res.metrics["pes_peak_tracks"]
            rms_an, rms_mj = float(np.sqrt(np.mean(an ** 2))), res.metrics["pes_rms_tracks"]
            irows.append([f"{what}, {label}", pk_an, pk_mj, rms_an, rms_mj,
                          ratio(pk_mj - pk_an, pk_an)])
            ires.setdefault(what, {})[label] = {
                "analytic_peak_tracks": pk_an, "mujoco_peak_tracks": pk_mj,
                "analytic_rms_tracks": rms_an, "mujoco_rms_tracks": rms_mj}
            pair.append((res, an))
        gain_rows = irows[-2:]
        factor = [ratio(gain_rows[0][i], gain_rows[1][i]) for i in (1, 2, 3, 4)]
        irows.append([f"{what}, improvement factor", *factor,
                      ratio(factor[1] - factor[0], factor[0])])
        ires[what]["improvement"] = {"analytic_peak": factor[0], "mujoco_peak": factor[1],
                                     "analytic_rms": factor[2], "mujoco_rms": factor[3]}
        if c:
            shown = pair
    ires["contact_ms"] = contact_ms
    fig = plots.plot_runs(
        [r for r, _ in shown], signals=("pes_tracks", "current_a"), t_ms=(0.0, 60.0),
        title=f"Track error after a {HAMMER_IMPULSE_N_M_S:g} N m s hammer tap on the HDA, "
              f"{contact_ms:g} ms contact (track following)")
    ax = fig.axes[0]
    for k, (res, an) in enumerate(shown):
        ax.plot(res.signals["time_s"] * 1e3, an, ls=(0, (2, 2)), color="k", lw=0.9,
                label="sampled analytic loop" if k == 0 else None)
    ax.legend(loc="upper right", fontsize="small")
    improved = ires[f"{contact_ms:g} ms contact"]["improvement"]
    ideal = ires["ideal impulse"]["improvement"]
    figs.append(ctx.figure("hammer_impulse", fig, contact_ms=contact_ms))
    tables = [
        ctx.table("seeks", SEEK_COLUMNS, rows),
        ctx.table("mix", ["quantity", "without ADCS", "with ADCS", "improvement, %"], mix_rows,
                  n_lengths=len(lengths), seed=st.seed,
                  lengths=", ".join(str(v) for v in lengths)),
        ctx.table("hammer", ["run", "analytic peak", "MuJoCo peak", "analytic rms",
                             "MuJoCo rms", "MuJoCo vs analytic (peak)"], irows,
                  impulse=HAMMER_IMPULSE_N_M_S, contact_ms=contact_ms,
                  ideal_peak=ideal["mujoco_peak"]),
    ]
    text = prose("text", contact_ms=contact_ms, peak=improved["mujoco_peak"],
                 rms=improved["mujoco_rms"], analytic_peak=improved["analytic_peak"],
                 analytic_rms=improved["analytic_rms"])
    return {"text": text, "figures": figs, "tables": tables, "results": {
        "seeks": seeks, "seek_mix": mix, "impulse": ires}}


SECTION = Section(9, "drive_seeks",
                  "Seeks on the rigidly bolted drive, seek mix and hammer impulse", run,
                  "s09_drive_seeks.md")
