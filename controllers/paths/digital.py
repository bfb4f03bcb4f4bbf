"""The digital ADCS path: sampled in the servo, ``v_k = C(z) F(z) [L Q theta_dd_meas,k]``.

The arithmetic is :class:`~adcs_mj.controllers.adcs.AdcsPath`'s (this path is its
default); this module names it and says what the comparison study shows of it.
"""

from __future__ import annotations

from adcs_mj.config import DriveConfig, with_overrides

from ..adcs import AdcsPath

__all__ = ["DigitalPath"]


class DigitalPath(AdcsPath):
    """The digital path (``adcs.path = "digital"``); see :class:`AdcsPath`."""

    __slots__ = ()
    name = "digital"

    @classmethod
    def comparison_rows(cls, base: DriveConfig) -> dict:
        """The static gain behind each named sensor filter."""
        return {f"static L, {f}": with_overrides(base, {"sensor.filter": f})
                for f in ("none", "lp200", "lp400")}
