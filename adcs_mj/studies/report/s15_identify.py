"""Section 15: identification -- the drive's simulated shaker tests fitted back by
``adcs-mj identify`` (prose: s15_identify.md).

The MuJoCo round trip (:func:`adcs_mj.identify.round_trip.mujoco_round_trip`) on the
report's configured drive: the stepped-sine shaker tests along frame x and y (section
3's measurement), fitted from a neutral start, and every mount field set beside its
configured value with the fit's standard error and the tolerance.
"""

from __future__ import annotations

import numpy as np

from adcs_mj.studies.report.core import Context, Section

#: Stepped-sine frequencies of the full and the quick report, Hz (logarithmic, 8-300).
FULL_FREQS = tuple(float(f) for f in np.geomspace(8.0, 300.0, 24))
QUICK_FREQS = tuple(float(f) for f in np.geomspace(8.0, 300.0, 8))

_UNITS = {"translation_freq_hz": "Hz", "rotation_freq_hz": "Hz", "com_x_m": "m",
          "com_y_m": "m"}


def run(ctx: Context) -> dict:
    """The MuJoCo shaker tests of the configured drive, identified back."""
    from adcs_mj.identify.plots import plot_mount_fit
    from adcs_mj.identify.round_trip import mujoco_round_trip

    cfg = ctx.cfg
    if cfg.hda.flexible.enabled:
        return {"text": ctx.prose("text.flexible"), "figures": [], "tables": [],
                "results": {"skipped": "hda.flexible enabled"}}
    freqs = QUICK_FREQS if ctx.settings.quick else FULL_FREQS
    res = mujoco_round_trip(cfg, freqs_hz=freqs)
    rows = []
    for k, c in res["configured"].items():
        e = res["errors"][k]
        tol = (f"{e['tolerance']:.1%}" if e["kind"] == "rel"
               else f"{e['tolerance']:g} {_UNITS.get(k, '')}".strip())
        rows.append([k, c, res["fitted"][k], res["std"][k], e["error"], tol,
                     "ok" if e["pass"] else "FAIL"])
    tables = [ctx.table("fields", ["field", "configured", "identified", "std",
                                   "error (rel. or abs.)", "tolerance", ""], rows,
                        points=len(res["freqs_hz"]), f_lo=res["freqs_hz"][0],
                        f_hi=res["freqs_hz"][-1])]
    fig = plot_mount_fit(res["measurements"], res["fitted_responses"])
    figs = [ctx.figure("identify", fig)]
    worst = max(v for d in res["nrmse"].values() for v in d.values())
    if res["pass"]:
        verdict = ctx.prose("verdict.pass")
    else:
        verdict = ctx.prose("verdict.fail")
    text = ctx.prose("text", verdict=verdict, worst=worst)
    results = {k: res[k] for k in ("configured", "fitted", "std", "errors", "nrmse", "pass",
                                   "freqs_hz", "points_used")}
    return {"text": text, "figures": figs, "tables": tables, "results": results}


SECTION = Section(15, "identify",
                  "Identification: the drive's simulated shaker tests fitted back",
                  run, "s15_identify.md")
