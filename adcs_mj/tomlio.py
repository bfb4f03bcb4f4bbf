"""Configurations written as TOML that :func:`adcs_mj.config.load_config` reads back.

One writer for every TOML the package produces: ``adcs-mj config --dump`` (the full
resolved configuration, a starting point for one's own drive file) and ``adcs-mj
design --out`` (the drive with its compensator). :func:`dumps` writes any nested
mapping of TOML values: tables (``[hda.flexible]``), arrays of tables
(``[[actuator.modes]]``), booleans, integers, floats (``inf`` and ``nan`` included),
strings and arrays; :func:`config_toml` writes a :class:`~adcs_mj.config.DriveConfig`
with every field, so that loading the text gives an equal configuration.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["dumps", "config_toml", "config_document"]


def _key(k: str) -> str:
    if k and all(c.isalnum() or c in "-_" for c in k):
        return k
    return _string(k)


def _string(s: str) -> str:
    out = s.replace("\\", "\\\\").replace('"', '\\"')
    out = "".join(c if c >= " " and c != "\x7f" else f"\\u{ord(c):04x}" for c in out)
    return f'"{out}"'


def _value(v: Any) -> str:
    if isinstance(v, bool):  # before int: True is an int
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest repr: reads back bit for bit
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, Mapping):  # an inline table (inside an array)
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, Sequence):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if hasattr(v, "__float__"):  # a numpy scalar
        return _value(float(v))
    raise TypeError(f"dumps: a value of type {type(v).__name__} has no TOML form")


def _is_table_array(v: Any) -> bool:
    return (isinstance(v, Sequence) and not isinstance(v, str) and len(v) > 0
            and all(isinstance(x, Mapping) for x in v))


def _table(lines: list[str], name: str, table: Mapping[str, Any], header: str) -> None:
    plain = [(k, v) for k, v in table.items()
             if not isinstance(v, Mapping) and not _is_table_array(v)]
    if header:
        lines += ["", header]
    lines += [f"{_key(k)} = {_value(v)}" for k, v in plain]
    for k, v in table.items():
        sub = f"{name}.{_key(k)}" if name else _key(k)
        if isinstance(v, Mapping):
            _table(lines, sub, v, f"[{sub}]")
        elif _is_table_array(v):
            for item in v:
                _table(lines, sub, item, f"[[{sub}]]")


def dumps(doc: Mapping[str, Any], header: Sequence[str] = ()) -> str:
    """``doc`` as TOML text, with ``header`` lines as ``#`` comments on top.

    Parameters
    ----------
    doc : mapping
        Nested mappings of TOML values; a list of mappings becomes an array of tables.
    header : sequence of str
        Comment lines.

    Returns
    -------
    str

    Examples
    --------
    >>> print(dumps({"hda": {"mass_kg": 2.54, "flexible": {"enabled": False}}}))
    <BLANKLINE>
    [hda]
    mass_kg = 2.54
    <BLANKLINE>
    [hda.flexible]
    enabled = false
    <BLANKLINE>
    """
    lines = [f"# {h}" for h in header]
    _table(lines, "", doc, "")
    return "\n".join(lines) + "\n"


def config_document(cfg) -> dict[str, dict[str, Any]]:
    """Every field of ``cfg`` (a :class:`~adcs_mj.config.DriveConfig`) by section.

    Unlike :func:`adcs_mj.config.config_to_dict` (what provenance records keep), nothing
    is left out: ``hda.flexible`` appears even when off and an infinite
    ``actuator.current_loop_bandwidth_hz`` as ``inf``.
    """
    out = {}
    for f in dataclasses.fields(cfg):
        if f.name == "sections":  # issue 18's (adcs_mj.config_sections): not thesis fields
            if cfg.sections is not None:
                from adcs_mj.errors import ConfigError

                raise ConfigError(cfg.sections.present()[0], "<its table>",
                                  "a drive without it for a dump of the thesis drive's fields "
                                  "(the drive file itself holds it; a modal dual-stage drive "
                                  "runs on adcs-mj score ieej-2022 --config FILE)")
            continue
        if f.name == "sensor_terms":  # [sensor.<term>]: every registered term's fields
            continue
        section = dataclasses.asdict(getattr(cfg, f.name))
        out[f.name] = _plain(section)
    from adcs_mj import sensor_terms

    out["sensor"].update(sensor_terms.document_tables(cfg))
    return out


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def config_toml(cfg, header: Sequence[str] = ()) -> str:
    """The full configuration ``cfg`` as TOML that loads back to an equal configuration.

    Parameters
    ----------
    cfg : DriveConfig
    header : sequence of str
        Comment lines on top.

    Returns
    -------
    str
    """
    return dumps(config_document(cfg), header)
