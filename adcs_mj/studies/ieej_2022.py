"""The IEEJ 2022 benchmark drive's column of report section 12 (:func:`ieej_rv_reduction`);
the benchmark's own section is :mod:`adcs_mj.studies.report.s14_ieej_benchmark`."""

from __future__ import annotations

__all__ = ["ieej_rv_reduction", "IEEJ_COLUMN"]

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
