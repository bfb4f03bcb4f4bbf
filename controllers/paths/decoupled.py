"""The decoupled ADCS path: the digital path with the coil's own reaction removed.

The reading still holds the reaction of the current held before it; the path adds
``c i_(k-1)`` back (:meth:`~adcs_mj.controllers.adcs.AdcsPath.free`,
:meth:`~adcs_mj.controllers.adcs.AdcsPath.commit`) and the servo solves the sample's
algebraic loop (``docs/compensators.md``).
"""

from __future__ import annotations

from adcs_mj.config import DriveConfig, with_overrides

from ..adcs import AdcsPath

__all__ = ["DecoupledPath"]


class DecoupledPath(AdcsPath):
    """The decoupled path (``adcs.path = "decoupled"``); see :class:`AdcsPath`."""

    __slots__ = ()
    name = "decoupled"
    solves_algebraic_loop = True

    @classmethod
    def comparison_rows(cls, base: DriveConfig) -> dict:
        """The decoupled static gain, and the C(z) ``adcs-mj design`` makes for it."""
        from adcs_mj.analytic.design import design_compensator

        return {"decoupled, none": with_overrides(base, {"adcs.path": "decoupled",
                                                          "sensor.filter": "none"}),
                "designed C(z), lp400": design_compensator(base, filter="lp400").cfg}
