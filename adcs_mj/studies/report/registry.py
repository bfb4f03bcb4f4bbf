"""The report's sections: the one list that says which there are, in which order.

Each entry of :data:`SECTION_MODULES` names a module of this package that declares one
``SECTION = Section(number, key, title, run, template)``
(:class:`~adcs_mj.studies.report.core.Section`) and ships its template beside it.
:data:`SECTIONS`, and from it ``ANALYSES``, ``--only``, the order of the report and
:func:`~adcs_mj.studies.report.build.build_report`, are derived from this list.

To add a section: write ``sNN_key.py`` (its ``run`` and ``SECTION``) and ``sNN_key.md``
(its prose), and add ``"sNN_key"`` below (docs/architecture.md, "Report sections").
"""

from __future__ import annotations

import importlib

from adcs_mj.studies.report.core import Section

__all__ = ["SECTION_MODULES", "SECTIONS", "load_sections"]

#: The sections' modules, in the report's order (their numbers must increase).
SECTION_MODULES = (
    "s01_impact",
    "s02_windup",
    "s03_frf",
    "s04_actuator",
    "s05_error_surface",
    "s06_root_locus",
    "s07_gain_error",
    "s08_simulated",
    "s09_drive_seeks",
    "s10_flexible_modes",
    "s11_sensor_chain",
    "s12_compensators",
    "s13_rack",
    "s14_ieej_benchmark",
    "s15_identify",
    "s16_faults",
)


def load_sections(modules=SECTION_MODULES, package: str = __package__) -> dict[int, Section]:
    """Import the sections' modules and collect their declarations.

    Parameters
    ----------
    modules : sequence of str
        Module names inside ``package``, in the report's order.
    package : str

    Returns
    -------
    dict
        Section number -> :class:`Section`, in the report's order.

    Raises
    ------
    ValueError
        A module without a ``SECTION``, numbers that do not increase along the list,
        or a key used twice.
    """
    out: dict[int, Section] = {}
    keys = set()
    for name in modules:
        sec = getattr(importlib.import_module(f"{package}.{name}"), "SECTION", None)
        if not isinstance(sec, Section):
            raise ValueError(f"report section module {name!r} declares no SECTION = Section(...)")
        if out and sec.number <= max(out):
            raise ValueError(f"report section module {name!r}: number {sec.number} does not "
                             f"follow {max(out)} (the list is in the report's order)")
        if sec.key in keys:
            raise ValueError(f"report section module {name!r}: key {sec.key!r} is used twice")
        keys.add(sec.key)
        out[sec.number] = sec
    return out


#: Section number -> its declaration, in the report's order.
SECTIONS = load_sections()
