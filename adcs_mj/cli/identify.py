"""``adcs-mj identify``: a drive file fitted to the user's own measurements.

Shaker tests (``--shaker AXIS=FILE``: a frequency response, CSV or UFF dataset 58;
``--shaker-time AXIS=FILE``: time records, turned into an H1 estimate) give the mount
fields of ``[hda]`` (:mod:`adcs_mj.identify.mounts`), written into a copy of the base
file (``--config``, default the shipped thesis drive) as ``--out FITTED.toml``. Every
input is checked before the fit, and the fitted file is loaded back before it is
written: a bad file or a fit that does not converge is one line, exit 2, nothing
written. Formats and a worked example: ``docs/identify.md``.
"""

from __future__ import annotations

import argparse
import hashlib
from pathlib import Path

from adcs_mj.config import _shipped_toml, config_to_dict, load_config
from adcs_mj.errors import OptionError
from adcs_mj.provenance import package_versions
from adcs_mj.simulation.results import atomic_write

NAME = "identify"
HELP = "fit a drive file to measured shaker-table (and actuator) frequency responses"

__all__ = ["NAME", "HELP", "add_arguments", "outputs", "run", "summary", "read_shaker"]

_UFF_SUFFIXES = (".uff", ".unv")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--shaker", action="append", default=[], metavar="AXIS=FILE",
                   help="frequency response from frame acceleration along AXIS (x, y or "
                        "theta) to the HDA's accelerations: CSV, or UFF dataset 58 "
                        "(.uff/.unv); repeat for more axes")
    p.add_argument("--shaker-time", action="append", default=[], metavar="AXIS=FILE",
                   help="time records (CSV: t_s, frame_AXIS_dd, outputs) of a shaker test; "
                        "an H1 estimate with coherence by Welch averaging")
    p.add_argument("--nperseg", type=int, default=None, metavar="N",
                   help="Welch segment length of --shaker-time, samples (default: the power "
                        "of two giving at least 16 segments)")
    p.add_argument("--out", required=True, metavar="FITTED.toml",
                   help="the fitted drive file (the base file with the fitted values)")
    p.add_argument("--plot", default=None, metavar="FIT.png",
                   help="measured and fitted magnitude and phase per output (PNG)")


def outputs(args) -> list:
    """``--out`` (.toml) and ``--plot`` (.png)."""
    from adcs_mj.cli._outputs import file_output

    if not str(args.out).endswith(".toml"):
        raise OptionError("--out", args.out, "a file name ending in .toml")
    if args.plot is not None and not str(args.plot).endswith(".png"):
        raise OptionError("--plot", args.plot, "a file name ending in .png")
    return [file_output("--out", args.out)] + \
        ([file_output("--plot", args.plot)] if args.plot is not None else [])


def read_shaker(args) -> list:
    """The measurements of ``--shaker`` and ``--shaker-time``, checked."""
    from adcs_mj.identify.measurements import (
        parse_axis_spec,
        read_frf_csv,
        read_time_csv,
        read_uff58,
    )

    if args.nperseg is not None and args.nperseg < 16:
        raise OptionError("--nperseg", args.nperseg, "an integer >= 16")
    meas = []
    for spec in args.shaker:
        axis, path = parse_axis_spec("--shaker", spec)
        reader = read_uff58 if path.lower().endswith(_UFF_SUFFIXES) else read_frf_csv
        meas.append(reader(path, axis))
    for spec in args.shaker_time:
        axis, path = parse_axis_spec("--shaker-time", spec)
        meas.append(read_time_csv(path, axis, nperseg=args.nperseg))
    return meas


def _sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run(args: argparse.Namespace, cfg) -> dict:
    """Read, fit, write ``--out`` (and ``--plot``); return the record."""
    from adcs_mj.identify import fitted_responses, identify_mounts
    from adcs_mj.identify.drive_file import fitted_toml
    from adcs_mj.progress import Progress

    if not args.shaker and not args.shaker_time:
        raise OptionError("--shaker", None, "at least one --shaker or --shaker-time AXIS=FILE")
    prog = Progress("identify", quiet=args.quiet)
    meas = read_shaker(args)
    prog.log(f"fitting {len(meas)} shaker test(s), "
             f"{sum(m.response.size for m in meas)} complex points ...")
    fit, rec = identify_mounts(meas, cfg)
    base_path = _shipped_toml() if args.config is None else Path(args.config)
    header = ["adcs-mj identify: the mount fields of [hda] fitted to "
              + ", ".join(m.source for m in meas),
              "nrmse " + ", ".join(f"{a}->{o} {v:.3g}" for a, d in fit.nrmse.items()
                                   for o, v in d.items())]
    text = fitted_toml(base_path.read_text(encoding="utf-8"), cfg, fit.fitted, fit.std, header)
    out = Path(args.out)

    def write(tmp):
        Path(tmp).write_text(text, encoding="utf-8")
        load_config(tmp)  # the file every command will read: it must load
    atomic_write(out, write)
    if args.plot is not None:
        from adcs_mj.identify.plots import plot_mount_fit

        plot_mount_fit(meas, fitted_responses(fit, meas), out=args.plot)
    prog.log(f"wrote {out}")
    rec.update({
        "out": str(out), "plot": args.plot, "base": str(base_path),
        "inputs": [{"source": s, "sha256": _sha256(s.split("=", 1)[1])}
                   for s in (m.source for m in meas)],
        "config": config_to_dict(fit.cfg), "versions": package_versions(),
    })
    return rec


def summary(r: dict) -> str:
    """The fitted fields with their standard errors, and the fit quality."""
    lines = [f"{'field':28s} {'fitted':>14s} {'std':>12s}"]
    for k, v in r["fitted"].items():
        s = r["std"][k]
        lines.append(f"{k:28s} {v:14.6g} {s:12.3g}")
    for axis, d in r["nrmse"].items():
        lines.append(f"frame {axis}: nrmse " + ", ".join(f"{o} {v:.3g}" for o, v in d.items()))
    if "coherence_min" in r:
        cm = min(v for d in r["coherence_min"].values() for v in d.values())
        lines.append(f"coherence min {cm:.3g}; {r['low_coherence_points']} points below "
                     f"{r['low_coherence_threshold']:g} (weighted down)")
    lines.append(f"{r['points_used']} complex points; wrote {r['out']}"
                 + (f" and {r['plot']}" if r.get("plot") else ""))
    return "\n".join(lines)
