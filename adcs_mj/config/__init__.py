"""Drive configuration: frozen dataclasses in SI units, loaded from TOML and validated once.

The defaults are the 5.25-inch drive of D. B. Davies (MIT, 1991) as restated in
``docs/model.md``; the same numbers are shipped as ``models/thesis_drive.toml``
for users to copy and edit. Everything downstream (analytic model, MuJoCo model,
controllers) trusts a :class:`DriveConfig`: validation happens here, at the edge.

Field names carry their units (``mass_kg``, ``freq_hz``); dimensionless fields say
what they are (``damping_ratio``, ``coupling``).

The package holds the dataclasses (:mod:`~adcs_mj.config.sections`), their checks
(:mod:`~adcs_mj.config.checks`: coercion, ranges, cross-field rules) and loading
(:mod:`~adcs_mj.config.loading`: TOML, overrides, the dict round trip); every name is
importable from ``adcs_mj.config`` as before the split.
"""

from __future__ import annotations

import sys

from adcs_mj.config.checks import (  # noqa: F401 - the private ones: field_ranges, tests
    _BANDWIDTH_ALLOWED,
    _CHOICES,
    _FAULTS,
    _FLEX,
    _FLEX_POSITIVE,
    _FLEX_UNIT_INTERVAL,
    _MAY_BE_INF,
    _POSITIVE,
    _UNIT_INTERVAL,
    MAX_DELAY_PERIODS,
    MAX_STEPS_PER_SAMPLE,
    MIN_SAMPLE_RATE_HZ,
    _check_number,
    _coerce,
    _validate,
    _validate_analog,
    _validate_compensator,
    _validate_flexible,
)
from adcs_mj.config.loading import (  # noqa: F401
    _blame_what_was_set,
    _flatten_adcs,
    _flexible_from_dict,
    _shipped_toml,
    config_from_dict,
    config_to_dict,
    default_config,
    load_config,
    require_config,
    with_overrides,
)
from adcs_mj.config.sections import (  # noqa: F401
    _SECTIONS,
    ActuatorConfig,
    AdcsConfig,
    DriveConfig,
    FrameConfig,
    HardeningConfig,
    HDAConfig,
    HDAFlexibleConfig,
    SensorConfig,
    ServoConfig,
    SimulationConfig,
    SnubberConfig,
    config_fields,
    flexible_fields,
)
from adcs_mj.constants import FILTER_CORNERS_HZ  # re-exported: the named sensor filters
from adcs_mj.errors import ConfigError  # noqa: F401 - importable from here as before

if sys.version_info >= (3, 11):
    import tomllib  # noqa: F401 - kept importable from here; files go through adcs_mj.infile
else:  # pragma: no cover
    import tomli as tomllib  # noqa: F401



def __getattr__(name: str):
    """The mount solvers' old private names here: they live in :mod:`adcs_mj.analytic.mounts`
    (imported on demand: the analytic package imports this one)."""
    if name in ("_coupled_modes", "_solve_modal_mounts"):
        from adcs_mj.analytic import mounts

        return getattr(mounts, name.replace("_solve_", "solve_"))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "HDAFlexibleConfig",
    "HDAConfig",
    "ActuatorConfig",
    "ServoConfig",
    "SensorConfig",
    "FrameConfig",
    "SimulationConfig",
    "SnubberConfig",
    "HardeningConfig",
    "AdcsConfig",
    "DriveConfig",
    "default_config",
    "load_config",
    "config_from_dict",
    "config_to_dict",
    "with_overrides",
    "config_fields",
    "flexible_fields",
    "FILTER_CORNERS_HZ",
]
