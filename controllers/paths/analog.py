"""The analog ADCS path: the accelerometer signal added in the amplifier, continuously.

The servo adds no ADCS voltage (its path runs at gain 0, unfiltered); the engine's
analog stepper (:mod:`adcs_mj.simulation.analog`) and the analytic model's hybrid loop
(:mod:`adcs_mj.analytic.hybrid`) carry the gain and the filter instead.
"""

from __future__ import annotations

import numpy as np

from adcs_mj.config import DriveConfig, with_overrides

from ..adcs import AdcsPath, resolve_filter_corners, resolve_gain

__all__ = ["AnalogPath", "ANALOG_BANDWIDTH_HZ"]

#: The analog path's current-loop bandwidth in the comparison study, Hz.
ANALOG_BANDWIDTH_HZ = 10000.0


class AnalogPath(AdcsPath):
    """The analog path (``adcs.path = "analog"``): none in the servo.

    The gain and filter are checked as for the other paths, then the servo's share is
    gain 0 without a filter (one per world when they are given per world).
    """

    __slots__ = ()
    name = "analog"
    runs_in_amplifier = True

    def __init__(self, cfg: DriveConfig, *, gain="opt", filter=None):
        g = np.asarray(resolve_gain(cfg, gain), dtype=float)
        gain = 0.0 if g.ndim == 0 else np.zeros(g.shape)
        corners = resolve_filter_corners(cfg, filter)
        filter = ["none"] * len(corners) if isinstance(corners, list) else "none"
        super().__init__(cfg, gain=gain, filter=filter)

    @classmethod
    def comparison_rows(cls, base: DriveConfig) -> dict:
        """Unfiltered, behind a real current loop of :data:`ANALOG_BANDWIDTH_HZ`."""
        from adcs_mj.analytic.hybrid import analog_config

        return {f"analog, {ANALOG_BANDWIDTH_HZ / 1e3:g} kHz amplifier, none": analog_config(
            with_overrides(base, {"sensor.filter": "none"}), ANALOG_BANDWIDTH_HZ)}
