"""Section 13: a rack of drives, an idle victim's PES and throughput against N and the
cage (prose: s13_rack.md)."""

from __future__ import annotations

from adcs_mj.studies.report.core import Context, Section, ratio
from adcs_mj.viz import plots


def run(ctx: Context) -> dict:
    """The rack study against the number of drives and the cage's stiffness."""
    from adcs_mj.studies.rack_study import rack_scaling

    res = rack_scaling(ctx.cfg, quick=ctx.settings.quick, seed=ctx.settings.seed)

    def row(label, p):
        w, a = p["without"], p["with"]
        return [label, w["victim_pes_sigma_tracks"], a["victim_pes_sigma_tracks"],
                ratio(w["victim_pes_sigma_tracks"], a["victim_pes_sigma_tracks"]),
                w["seeks_completed"], a["seeks_completed"], w["seeks_requested"],
                w["cage_angacc_peak_rad_s2"], a["cage_angacc_peak_rad_s2"]]

    cols = ["", "victim PES sigma, L = 0 (tracks)", "victim PES sigma, L_opt (tracks)",
            "reduction", "seeks completed, L = 0", "seeks completed, L_opt",
            "seeks requested", "peak cage angular acc., L = 0 (rad/s^2)",
            "peak cage angular acc., L_opt (rad/s^2)"]
    workload = {"seek_rate_hz": res["seek_rate_hz"], "max_tracks": res["max_tracks"],
                "duration_s": res["duration_s"], "seed": res["seed"]}
    tables = [
        ctx.table("by_drives", cols, [row(f"N = {p['drives']}", p) for p in res["by_drives"]],
                  note_block="note.workload", **workload),
        ctx.table("by_cage", cols,
                  [row(f"{p['rotation_freq_hz']:g} Hz", p) for p in res["by_cage"]],
                  note_block="note.workload", **workload)]
    figs = [ctx.figure("rack", plots.plot_rack_scaling(res))]
    last = res["by_drives"][-1]
    w, a = last["without"], last["with"]
    stiff = res["by_cage"]
    sw = [p["without"]["victim_pes_sigma_tracks"] for p in stiff]
    sa = [p["with"]["victim_pes_sigma_tracks"] for p in stiff]
    text = ctx.prose(
        "text", drives=last["drives"], sigma_without=w["victim_pes_sigma_tracks"],
        sigma_with=a["victim_pes_sigma_tracks"], completed_with=a["seeks_completed"],
        completed_without=w["seeks_completed"], cage_lo_hz=stiff[0]["rotation_freq_hz"],
        cage_hi_hz=stiff[-1]["rotation_freq_hz"], without_lo=min(sw), without_hi=max(sw),
        with_lo=min(sa), with_hi=max(sa))
    return {"text": text, "figures": figs, "tables": tables, "results": res}


SECTION = Section(13, "rack",
                  "A rack of drives: an idle victim's PES and throughput against N and the cage",
                  run, "s13_rack.md")
