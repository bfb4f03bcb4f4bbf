"""``adcs-mj design``: synthesise the ADCS compensator ``C(z)`` and write DESIGN.toml.

Parses the options, runs :func:`adcs_mj.analytic.design.design_compensator` and writes
the complete drive configuration holding ``C(z)`` (``[adcs.compensator]``), the
sensor filter and the ADCS path the design assumes, so that ``--config DESIGN.toml``
runs it in every command (``docs/design.md``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from adcs_mj.analytic.design import METHOD, DesignTargets, design_compensator
from adcs_mj.config import DriveConfig, config_to_dict
from adcs_mj.controllers.paths import sampled_path_names
from adcs_mj.errors import OptionError
from adcs_mj.filter_value import FILTER_NAMES, Filter
from adcs_mj.provenance import package_versions
from adcs_mj.simulation.results import atomic_write

NAME = "design"
HELP = "synthesise an ADCS compensator C(z) behind the sensor filter; write DESIGN.toml"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "exit_status", "parse_band",
           "design_toml"]

_BAND_ALLOWED = "LO,HI in Hz with 0 < LO < HI, e.g. 20,200"


def parse_band(text: str) -> tuple[float, float]:
    """``"LO,HI"`` (Hz) as two floats, or :class:`OptionError` naming ``band``."""
    parts = str(text).split(",")
    try:
        lo, hi = (float(x) for x in parts)
    except ValueError:
        raise OptionError("band", text, _BAND_ALLOWED) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise OptionError("band", text, _BAND_ALLOWED)
    return lo, hi


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--filter", default="lp400", metavar="NAME",
                   help=f"sensor low-pass the design sits behind, one of "
                        f"{list(FILTER_NAMES)} (default lp400)")
    p.add_argument("--band", default="20,200", metavar="LO,HI",
                   help="band of the 10x target, Hz (default 20,200)")
    p.add_argument("--extend-to", type=float, default=300.0, metavar="HZ",
                   help="the 5x target runs from the band's top to here, Hz (default 300)")
    p.add_argument("--order", type=int, default=2, metavar="N",
                   help="poles of C(z), 1-8 (default 2, a biquad)")
    p.add_argument("--adcs-path", default="decoupled", choices=sampled_path_names(),
                   help="ADCS path the design assumes and DESIGN.toml sets (default "
                        "decoupled)")
    p.add_argument("--out", required=True, metavar="DESIGN.toml",
                   help="the drive configuration with the compensator (written atomically)")


def outputs(args: argparse.Namespace) -> list:
    """``--out``, checked before the design runs (it used to fail only after it)."""
    from adcs_mj.cli._outputs import file_output

    if Path(args.out).suffix != ".toml":
        raise OptionError("out", args.out, "a file name ending in .toml")
    return [file_output("--out", args.out)]


def design_toml(cfg: DriveConfig, header: list[str]) -> str:
    """The whole configuration as TOML, ``C(z)`` as ``[adcs.compensator]``."""
    from adcs_mj.tomlio import config_document, dumps

    d = config_document(cfg)
    adcs = d["adcs"]
    adcs["compensator"] = {"num": adcs.pop("compensator_num"),
                           "den": adcs.pop("compensator_den")}
    return dumps(d, header)


def run(args: argparse.Namespace, cfg: DriveConfig) -> dict:
    """Design, write ``--out``, return the record (see ``docs/design.md``)."""
    band = parse_band(args.band)
    Filter.named(args.filter, error=OptionError)
    targets = DesignTargets(band_hz=band, extend_to_hz=args.extend_to)
    out = Path(args.out)  # checked by outputs() before any work
    try:
        d = design_compensator(cfg, filter=args.filter, path=args.adcs_path, targets=targets,
                               order=args.order)
    except OptionError as exc:  # the band as the user typed it, not as re-formatted
        if exc.option != "band":
            raise
        raise OptionError("band", args.band, exc.allowed) from None
    m = d.margins
    pm = m["phase_margin_deg"]
    header = [
        "adcs-mj design: the drive with a designed ADCS compensator C(z) (docs/design.md)",
        f"assumes adcs.path = {args.adcs_path!r} behind sensor.filter = {args.filter!r}, "
        "run at L = L_opt (--gain opt)",
        f"predicted (sampled analytic loop): worst improvement / target "
        f"{d.worst_ratio:.3f} over {band[0]:g}-{band[1]:g} Hz (x{targets.factor:g}) and "
        f"to {targets.extend_to_hz:g} Hz (x{targets.extend_factor:g})",
        f"gain margin {m['gain_margin_db']:.1f} dB, phase margin "
        + ("unbounded (|loop gain| < 1)" if pm is None else f"{pm:.1f} deg"),
    ]
    text = design_toml(d.cfg, header)
    atomic_write(out, lambda tmp: Path(tmp).write_text(text))
    return {
        "out": str(out),
        "compensator": {"num": list(d.num), "den": list(d.den)},
        "order": d.order,
        "adcs_path": args.adcs_path,
        "filter": args.filter,
        "method": METHOD,
        "meets_targets": d.meets_targets,
        "worst_ratio_to_target": d.worst_ratio,
        "targets": {"band_hz": list(band), "factor": targets.factor,
                    "extend_to_hz": targets.extend_to_hz,
                    "extend_factor": targets.extend_factor,
                    "gain_margin_db": targets.gain_margin_db,
                    "phase_margin_deg": targets.phase_margin_deg,
                    "cushion": targets.cushion},
        "improvement_hz": d.improvement_hz,
        "static_improvement_hz": d.static,
        "gain_margin_db": m["gain_margin_db"],
        "phase_margin_deg": pm,
        "margins": m,
        "loop_break": "ADCS path output (volts summed into the amplifier input), position "
                      "loop closed; gain margin by the stability-limit scan, phase margin at "
                      "the gain crossovers (null: none, |loop gain| < 1 everywhere)",
        "path_gain_peak": d.path_gain_peak,
        "noise_gain": d.noise_gain,
        "optimizer": d.optimizer,
        "config": config_to_dict(d.cfg),
        "versions": package_versions(),
    }


def _coeffs(xs) -> str:
    return ", ".join(f"{x:.6g}" for x in xs)


def summary(r: dict) -> str:
    """The design in a few lines."""
    imp = dict((round(f), v) for f, v in r["improvement_hz"])
    show = [f for f in (20, 40, 80, 150, 200, 250, 300) if f in imp]
    pm = r["phase_margin_deg"]
    lines = [
        f"C(z) order {r['order']}: num [{_coeffs(r['compensator']['num'])}]",
        f"                den [{_coeffs(r['compensator']['den'])}]",
        f"assumes adcs.path = {r['adcs_path']}, sensor.filter = {r['filter']}; "
        f"targets {'met' if r['meets_targets'] else 'NOT met'} "
        f"(worst improvement / target {r['worst_ratio_to_target']:.3f})",
        "predicted improvement vs L = 0: " + ", ".join(f"{f} Hz {imp[f]:.3g}x" for f in show),
        f"gain margin {r['gain_margin_db']:.1f} dB, phase margin "
        + ("unbounded (no gain crossover)" if pm is None else f"{pm:.1f} deg")
        + f"; |C F| peak {r['path_gain_peak']:.3g}, noise gain {r['noise_gain']:.3g}",
        f"wrote {r['out']}",
    ]
    return "\n".join(lines)


def exit_status(r: dict) -> int:
    """1 when the design misses its targets (the file is written all the same)."""
    return 0 if r["meets_targets"] else 1
