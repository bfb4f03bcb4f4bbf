"""Section 3: shaker-table frequency responses, frame x acceleration, 10-200 Hz (prose:
s03_frf.md)."""

from __future__ import annotations

import numpy as np

from adcs_mj.studies.report.core import Context, Section
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """Analytic T against MuJoCo stepped sines; mount modes against MuJoCo's linearisation."""
    from adcs_mj.analytic import hda_transfer_matrix
    from adcs_mj.validation import compare_modes, frame_frf

    cfg, st = ctx.cfg, ctx.settings
    res = frame_frf(cfg, st.frf_freqs_hz, axis="x")
    mujoco = {name: (res.freqs_hz, res.mujoco[:, k]) for k, name in enumerate(res.outputs)}
    fig = plots.plot_frf(cfg, mujoco=mujoco)
    f = np.linspace(10.0, 200.0, 1901)
    T = hda_transfer_matrix(cfg, f, outputs=res.outputs)[:, :, 0]
    rows, results = [], {}
    for k, name in enumerate(res.outputs):
        i = int(np.argmax(np.abs(T[:, k])))
        j = int(np.argmax(np.abs(res.mujoco[:, k])))
        rows.append([name, f[i], res.freqs_hz[j], float(np.abs(T[i, k])),
                     float(np.abs(res.mujoco[j, k])), float(res.max_error_db[k]),
                     float(res.max_error_deg[k])])
        results[name] = {"analytic_peak_hz": f[i], "mujoco_peak_hz_on_grid": res.freqs_hz[j],
                         "max_error_db": float(res.max_error_db[k]),
                         "max_error_deg": float(res.max_error_deg[k])}
    results["freqs_hz"] = res.freqs_hz
    results["mujoco"] = res.mujoco
    results["analytic"] = res.analytic
    modes = compare_modes(cfg)
    mrows = [[p.kind, p.dominant_dof, p.analytic_damped_hz, p.mujoco_damped_hz, p.analytic_zeta,
              p.mujoco_zeta, p.rel_error_hz] for p in modes.pairs]
    results["modes"] = [{"kind": p.kind, "analytic_damped_hz": p.analytic_damped_hz,
                         "mujoco_damped_hz": p.mujoco_damped_hz, "analytic_zeta": p.analytic_zeta,
                         "mujoco_zeta": p.mujoco_zeta} for p in modes.pairs]
    figs = [ctx.figure("frf", fig)]
    tables = [
        ctx.table("peaks", ["output", "peak analytic, Hz", "peak MuJoCo (on the grid), Hz",
                            "|T| at peak, analytic", "|T| at peak, MuJoCo", "max |error|, dB",
                            "max |error|, deg"], rows, n_freqs=len(res.freqs_hz)),
        ctx.table("modes", ["kind", "mostly", "damped analytic, Hz", "damped MuJoCo, Hz",
                            "\u03b6 analytic", "\u03b6 MuJoCo", "natural freq. rel. error"],
                  mrows),
    ]
    return {"text": ctx.prose("text"), "figures": figs, "tables": tables, "results": results}


SECTION = Section(3, "frf", "Shaker-table frequency responses, frame x acceleration, 10-200 Hz",
                  run, "s03_frf.md")
