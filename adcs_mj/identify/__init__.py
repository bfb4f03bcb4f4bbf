"""Bring your own drive: a drive file identified from shaker and actuator measurements.

- :mod:`adcs_mj.identify.measurements` -- CSV tables, time records (H1 and coherence by
  Welch averaging) and UFF dataset 58, checked at the edge;
- :mod:`adcs_mj.identify.mounts` -- the mount fields of ``[hda]`` fitted to the analytic
  transfer matrix ``T``, with standard errors;
- :mod:`adcs_mj.identify.actuator` -- the actuator's modal table (vector fitting, a
  stabilisation diagram, nonlinear least-squares refinement);
- :mod:`adcs_mj.identify.drive_file` -- FITTED.toml, the base file with the fitted values;
- :mod:`adcs_mj.identify.plots` -- measured against fitted responses.

The command is ``adcs-mj identify`` (``docs/identify.md``).
"""

from __future__ import annotations

import numpy as np

from adcs_mj.identify.measurements import LOW_COHERENCE, MeasuredFRF
from adcs_mj.identify.mounts import METHOD, MountFit, fit_mounts, model_response, sees_y_sign

__all__ = ["mount_record", "identify_mounts", "fitted_responses"]


def mount_record(fit: MountFit, measurements: list[MeasuredFRF]) -> dict:
    """The JSON record of a mount fit: ``fitted``, ``std``, ``nrmse``, ``method``,
    ``points_used`` and, for time records, ``coherence_min`` and ``low_coherence_points``.
    """
    rec = {"fitted": dict(fit.fitted), "std": dict(fit.std), "nrmse": fit.nrmse,
           "method": METHOD, "points_used": fit.points_used,
           "y_sign_determined": sees_y_sign(measurements),
           "frequency_convention": fit.cfg.hda.frequency_convention,
           "tests": [{"axis": m.axis, "source": m.source, "outputs": list(m.outputs),
                      "points": int(m.freqs_hz.size),
                      "freq_range_hz": [float(m.freqs_hz[0]), float(m.freqs_hz[-1])],
                      "welch_averages": m.averages} for m in measurements]}
    timed = [m for m in measurements if m.coherence is not None]
    if timed:
        rec["method"] += ("; time records: H1 = G_xy / G_xx with coherence by Welch "
                          "averaging (scipy.signal, Hann, half overlap), points weighted "
                          "by g / (1 - g)")
        rec["coherence_min"] = {m.axis: {o: float(m.coherence[:, j].min())
                                         for j, o in enumerate(m.outputs)} for m in timed}
        rec["low_coherence_points"] = int(sum(int(np.sum(m.coherence < LOW_COHERENCE))
                                              for m in timed))
        rec["low_coherence_threshold"] = LOW_COHERENCE
    return rec


def identify_mounts(measurements: list[MeasuredFRF], base) -> tuple[MountFit, dict]:
    """Fit the mounts (:func:`adcs_mj.identify.mounts.fit_mounts`) and build the record.

    Warns (:class:`UserWarning`) when no response passes through y once
    (:func:`adcs_mj.identify.mounts.sees_y_sign`): the signs of the couplings and of
    ``com_x_m`` are then the start's, not the data's.
    """
    import warnings

    fit = fit_mounts(measurements, base)
    if not sees_y_sign(measurements):
        warnings.warn("no measured response passes through y once (frame x or theta to "
                      "hda_y_dd, frame y to hda_x_dd or hda_theta_dd): the data cannot tell "
                      "the drive from its mirror image in y, so the signs of "
                      "stiffness_coupling, damping_coupling and com_x_m are not the data's "
                      "(the fit may return either image)", stacklevel=2)
    return fit, mount_record(fit, measurements)


def fitted_responses(fit: MountFit, measurements: list[MeasuredFRF]) -> list[np.ndarray]:
    """The fitted model's response at each test's frequencies (for plots)."""
    return [model_response(fit.cfg, m) for m in measurements]
