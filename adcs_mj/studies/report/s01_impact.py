"""Section 1: impact tests, the HDA's free decay after a hammer tap (prose: s01_impact.md)."""

from __future__ import annotations

from adcs_mj.studies.report.core import Context, Section
from adcs_mj.viz import plots


def _impact_panel(test, title: str, model_fd: float, model_zeta: float) -> dict:
    scale, unit = {"m": (1e6, "\u00b5m"), "rad": (1e6, "\u00b5rad"),
                   "rad/s^2": (1.0, "rad/s$^2$")}.get(test.unit, (1.0, test.unit))
    return {"title": title, "time_s": test.time_s, "signal": test.signal * scale,
            "unit": f"{test.signal_name}, {unit}", "peak_times_s": test.peak_times_s,
            "peak_values": test.peak_values * scale,
            "used": (test.first_peak, test.first_peak + test.n_pairs),
            "fd_hz": test.fd_hz, "zeta": test.zeta, "fd_model_hz": model_fd,
            "zeta_model": model_zeta}


def run(ctx: Context) -> dict:
    """Identify the mounts from MuJoCo hammer taps; compare with the analytic modes."""
    from adcs_mj.analytic import hda_modes
    from adcs_mj.validation import identify_modes

    cfg = ctx.cfg
    ident = identify_modes(cfg)
    trans = sorted((m for m in hda_modes(cfg) if m.kind == "translation"),
                   key=lambda m: m.natural_freq_hz)
    panels, rows = [], []
    # The x-y coupling splits translation into a pair: x+y and x-y each pick one
    # (which one depends on the sign of the coupling: pair each test with the nearest).
    for test in ident.translation:
        mode = min(trans, key=lambda m, t=test: abs(m.damped_freq_hz - t.fd_hz))
        panels.append(_impact_panel(test, f"x tap {test.impulse:g} N s at the mount centre, "
                                    f"signal {test.signal_name}", mode.damped_freq_hz,
                                    mode.damping_ratio))
        rows.append([f"translation ({test.signal_name})", mode.damped_freq_hz, test.fd_hz,
                     mode.damping_ratio, test.zeta, None, None])
    rot = ident.rotation
    panels.append(_impact_panel(rot, f"torque tap {rot.impulse:g} N m s, signal: sensed "
                                "angular acceleration", ident.analytic_fd_rotation_hz,
                                ident.analytic_zeta_rotation))
    rows.append(["translation (pair average)", ident.analytic_fd_translation_hz,
                 ident.fd_translation_hz, ident.analytic_zeta_translation,
                 ident.zeta_translation, ident.config_translation_hz,
                 ident.config_zeta_translation])
    rows.append(["rotation", ident.analytic_fd_rotation_hz, ident.fd_rotation_hz,
                 ident.analytic_zeta_rotation, ident.zeta_rotation, ident.config_rotation_hz,
                 ident.config_zeta_rotation])
    figs = [ctx.figure("impact_decay", plots.plot_impact_decay(panels))]
    tables = [ctx.table("identified",
                        ["mode", "f_d analytic, Hz", "f_d MuJoCo (peaks), Hz", "\u03b6 analytic",
                         "\u03b6 MuJoCo (log decrement)", "f_d configured, Hz",
                         "\u03b6 configured"], rows)]
    results = {"fd_translation_hz": ident.fd_translation_hz,
               "zeta_translation": ident.zeta_translation,
               "fd_rotation_hz": ident.fd_rotation_hz, "zeta_rotation": ident.zeta_rotation,
               "analytic": {"fd_translation_hz": ident.analytic_fd_translation_hz,
                            "zeta_translation": ident.analytic_zeta_translation,
                            "fd_rotation_hz": ident.analytic_fd_rotation_hz,
                            "zeta_rotation": ident.analytic_zeta_rotation},
               "rel_errors_vs_analytic": ident.rel_errors("analytic")}
    return {"text": ctx.prose("text"), "figures": figs, "tables": tables, "results": results}


SECTION = Section(1, "impact", "Impact tests: free decay of the HDA after a hammer tap", run,
                  "s01_impact.md")
