"""``adcs-mj analyze``: the analytic model in continuous time (detent mode, ADCS closed loop).

Reports ``L_opt``; per sensor filter (none, lp200, lp400) the stability limit in ``L``,
the loop poles at ``L = 0`` and ``L = L_opt``, the optimal static gain and the
improvement factor at ``L_opt`` for frame x vibration at 10, 20, ..., 200 Hz; the
improvement factor against a gain error of 5-50 %; and row 3 of the HDA transfer
matrix in lowest terms. Keys per ``docs/commands.md``; extra keys: mount modes, the
sampled loop's improvement at the configured servo rate, the configuration and the
library versions.
"""

from __future__ import annotations

import argparse
import math
import sys

import control
import numpy as np
import scipy

import adcs_mj
from adcs_mj.analytic import (
    DEFAULT_BAND_HZ,
    closed_loop_poles,
    hda_modes,
    hda_tf_row3,
    improvement_at_lopt,
    improvement_vs_gain_error,
    optimal_gain_vs_frequency,
    sampled_stability_limit,
    sampled_track_error_response,
    stability_limit,
    track_error_response,
)
from adcs_mj.config import FILTER_CORNERS_HZ, DriveConfig, config_to_dict

NAME = "analyze"
HELP = "analytic model: stability limits, poles, optimal gains and improvement factors"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "analysis_report",
           "FREQS_HZ", "GAIN_ERRORS"]

#: Disturbance frequencies of the per-frequency tables, Hz.
FREQS_HZ = tuple(float(f) for f in range(10, 201, 10))
#: Relative gain errors of the gain-error table.
GAIN_ERRORS = tuple(round(0.05 * k, 2) for k in range(1, 11))


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``analyze`` has only the common options (``--config``, ``--json``, ``--quiet``)."""


def _pairs(poles) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in poles]


def _finite_or_none(x: float):
    return float(x) if math.isfinite(x) else None


def analysis_report(cfg: DriveConfig) -> dict:
    """Every number of ``adcs-mj analyze`` as a JSON-ready dict.

    Parameters
    ----------
    cfg : DriveConfig

    Returns
    -------
    dict
        Keys ``L_opt``, ``filters``, ``gain_error_improvement``, ``hda_tf`` (the
        contract of ``docs/commands.md``) plus ``modes``, ``sampled``, ``poles_note``,
        ``gain_error_measure``, ``config`` and ``versions``. Poles in rad/s as
        ``[re, im]``; gains in V/V; a vanished error's factor is ``None``.
    """
    lopt = cfg.l_opt
    freqs = np.array(FREQS_HZ)
    filters = {}
    for name in FILTER_CORNERS_HZ:
        limit = stability_limit(cfg, name)
        lstar = optimal_gain_vs_frequency(cfg, name, freqs)
        impr = improvement_at_lopt(cfg, name, freqs)
        filters[name] = {
            "corner_hz": FILTER_CORNERS_HZ[name],
            "stability_limit": _finite_or_none(limit),
            "stability_limit_over_L_opt": _finite_or_none(limit / lopt),
            # the same loop run by the digital servo (one-sample-late accelerometer)
            "sampled_stability_limit": _finite_or_none(sampled_stability_limit(cfg, name)),
            "poles_L0": _pairs(closed_loop_poles(cfg, 0.0, name)),
            "poles_Lopt": _pairs(closed_loop_poles(cfg, lopt, name)),
            "optimal_gain_hz": [[float(f), float(g)] for f, g in zip(freqs, lstar, strict=True)],
            "improvement_at_Lopt_hz": [[float(f), v] for f, v in zip(freqs, impr, strict=True)],
        }
    ge = improvement_vs_gain_error(cfg, GAIN_ERRORS)
    # The digital loop at the configured servo rate: the cancellation is no longer exact.
    e0 = np.abs(sampled_track_error_response(cfg, 0.0, "none", freqs))
    e1 = np.abs(sampled_track_error_response(cfg, lopt, "none", freqs))
    c0 = np.abs(track_error_response(cfg, 0.0, "none", freqs))
    return {
        "L_opt": lopt,
        "filters": filters,
        "gain_error_improvement": [[e, _finite_or_none(f)] for e, f in zip(GAIN_ERRORS, ge,
                                                                           strict=True)],
        "poles_note": (
            "loop poles in rad/s; the six frame-kinematics integrators at s = 0 (exogenous "
            "frame acceleration, uncontrollable from the coil current) are left out"),
        "gain_error_measure": (
            f"peak |Xe/xs_dd| over {DEFAULT_BAND_HZ[0]:g}-{DEFAULT_BAND_HZ[-1]:g} Hz "
            f"({len(DEFAULT_BAND_HZ)} points), unfiltered, L = (1 + e) L_opt; "
            "factor = value at L = 0 / value at L"),
        "hda_tf": {k: {"num": tf.num.tolist(), "den": tf.den.tolist()}
                   for k, tf in hda_tf_row3(cfg).items()},
        "modes": [{"natural_freq_hz": m.natural_freq_hz, "damped_freq_hz": m.damped_freq_hz,
                   "damping_ratio": m.damping_ratio, "dominant_dof": m.dominant_dof,
                   "participation": m.participation} for m in hda_modes(cfg)],
        "sampled": {
            "sample_rate_hz": cfg.servo.sample_rate_hz,
            "timestep_s": cfg.simulation.timestep_s,
            "filter": "none",
            "improvement_at_Lopt_hz": [[float(f), float(a / b)]
                                       for f, a, b in zip(freqs, e0, e1, strict=True)],
            "max_rel_diff_L0_vs_continuous": float(np.max(np.abs(e0 - c0) / c0)),
        },
        "config": config_to_dict(cfg),
        "versions": {"adcs_mj": adcs_mj.__version__, "numpy": np.__version__,
                     "scipy": scipy.__version__, "control": control.__version__,
                     "python": sys.version.split()[0]},
    }


def run(args: argparse.Namespace, cfg: DriveConfig) -> dict:
    """Compute the report (see :func:`analysis_report`)."""
    return analysis_report(cfg)


def _fmt(x) -> str:
    return "unbounded" if x is None else f"{x:.4g}"


def summary(result: dict) -> str:
    """A readable summary of :func:`analysis_report`'s result."""
    lopt = result["L_opt"]
    lines = [f"L_opt = {lopt:.5g} V/V  (I_act / (K_t K_amp Q))", "",
             "Stability limit of L (root-locus crossing):"]
    for name, f in result["filters"].items():
        lim = f["stability_limit"]
        rel = "" if lim is None else f"  = {f['stability_limit_over_L_opt']:.4g} L_opt"
        dig = f["sampled_stability_limit"]
        rel += "" if dig is None else (f";  digital servo: {_fmt(dig)} = {dig / lopt:.4g} L_opt")
        lines.append(f"  {name:6s} {_fmt(lim)}{rel}")
    lines += ["", "Improvement factor at L_opt, frame x vibration (error L=0 / error L_opt):"]
    show = (10.0, 50.0, 100.0, 200.0)
    lines.append("  filter " + "".join(f"{h:>10.0f} Hz" for h in show))
    for name, f in result["filters"].items():
        table = dict((h, v) for h, v in f["improvement_at_Lopt_hz"])
        cells = "".join(f"{('exact' if table[h] is None else f'{table[h]:.3g}'):>13s}"
                        for h in show)
        lines.append(f"  {name:6s} {cells}")
    s = result["sampled"]
    table = dict((h, v) for h, v in s["improvement_at_Lopt_hz"])
    lines.append(f"  sampled at {s['sample_rate_hz']:g} Hz, unfiltered: "
                 + ", ".join(f"{table[h]:.3g} at {h:g} Hz" for h in show))
    lines += ["", "Gain error e (L = (1+e) L_opt, unfiltered): improvement factor"]
    lines.append("  " + ", ".join(f"{e:.0%}: {_fmt(v)}" for e, v in
                                  result["gain_error_improvement"][1::2]))
    lines += ["", "Mount modes:"]
    for m in result["modes"]:
        lines.append(f"  {m['damped_freq_hz']:7.2f} Hz damped ({m['natural_freq_hz']:.2f} Hz "
                     f"natural), zeta {m['damping_ratio']:.3f}, mostly {m['dominant_dof']}")
    return "\n".join(lines)
