"""Section 8: the simulated track error, a 15 ms seek and 80 Hz frame vibration (prose:
s08_simulated.md)."""

from __future__ import annotations

from adcs_mj.constants import STANDARD_GRAVITY_M_S2
from adcs_mj.studies.report.core import (
    SEEK_15MS_TRACKS,
    SEEK_COLUMNS,
    VIB_AMP_G,
    VIB_FREQ_HZ,
    Context,
    Section,
    ratio,
    seek_rows,
)
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """A 15 ms seek without and with ADCS; 80 Hz vibration against the analytic loop."""
    from adcs_mj.analytic import sampled_track_error_response, track_error_response
    from adcs_mj.simulation import scenarios

    cfg = ctx.cfg
    lopt = cfg.l_opt
    n = SEEK_15MS_TRACKS
    scn = scenarios.seek(n)
    runs = [*ctx.pair(("seek", n), scn, gain=lopt),
            ctx.sim(("seek", n), scn, gain=lopt, filter="lp400")]
    labels = ["without ADCS", "ADCS unfiltered", "ADCS 400 Hz filter"]
    fig = plots.plot_seeks([(f"{n}-track seek (about 15 ms)", *runs)])
    figs = [ctx.figure("seek_15ms", fig, tracks=n)]
    rows = seek_rows(zip(labels, runs, strict=True))
    hz = VIB_FREQ_HZ
    amp_si = VIB_AMP_G * STANDARD_GRAVITY_M_S2
    v0, v1 = ctx.vibration_pair(hz, lopt, "lp400")
    vrows, vres = [], {}
    for label, res, g, filt in (("without ADCS", v0, 0.0, "none"),
                                ("ADCS 400 Hz filter", v1, lopt, "lp400")):
        ca = amp_si * abs(track_error_response(cfg, g, filt, [hz])[0])
        sa = amp_si * abs(sampled_track_error_response(cfg, g, filt, [hz])[0])
        mj = res.metrics["pes_amplitude_tracks"]
        vrows.append([label, ca, sa, mj, ratio(mj - sa, sa)])
        vres[filt if g else "without"] = {"continuous_tracks": ca, "sampled_tracks": sa,
                                          "mujoco_tracks": mj}
    reduction = {"continuous": ratio(vrows[0][1], vrows[1][1]),
                 "sampled": ratio(vrows[0][2], vrows[1][2]),
                 "mujoco": ratio(vrows[0][3], vrows[1][3])}
    vrows.append(["reduction factor", reduction["continuous"], reduction["sampled"],
                  reduction["mujoco"], None])
    figs.append(ctx.figure("vibration_80hz", plots.plot_vibration(
        [v0, v1], analytic={"analytic amplitude without ADCS (sampled loop)": vrows[0][2],
                            "analytic amplitude with ADCS (sampled loop)": vrows[1][2]}),
        hz=hz, amp_g=VIB_AMP_G))
    tables = [
        ctx.table("seek", SEEK_COLUMNS, rows, tracks=n),
        ctx.table("vibration", ["run", "analytic continuous", "analytic sampled (20 kHz)",
                                "MuJoCo", "MuJoCo vs sampled"], vrows, hz=hz, amp_g=VIB_AMP_G),
    ]
    return {"text": ctx.prose("text"), "figures": figs, "tables": tables, "results": {
        "seek_tracks": n,
        "seek": {lab: r.metrics for lab, r in zip(labels, runs, strict=True)},
        "vibration_80hz": vres, "vibration_reduction": reduction}}


SECTION = Section(8, "simulated", "Simulated track error: 15 ms seek and 80 Hz frame vibration",
                  run, "s08_simulated.md")
