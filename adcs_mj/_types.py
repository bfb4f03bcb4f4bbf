"""The Python API's type checks: a wrong type is a ``TypeError`` naming the parameter.

A path where a configuration is expected, a scenario's name where a scenario is
expected, a list where a mapping is expected used to end in an ``AttributeError`` from
deep inside (``'str' object has no attribute 'servo'``). :func:`require` refuses it at
the door, in the shape of every other refusal of the package (the checks of a
configuration and of a scenario, which name their classes, live beside them:
:func:`adcs_mj.config.require_config`, :func:`adcs_mj.simulation.simulator.require_scenario`)::

    TypeError: cfg = 'models/thesis_drive.toml' is not allowed: expected a DriveConfig
    (adcs_mj.load_config(PATH) reads a file)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["require", "require_mapping"]


def require(name: str, value: Any, types, expected: str) -> Any:
    """``value`` if it is an instance of ``types``, else a ``TypeError`` naming ``name``."""
    if not isinstance(value, types):
        shown = repr(value)
        if len(shown) > 80:
            shown = f"<{type(value).__name__}>"
        raise TypeError(f"{name} = {shown} is not allowed: expected {expected}")
    return value


def require_mapping(name: str, value: Any, example: str) -> Any:
    """``value`` if it is a mapping (``{"hda.mass_kg": 2.6}``)."""
    return require(name, value, Mapping, f"a mapping such as {example}")
