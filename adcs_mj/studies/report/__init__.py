"""The reproduction report's studies: every analysis of the source, regenerated.

Sections 1-9 are the source's chapter 5; section 10 adds the HDA's flexible modes
(``[hda.flexible]``, ``docs/flexible_modes.md``); 11-13 the sensor chain, the
compensators and the rack.

The report is a registry of sections (:mod:`~adcs_mj.studies.report.registry`): one
module each (``s01_impact.py`` ... ``s13_rack.py``) with its prose -- the section's
text, figure captions, table titles and notes -- in a Markdown template beside it
(``s01_impact.md`` ...), read by :func:`~adcs_mj.studies.report.core.load_prose`.
What the sections share (settings, the run context, table helpers) is
:mod:`~adcs_mj.studies.report.core`.

:func:`build_report` runs the analyses (or a chosen subset) on one configured drive --
analytic computations and MuJoCo runs -- draws their figures with
:mod:`adcs_mj.viz.plots` and writes, into one directory (through
:func:`adcs_mj.viz.report.write_report`):

- ``index.md`` and a self-contained ``index.html`` -- one section per analysis;
- ``results.json`` -- every computed number, the configuration, seed and versions;
- the figures ``sNN_*.png``.

Regenerating some sections (``only=[5]``) into a directory that already holds a report
of the same configuration, seed and setting keeps the other sections: the index is
rebuilt from ``results.json``. Every file is written atomically.
"""

from __future__ import annotations

from adcs_mj.studies.report.build import ANALYSES, build_report, parse_only
from adcs_mj.studies.report.core import (
    HAMMER_IMPULSE_N_M_S,
    SEEK_15MS_TRACKS,
    VIB_AMP_G,
    VIB_FREQ_HZ,
    ReportSettings,
)

__all__ = [
    "ANALYSES",
    "ReportSettings",
    "build_report",
    "parse_only",
    "SEEK_15MS_TRACKS",
    "VIB_FREQ_HZ",
    "VIB_AMP_G",
    "HAMMER_IMPULSE_N_M_S",
]
