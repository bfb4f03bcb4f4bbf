"""The analytic study behind ``adcs-mj analyze``: every number of the continuous model.

:func:`analysis_report` reports ``L_opt``; per sensor filter (none, lp200, lp400) the
stability limit in ``L`` (continuous and of the 20 kHz digital loop), the loop poles
at ``L = 0`` and ``L = L_opt``, the optimal static gain and the improvement factor at
``L_opt`` for frame x vibration at 10, 20, ..., 200 Hz; the improvement factor against
a gain error of 5-50 %; row 3 of the HDA transfer matrix in lowest terms; the mount
modes, the sampled loop's improvement at the configured servo rate, the configuration
and the library versions. No MuJoCo run is made.
"""

from __future__ import annotations

import math
import sys

import control
import numpy as np
import scipy

from adcs_mj._version import __version__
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
from adcs_mj.config import DriveConfig, config_to_dict
from adcs_mj.filter_value import FILTER_NAMES, Filter
from adcs_mj.progress import Progress

__all__ = ["analysis_report", "FREQS_HZ", "GAIN_ERRORS"]

#: Disturbance frequencies of the per-frequency tables, Hz.
FREQS_HZ = tuple(float(f) for f in range(10, 201, 10))
#: Relative errors of the decoupled path's coupling coefficient in its robustness table.
COUPLING_ERRORS = (-0.9, -0.7, -0.5, -0.3, -0.1, 0.0, 0.1, 0.3, 0.5, 1.0, 2.0)
#: Current-loop bandwidths of the analog path's table, Hz (inf: an ideal current source).
ANALOG_BANDWIDTHS_HZ = (2000.0, 5000.0, 10000.0, math.inf)
#: The frequency of the analog path's improvement column, Hz.
ANALOG_FREQ_HZ = 80.0
#: Relative gain errors of the gain-error table.
GAIN_ERRORS = tuple(round(0.05 * k, 2) for k in range(1, 11))


def _pairs(poles) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in poles]


def _finite_or_none(x: float):
    return float(x) if math.isfinite(x) else None


def analysis_report(cfg: DriveConfig, *, quiet: bool = True) -> dict:
    """Every number of ``adcs-mj analyze`` as a JSON-ready dict.

    Parameters
    ----------
    cfg : DriveConfig
    quiet : bool
        No progress on stderr (the report takes about 10 s, most of it the sampled
        loop's stability limits).

    Returns
    -------
    dict
        Keys ``L_opt``, ``filters``, ``gain_error_improvement``, ``hda_tf`` (the
        command's documented contract) plus ``modes``, ``sampled``, ``poles_note``,
        ``gain_error_measure``, ``config`` and ``versions``. Poles in rad/s as
        ``[re, im]``; gains in V/V; a vanished error's factor is ``None``.
    """
    lopt = cfg.l_opt
    freqs = np.array(FREQS_HZ)
    filters = {}
    # one unit per filter, then the gain-error table, the sampled loop, the transfer row
    prog = Progress("analyze", total=len(FILTER_NAMES) + 4, quiet=quiet)
    for name in FILTER_NAMES:
        limit = stability_limit(cfg, name)
        lstar = optimal_gain_vs_frequency(cfg, name, freqs)
        impr = improvement_at_lopt(cfg, name, freqs)
        filters[name] = {
            "corner_hz": Filter.named(name).corners,
            "stability_limit": _finite_or_none(limit),
            "stability_limit_over_L_opt": _finite_or_none(limit / lopt),
            # the same loop run by the digital servo (one-sample-late accelerometer)
            "sampled_stability_limit": _finite_or_none(sampled_stability_limit(cfg, name)),
            "poles_L0": _pairs(closed_loop_poles(cfg, 0.0, name)),
            "poles_Lopt": _pairs(closed_loop_poles(cfg, lopt, name)),
            "optimal_gain_hz": [[float(f), float(g)] for f, g in zip(freqs, lstar, strict=True)],
            "improvement_at_Lopt_hz": [[float(f), v] for f, v in zip(freqs, impr, strict=True)],
        }
        prog.advance(note=f"filter {name}")
    ge = improvement_vs_gain_error(cfg, GAIN_ERRORS)
    prog.advance(note="gain-error table")
    # The digital loop at the configured servo rate: the cancellation is no longer exact.
    e0 = np.abs(sampled_track_error_response(cfg, 0.0, "none", freqs))
    e1 = np.abs(sampled_track_error_response(cfg, lopt, "none", freqs))
    c0 = np.abs(track_error_response(cfg, 0.0, "none", freqs))
    prog.advance(note="sampled loop")
    paths = adcs_path_limits(cfg)
    analog = analog_path_figures(cfg)
    prog.advance(note="ADCS paths")
    random = random_vibration_predictions(cfg)
    hda_tf = {k: {"num": tf.num.tolist(), "den": tf.den.tolist()}
              for k, tf in hda_tf_row3(cfg).items()}
    prog.advance(note="HDA transfer row")
    prog.finish()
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
        "hda_tf": hda_tf,
        "adcs_paths": paths,
        "analog_paths": analog,
        "random_vibration": random,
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
        "versions": {"adcs_mj": __version__, "numpy": np.__version__,
                     "scipy": scipy.__version__, "control": control.__version__,
                     "python": sys.version.split()[0]},
    }


def adcs_path_limits(cfg: DriveConfig, coupling_errors=COUPLING_ERRORS) -> dict:
    """The digital loop's stability limits for each ADCS path, and the decoupled path's
    robustness to an error in its coil-coupling coefficient.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (its ``adcs.path`` is replaced by each path in turn).
    coupling_errors : sequence of float
        Relative errors of the decoupled path's coefficient (``adcs.coupling_error``).

    Returns
    -------
    dict
        ``{"digital": {filter: {"limit", "over_L_opt"}}, "decoupled": {...},
        "continuous": {...}, "decoupled_coupling_error": [[e, limit / L_opt], ...]}``
        (filter ``"none"`` for the table: the filters break the parasitic loop anyway).
    """
    from adcs_mj.analytic.hybrid import digital_config
    from adcs_mj.config import with_overrides
    from adcs_mj.controllers.paths import sampled_path_names

    lopt = cfg.l_opt
    out: dict = {}
    for path in sampled_path_names():
        c = digital_config(cfg, path, **{"adcs.coupling_error": 0.0})
        out[path] = {}
        for name in FILTER_NAMES:
            lim = sampled_stability_limit(c, name)
            out[path][name] = {"limit": _finite_or_none(lim),
                               "over_L_opt": _finite_or_none(lim / lopt)}
    out["continuous"] = {}
    for name in FILTER_NAMES:
        lim = stability_limit(cfg, name)
        out["continuous"][name] = {"limit": _finite_or_none(lim),
                                   "over_L_opt": _finite_or_none(lim / lopt)}
    dec = digital_config(cfg, "decoupled")
    out["decoupled_coupling_error"] = [
        [float(e), _finite_or_none(sampled_stability_limit(
            with_overrides(dec, {"adcs.coupling_error": float(e)}), "none") / lopt)]
        for e in coupling_errors]
    return out


def analog_path_figures(cfg: DriveConfig, bandwidths_hz=ANALOG_BANDWIDTHS_HZ) -> dict:
    """The analog ADCS path per current-loop bandwidth: stability limit and 80 Hz improvement.

    The hybrid loop of :mod:`adcs_mj.analytic.hybrid` (continuous ADCS path and current
    loop, the digital servo at its rate), unfiltered, on the drive as
    :func:`~adcs_mj.analytic.hybrid.analog_config` gives it (the sampled channel's
    terms off).

    Parameters
    ----------
    cfg : DriveConfig
        The drive (its ``adcs.path`` and bandwidth are replaced).
    bandwidths_hz : sequence of float
        ``actuator.current_loop_bandwidth_hz`` values, Hz (``inf``: ideal).

    Returns
    -------
    dict
        ``{label: {"current_loop_bandwidth_hz", "limit", "over_L_opt",
        "improvement_80hz"}}`` with labels ``"2000"``, ..., ``"inf"``; the bandwidth
        ``None`` for the ideal amplifier, the improvement ``None`` where the error at
        ``L_opt`` vanishes (the ideal analog path cancels exactly).
    """
    from adcs_mj.analytic.analyses import VANISHING_ERROR_RATIO
    from adcs_mj.analytic.hybrid import analog_config

    lopt = cfg.l_opt
    out: dict = {}
    for bw in bandwidths_hz:
        c = analog_config(cfg, bw)
        lim = sampled_stability_limit(c, "none")
        e0, e1 = (abs(sampled_track_error_response(c, g, "none", [ANALOG_FREQ_HZ])[0])
                  for g in (0.0, lopt))
        label = "inf" if math.isinf(bw) else f"{bw:g}"
        out[label] = {"current_loop_bandwidth_hz": _finite_or_none(float(bw)),
                      "limit": _finite_or_none(lim), "over_L_opt": _finite_or_none(lim / lopt),
                      "improvement_80hz": (None if e1 <= VANISHING_ERROR_RATIO * e0
                                           else float(e0 / e1))}
    return out


#: Record length the random-vibration prediction quotes its statistical error for, s.
RANDOM_RECORD_S = 4.0


def random_vibration_predictions(cfg: DriveConfig, record_s: float = RANDOM_RECORD_S) -> dict:
    """PES sigma under each built-in random profile, at L = 0 and L_opt (unfiltered).

    ``sigma = sqrt(int |H(f)|^2 S(f) df)`` with ``H`` the sampled loop's response, and the
    relative standard error of a sigma measured over a ``record_s`` record (what a
    simulation of that length should agree with).

    Returns
    -------
    dict
        ``{profile: {"axis", "input_rms", "L0": {...}, "Lopt": {...}}}`` with
        ``sigma_tracks``, ``relative_standard_error``, ``quadrature_rel_error``.
    """
    from adcs_mj.analytic.random_vibration import pes_sigma_prediction
    from adcs_mj.simulation.random_vibration import PROFILES

    out = {}
    for name, prof in PROFILES.items():
        row = {"axis": prof.axis, "input_rms": prof.rms, "record_s": record_s}
        for key, gain in (("L0", 0.0), ("Lopt", cfg.l_opt)):
            pred = pes_sigma_prediction(cfg, gain, "none", prof)
            row[key] = {"sigma_tracks": pred.sigma_tracks,
                        "relative_standard_error": pred.relative_standard_error(record_s),
                        "quadrature_rel_error": pred.quadrature_rel_error}
        row["improvement"] = row["L0"]["sigma_tracks"] / row["Lopt"]["sigma_tracks"]
        out[name] = row
    return out
