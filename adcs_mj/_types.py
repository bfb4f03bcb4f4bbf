"""The Python API's type checks: a wrong type is a ``TypeError`` naming the parameter.

A path where a configuration is expected, a scenario's name where a scenario is
expected, a list where a mapping is expected used to end in an ``AttributeError`` from
deep inside (``'str' object has no attribute 'servo'``). :func:`require` refuses it at
the door, in the shape of every other refusal of the package::

    TypeError: cfg = 'models/thesis_drive.toml' is not allowed: expected a DriveConfig
    (adcs_mj.load_config(PATH) reads a file)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["require", "require_config", "require_scenario", "require_mapping"]


def require(name: str, value: Any, types, expected: str) -> Any:
    """``value`` if it is an instance of ``types``, else a ``TypeError`` naming ``name``."""
    if not isinstance(value, types):
        shown = repr(value)
        if len(shown) > 80:
            shown = f"<{type(value).__name__}>"
        raise TypeError(f"{name} = {shown} is not allowed: expected {expected}")
    return value


def require_config(name: str, value: Any) -> Any:
    """``value`` if it is a :class:`~adcs_mj.config.DriveConfig`."""
    from adcs_mj.config import DriveConfig

    hint = ("adcs_mj.load_config(PATH) reads a file" if isinstance(value, (str, bytes))
            or hasattr(value, "__fspath__") else
            "adcs_mj.config.config_from_dict(TABLE) builds one from a mapping"
            if isinstance(value, Mapping) else "adcs_mj.default_config() is the thesis drive")
    return require(name, value, DriveConfig, f"a DriveConfig ({hint})")


def require_scenario(name: str, value: Any) -> Any:
    """``value`` if it is a :class:`~adcs_mj.simulation.scenarios.Scenario`."""
    from adcs_mj.simulation.scenarios import Scenario

    hint = (f"adcs_mj.scenarios.{value}(...) builds one" if isinstance(value, str)
            and value.isidentifier() else "adcs_mj.scenarios.vibration(...), seek(...), ...")
    return require(name, value, Scenario, f"a Scenario ({hint})")


def require_mapping(name: str, value: Any, example: str) -> Any:
    """``value`` if it is a mapping (``{"hda.mass_kg": 2.6}``)."""
    return require(name, value, Mapping, f"a mapping such as {example}")
