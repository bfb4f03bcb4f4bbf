"""What every section of the report shares: settings, the run context, the prose loader.

A section (one module ``sNN_key.py``, see :mod:`adcs_mj.studies.report.registry`) is a
:class:`Section`: its number, key and title, the function that computes it, and the
Markdown template beside it (``sNN_key.md``) holding its prose as named blocks. The
function receives a :class:`Context` -- the drive, the settings, the cache of MuJoCo runs
and the section's :class:`Prose` -- and returns the section's body (text, figures,
tables, results); :func:`record` turns that into the dict ``results.json`` stores.

Templates
---------
A template is Markdown. Each line ``## name`` starts a block (names: lower case,
digits, ``_`` and ``.``, e.g. ``text``, ``caption.windup``, ``table.peaks.title``,
``table.peaks.note``); what comes before the first block is a comment for the reader.
A block's lines are joined as Markdown joins them: the lines of a paragraph with one
space, paragraphs (separated by blank lines) with a blank line. Fields are those of
:meth:`str.format_map`: ``{name}``, ``{name:.3g}``, ``{name!r}``; the extra format spec
``{name:cell}`` writes a number as a table cell does
(:func:`adcs_mj.viz.report.format_cell`: 4 significant digits, ``-`` for a missing or
non-finite value). ``{{`` and ``}}`` are literal braces.
"""

from __future__ import annotations

import re
import string
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.jsonio import to_jsonable
from adcs_mj.progress import Progress
from adcs_mj.studies.pairs import AdcsPair, run_pair
from adcs_mj.viz import plots
from adcs_mj.viz.report import format_cell

__all__ = [
    "SEEK_15MS_TRACKS", "VIB_FREQ_HZ", "VIB_AMP_G", "HAMMER_IMPULSE_N_M_S",
    "ReportSettings", "Section", "Prose", "load_prose", "Context", "table", "record",
    "ratio", "seek_rows", "SEEK_COLUMNS",
]

#: Seek length whose servo seek takes about 15 ms (arrival 14.9 ms on the thesis drive
#: with the shipped seek calibration; 1300 tracks arrive at 13.9 ms).
SEEK_15MS_TRACKS = 1500
#: Frame vibration of the simulated analyses: 80 Hz, x, amplitude in g.
VIB_FREQ_HZ = 80.0
VIB_AMP_G = 0.5
#: Hammer tap of analysis 9: a torque impulse on the HDA, N m s (the CLI's default).
HAMMER_IMPULSE_N_M_S = 1e-4


@dataclass(frozen=True)
class ReportSettings:
    """How much work the report does.

    Attributes
    ----------
    quick : bool
        Reduced setting (coarser grids, fewer MuJoCo runs, shorter vibration runs)
        for tests and previews; the numbers it reports are still exact for the
        points it computes.
    seed : int
        Seed of the seek mix and of every simulation.
    """

    quick: bool = False
    seed: int = 0

    @property
    def surface_gains(self) -> np.ndarray:
        """ADCS gains of the error surface, V/V (0 to 1e-3)."""
        return np.linspace(0.0, 1e-3, 21 if self.quick else 101)

    @property
    def surface_freqs_hz(self) -> np.ndarray:
        """Frequencies of the error surface, Hz (10-200)."""
        return np.linspace(10.0, 200.0, 20 if self.quick else 96)

    @property
    def frf_freqs_hz(self) -> np.ndarray:
        """Stepped-sine frequencies of the shaker FRFs, Hz (10-200)."""
        return np.linspace(10.0, 200.0, 8 if self.quick else 39)

    @property
    def table_freqs_hz(self) -> tuple:
        """Frequencies of the per-frequency tables, Hz."""
        return (10.0, 50.0, 100.0, 200.0) if self.quick else (10.0, 20.0, 50.0, 80.0, 100.0,
                                                               150.0, 200.0)

    @property
    def mujoco_vib_freqs_hz(self) -> tuple:
        """Frequencies of the MuJoCo vibration checks of the error surface, Hz."""
        return (VIB_FREQ_HZ,) if self.quick else (20.0, VIB_FREQ_HZ, 150.0)

    @property
    def vib_duration_s(self) -> float | None:
        """Length of the vibration runs (None: the scenario's default, 0.3 s at 80 Hz)."""
        return 0.2 if self.quick else None

    @property
    def gain_errors(self) -> np.ndarray:
        """Relative gain errors of the improvement curve."""
        return np.linspace(0.01, 0.5, 11 if self.quick else 50)

    @property
    def mujoco_gain_errors(self) -> tuple:
        """Gain errors checked in MuJoCo (80 Hz vibration)."""
        return (0.25,) if self.quick else (0.1, 0.25, 0.5)

    @property
    def root_locus_points(self) -> int:
        """Gains per root locus."""
        return 120 if self.quick else 400

    @property
    def seek_mix_size(self) -> int:
        """Seek lengths in the seek mix (the seek-stats default is 32)."""
        return 3 if self.quick else 32


# --------------------------------------------------------------------------------------
# a section and its prose
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Section:
    """One section of the report, declared once in its module.

    Attributes
    ----------
    number : int
        Its number (``--only N``, the figure files ``sNN_*.png``, the heading).
    key : str
        Short name (the HTML anchor ``sN-key``).
    title : str
        The heading.
    run : callable
        ``run(ctx: Context) -> dict`` with ``text``, ``figures``, ``tables`` and
        ``results``.
    template : str
        File name of the section's Markdown template (``sNN_key.md``), shipped in the
        package of the module that defines ``run``.
    """

    number: int
    key: str
    title: str
    run: Callable[[Context], dict]
    template: str

    @property
    def package(self) -> str:
        """The package whose data holds the template (that of ``run``'s module)."""
        return self.run.__module__.rpartition(".")[0]

    @property
    def prose(self) -> Prose:
        """The section's template, read once."""
        return load_prose(self.template, self.package)


_BLOCK = re.compile(r"^## ([a-z0-9_.]+)\s*$")


class _Formatter(string.Formatter):
    """:meth:`str.format_map`'s fields, plus the format spec ``cell``."""

    def format_field(self, value, format_spec):
        if format_spec == "cell":
            return format_cell(value)
        return super().format_field(value, format_spec)


_FORMATTER = _Formatter()


@dataclass(frozen=True)
class Prose:
    """The named blocks of one template (see the module's docstring).

    Attributes
    ----------
    source : str
        Where the template came from (for messages).
    blocks : dict
        Block name -> its text, fields not yet filled.
    """

    source: str
    blocks: Mapping[str, str]

    @classmethod
    def parse(cls, text: str, source: str = "<template>") -> Prose:
        """Split a template's text into its blocks.

        Raises
        ------
        ValueError
            A block named twice, or a line ``## ...`` that is not a valid block name.
        """
        blocks: dict[str, list[str]] = {}
        current = None
        for number, line in enumerate(text.splitlines(), 1):
            m = _BLOCK.match(line)
            if m:
                current = m.group(1)
                if current in blocks:
                    raise ValueError(f"{source}:{number}: block {current!r} appears twice")
                blocks[current] = []
            elif line.startswith("## "):
                raise ValueError(f"{source}:{number}: block name {line[3:].strip()!r} is not "
                                 "allowed: expected lower-case letters, digits, '_' and '.'")
            elif current is not None:
                blocks[current].append(line.strip())
        return cls(source, {name: _join(lines) for name, lines in blocks.items()})

    def __contains__(self, name: str) -> bool:
        return name in self.blocks

    def __call__(self, name: str, /, **values) -> str:
        """Block ``name`` with its fields filled from ``values``.

        Raises
        ------
        KeyError
            No such block, or a field the values do not give; the message names the
            template, the block and the field.
        """
        if name not in self.blocks:
            raise KeyError(f"{self.source}: no block {name!r} (it has "
                           f"{', '.join(sorted(self.blocks))})")
        try:
            return _FORMATTER.vformat(self.blocks[name], (), values)
        except KeyError as exc:
            raise KeyError(f"{self.source}, block {name!r}: no value for field "
                           f"{exc.args[0]!r}") from None


def _join(lines: list[str]) -> str:
    """Lines as Markdown reads them: a paragraph's lines with spaces, paragraphs apart."""
    paragraphs, cur = [], []
    for line in [*lines, ""]:
        if line:
            cur.append(line)
        elif cur:
            paragraphs.append(" ".join(cur))
            cur = []
    return "\n\n".join(paragraphs)


@cache
def load_prose(template: str, package: str = "adcs_mj.studies.report") -> Prose:
    """Read a section's template from the installed package (``importlib.resources``).

    Parameters
    ----------
    template : str
        File name, e.g. ``"s01_impact.md"``.
    package : str
        The package that ships it.

    Returns
    -------
    Prose
    """
    text = resources.files(package).joinpath(template).read_text(encoding="utf-8")
    return Prose.parse(text, f"{package}/{template}")


# --------------------------------------------------------------------------------------
# the run context
# --------------------------------------------------------------------------------------
@dataclass
class Context:
    """What a section's ``run`` works with.

    One context serves the whole report (its MuJoCo runs are cached in ``sims`` and
    shared by the sections); :meth:`for_section` gives the view of one section, which
    knows the section's number (for its figure files and command) and its prose.
    """

    cfg: DriveConfig
    out_dir: Path
    settings: ReportSettings
    quiet: bool
    command_base: str
    progress: Progress
    sims: dict = field(default_factory=dict)
    section: Section | None = None

    def for_section(self, section: Section) -> Context:
        """The same context (same run cache) seen from ``section``."""
        return replace(self, section=section)

    @property
    def prose(self) -> Prose:
        """The current section's template."""
        return self.section.prose

    def figure(self, name: str, fig, /, **values) -> dict:
        """Save ``fig`` as ``sNN_<name>.png``; its caption is block ``caption.<name>``."""
        fname = f"s{self.section.number:02d}_{name}.png"
        plots.save_figure(fig, self.out_dir / fname)
        return {"file": fname, "caption": self.prose(f"caption.{name}", **values)}

    def table(self, name: str, columns, rows, /, *, note_block: str | None = None,
              **values) -> dict:
        """A table titled by block ``table.<name>.title`` and noted by ``note_block``
        (default ``table.<name>.note``, or no note when the template has no such block)."""
        prose = self.prose
        if note_block is None:
            note_block = f"table.{name}.note"
            if note_block not in prose:
                note_block = None
        return table(prose(f"table.{name}.title", **values), columns, rows,
                     "" if note_block is None else prose(note_block, **values))

    def sim(self, key: tuple, scenario, *, gain, filter="none"):
        """Run (or reuse) one MuJoCo simulation; ``key`` names it for the cache."""
        from adcs_mj.simulation.simulator import Simulator

        if not isinstance(gain, str) and float(gain) == 0.0:
            filter = "none"  # the filter has no effect at L = 0: one cached run serves all
        full = (key, gain if isinstance(gain, str) else float(gain), filter)
        if full not in self.sims:
            self.sims[full] = Simulator(self.cfg, scenario, gain=gain, filter=filter,
                                        seed=self.settings.seed).run()
        return self.sims[full]

    def pair(self, key: tuple, scenario, *, gain, filter="none") -> AdcsPair:
        """The scenario without and with ADCS (cached like :meth:`sim`)."""
        def runner(scn, g, f):
            return self.sim(key, scn, gain=g, filter=f)

        return run_pair(self.cfg, scenario, gain=gain, filter=filter, runner=runner)

    def vibration(self, freq_hz: float, gain, filter="none"):
        """The report's frame x vibration at ``freq_hz`` (cached)."""
        return self.sim(("vibration", freq_hz), self._vibration_scenario(freq_hz), gain=gain,
                        filter=filter)

    def vibration_pair(self, freq_hz: float, gain, filter="none") -> AdcsPair:
        """The report's frame x vibration without and with ADCS (cached)."""
        return self.pair(("vibration", freq_hz), self._vibration_scenario(freq_hz), gain=gain,
                         filter=filter)

    def _vibration_scenario(self, freq_hz: float):
        from adcs_mj.simulation import scenarios

        return scenarios.vibration("x", freq_hz, VIB_AMP_G, duration_s=self.settings.vib_duration_s)

    def command(self, number: int | None = None) -> str:
        """The command that regenerates one section alone (default: the current one)."""
        return f"{self.command_base} --only {self.section.number if number is None else number}"


def table(title: str, columns, rows, note: str = "") -> dict:
    """A table as the report stores it."""
    return {"title": title, "columns": list(columns), "rows": to_jsonable(rows), "note": note}


def record(section: Section, body: dict, command: str) -> dict:
    """A section's entry of ``results.json`` from what its ``run`` returned.

    Raises
    ------
    ValueError
        ``body`` does not hold exactly ``text``, ``figures``, ``tables`` and ``results``.
    """
    if set(body) != {"text", "figures", "tables", "results"}:
        raise ValueError(f"section {section.number} ({section.key}) returned {sorted(body)}: "
                         "expected exactly text, figures, tables and results")
    return {"number": section.number, "key": section.key, "title": section.title,
            "text": body["text"], "figures": body["figures"], "tables": body["tables"],
            "results": to_jsonable(body["results"]), "command": command}


def ratio(a, b):
    """``a / b`` as a float, None when either is missing or ``b`` is 0."""
    if a is None or b is None or b == 0:
        return None
    return float(a) / float(b)


#: Columns of the seek tables (sections 8 and 9).
SEEK_COLUMNS = ["run", "arrival, ms", "settle (0.1 track), ms",
                "peak error after arrival, tracks", "HDA angle peak, \u00b5rad"]


def seek_rows(runs_by_label) -> list:
    """Rows of :data:`SEEK_COLUMNS` for ``(label, result)`` pairs."""
    rows = []
    for label, res in runs_by_label:
        m = res.metrics
        rows.append([label, m["arrival_ms"], m["settle_ms"], m["pes_peak_after_arrival_tracks"],
                     m["hda_theta_peak_rad"] * 1e6])
    return rows
