"""Section 5: the closed-loop track error over the ADCS gain and the frequency (prose:
s05_error_surface.md)."""

from __future__ import annotations

import numpy as np

from adcs_mj.constants import FILTER_NAMES, STANDARD_GRAVITY_M_S2
from adcs_mj.studies.report.core import VIB_AMP_G, Context, Section, ratio
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """The analytic error surface, improvements at L_opt and MuJoCo vibration checks."""
    from adcs_mj.analytic import (
        improvement_at_lopt,
        optimal_gain_vs_frequency,
        sampled_track_error_response,
        track_error_response,
    )

    cfg, st = ctx.cfg, ctx.settings
    lopt = cfg.l_opt
    g, f = st.surface_gains, st.surface_freqs_hz
    surfaces = {name: plots.error_surface(cfg, name, g, f) for name in FILTER_NAMES}
    ctx.progress.log("  error surface done; optimal gains per frequency")
    tf = np.array(st.table_freqs_hz)
    lstar = {name: optimal_gain_vs_frequency(cfg, name, tf) for name in ("lp200", "lp400")}
    fig = plots.plot_error_surface(cfg, gains=g, freqs_hz=f, surfaces=surfaces,
                                   optimal_gains={k: (tf, v) for k, v in lstar.items()})
    figs = [ctx.figure("error_surface", fig)]
    impr = {name: improvement_at_lopt(cfg, name, tf) for name in FILTER_NAMES}
    rows = []
    for i, hz in enumerate(tf):
        rows.append([hz, impr["none"][i], impr["lp200"][i], impr["lp400"][i],
                     lstar["lp200"][i], lstar["lp400"][i]])
    tables = [ctx.table("analytic", ["frequency, Hz", "improvement unfiltered",
                                     "improvement 200 Hz", "improvement 400 Hz",
                                     "best L, 200 Hz", "best L, 400 Hz"], rows)]
    # MuJoCo checks: frame x vibration at a few frequencies, L = 0 and L_opt per filter.
    mrows, mres = [], []
    amp_si = VIB_AMP_G * STANDARD_GRAVITY_M_S2
    for hz in st.mujoco_vib_freqs_hz:
        for name, gain in (("none", 0.0), ("lp200", lopt), ("lp400", lopt)):
            filt = name if gain else "none"
            res = ctx.vibration(hz, gain, filt)
            mj = res.metrics["pes_amplitude_tracks"] / amp_si
            ca = float(np.abs(track_error_response(cfg, gain, filt, [hz]))[0])
            sa = float(np.abs(sampled_track_error_response(cfg, gain, filt, [hz]))[0])
            label = "L = 0" if not gain else f"L_opt, {plots.FILTER_LABELS[name]}"
            mrows.append([hz, label, ca, sa, mj, ratio(mj - sa, sa)])
            mres.append({"freq_hz": hz, "gain": gain, "filter": filt, "continuous": ca,
                         "sampled": sa, "mujoco": mj})
        ctx.progress.log(f"  MuJoCo vibration checks at {hz:g} Hz done")
    tables.append(ctx.table("mujoco", ["frequency, Hz", "case", "analytic continuous",
                                       "analytic sampled (20 kHz)", "MuJoCo",
                                       "MuJoCo vs sampled"], mrows, amp_g=VIB_AMP_G))
    return {"text": ctx.prose("text"), "figures": figs, "tables": tables, "results": {
        "gains": g, "freqs_hz": f, "surfaces": surfaces,
        "improvement_at_lopt": {k: [[h, v] for h, v in zip(tf, impr[k], strict=True)]
                                for k in FILTER_NAMES},
        "optimal_gain": {k: [[h, v] for h, v in zip(tf, lstar[k], strict=True)]
                         for k in lstar},
        "mujoco_checks": mres}}


SECTION = Section(5, "error_surface", "Closed-loop track error versus ADCS gain and frequency",
                  run, "s05_error_surface.md")
