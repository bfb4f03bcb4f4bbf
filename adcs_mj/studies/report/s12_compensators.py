"""Section 12: the ADCS compensators compared -- static, decoupled, designed, analog,
adaptive (prose: s12_compensators.md)."""

from __future__ import annotations

from adcs_mj.studies.report.core import Context, Section
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """Improvement, margin, sensitivity and settle per compensator."""
    from adcs_mj.studies.compare import compare_compensators

    res = compare_compensators(ctx.cfg, quick=ctx.settings.quick, seed=ctx.settings.seed)
    rows = [[name, *vals] for name, vals in res["rows"].items()]
    tables = [ctx.table("compensators", ["compensator", *res["columns"]], rows,
                        sensitivity_error=res["sensitivity_error"])]
    figs = [ctx.figure("compensators", plots.plot_chain_improvements(
        {"cases": res["cases"], "rows": res["improvement_rows"]},
        title="ADCS compensators: predicted improvement against frequency"))]
    r = res["rows"]
    # columns of a row: 2 the 80 Hz factor, 6 the margin, 7 the sensitivity
    text = ctx.prose(
        "text", static_80=r["static L, lp400"][2], designed_80=r["designed C(z), lp400"][2],
        designed_sensitivity=r["designed C(z), lp400"][7],
        static_none_sensitivity=r["static L, none"][7],
        static_none_margin=r["static L, none"][6], decoupled_margin=r["decoupled, none"][6],
        analog_80=r["analog, 10 kHz amplifier, none"][2],
        analog_margin=r["analog, 10 kHz amplifier, none"][6],
        adaptive_80=r["adaptive L (MuJoCo)"][2])
    return {"text": text, "figures": figs, "tables": tables, "results": res}


SECTION = Section(12, "compensators",
                  "ADCS compensators compared: static, decoupled, designed, analog, adaptive",
                  run, "s12_compensators.md")
