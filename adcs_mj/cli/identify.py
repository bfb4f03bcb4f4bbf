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
    p.add_argument("--actuator-frf", default=None, metavar="FILE",
                   help="the actuator's frequency response (CSV: freq_hz, head_position_re, "
                        "head_position_im, m per A): fit its modal table, written as "
                        "--out ACTUATOR.toml ([actuator] and its [[actuator.modes]])")
    p.add_argument("--modes", default=None, metavar="auto|N",
                   help="resonances of the actuator's table: N, or auto (a stabilisation "
                        "criterion; default)")
    p.add_argument("--max-modes", type=int, default=None, metavar="N",
                   help="highest order of the stabilisation diagram, pole pairs (default 30)")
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


def _made_by() -> str:
    v = package_versions()
    return (f"made by adcs-mj {v['adcs-mj']} (numpy {v['numpy']}, scipy {v['scipy']}"
            f"{', pyuff ' + _pyuff_version() if _pyuff_version() else ''})")


def _pyuff_version() -> str:
    from importlib import metadata

    try:
        return metadata.version("pyuff")
    except metadata.PackageNotFoundError:
        return ""


def _sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _check_applicable(args) -> None:
    """An option of the other kind of run is refused, not ignored: ``--modes`` and
    ``--max-modes`` fit an actuator, ``--nperseg`` averages time records."""
    if args.nperseg is not None and not args.shaker_time:
        raise OptionError("--nperseg", args.nperseg, "given with --shaker-time only (the "
                          "Welch segment of a time record; an FRF has none)")
    if args.actuator_frf is None:
        for flag, value in (("--modes", args.modes), ("--max-modes", args.max_modes)):
            if value is not None:
                raise OptionError(flag, value, "given with --actuator-frf only (the mounts' "
                                  "fit has a fixed set of fields)")
    elif args.max_modes is not None and args.modes not in (None, "auto"):
        raise OptionError("--max-modes", args.max_modes, "given with --modes auto only (it "
                          f"bounds the stabilisation diagram; --modes {args.modes} fixes the "
                          "count)")


def run(args: argparse.Namespace, cfg) -> dict:
    """Read, fit, write ``--out`` (and ``--plot``); return the record."""
    from adcs_mj.identify import fitted_responses, identify_mounts
    from adcs_mj.identify.drive_file import fitted_toml
    from adcs_mj.progress import Progress

    _check_applicable(args)
    if args.modes is None:
        args.modes = "auto"
    if args.max_modes is None:
        args.max_modes = 30
    if args.actuator_frf is not None:
        if args.shaker or args.shaker_time:
            raise OptionError("--actuator-frf", args.actuator_frf,
                              "given alone: the actuator and the mounts are identified in "
                              "separate runs (--shaker writes a drive file, --actuator-frf "
                              "a modal table)")
        return _run_actuator(args)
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
                                   for o, v in d.items()), _made_by()]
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
        "config": config_to_dict(fit.cfg),
        "versions": {**package_versions(), "pyuff": _pyuff_version() or "absent"},
    })
    return rec


def parse_modes(text) -> str | int:
    """``--modes``: ``"auto"`` or a whole number of resonances >= 1."""
    if str(text) == "auto":
        return "auto"
    try:
        n = int(str(text))
    except ValueError:
        n = 0
    if n < 1:
        raise OptionError("--modes", text, "auto or a whole number of resonances >= 1")
    return n


def _run_actuator(args) -> dict:
    from adcs_mj.identify.actuator import (
        METHOD,
        actuator_toml,
        fit_actuator,
        modal_response,
        read_actuator_csv,
    )
    from adcs_mj.progress import Progress

    modes = parse_modes(args.modes)
    if not 2 <= args.max_modes <= 100:
        raise OptionError("--max-modes", args.max_modes, "an integer from 2 to 100")
    prog = Progress("identify", quiet=args.quiet)
    f, P = read_actuator_csv(args.actuator_frf)
    how = (f"stabilisation diagram up to {args.max_modes} pole pairs" if modes == "auto"
           else f"{modes} modes")
    prog.log(f"fitting the actuator's modal table to {f.size} points ({how}) ...")
    fit = fit_actuator(f, P, modes, max_modes=args.max_modes)
    header = [f"adcs-mj identify: the actuator's modal table fitted to {args.actuator_frf}",
              f"{fit.n_modes} resonances (--modes {modes}), nrmse {fit.nrmse:.3g}",
              _made_by()]
    text = actuator_toml(fit, header)
    out = Path(args.out)
    atomic_write(out, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    if args.plot is not None:
        from adcs_mj.identify.plots import plot_actuator_fit

        plot_actuator_fit(f, P, modal_response(fit.modes, f), fit.stabilisation,
                          out=args.plot)
    prog.log(f"wrote {out}")
    return {"modes": fit.modes, "std": fit.std, "n_modes": fit.n_modes,
            "modes_option": modes, "nrmse": fit.nrmse, "method": METHOD,
            "points_used": int(f.size), "stabilisation": fit.stabilisation,
            "out": str(out), "plot": args.plot,
            "inputs": [{"source": f"--actuator-frf {args.actuator_frf}",
                        "sha256": _sha256(args.actuator_frf)}],
            "versions": package_versions()}


def summary(r: dict) -> str:
    """The fitted fields with their standard errors, and the fit quality."""
    if "n_modes" in r:
        lines = [f"{'freq_hz':>12s} {'damping_ratio':>14s} {'residue':>14s}"]
        lines += [f"{m['freq_hz']:12.6g} {m['damping_ratio']:14.5g} {m['residue']:14.6g}"
                  for m in r["modes"]]
        how = "stabilisation criterion" if r["modes_option"] == "auto" else "as asked"
        lines.append(f"{r['n_modes']} resonances and the rigid-body term ({how}); "
                     f"nrmse {r['nrmse']:.3g} on {r['points_used']} points; wrote {r['out']}")
        return "\n".join(lines)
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
