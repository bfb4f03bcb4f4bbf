"""Section 7: the improvement factor against the relative gain error, 0-50 % (prose:
s07_gain_error.md)."""

from __future__ import annotations

import numpy as np

from adcs_mj.studies.report.core import VIB_FREQ_HZ, Context, Section, ratio
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """The analytic 1/e law and MuJoCo runs at 80 Hz with a gain error."""
    from adcs_mj.analytic import (
        DEFAULT_BAND_HZ,
        improvement_vs_gain_error,
        sampled_track_error_response,
        track_error_response,
    )

    cfg, st, prose = ctx.cfg, ctx.settings, ctx.prose
    lopt = cfg.l_opt
    e = st.gain_errors
    fac = improvement_vs_gain_error(cfg, e)
    table_e = np.round(np.arange(0.05, 0.501, 0.05), 2)
    table_f = improvement_vs_gain_error(cfg, table_e)
    hz = VIB_FREQ_HZ
    c0 = abs(track_error_response(cfg, 0.0, "none", [hz])[0])
    s0 = abs(sampled_track_error_response(cfg, 0.0, "none", [hz])[0])
    r0 = ctx.vibration(hz, 0.0)
    m0 = r0.metrics["pes_amplitude_tracks"]
    mrows, mpts = [], []
    for ee in st.mujoco_gain_errors:
        g = (1 + ee) * lopt
        ca = c0 / abs(track_error_response(cfg, g, "none", [hz])[0])
        sa = s0 / abs(sampled_track_error_response(cfg, g, "none", [hz])[0])
        mj = m0 / ctx.vibration(hz, g).metrics["pes_amplitude_tracks"]
        mrows.append([ee, ca, sa, mj, ratio(mj - sa, sa)])
        mpts.append(mj)
    fig = plots.plot_gain_error(
        e, fac, points={f"MuJoCo, {hz:g} Hz frame x vibration": (st.mujoco_gain_errors, mpts)},
        measure=f"analytic: peak error over {DEFAULT_BAND_HZ[0]:g}-{DEFAULT_BAND_HZ[-1]:g} Hz")
    figs = [ctx.figure("gain_error", fig)]
    tables = [
        ctx.table("analytic", ["gain error e", "improvement factor", "1 / e"],
                  [[a, b, 1 / a] for a, b in zip(table_e, table_f, strict=True)]),
        ctx.table("mujoco", ["gain error e", "analytic continuous", "analytic sampled (20 kHz)",
                             "MuJoCo", "MuJoCo vs sampled"], mrows, hz=hz),
    ]
    return {"text": prose("text"), "figures": figs, "tables": tables, "results": {
        "errors": e, "factors": fac,
        "table": [[a, b] for a, b in zip(table_e, table_f, strict=True)],
        "mujoco_80hz": [{"e": r[0], "continuous": r[1], "sampled": r[2], "mujoco": r[3]}
                        for r in mrows]}}


SECTION = Section(7, "gain_error", "Improvement factor versus relative gain error, 0-50 %", run,
                  "s07_gain_error.md")
