"""Section 2: the HDA's wind-up under the idealised 14 ms seek current (prose:
s02_windup.md)."""

from __future__ import annotations

import numpy as np

from adcs_mj.studies.references import windup_analytic
from adcs_mj.studies.report.core import Context, Section, ratio
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """MuJoCo's open-loop wind-up against the analytic mount model, per unit torque."""
    from adcs_mj.simulation import scenarios

    cfg = ctx.cfg
    scn = scenarios.windup(14.0)
    res = ctx.sim(("windup", 14.0), scn, gain=0.0)
    t = res.signals["time_s"]
    torque = cfg.actuator.torque_constant_n_m_per_a * scn.open_loop.amp_a
    th_mj = res.signals["hda_theta_rad"] / torque
    th_an = windup_analytic(cfg, scn, t) / torque
    end = scn.open_loop.start_s + scn.open_loop.seek_s
    late = t >= end

    def stats(th):
        return {"peak_rad_per_n_m": float(np.max(np.abs(th))),
                "peak_during_seek_rad_per_n_m": float(np.max(np.abs(th[~late]))),
                "residual_peak_rad_per_n_m": float(np.max(np.abs(th[late])))}

    mj, an = stats(th_mj), stats(th_an)
    max_diff = float(np.max(np.abs(th_mj - th_an)) / an["peak_rad_per_n_m"])
    rows = [[label, an[k], mj[k], ratio(mj[k] - an[k], an[k])] for label, k in (
        ("peak |theta| per unit torque, rad/(N m)", "peak_rad_per_n_m"),
        ("peak during the seek, rad/(N m)", "peak_during_seek_rad_per_n_m"),
        ("peak after the seek (residual ringing), rad/(N m)", "residual_peak_rad_per_n_m"))]
    tracks = cfg.servo.tracks_per_rad * torque * mj["residual_peak_rad_per_n_m"]
    figs = [ctx.figure("windup", plots.plot_windup(res, analytic=(t, th_an)))]
    tables = [ctx.table("windup", ["quantity", "analytic", "MuJoCo", "relative difference"],
                        rows, max_diff=max_diff,
                        torque_constant=cfg.actuator.torque_constant_n_m_per_a, tracks=tracks)]
    return {"text": ctx.prose("text"), "figures": figs, "tables": tables,
            "results": {"analytic": an, "mujoco": mj, "max_rel_diff": max_diff,
                        "residual_tracks_at_1A": tracks}}


SECTION = Section(2, "windup", "HDA angle due to the idealised 14 ms seek current", run,
                  "s02_windup.md")
