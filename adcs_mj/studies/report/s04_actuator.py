"""Section 4: the open-loop actuator frequency response, 75-2000 Hz (prose:
s04_actuator.md)."""

from __future__ import annotations

from adcs_mj.studies.report.core import Context, Section
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """The detent loop's crossover and phase margin (analytic)."""
    cfg = ctx.cfg
    m = plots.actuator_margins(cfg)
    figs = [ctx.figure("actuator_open_loop", plots.plot_actuator_open_loop(cfg, margins=m))]
    rows = [["crossover of K_p C_det P, Hz", m["crossover_hz"], "about 400"],
            ["phase margin, deg", m["phase_margin_deg"], "about 30"],
            ["crossover of K_p P alone (phase margin 0), Hz", m["plant_crossover_hz"], "-"]]
    tables = [ctx.table("detent", ["quantity", "computed", "source"], rows)]
    return {"text": ctx.prose("text"), "figures": figs, "tables": tables, "results": m}


SECTION = Section(4, "actuator", "Open-loop actuator frequency response, 75-2000 Hz", run,
                  "s04_actuator.md")
