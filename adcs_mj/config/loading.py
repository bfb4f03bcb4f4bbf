"""Loading a configuration: from TOML, from a mapping, with overrides, and back to a dict.

:func:`load_config` reads a drive file (``models/thesis_drive.toml`` by default),
:func:`config_from_dict` builds a validated :class:`~adcs_mj.config.DriveConfig` from
nested tables, :func:`with_overrides` changes fields by dotted name and
:func:`config_to_dict` gives the plain nested dict that TOML and JSON records hold.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

from adcs_mj import config_sections, config_servo, sensor_terms  # issue 18; servo.kind; terms
from adcs_mj.config.checks import _FLEX, _coerce
from adcs_mj.config.sections import (
    _SECTIONS,
    DriveConfig,
    HDAFlexibleConfig,
    ServoConfig,
    config_fields,
)
from adcs_mj.errors import ConfigError

__all__ = ["default_config", "load_config", "config_from_dict", "config_to_dict",
           "with_overrides", "require_config"]


def _flatten_adcs(table: Mapping[str, Any]) -> dict[str, Any]:
    """``[adcs.compensator] num/den`` as the flat fields ``compensator_num/_den``."""
    sub = table.get("compensator")
    if sub is None:
        return dict(table)
    if not isinstance(sub, Mapping):
        raise ConfigError("adcs.compensator", sub, "a table with 'num' and 'den'")
    out = {k: v for k, v in table.items() if k != "compensator"}
    for key, value in sub.items():
        if key not in ("num", "den"):
            raise ConfigError(f"adcs.compensator.{key}", value,
                              "a known field of [adcs.compensator], one of ['den', 'num']")
        flat = f"compensator_{key}"
        if flat in out:
            raise ConfigError(f"adcs.{flat}", value,
                              f"one of [adcs.compensator] {key} or adcs.{flat}, not both")
        out[flat] = value
    return out


def config_from_dict(data: Mapping[str, Any], *, base: DriveConfig | None = None) -> DriveConfig:
    """Build a validated configuration from a nested mapping (as parsed from TOML).

    Parameters
    ----------
    data : mapping
        ``{"hda": {"mass_kg": 2.6}, ...}``; missing sections and fields keep the
        values of ``base``.
    base : DriveConfig, optional
        Starting point; default the thesis drive.

    Returns
    -------
    DriveConfig

    Raises
    ------
    ConfigError
        On an unknown section or key, a wrong type, or a value out of range.
    """
    base = base or DriveConfig()
    if not isinstance(data, Mapping):
        raise ConfigError("<config>", data, "a table of sections")
    parts = {}
    changed: dict[str, Any] = {}  # what the data changes from base: what the user set
    terms = {n: dict(v) for n, v in base.sensor_terms}
    for sec, table in data.items():
        if sec not in _SECTIONS:
            config_sections.refuse_unparsed(sec, table)
            raise ConfigError(sec, table, f"a known section, one of {list(_SECTIONS)}")
        if not isinstance(table, Mapping):
            raise ConfigError(sec, table, "a table of fields")
        cls = _SECTIONS[sec]
        if sec == "adcs":
            table = _flatten_adcs(table)
        known = {f.name for f in fields(cls)}
        current = getattr(base, sec)
        updates = {}
        for key, value in table.items():
            name = f"{sec}.{key}"
            if name == _FLEX:
                updates[key] = _flexible_from_dict(value, current.flexible)
                changed.update({f"{_FLEX}.{f.name}": getattr(updates[key], f.name)
                                for f in fields(HDAFlexibleConfig)
                                if getattr(updates[key], f.name) != getattr(current.flexible,
                                                                            f.name)})
                continue
            if sec == "sensor" and key not in known and sensor_terms.term_named(key):
                terms[key] = sensor_terms.parse_table(key, value, terms.get(key))
                changed.update({f"{name}.{k}": v for k, v in terms[key].items()})
                continue
            if key not in known:
                config_sections.refuse_unparsed(name, value)
                raise ConfigError(name, value, f"a known field of [{sec}], one of {sorted(known)}")
            updates[key] = _coerce(name, getattr(current, key), value)
            if updates[key] != getattr(current, key):
                changed[name] = updates[key]
        parts[sec] = replace(current, **updates)
    if terms or base.sensor_terms:
        parts["sensor_terms"] = sensor_terms.frozen(terms)
    try:
        return replace(base, **parts)
    except ConfigError as err:
        raise _blame_what_was_set(err, changed) from None


def _blame_what_was_set(err: ConfigError, changed: Mapping[str, Any]) -> ConfigError:
    """A cross-check's refusal, naming first the field the user changed.

    A check that ties fields together raises naming one of them (``field``) and lists
    the others it reads (``related``). When the user changed one of those others but
    not ``field`` itself (``[hda] mass_kg = 1e-30`` trips the check that the arm's
    ``actuator.mass_kg`` is part of it), the refusal names the changed field first
    (:class:`ConfigError`'s ``set_by``), then the check; otherwise ``err`` as it is.
    """
    if not err.related or err.field in changed or err.set_by is not None:
        return err
    named = [f for f in err.related if f in changed]
    if not named:
        return err
    value = changed[named[0]]
    shown = list(value) if isinstance(value, tuple) else value
    return ConfigError(err.field, err.value, err.allowed, err.related,
                       set_by=(named[0], shown))


def _flexible_from_dict(table: Any, current: HDAFlexibleConfig) -> HDAFlexibleConfig:
    if not isinstance(table, Mapping):
        raise ConfigError(_FLEX, table, "a table of fields")
    known = {f.name for f in fields(HDAFlexibleConfig)}
    updates = {}
    for key, value in table.items():
        name = f"{_FLEX}.{key}"
        if key not in known:
            raise ConfigError(name, value, f"a known field of [{_FLEX}], one of {sorted(known)}")
        updates[key] = _coerce(name, getattr(current, key), value)
    return replace(current, **updates)


def with_overrides(cfg: DriveConfig, overrides: Mapping[str, Any]) -> DriveConfig:
    """Return a copy of ``cfg`` with fields changed by dotted name.

    Parameters
    ----------
    cfg : DriveConfig
    overrides : mapping
        ``{"hda.mass_kg": 2.6, "sensor.filter": "lp400"}``.

    Raises
    ------
    ConfigError
        If a name is not a configuration field or a value is invalid.
    """
    from adcs_mj._types import require_mapping

    require_config("cfg", cfg)
    require_mapping("overrides", overrides, "{'hda.mass_kg': 2.6}")
    nested: dict[str, dict[str, Any]] = {}
    for name, value in overrides.items():
        if not isinstance(name, str):  # a key that is no text cannot be a field's name
            raise ConfigError(repr(name), value, "a dotted field name (str) such as "
                              "'hda.mass_kg'")
        sec, _, key = name.partition(".")
        if not key:
            raise ConfigError(name, value, "a dotted field name such as 'hda.mass_kg'; "
                              f"known: {sorted(config_fields())}")
        if name.startswith(_FLEX + "."):
            nested.setdefault("hda", {}).setdefault("flexible", {})[key.partition(".")[2]] = value
            continue
        term, dot, field_ = key.partition(".")
        if sec == "sensor" and dot and sensor_terms.term_named(term):  # sensor.<term>.<f>
            nested.setdefault(sec, {}).setdefault(term, {})[field_] = value
            continue
        nested.setdefault(sec, {})[key] = value
    return config_from_dict(nested, base=cfg)


def config_to_dict(cfg: DriveConfig) -> dict[str, dict[str, Any]]:
    """The configuration as a nested dict of plain Python values (TOML/JSON ready).

    ``hda.flexible`` appears (as a nested dict) only when it differs from its default,
    so that a drive without flexible modes gives the same dict as before they existed;
    likewise ``actuator.current_loop_bandwidth_hz`` only when finite (``inf``, the ideal
    current source, has no strict-JSON form and is the default).
    """
    out = {}
    for sec in _SECTIONS:
        d = dataclasses.asdict(getattr(cfg, sec))
        out[sec] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}
    out["sensor"]["faults"] = [f.to_dict() for f in cfg.sensor.faults]
    if cfg.hda.flexible == HDAFlexibleConfig():
        del out["hda"]["flexible"]
    if cfg.actuator.current_loop_bandwidth_hz == math.inf:
        del out["actuator"]["current_loop_bandwidth_hz"]
    config_servo.drop_defaults(out["servo"])
    out["sensor"].update(sensor_terms.to_tables(cfg))  # only the terms the drive sets
    return out


def default_config() -> DriveConfig:
    """The shipped thesis drive, read from ``models/thesis_drive.toml``."""
    return load_config(None)


def _shipped_toml() -> Path:
    return Path(str(resources.files("adcs_mj.models").joinpath("thesis_drive.toml")))


def load_config(path: str | Path | None = None,
                overrides: Mapping[str, Any] | None = None) -> DriveConfig:
    """Load and validate a drive configuration from TOML.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file with any subset of the sections of ``models/thesis_drive.toml``.
        Fields it omits keep the thesis drive's values. ``None`` loads the shipped file.
    overrides : mapping, optional
        Fields set on top of the file by dotted name (``{"adcs.path": "analog"}``), as
        if the file had them: the checks that tie fields together see the result (a
        file with a finite current loop and an ``adcs.path = "analog"`` given here is
        valid), not the file alone.

    Returns
    -------
    DriveConfig

    Raises
    ------
    ConfigError
        If the file is missing, is not valid TOML, or any field is invalid.
    """
    import os

    from adcs_mj._types import require
    from adcs_mj.infile import load_toml

    if path is not None:
        require("path", path, (str, os.PathLike), "a path to a TOML file (str or Path)")
    if overrides is not None:
        require("overrides", overrides, Mapping, "a mapping such as {'adcs.path': 'analog'}")
    # checked as a file first: a FIFO, /dev/zero, a huge or 2000-deep file is refused
    data = load_toml(_shipped_toml() if path is None else path, "--config")
    config_servo.resolve_files(data, path)
    issue18 = config_sections.split_sections(data, path, ServoConfig.sample_rate_hz)
    if issue18 is not None and issue18.plant_substeps is not None:  # h = Ts / Mr_p
        rate = data.get("servo", {}).get("sample_rate_hz", ServoConfig.sample_rate_hz)
        if isinstance(rate, (int, float)) and not isinstance(rate, bool) and rate > 0:
            data.setdefault("simulation", {}).setdefault(
                "timestep_s", 1.0 / (rate * issue18.plant_substeps))
    for name, value in (overrides or {}).items():
        *sections, key = name.split(".")
        node = data
        for sec in sections:
            if not isinstance(node.get(sec, {}), dict):
                break  # the file's own bad value: config_from_dict names it
            node = node.setdefault(sec, {})
        else:
            if key in node:  # the file's own value is checked too, on the shipped drive
                with_overrides(default_config(), {name: node[key]})
            node[key] = value
    cfg = config_from_dict(data)
    return cfg if issue18 is None else replace(cfg, sections=issue18)


def require_config(name: str, value: Any) -> DriveConfig:
    """``value`` if it is a :class:`~adcs_mj.config.DriveConfig`."""
    hint = ("adcs_mj.load_config(PATH) reads a file" if isinstance(value, (str, bytes))
            or hasattr(value, "__fspath__") else
            "adcs_mj.config.config_from_dict(TABLE) builds one from a mapping"
            if isinstance(value, Mapping) else "adcs_mj.default_config() is the thesis drive")
    from adcs_mj._types import require

    return require(name, value, DriveConfig, f"a DriveConfig ({hint})")
