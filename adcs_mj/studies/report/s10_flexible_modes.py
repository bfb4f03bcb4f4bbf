"""Section 10: the HDA's flexible modes, the digital stability limit and the 80 Hz
improvement (prose: s10_flexible_modes.md)."""

from __future__ import annotations

import math

import numpy as np

from adcs_mj.analytic.discrete import sampled_stability_limit
from adcs_mj.constants import FILTER_NAMES
from adcs_mj.studies.report.core import VIB_AMP_G, VIB_FREQ_HZ, Context, Section, ratio
from adcs_mj.viz import plots


def _pole_freq_hz(z, period_s: float) -> float:
    """Frequency of the largest-modulus pole ``z`` of a loop sampled at ``period_s``, Hz."""
    k = int(np.argmax(np.abs(z)))
    return float(abs(np.angle(z[k])) / (2.0 * np.pi * period_s))


def run(ctx: Context) -> dict:
    """The flexible drive against the rigid one: modes, limits, improvements, the path."""
    from adcs_mj.analytic import hda_modes, sampled_closed_loop_poles, sampled_track_error_response
    from adcs_mj.config import with_overrides
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator
    from adcs_mj.validation.modes import compare_modes

    rigid = ctx.cfg
    if rigid.hda.flexible.enabled:
        flex, rigid = rigid, with_overrides(rigid, {"hda.flexible.enabled": False})
    else:
        flex = with_overrides(rigid, {"hda.flexible.enabled": True})
    fx = flex.hda.flexible
    lopt, T = flex.l_opt, flex.servo.sample_period_s
    # modes: analytic against MuJoCo's linearisation
    mode_rows = []
    for pair in compare_modes(flex).pairs:
        mode_rows.append([pair.group, pair.kind, pair.mujoco_joint, pair.analytic_damped_hz,
                          pair.mujoco_damped_hz, pair.analytic_zeta, pair.mujoco_zeta])
    rot = next(m for m in hda_modes(flex) if m.group == "flexible" and m.kind == "rotation")
    f_rot = rot.damped_freq_hz
    # digital stability limits and the 80 Hz improvement, analytic (sampled loop)
    results, stab_rows, imp_rows = {"filters": {}}, [], []
    scn = scenarios.vibration("x", VIB_FREQ_HZ, VIB_AMP_G, duration_s=ctx.settings.vib_duration_s)
    base_run = Simulator(flex, scn, gain=0.0, filter="none", seed=ctx.settings.seed).run()
    for name in FILTER_NAMES:
        lim_r, lim_f = sampled_stability_limit(rigid, name), sampled_stability_limit(flex, name)
        f_unst = (_pole_freq_hz(sampled_closed_loop_poles(flex, lim_f * (1 + 1e-4), name), T)
                  if math.isfinite(lim_f) else None)
        imp = {}
        for label, c in (("rigid", rigid), ("flexible", flex)):
            e0 = abs(sampled_track_error_response(c, 0.0, name, [VIB_FREQ_HZ])[0])
            e1 = abs(sampled_track_error_response(c, c.l_opt, name, [VIB_FREQ_HZ])[0])
            imp[label] = ratio(e0, e1)
        flex_run = Simulator(flex, scn, gain=lopt, filter=name, seed=ctx.settings.seed).run()
        imp["mujoco_flexible"] = ratio(base_run.metrics["pes_amplitude_tracks"],
                                       flex_run.metrics["pes_amplitude_tracks"])
        path = plots.adcs_path_gain(flex, lopt, name, [VIB_FREQ_HZ, f_rot])
        stab_rows.append([plots.FILTER_LABELS[name], ratio(lim_r, lopt), ratio(lim_f, lopt),
                          f_unst, float(path[1])])
        imp_rows.append([plots.FILTER_LABELS[name], imp["rigid"], imp["flexible"],
                         imp["mujoco_flexible"]])
        results["filters"][name] = {
            "sampled_stability_limit_rigid": lim_r, "sampled_stability_limit_flexible": lim_f,
            "limit_over_L_opt_rigid": ratio(lim_r, lopt),
            "limit_over_L_opt_flexible": ratio(lim_f, lopt),
            "unstable_pole_hz_flexible": f_unst,
            "improvement_80hz_rigid": imp["rigid"], "improvement_80hz_flexible": imp["flexible"],
            "improvement_80hz_mujoco_flexible": imp["mujoco_flexible"],
            "adcs_path_gain_80hz": float(path[0]), "adcs_path_gain_rotational_mode": float(path[1]),
        }
    freqs = np.geomspace(10.0, 3000.0, 300 if ctx.settings.quick else 800)
    figs = [ctx.figure("flexible_modes", plots.plot_flexible_modes(rigid, flex, freqs))]
    fr = results["filters"]
    tables = [
        ctx.table("modes", ["group", "kind", "MuJoCo joint", "analytic fd, Hz", "MuJoCo fd, Hz",
                            "analytic zeta", "MuJoCo zeta"], mode_rows,
                  fx=fx, com_x_mm=fx.com_x_m * 1e3, com_y_mm=fx.com_y_m * 1e3),
        ctx.table("limits", ["filter", "limit / L_opt, rigid", "limit / L_opt, flexible",
                             "unstable pole at the limit, Hz",
                             f"|ADCS path| at L_opt, {f_rot:.0f} Hz"], stab_rows),
        ctx.table("improvement", ["filter", "rigid, sampled analytic",
                                  "flexible, sampled analytic", "flexible, MuJoCo"], imp_rows,
                  hz=VIB_FREQ_HZ, amp_g=VIB_AMP_G),
    ]
    # the prose names each filter's numbers: limit, improvement (analytic, MuJoCo), path
    values = {"f_rot": f_rot, "limit_rigid_none": fr["none"]["limit_over_L_opt_rigid"]}
    for k in FILTER_NAMES:
        values[f"limit_{k}"] = fr[k]["limit_over_L_opt_flexible"]
        values[f"improvement_{k}"] = fr[k]["improvement_80hz_flexible"]
        values[f"mujoco_{k}"] = fr[k]["improvement_80hz_mujoco_flexible"]
        values[f"path_{k}"] = fr[k]["adcs_path_gain_rotational_mode"]
    return {"text": ctx.prose("text", **values), "figures": figs, "tables": tables,
            "results": results}


SECTION = Section(10, "flexible_modes",
                  "HDA flexible modes: digital stability limit and 80 Hz improvement", run,
                  "s10_flexible_modes.md")
