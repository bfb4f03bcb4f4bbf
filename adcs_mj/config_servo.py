"""The servo's kind in the configuration: ``servo.kind`` and ``servo.controller_file``.

``servo.kind = "source"`` (the default) is the source's seek/detent servo;
``"state_space"`` a discrete state-space track-following controller read from
``servo.controller_file`` (``docs/servo_kinds.md``). :mod:`adcs_mj.config` holds the two
fields in :class:`~adcs_mj.config.ServoConfig` and calls the functions here to coerce,
check, resolve and record them; a drive that leaves both at their defaults is recorded
and simulated exactly as before they existed (they are left out of
:func:`~adcs_mj.config.config_to_dict` and of :func:`~adcs_mj.config.config_fields`,
like ``hda.flexible``; :func:`servo_fields` lists them).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from adcs_mj.errors import ConfigError

__all__ = ["FIELDS", "SERVO_KINDS", "SERVO_CLASSES", "coerce", "validate", "drop_defaults",
           "resolve_files", "servo_fields"]

#: ``servo.kind`` -> the class that implements it, ``"module:Class"`` (a name, not an
#: import: the configuration layer does not import the controllers). The one list of
#: servo kinds: :mod:`adcs_mj.controllers.servo_interface` builds from it; the
#: ``"source"`` servo is built by the engine with its adaptive and supervised variants.
SERVO_CLASSES = {
    "source": "adcs_mj.controllers.servo:DriveServo",
    "state_space": "adcs_mj.controllers.servo_state_space:StateSpaceDriveServo",
}
#: The values of ``servo.kind``.
SERVO_KINDS = tuple(SERVO_CLASSES)
#: The fields this module owns, with their defaults.
FIELDS = {"servo.kind": "source", "servo.controller_file": ""}

_KIND_ALLOWED = f"one of {list(SERVO_KINDS)}"
_FILE_ALLOWED = "a path to a controller .npz (docs/servo_kinds.md)"


def servo_fields() -> dict[str, type]:
    """The fields of this module by dotted name, with their types.

    Returns
    -------
    dict
        ``{"servo.kind": str, "servo.controller_file": str}``.
    """
    return {name: type(default) for name, default in FIELDS.items()}


def coerce(name: str, value: Any) -> str:
    """A TOML value of one of :data:`FIELDS`, or a one-line :class:`ConfigError`.

    Parameters
    ----------
    name : str
        ``"servo.kind"`` or ``"servo.controller_file"``.
    value : object
        As parsed.

    Returns
    -------
    str
    """
    if name == "servo.kind":
        if not isinstance(value, str) or value not in SERVO_KINDS:
            raise ConfigError(name, value, _KIND_ALLOWED)
        return value
    if not isinstance(value, str):
        raise ConfigError(name, value, _FILE_ALLOWED)
    return value


def validate(cfg) -> None:
    """Cross-checks of the servo's kind with the rest of the drive.

    Parameters
    ----------
    cfg : DriveConfig

    Raises
    ------
    ConfigError
        A kind not in :data:`SERVO_KINDS`; a controller file with ``kind = "source"``
        (it would be ignored); ``kind = "state_space"`` without a readable
        single-actuator controller file, or with an ADCS path or supervisor it does
        not run.
    """
    s = cfg.servo
    coerce("servo.kind", s.kind)
    coerce("servo.controller_file", s.controller_file)
    if s.kind == "source":
        if s.controller_file:
            raise ConfigError("servo.controller_file", s.controller_file,
                              "'' with servo.kind = 'source' (the source's servo reads no "
                              "file; set servo.kind = 'state_space' to use it)",
                              related=("servo.kind",))
        return
    if not s.controller_file:
        raise ConfigError("servo.controller_file", s.controller_file,
                          f"{_FILE_ALLOWED} with servo.kind = 'state_space'",
                          related=("servo.kind",))
    if cfg.adcs.path != "digital":
        raise ConfigError("adcs.path", cfg.adcs.path, "'digital' with servo.kind = "
                          "'state_space' (its ADCS term is the digital path's)",
                          related=("servo.kind",))
    if cfg.adcs.supervisor != "off":
        raise ConfigError("adcs.supervisor", cfg.adcs.supervisor, "'off' with servo.kind = "
                          "'state_space' (the supervisor wraps the source's servo)",
                          related=("servo.kind",))
    if not Path(s.controller_file).is_file():
        raise ConfigError("servo.controller_file", s.controller_file,
                          f"an existing file ({_FILE_ALLOWED}; a relative path is relative "
                          "to the TOML file that names it)")
    # its contents are checked where the servo is built, before any run
    # (adcs_mj.controllers.servo_state_space.load_drive_controller): the configuration
    # layer does not import the controllers


def drop_defaults(servo_table: dict[str, Any]) -> None:
    """Leave the fields at their defaults out of a recorded ``servo`` table (in place),
    so that a record of the source's servo is what it was before they existed."""
    for name, default in FIELDS.items():
        key = name.partition(".")[2]
        if servo_table.get(key, default) == default:
            servo_table.pop(key, None)


def resolve_files(data: Mapping[str, Any], path) -> None:
    """Make a relative ``servo.controller_file`` relative to the TOML file that names it.

    Parameters
    ----------
    data : mapping
        The parsed TOML (changed in place).
    path : str or Path or None
        The file it came from (``None``: the shipped drive, which names none).
    """
    servo = data.get("servo") if isinstance(data, Mapping) else None
    if path is None or not isinstance(servo, dict):
        return
    from adcs_mj.config_sections import drive_relative  # the one rule for drive files

    file = servo.get("controller_file")
    if isinstance(file, str) and file and not Path(file).is_absolute():
        servo["controller_file"] = str(drive_relative(file, Path(path).resolve().parent))


def require_source(cfg, what: str) -> None:
    """Refuse a servo of another kind where ``what`` closes the source's detent loop.

    Parameters
    ----------
    cfg : DriveConfig
    what : str
        The analysis, for the message (``"the analytic detent loop"``).

    Raises
    ------
    ConfigError
        Naming ``servo.kind`` when it is not ``"source"``: the analytic models close the
        source's lead (``servo.detent_lead_*``), not a controller file.
    """
    if cfg.servo.kind != "source":
        raise ConfigError("servo.kind", cfg.servo.kind, f"'source' for {what} (it closes the "
                          "source's lead, servo.detent_lead_*; a state-space servo is "
                          "simulated: adcs-mj simulate vibration|shock|random|impulse)")
