"""Sensor-chain terms as plug-ins: one class, one :func:`register_term` line.

A term is a stage of the accelerometer channel
(:class:`adcs_mj.physics.sensors.AccelerometerChannel`) that the built-in chain does not
have: it declares its configuration fields (:class:`TermField`: name, default, unit,
range), an optional cross-check, where in the chain it acts (:data:`STAGES`), a
per-accelerometer filter (:meth:`SensorTerm.build`) and, optionally, its discrete-time
transfer at the servo rate (:meth:`SensorTerm.discrete_tf`) that the sampled analytic
model (:mod:`adcs_mj.analytic.discrete`) puts in series with the chain's own filters.

In TOML a term's fields are a table ``[sensor.<name>]``; by dotted name they are
``sensor.<name>.<field>`` (``with_overrides``, ``load_config(overrides=...)``). A drive
that does not set a term does not carry it (its records and dumps are as before the
term existed) and its channel costs nothing more per sample. How to write one:
``docs/sensors.md``.

This module is of the foundation layer: the configuration (parsing, checks, dump) and
the channel both read the registry; it imports nothing of the package but its errors.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from adcs_mj.errors import ConfigError

__all__ = ["STAGES", "TermField", "SensorTerm", "register_term", "unregister_term",
           "registered_terms", "term_named", "parse_table", "validate", "term_values",
           "frozen", "to_tables", "document_tables", "transfers", "range_rows"]

#: Where a term acts, in the order of the chain (``docs/sensors.md``):
#: ``"input"`` on each reading after the sensitivity and transverse terms, before the
#: resonance; ``"filter"`` after the AC coupling, before the delay line; ``"output"``
#: on the reading the servo sees, after the converter (before the output faults).
STAGES = ("input", "filter", "output")

#: The shipped terms: ``"name": "module:Class"``, imported on first use of the registry
#: (a term's module, ``adcs_mj/physics/sensor_<name>.py``, is of the drive-model layer;
#: a user's own term calls :func:`register_term` instead). None yet.
_BUILTIN: dict[str, str] = {}

_REGISTRY: dict[str, SensorTerm] = {}
_LOADED: list[bool] = [False]
#: Names a term may not take: the fields of ``[sensor]`` (filled in by the configuration,
#: which imports this module, not the other way round).
RESERVED: set[str] = set()


@dataclass(frozen=True)
class TermField:
    """One configuration field of a term.

    Attributes
    ----------
    name : str
        The key in ``[sensor.<term>]`` (carry the unit in it: ``corner_hz``).
    default : float
        Its value when not set; a term at all its defaults must be off (the identity).
    unit : str
        The unit, for the documentation (``"Hz"``, ``"1"``).
    low, high : float or None
        The allowed range; ``None`` is no bound.
    low_included, high_included : bool
        Whether the bound itself is allowed.
    doc : str
        One line for ``docs/ranges.md``.
    """

    name: str
    default: float
    unit: str
    low: float | None = None
    high: float | None = None
    low_included: bool = True
    high_included: bool = True
    doc: str = ""

    def allowed(self) -> str:
        """The range in words, as a refusal and ``docs/ranges.md`` state it."""
        lo, hi = self.low, self.high
        if lo is None and hi is None:
            return "a finite number"
        if hi is None:
            return f"a finite number {'>=' if self.low_included else '>'} {lo:g}"
        if lo is None:
            return f"a finite number {'<=' if self.high_included else '<'} {hi:g}"
        return (f"a finite number in {'[' if self.low_included else '('}{lo:g}, {hi:g}"
                f"{']' if self.high_included else ')'}")

    def check(self, name: str, value: Any) -> float:
        """``value`` as a float if it is in range, else a ConfigError naming ``name``."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise ConfigError(name, value, self.allowed())
        v = float(value)
        lo, hi = self.low, self.high
        if lo is not None and (v < lo or (v == lo and not self.low_included)):
            raise ConfigError(name, value, self.allowed())
        if hi is not None and (v > hi or (v == hi and not self.high_included)):
            raise ConfigError(name, value, self.allowed())
        return v


class SensorTerm:
    """Base of a sensor-chain term: subclass, set the class attributes, implement build.

    Attributes
    ----------
    name : str
        The table ``[sensor.<name>]`` (a Python identifier, not a field of ``[sensor]``).
    stage : str
        One of :data:`STAGES`.
    fields : tuple of TermField
        Its configuration fields.
    """

    name: ClassVar[str] = ""
    stage: ClassVar[str] = "input"
    fields: ClassVar[tuple[TermField, ...]] = ()

    def check(self, values: Mapping[str, float], cfg) -> None:
        """Cross-field rules (the fields' ranges are checked before); raise ConfigError.

        Parameters
        ----------
        values : mapping
            The term's fields (all of them, defaults filled in).
        cfg : DriveConfig
            The rest of the drive (``cfg.servo.sample_period_s``, ...).
        """

    def build(self, values: Mapping[str, Any], period_s: float):
        """The term's filter for ONE accelerometer of the channel.

        Parameters
        ----------
        values : mapping
            Field name to a float (one drive) or an ndarray of one value per world (the
            batched engine): write the arithmetic so that it serves both.
        period_s : float
            The servo sample period T, s (the rate the term runs at).

        Returns
        -------
        object
            With ``reset(x) -> y`` (set the state at rest on the constant reading ``x``,
            m/s^2, and return the output at rest; the next call on ``x`` must return
            that ``y`` and keep the state) and ``__call__(x) -> y`` (one sample).
        """
        raise NotImplementedError(f"sensor term {self.name!r} has no build()")

    def discrete_tf(self, values: Mapping[str, float], period_s: float):
        """Optional: the term's transfer in z at the servo rate, ``(num, den)``.

        Coefficients in powers of ``z^-1``, ``num`` and ``den`` of one length
        (``den[0] = 1``); the sampled analytic model
        puts it in series with the resonance and AC coupling (``"input"`` and
        ``"filter"`` terms, which are linear and before the delay). ``None``: the
        analytic model does not see the term.
        """
        return None


def _registry() -> dict[str, SensorTerm]:
    """The registry, the shipped terms of :data:`_BUILTIN` loaded on the first call."""
    if not _LOADED[0]:
        _LOADED[0] = True
        import importlib

        for where in _BUILTIN.values():
            module, _, cls = where.partition(":")
            register_term(getattr(importlib.import_module(module), cls)())
    return _REGISTRY


def register_term(term: SensorTerm) -> SensorTerm:
    """Add ``term`` (an instance) to the chain; returns it (usable as a decorator's body).

    Raises
    ------
    ValueError
        On a name already taken (by a term or a field of ``[sensor]``), an unknown
        stage or a field whose default is out of its own range.
    """
    name = term.name
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"sensor term name {name!r}: a Python identifier")
    if name in _registry() or name in RESERVED:
        raise ValueError(f"sensor term name {name!r}: taken; allowed: a name that is not "
                         "a registered term or a field of [sensor]")
    if term.stage not in STAGES:
        raise ValueError(f"sensor term {name!r} stage {term.stage!r}: one of {list(STAGES)}")
    if not term.fields:
        raise ValueError(f"sensor term {name!r}: at least one TermField")
    for f in term.fields:
        f.check(f"sensor.{name}.{f.name}", f.default)
    _REGISTRY[name] = term
    return term


def unregister_term(name: str) -> None:
    """Remove a registered term (a test's clean-up)."""
    _REGISTRY.pop(name, None)


def registered_terms() -> tuple[SensorTerm, ...]:
    """The registered terms, in their order of registration."""
    return tuple(_registry().values())


def term_named(name: str) -> SensorTerm | None:
    """The registered term ``name``, or None."""
    return _registry().get(name)


def parse_table(name: str, table: Any, current: Mapping[str, float] | None) -> dict:
    """``[sensor.<name>]`` from TOML (over ``current``, the base's values) as a dict.

    Raises
    ------
    ConfigError
        Naming ``sensor.<name>.<field>`` (or the table) on an unknown field, a wrong
        type or a value out of range.
    """
    term = _registry()[name]
    if not isinstance(table, Mapping):
        raise ConfigError(f"sensor.{name}", table, "a table of fields")
    out = dict(current) if current else {f.name: float(f.default) for f in term.fields}
    byname = {f.name: f for f in term.fields}
    for key, value in table.items():
        if key not in byname:
            raise ConfigError(f"sensor.{name}.{key}", value,
                              f"a known field of [sensor.{name}], one of {sorted(byname)}")
        out[key] = byname[key].check(f"sensor.{name}.{key}", value)
    return out


def validate(cfg) -> None:
    """Check every term ``cfg`` sets: registered, each field in range, the term's rules."""
    for name, items in cfg.sensor_terms:
        term = _registry().get(name)
        if term is None:
            raise ConfigError(f"sensor.{name}", "<its table>",
                              f"a registered sensor term, one of {sorted(_registry())}")
        values = dict(items)
        if cfg.adcs.path == "analog":  # adcs_mj.config.checks._validate_analog's rule
            raise ConfigError(f"sensor.{name}", values,
                              "absent with adcs.path = 'analog' (it reads the accelerometers "
                              "continuously, not through the sampled channel's terms)",
                              related=("adcs.path",))
        for f in term.fields:
            f.check(f"sensor.{name}.{f.name}", values.get(f.name, f.default))
        term.check(values, cfg)


def term_values(cfg, name: str) -> dict[str, float] | None:
    """The fields of term ``name`` in ``cfg``, or None when ``cfg`` does not set it."""
    for n, items in cfg.sensor_terms:
        if n == name:
            return dict(items)
    return None


def frozen(values_by_term: Mapping[str, Mapping[str, float]]) -> tuple:
    """The hashable form :attr:`DriveConfig.sensor_terms` holds (sorted by term)."""
    return tuple((n, tuple(sorted(v.items()))) for n, v in sorted(values_by_term.items()))


def to_tables(cfg) -> dict[str, dict[str, float]]:
    """The terms ``cfg`` sets as ``{name: {field: value}}`` (records: ``config_to_dict``)."""
    return {n: dict(items) for n, items in cfg.sensor_terms}


def document_tables(cfg) -> dict[str, dict[str, float]]:
    """Every registered term's fields, ``cfg``'s values or the defaults (``config --dump``)."""
    out = {}
    for term in _registry().values():
        values = term_values(cfg, term.name) or {}
        out[term.name] = {f.name: values.get(f.name, float(f.default)) for f in term.fields}
    return out


def transfers(cfg, stage: str) -> list:
    """``(num, den)`` of each term of ``stage`` that ``cfg`` sets and that gives one."""
    out = []
    for term in _registry().values():
        values = term_values(cfg, term.name)
        if values is not None and term.stage == stage:
            tf = term.discrete_tf(values, cfg.servo.sample_period_s)
            if tf is not None:
                out.append(tf)
    return out


def range_rows() -> list[tuple[str, str]]:
    """``(field, allowed)`` of every registered term's fields (``docs/ranges.md``)."""
    return [(f"sensor.{t.name}.{f.name}",
             f"{f.allowed()} {f.unit}; default {f.default:g}"
             + (f" ({f.doc})" if f.doc else "") + f"; stage `{t.stage}`")
            for t in _registry().values() for f in t.fields]
