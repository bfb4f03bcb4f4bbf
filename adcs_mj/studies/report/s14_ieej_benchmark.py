"""Section 14: the IEEJ 2022 HDD benchmark -- the published table beside ours, the
disturbances' spectra, ADCS off / ideal / accelerometer (prose: s14_ieej_benchmark.md).

The section scores the shipped benchmark drive (``models/ieej_2022.toml``), whatever the
report's ``--config``: the benchmark is a drive of its own (``docs/ieej_2022.md``). The
quick setting scores cases 2 and 9.
"""

from __future__ import annotations

from adcs_mj.jsonio import to_jsonable
from adcs_mj.studies.report.core import Context, Section

#: Cases of the quick setting (room temperature, and the worst case).
QUICK_CASES = (2, 9)


def run(ctx: Context) -> dict:
    """Score the benchmark with ADCS off, ideal and through the accelerometer pair."""
    from adcs_mj.benchmarks.ieej_2022.plots import benchmark_figure
    from adcs_mj.benchmarks.ieej_2022.runner import score_cases

    cases = list(QUICK_CASES) if ctx.settings.quick else "all"
    workers = 1 if ctx.settings.quick else None  # two cases: no process start-up
    records, details = {}, None
    for adcs in ("off", "ideal", "accelerometer"):
        rec, res = score_cases(cases=cases, adcs=adcs, workers=workers, quiet=True,
                               details=adcs == "off")
        records[adcs] = rec
        if adcs == "off":
            details = res
    off = records["off"]
    published = {p["case"]: p for p in off["published"]}
    rows = [[s["case"], s["three_sigma_percent_track"],
             published[s["case"]]["three_sigma_percent_track"],
             s["pzt_stroke_max_nm"], published[s["case"]]["pzt_stroke_max_nm"],
             s["stable"]] for s in off["cases"]]
    by_case = {a: {s["case"]: s for s in r["cases"]} for a, r in records.items()}
    adcs_rows = []
    for s in off["cases"]:
        c = s["case"]
        adcs_rows.append([c] + [by_case[a][c]["three_sigma_percent_track"] for a in records]
                         + [by_case[a][c]["rv_only_three_sigma_percent_track"]
                            for a in records]
                         + [s["fan_only_three_sigma_percent_track"],
                            s["rro_only_three_sigma_percent_track"]])
    tables = [
        ctx.table("published", ["case", "3 sigma, % of track", "published",
                                "max |y_pzt|, nm", "published", "stable"], rows),
        ctx.table("adcs", ["case", "off", "ideal", "accelerometer", "RV alone, off",
                           "RV alone, ideal", "RV alone, accelerometer", "fan alone",
                           "run-out alone"], adcs_rows),
    ]
    worst = off["worst_case"]
    figs = [ctx.figure("ieej_2022", benchmark_figure(details, off), worst=worst)]
    w = {a: by_case[a][worst] for a in records}
    text = ctx.prose(
        "text", worst=worst, worst_sigma=off["worst_three_sigma_percent_track"],
        published_sigma=published[worst]["three_sigma_percent_track"],
        fan=w["off"]["fan_only_three_sigma_percent_track"],
        rv_off=w["off"]["rv_only_three_sigma_percent_track"],
        rv_ideal=w["ideal"]["rv_only_three_sigma_percent_track"],
        rv_accel=w["accelerometer"]["rv_only_three_sigma_percent_track"])
    results = {"records": {a: {k: v for k, v in r.items() if k != "config"}
                           for a, r in records.items()}}
    return {"text": text, "figures": figs, "tables": tables, "results": to_jsonable(results)}


SECTION = Section(14, "ieej_benchmark",
                  "The IEEJ 2022 HDD benchmark: the published table, disturbances, ADCS",
                  run, "s14_ieej_benchmark.md")
