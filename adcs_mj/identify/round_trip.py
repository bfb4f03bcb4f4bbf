"""The identification checked end to end: a simulated shaker test identified back.

:func:`simulated_shaker_test` runs the report's stepped sine in MuJoCo
(:func:`adcs_mj.validation.frf.frame_frf`: frame pushed along each axis, servo off, the
HDA's accelerations at the mount centre per sensed frame acceleration) and returns it as
the measurements a user would bring. :func:`mujoco_round_trip` fits them
(:func:`adcs_mj.identify.mounts.fit_mounts`) from a neutral start -- mount frequencies
25 % off, damping ratios 0.1, no coupling, CoM on the mount centre -- and compares the
fitted fields with the configured ones under the issue's tolerances
(:data:`TOLERANCES`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.identify.measurements import SHAKER_OUTPUTS, MeasuredFRF
from adcs_mj.identify.mounts import MOUNT_FIELDS, fit_mounts

__all__ = ["TOLERANCES", "ROUND_TRIP_FREQS_HZ", "neutral_start", "simulated_shaker_test",
           "within_tolerance", "mujoco_round_trip"]

#: The issue's tolerances per field: ``("rel", bound)`` relative, ``("abs", bound)`` in
#: the field's unit (frequencies 0.5 %, damping ratios 3 %, couplings 0.003, CoM 0.1 mm).
TOLERANCES = {"translation_freq_hz": ("rel", 0.005), "rotation_freq_hz": ("rel", 0.005),
              "translation_damping_ratio": ("rel", 0.03),
              "rotation_damping_ratio": ("rel", 0.03),
              "stiffness_coupling": ("abs", 0.003), "damping_coupling": ("abs", 0.003),
              "com_x_m": ("abs", 1e-4), "com_y_m": ("abs", 1e-4)}
#: Stepped-sine frequencies of the round trip: 12 points, logarithmic, 8-300 Hz.
ROUND_TRIP_FREQS_HZ = tuple(float(f) for f in np.geomspace(8.0, 300.0, 12))


def neutral_start(cfg: DriveConfig) -> DriveConfig:
    """``cfg`` with its mount fields replaced by a guess that knows nothing of them."""
    h = cfg.hda
    return dataclasses.replace(cfg, hda=dataclasses.replace(
        h, translation_freq_hz=1.25 * h.translation_freq_hz,
        rotation_freq_hz=1.25 * h.rotation_freq_hz, translation_damping_ratio=0.1,
        rotation_damping_ratio=0.1, stiffness_coupling=0.0, damping_coupling=0.0,
        com_x_m=0.0, com_y_m=0.0))


def simulated_shaker_test(cfg: DriveConfig, freqs_hz=ROUND_TRIP_FREQS_HZ,
                          axes=("x", "y")) -> list[MeasuredFRF]:
    """MuJoCo stepped-sine shaker tests of ``cfg``, one per axis, as measurements."""
    from adcs_mj.validation.frf import frame_frf

    out = []
    for axis in axes:
        r = frame_frf(cfg, freqs_hz, axis=axis)
        out.append(MeasuredFRF(axis=axis, freqs_hz=np.asarray(r.freqs_hz), outputs=SHAKER_OUTPUTS,
                               response=np.asarray(r.mujoco[:, :3]),
                               source=f"MuJoCo stepped sine, frame {axis}"))
    return out


def within_tolerance(fitted: dict, configured: dict) -> dict:
    """``{field: (error, bound, ok)}``: error relative or absolute as :data:`TOLERANCES`."""
    out = {}
    for k, (kind, bound) in TOLERANCES.items():
        err = fitted[k] - configured[k]
        size = abs(err) / abs(configured[k]) if kind == "rel" else abs(err)
        out[k] = (float(size), bound, bool(size <= bound))
    return out


def mujoco_round_trip(cfg: DriveConfig, *, freqs_hz=ROUND_TRIP_FREQS_HZ,
                      axes=("x", "y")) -> dict:
    """Identify ``cfg``'s mounts back from its simulated shaker tests.

    Returns
    -------
    dict
        ``configured``, ``fitted``, ``std`` (field: value), ``errors`` (field:
        ``{"error", "tolerance", "kind", "pass"}``), ``nrmse``, ``pass``, ``freqs_hz``
        and the measurements and fitted responses (``measurements``, ``fitted_responses``:
        lists per axis, for the figure).
    """
    from adcs_mj.identify.mounts import model_response

    meas = simulated_shaker_test(cfg, freqs_hz, axes)
    fit = fit_mounts(meas, neutral_start(cfg))
    configured = {k: float(getattr(cfg.hda, k)) for k in MOUNT_FIELDS}
    checks = within_tolerance(fit.fitted, configured)
    return {
        "configured": configured, "fitted": fit.fitted, "std": fit.std,
        "errors": {k: {"error": e, "tolerance": b, "kind": TOLERANCES[k][0], "pass": ok}
                   for k, (e, b, ok) in checks.items()},
        "nrmse": fit.nrmse, "pass": all(ok for _, _, ok in checks.values()),
        "freqs_hz": meas[0].freqs_hz, "points_used": fit.points_used,
        "measurements": meas, "fitted_responses": [model_response(fit.cfg, m) for m in meas],
    }
