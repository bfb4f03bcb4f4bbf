"""The report's identification section: the drive's simulated shaker tests identified back.

The MuJoCo round trip of ``adcs-mj identify``
(:func:`adcs_mj.identify.round_trip.mujoco_round_trip`) on the report's configured
drive: the stepped-sine shaker tests along frame x and y (section 3's measurement),
fitted from a neutral start, and every mount field set beside its configured value with
the fit's standard error and the issue's tolerance. Called by
:func:`adcs_mj.studies.report.build_report` through its runner table.
"""

from __future__ import annotations

import numpy as np

__all__ = ["identification_section", "FULL_FREQS", "QUICK_FREQS"]

#: Stepped-sine frequencies of the full and the quick report, Hz (logarithmic, 8-300).
FULL_FREQS = tuple(float(f) for f in np.geomspace(8.0, 300.0, 24))
QUICK_FREQS = tuple(float(f) for f in np.geomspace(8.0, 300.0, 8))

_UNITS = {"translation_freq_hz": "Hz", "rotation_freq_hz": "Hz", "com_x_m": "m",
          "com_y_m": "m"}


def identification_section(ctx, number: int) -> dict:
    """Section ``number`` of the report (``ctx``: the report's run context)."""
    from adcs_mj.identify.plots import plot_mount_fit
    from adcs_mj.identify.round_trip import mujoco_round_trip
    from adcs_mj.studies.report import _section, _table

    cfg = ctx.cfg
    if cfg.hda.flexible.enabled:
        text = ("This drive has the HDA's flexible modes ([hda.flexible]) enabled; adcs-mj "
                "identify fits the rigid HDA's mounts, so the round trip is not run here "
                "(run the report on the drive without [hda.flexible] to see it).")
        return _section(ctx, number, text=text, figures=[], tables=[],
                        results={"skipped": "hda.flexible enabled"})
    freqs = QUICK_FREQS if ctx.settings.quick else FULL_FREQS
    res = mujoco_round_trip(cfg, freqs_hz=freqs)
    rows = []
    for k, c in res["configured"].items():
        e = res["errors"][k]
        tol = (f"{e['tolerance']:.1%}" if e["kind"] == "rel"
               else f"{e['tolerance']:g} {_UNITS.get(k, '')}".strip())
        rows.append([k, c, res["fitted"][k], res["std"][k], e["error"], tol,
                     "ok" if e["pass"] else "FAIL"])
    tables = [_table("Mount fields: configured, identified from the MuJoCo shaker tests, "
                     "standard error, error and the tolerance",
                     ["field", "configured", "identified", "std", "error (rel. or abs.)",
                      "tolerance", ""], rows,
                     f"{len(res['freqs_hz'])} stepped-sine frequencies per axis, "
                     f"{res['freqs_hz'][0]:.3g}-{res['freqs_hz'][-1]:.3g} Hz, frames x and y, "
                     "three outputs each; start: mount frequencies 25 % off, damping ratios "
                     "0.1, no coupling, CoM on the mount centre.")]
    fig = plot_mount_fit(res["measurements"], res["fitted_responses"])
    figs = [ctx.figure(number, "identify", fig,
                       "MuJoCo stepped-sine shaker tests (points) and the identified model "
                       "(lines), frame x (top) and y (bottom).")]
    worst = max(v for d in res["nrmse"].values() for v in d.values())
    text = ("A user brings shaker-table measurements of their own drive; adcs-mj identify "
            "fits the mount fields of [hda] to them (docs/identify.md). Here the "
            "measurements are MuJoCo's: the stepped sine of section 3 along frame x and y "
            "on this drive, identified from a start that knows nothing of its mounts. "
            + ("Every field comes back within the tolerance" if res["pass"] else
               "Some fields miss the tolerance (table)")
            + f"; the largest normalised misfit of any output is {worst:.2g}.")
    results = {k: res[k] for k in ("configured", "fitted", "std", "errors", "nrmse", "pass",
                                   "freqs_hz", "points_used")}
    return _section(ctx, number, text=text, figures=figs, tables=tables, results=results)
