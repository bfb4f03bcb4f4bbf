"""Run the registered sections and write the report (:func:`build_report`)."""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from adcs_mj.config import DriveConfig, config_to_dict
from adcs_mj.errors import OptionError
from adcs_mj.jsonio import strict_json
from adcs_mj.progress import Progress
from adcs_mj.studies.report.core import Context, ReportSettings, Section, record
from adcs_mj.studies.report.registry import SECTIONS
from adcs_mj.viz.report import write_report

__all__ = ["ANALYSES", "parse_only", "build_report"]

#: The report's analyses: number -> (key, title), from the registry.
ANALYSES = {n: (s.key, s.title) for n, s in SECTIONS.items()}


def parse_only(text: str | None, sections: Mapping[int, Section] | None = None) -> list[int]:
    """Parse ``"N[,M...]"`` into sorted analysis numbers (all of them for ``None``).

    Parameters
    ----------
    text : str or None
        Comma-separated analysis numbers (:data:`ANALYSES`).
    sections : mapping, optional
        Number -> :class:`Section` to choose from (default: the registry's).

    Returns
    -------
    list of int

    Raises
    ------
    OptionError
        Naming ``only`` and the allowed numbers.
    """
    known = SECTIONS if sections is None else sections
    if text is None:
        return sorted(known)  # an empty --only '' is refused below: it ran everything
    try:
        nums = sorted({int(v) for v in str(text).split(",")})  # "1,,2" is a typo: refused
    except ValueError:
        nums = []
    if not nums or any(n not in known for n in nums):
        raise OptionError("only", text, f"comma-separated analysis numbers from 1 to "
                          f"{max(known)}, e.g. 5 or 2,8")
    return nums


def _config_hash(cfg: DriveConfig) -> str:
    return hashlib.sha256(strict_json(config_to_dict(cfg), sort_keys=True).encode()).hexdigest()


def build_report(cfg: DriveConfig, out_dir: str | Path, *, only=None, quick: bool = False,
                 seed: int = 0, quiet: bool = False, config_path: str | None = None,
                 sections: Mapping[int, Section] | None = None) -> dict:
    """Run the analyses and write the report into ``out_dir``.

    Parameters
    ----------
    cfg : DriveConfig
    out_dir : str or Path
        Created if missing.
    only : sequence of int, optional
        Analysis numbers to (re)generate (default all). Sections of an existing
        report in ``out_dir`` with the same configuration, seed and setting are kept.
    quick : bool
        The reduced setting (see :class:`ReportSettings`).
    seed : int
        Seed of the seek mix and the simulations.
    quiet : bool
        No progress on stderr.
    config_path : str, optional
        The ``--config`` file, recorded and repeated in the per-section commands.
    sections : mapping, optional
        Number -> :class:`Section` to run (default: the registry's,
        :data:`~adcs_mj.studies.report.registry.SECTIONS`; another one, e.g. from
        :func:`~adcs_mj.studies.report.registry.load_sections`, for a report of
        one's own sections).

    Returns
    -------
    dict
        The report (as in ``results.json``) plus ``"paths"``: the files written.
    """
    from adcs_mj._version import __version__
    from adcs_mj.provenance import machine_info, package_versions

    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise OptionError("seed", seed, "an integer >= 0")
    registry = SECTIONS if sections is None else dict(sections)
    numbers = (sorted(registry) if only is None else
               parse_only(",".join(str(n) for n in only), registry))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    settings = ReportSettings(quick=bool(quick), seed=int(seed))
    base = f"adcs-mj reproduce --out {out_dir}"
    if config_path:
        base += f" --config {config_path}"
    if quick:
        base += " --quick"
    if seed:
        base += f" --seed {seed}"
    chash = _config_hash(cfg)
    sections: dict[str, dict] = {}
    previous = out_dir / "results.json"
    prog = Progress("reproduce", total=len(numbers), quiet=quiet, min_interval_s=0.0)
    if previous.exists() and len(numbers) < len(registry):
        try:
            old = json.loads(previous.read_text(encoding="utf-8"))
            if old.get("config_sha256") == chash and old.get("settings") == {
                    "quick": settings.quick, "seed": settings.seed}:
                sections = {k: v for k, v in old.get("sections", {}).items()
                            if int(k) not in numbers}
                prog.log(f"keeping sections {sorted(int(k) for k in sections)} of the "
                         f"existing report in {out_dir}")
        except (OSError, ValueError, AttributeError):
            sections = {}
    ctx = Context(cfg, out_dir, settings, quiet, base, prog)
    t_all = time.perf_counter()
    for n in numbers:
        section = registry[n]
        prog.log(f"section {n}/{max(registry)}: {section.title} ...")
        t0 = time.perf_counter()
        view = ctx.for_section(section)
        sec = record(section, section.run(view), view.command())
        sec["wall_time_s"] = time.perf_counter() - t0
        sections[str(n)] = sec
        prog.advance(note=f"section {n} in {sec['wall_time_s']:.1f} s")
    report = {
        "command": base + ("" if numbers == sorted(registry) else
                           f" --only {','.join(str(n) for n in numbers)}"),
        "settings": {"quick": settings.quick, "seed": settings.seed},
        "l_opt": cfg.l_opt,
        "config_path": config_path,
        "config_sha256": chash,
        "config": config_to_dict(cfg),
        "versions": {"adcs_mj": __version__, **package_versions()},
        "machine": machine_info(),
        "wall_time_s": time.perf_counter() - t_all,
        "sections": {k: sections[k] for k in sorted(sections, key=int)},
    }
    report["paths"] = write_report(report, out_dir)
    return report
