"""A report section for the IEEJ 2022 HDD benchmark (``docs/ieej_2022.md``), and the
benchmark drive's column of report section 12 (:func:`ieej_rv_reduction`).

:func:`ieej_section` builds the section in the report's format (``number``, ``key``,
``title``, ``text``, ``figures``, ``tables``, ``results``, ``command``) from the report's
context; it is not yet numbered among :data:`adcs_mj.studies.report.ANALYSES`
(registering it there renumbers the report's range, ``--only 1..14``).

The published table beside ours (baseline controller, ADCS off, linear engine), the
head-position spectrum per disturbance with the sensitivity function, and ADCS off /
ideal / accelerometer per case with the RV's share. The section scores the shipped
benchmark drive (``models/ieej_2022.toml``), whatever the report's ``--config``: the
benchmark is a drive of its own. The quick setting scores cases 2 and 9.
"""

from __future__ import annotations

__all__ = ["ieej_section", "ieej_rv_reduction", "QUICK_CASES", "IEEJ_COLUMN", "SECTION"]

#: The section's number, key and title in the report.
SECTION = (14, "ieej_benchmark",
           "The IEEJ 2022 HDD benchmark: the published table, disturbances, ADCS")

#: Section 12's column for this drive.
IEEJ_COLUMN = "IEEJ 2022 drive: RV error reduction, case 2"


def ieej_rv_reduction() -> dict:
    """Section 12's column: the RV error's reduction on the benchmark drive, per row.

    The benchmark's servo has one ADCS path, the static gain L = R / Kp without a
    filter (``--adcs ideal``): the row ``static L, none``, the RV-only 3 sigma of case
    2 with ADCS off over that with it. The other compensators (filters, C(z), the
    decoupled and analog paths, the adaptive gain) are the thesis servo's: ``None``.
    """
    from adcs_mj.benchmarks.ieej_2022.drive import load_benchmark_drive
    from adcs_mj.benchmarks.ieej_2022.score import run_case

    drive = load_benchmark_drive()
    servo = drive.servo()
    key = "rv_only_three_sigma_percent_track"
    off = run_case(drive, 2, servo, adcs="off").summary[key]
    ideal = run_case(drive, 2, servo, adcs="ideal").summary[key]
    return {"static L, none": off / ideal}

#: Cases of the quick setting (room temperature, and the worst case).
QUICK_CASES = (2, 9)


def ieej_section(ctx) -> dict:
    """The benchmark's report section (``ctx``: the report's context, see the module)."""
    from adcs_mj.benchmarks.ieej_2022.plots import benchmark_figure
    from adcs_mj.benchmarks.ieej_2022.runner import score_cases
    from adcs_mj.jsonio import to_jsonable
    from adcs_mj.studies.report import _table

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
        adcs_rows.append([c] + [by_case[a][c]["three_sigma_percent_track"]
                                for a in records]
                         + [by_case[a][c]["rv_only_three_sigma_percent_track"]
                            for a in records]
                         + [s["fan_only_three_sigma_percent_track"],
                            s["rro_only_three_sigma_percent_track"]])
    tables = [
        _table("The published table (manual, Fig. 8) beside adcs-mj's (baseline "
               "controller, ADCS off, linear engine)",
               ["case", "3 sigma, % of track", "published", "max |y_pzt|, nm", "published",
                "stable"], rows,
               "3 sigma of the true head position over the scored second; the benchmark's "
               "figure is the worst case, with max |y_pzt| < 50 nm."),
        _table("ADCS on this drive: 3 sigma (% of track) with ADCS off, ideal and through "
               "the accelerometer pair of docs/sensors.md, and each disturbance's share",
               ["case", "off", "ideal", "accelerometer", "RV alone, off", "RV alone, ideal",
                "RV alone, accelerometer", "fan alone", "run-out alone"], adcs_rows,
               "Ideal: L alpha with L = R / Kp, the analogue of L_opt; the disturbances' "
               "runs add up in quadrature (the loop is linear)."),
    ]
    number, key, title = SECTION
    figs = [ctx.figure(number, "ieej_2022", benchmark_figure(details, off),
                       f"Head-position spectrum per disturbance (case {off['worst_case']}, "
                       "the worst), the sensitivity function of every case, and the case "
                       "table beside the published one.")]
    worst = off["worst_case"]
    w = {a: by_case[a][worst] for a in records}
    text = (f"The benchmark's drive (a dual-stage 3.5-inch drive of 2022 at 50.4 kHz), "
            f"scored by adcs-mj's own engine: the worst case is case {worst}, "
            f"{off['worst_three_sigma_percent_track']:.3f} % of track (published "
            f"{published[worst]['three_sigma_percent_track']:.2f} %). The fan vibration "
            f"dominates ({w['off']['fan_only_three_sigma_percent_track']:.2f} % alone, "
            f"above the servo's crossover); the RV gives "
            f"{w['off']['rv_only_three_sigma_percent_track']:.2f} %, "
            f"{w['ideal']['rv_only_three_sigma_percent_track']:.3f} % with ideal ADCS, "
            f"and {w['accelerometer']['rv_only_three_sigma_percent_track']:.2f} % through "
            "the source's shock accelerometers, whose noise and converter are coarser "
            "than this drive's RV. See docs/ieej_2022.md.")
    results = {"records": {a: {k: v for k, v in r.items() if k != "config"}
                           for a, r in records.items()}}
    return {"number": number, "key": key, "title": title, "text": text, "figures": figs,
            "tables": tables, "results": to_jsonable(results), "command": ctx.command(number)}
