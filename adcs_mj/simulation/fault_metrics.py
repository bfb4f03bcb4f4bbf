"""What a run with sensor faults or the ADCS supervisor adds to its JSON record.

Only runs with ``[[sensor.faults]]`` or ``adcs.supervisor = "on"`` get these keys, so
every other record is what it was (``docs/faults.md``):

- ``supervisor_events``: ``[{t_s, state, reason}, ...]``, one per change of the
  supervisor's state (:data:`adcs_mj.controllers.supervisor.STATES`, ``REASONS``);
- ``fault_detected_s``: the first sample, at or after the first fault's start, at which
  the supervisor stopped trusting the feed (``None``: never, or no supervisor/fault);
- ``adcs_off_fraction``: the share of the run's samples at which the feed was not at
  full gain (fade factor below 1);
- ``pes_peak_after_fault_tracks``: peak ``|PES|`` from the first fault's start to the
  end of the run (``None`` without faults).
"""

from __future__ import annotations

import numpy as np

from adcs_mj.config import DriveConfig

__all__ = ["fault_metrics", "FAULT_METRIC_KEYS", "first_fault_s"]

#: The keys :func:`fault_metrics` adds.
FAULT_METRIC_KEYS = ("supervisor_events", "fault_detected_s", "adcs_off_fraction",
                     "pes_peak_after_fault_tracks")


def first_fault_s(cfg: DriveConfig) -> float | None:
    """When the first fault of the drive starts, s (``None`` without faults)."""
    faults = cfg.sensor.faults
    return min(f.start_s for f in faults) if faults else None


def fault_metrics(cfg: DriveConfig, t_s: np.ndarray, pes_tracks: np.ndarray,
                  telemetry: dict) -> dict:
    """The fault and supervisor keys of one run (module docstring).

    Parameters
    ----------
    cfg : DriveConfig
        The drive (its faults and ``adcs.supervisor``).
    t_s, pes_tracks : ndarray
        Sample times (s) and track error (tracks).
    telemetry : dict of ndarray
        The controller's telemetry by name (``supervisor_state``, ``adcs_fade``,
        ``supervisor_reason`` when supervised).

    Returns
    -------
    dict
        Empty for a run with neither faults nor a supervisor.
    """
    from adcs_mj.controllers.supervisor import REASONS, STATES, TRUSTED

    start = first_fault_s(cfg)
    supervised = "supervisor_state" in telemetry
    if start is None and not supervised:
        return {}
    out: dict = {"supervisor_events": [], "fault_detected_s": None,
                 "adcs_off_fraction": 0.0, "pes_peak_after_fault_tracks": None}
    if start is not None:
        after = t_s >= start - 1e-12
        if after.any():
            out["pes_peak_after_fault_tracks"] = float(np.abs(pes_tracks[after]).max())
    if not supervised:
        return out
    state = np.asarray(telemetry["supervisor_state"])
    reason = np.asarray(telemetry["supervisor_reason"])
    fade = np.asarray(telemetry["adcs_fade"])
    prev = np.r_[TRUSTED, state[:-1]]
    for k in np.flatnonzero(state != prev):
        out["supervisor_events"].append({"t_s": float(t_s[k]), "state": STATES[int(state[k])],
                                         "reason": REASONS[int(reason[k])]})
    out["adcs_off_fraction"] = float(np.mean(fade < 1.0))
    if start is not None:
        k = np.flatnonzero((state != TRUSTED) & (t_s >= start - 1e-12))
        if k.size:
            out["fault_detected_s"] = float(t_s[k[0]])
    return out
