"""Accelerometer faults: scheduled events of the sensor chain (``[[sensor.faults]]``).

A fault names the sensor it hits (``"a"``, ``"b"`` or ``"both"``), its ``kind``, the
time it starts (``start_s``), optionally the time it ends (``end_s``; none: to the end
of the run) and the parameters of its kind (``docs/faults.md``). A fault is active at
the servo samples ``k`` with ``k0 <= k < k1``, ``k0 = ceil(start_s / T)`` and
``k1 = ceil(end_s / T)`` (``T`` the servo period).

Faults act at the output of the charge amplifier, on what the servo would otherwise
see at sample ``k`` (after the delay line of :class:`~adcs_mj.physics.sensors.
AccelerometerChannel`), in two stages around the channel's noise, range and converter:

============== ======================= ================================================
kind           parameters (default)    reading while active
============== ======================= ================================================
gain_step      factor (2.0)            ``factor * x``
drift          rate_per_s (10.0)       ``(1 + rate_per_s (t_k - start_s)) x``
bias_step      bias_g (1.0)            ``x + bias_g g``
noise_burst    rms_g (1.0)             ``x + rms_g g z_k`` (a seeded stream of its own)
-------------- ----------------------- ------------------------------------------------
stuck          --                      the output of sample ``k0 - 1``, held
dropout        --                      ``0``
rail           level_g (0: the range), ``sign * level``; level 0 takes
               sign (1.0)              ``sensor.range_g``, else ``adc_range_g``, else
                                       :data:`DEFAULT_RAIL_G`
intermittent   length_s (1e-3),        ``0`` during dropouts of ``length_s`` that start
               rate_hz (50.0)          with probability ``rate_hz T`` at each sample
                                       outside one (seeded)
============== ======================= ================================================

The first four are transducer faults (before noise, range and converter); the last four
replace the channel's output. Several faults apply in table order. A seeded kind of
fault ``j`` of world ``i`` draws from ``numpy.random.default_rng([seed_i, 20, j])``,
independent of the channel's noise stream, so a fault never changes the noise of the
other sensor or of the healthy samples. The same per-world float operations run in the
single-world and batched engines: world ``i`` of a batch equals its single run bit for
bit.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from adcs_mj.constants import STANDARD_GRAVITY_M_S2
from adcs_mj.errors import ConfigError, ScenarioError

__all__ = [
    "FAULT_KINDS",
    "FAULT_SENSORS",
    "FAULT_PARAMETERS",
    "ABRUPT_KINDS",
    "DEFAULT_RAIL_G",
    "SensorFault",
    "fault_from_dict",
    "faults_from_value",
    "parse_fault",
    "fault_text",
    "FaultInjector",
]

#: The kinds of fault, in the order of the issue and the report.
FAULT_KINDS = ("stuck", "dropout", "rail", "gain_step", "drift", "bias_step",
               "noise_burst", "intermittent")
#: Which sensor a fault hits.
FAULT_SENSORS = ("a", "b", "both")
#: Each kind's parameters and their defaults.
FAULT_PARAMETERS: dict[str, dict[str, float]] = {
    "stuck": {},
    "dropout": {},
    "rail": {"level_g": 0.0, "sign": 1.0},
    "gain_step": {"factor": 2.0},
    "drift": {"rate_per_s": 10.0},
    "bias_step": {"bias_g": 1.0},
    "noise_burst": {"rms_g": 1.0},
    "intermittent": {"length_s": 1e-3, "rate_hz": 50.0},
}
#: The kinds a supervisor must detect within 2 ms (a gain step of 2x or more).
ABRUPT_KINDS = ("stuck", "dropout", "rail", "gain_step", "bias_step")
#: The rail of a sensor without a configured range, g (the source's sheet: +-1000 g).
DEFAULT_RAIL_G = 1000.0
#: Kinds applied before the channel's noise, range and converter (the transducer's).
_PRE = ("gain_step", "drift", "bias_step", "noise_burst")

_KEYS = ("sensor", "kind", "start_s", "end_s")


def _err(where: str, field: str, value, allowed: str, cli: bool):
    if cli:
        return ScenarioError("--fault", where, f"{field} {allowed} (got {value!r})")
    return ConfigError(f"{where}.{field}", value, allowed)


def _number(where, field, value, cli) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise _err(where, field, value, "a finite number", cli)
    return float(value)


@dataclass(frozen=True)
class SensorFault:
    """One scheduled accelerometer fault (a row of ``[[sensor.faults]]``).

    Attributes
    ----------
    sensor : {"a", "b", "both"}
        The accelerometer(s) it hits.
    kind : str
        One of :data:`FAULT_KINDS`.
    start_s : float
        When it starts, s (>= 0).
    end_s : float or None
        When the sensor is healthy again, s (> ``start_s``); ``None``: never.
    params : tuple of (str, float)
        The kind's parameters (:data:`FAULT_PARAMETERS`), defaults filled in, sorted.
    """

    sensor: str
    kind: str
    start_s: float
    end_s: float | None = None
    params: tuple = ()

    def __post_init__(self):
        check_fault(self, "sensor.faults[?]")

    def param(self, name: str) -> float:
        """A parameter's value (the default if it was not given)."""
        return dict(self.params).get(name, FAULT_PARAMETERS[self.kind][name])

    def to_dict(self) -> dict:
        """The TOML/JSON table of this fault (``end_s`` left out when it never ends)."""
        out = {"sensor": self.sensor, "kind": self.kind, "start_s": self.start_s}
        if self.end_s is not None:
            out["end_s"] = self.end_s
        out.update(dict(self.params))
        return out

    def active_samples(self, period_s: float) -> tuple[int, float]:
        """``(k0, k1)``: the fault is active at servo samples ``k0 <= k < k1``."""
        k0 = int(math.ceil(self.start_s / period_s - 1e-9))
        k1 = math.inf if self.end_s is None else int(math.ceil(self.end_s / period_s - 1e-9))
        return k0, k1


def check_fault(f: SensorFault, where: str, cli: bool = False) -> None:
    """Every field of one fault, one error naming the first that is wrong."""
    if f.sensor not in FAULT_SENSORS:
        raise _err(where, "sensor", f.sensor, f"one of {list(FAULT_SENSORS)}", cli)
    if f.kind not in FAULT_KINDS:
        raise _err(where, "kind", f.kind, f"one of {list(FAULT_KINDS)}", cli)
    start = _number(where, "start_s", f.start_s, cli)
    if start < 0:
        raise _err(where, "start_s", f.start_s, "a time >= 0 s", cli)
    if f.end_s is not None:
        end = _number(where, "end_s", f.end_s, cli)
        if not end > start:
            raise _err(where, "end_s", f.end_s, f"a time > start_s = {start:g} s", cli)
    known = FAULT_PARAMETERS[f.kind]
    for name, value in f.params:
        if name not in known:
            allowed = (f"a parameter of {f.kind}, one of {sorted(known)}" if known
                       else f"no parameter ({f.kind} takes none)")
            raise _err(where, name, value, allowed, cli)
        v = _number(where, name, value, cli)
        if name in ("factor", "rms_g", "length_s", "rate_hz") and not v > 0:
            raise _err(where, name, value, "a number > 0", cli)
        if name == "level_g" and v < 0:
            raise _err(where, name, value, "a level >= 0 g (0: the sensor's range)", cli)
        if name == "sign" and v not in (1.0, -1.0):
            raise _err(where, name, value, "1 or -1", cli)
        if name == "factor" and v == 1.0:
            raise _err(where, name, value, "a factor other than 1 (1 is no fault)", cli)


def _normalised(kind: str, params: Mapping, where: str, cli: bool) -> tuple:
    known = FAULT_PARAMETERS.get(kind, {})
    full = dict(known)
    for name, value in params.items():
        if name not in known:
            allowed = (f"a parameter of {kind}, one of {sorted(known)}" if known
                       else f"no parameter ({kind} takes none)")
            raise _err(where, name, value, allowed, cli)
        full[name] = value
    return tuple(sorted(full.items()))


def fault_from_dict(table, where: str = "sensor.faults[0]", cli: bool = False) -> SensorFault:
    """A fault from its TOML table (``sensor``, ``kind``, ``start_s``, ``end_s``, params).

    Raises
    ------
    ConfigError
        Naming ``where.field`` (``sensor.faults[2].kind``), the value and what is allowed.
    """
    if isinstance(table, SensorFault):
        check_fault(table, where, cli)
        return table
    if not isinstance(table, Mapping):
        raise (ScenarioError("--fault", table, "KIND:SENSOR@START[-END][,param=value]")
               if cli else ConfigError(where, table, "a table with sensor, kind and start_s"))
    for key in ("sensor", "kind", "start_s"):
        if key not in table:
            raise _err(where, key, None, "a value (every fault has sensor, kind and start_s)",
                       cli)
    kind = table["kind"]
    if not isinstance(kind, str) or kind not in FAULT_KINDS:
        raise _err(where, "kind", kind, f"one of {list(FAULT_KINDS)}", cli)
    sensor = table["sensor"]
    if not isinstance(sensor, str) or sensor not in FAULT_SENSORS:
        raise _err(where, "sensor", sensor, f"one of {list(FAULT_SENSORS)}", cli)
    start = _number(where, "start_s", table["start_s"], cli)
    end = table.get("end_s")
    end = None if end is None else _number(where, "end_s", end, cli)
    params = {k: v for k, v in table.items() if k not in _KEYS}
    for name, value in params.items():
        _number(where, name, value, cli)
    f = object.__new__(SensorFault)  # checked below with its own name for the message
    for name, value in (("sensor", sensor), ("kind", kind), ("start_s", start),
                        ("end_s", end), ("params", _normalised(kind, params, where, cli))):
        object.__setattr__(f, name, value)
    check_fault(f, where, cli)
    return f


def faults_from_value(value, name: str = "sensor.faults") -> tuple[SensorFault, ...]:
    """``[[sensor.faults]]`` (a list of tables, or of faults) as a tuple of faults."""
    if isinstance(value, (Mapping, str)) or not isinstance(value, (list, tuple)):
        raise ConfigError(name, value, "a list of fault tables ([[sensor.faults]])")
    return tuple(fault_from_dict(t, f"{name}[{i}]") for i, t in enumerate(value))


_NUM = r"[0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?"
_CLI = re.compile(rf"^(?P<kind>[a-z_]+):(?P<sensor>[a-z]+)@(?P<start>{_NUM})"
                  rf"(?:-(?P<end>{_NUM}))?$")
_CLI_FORM = "KIND:SENSOR@START[-END][,param=value...] (e.g. stuck:a@0.02-0.03)"


def parse_fault(text: str) -> SensorFault:
    """``--fault KIND:SENSOR@START[-END][,param=value]`` as a fault.

    Examples
    --------
    >>> parse_fault("gain_step:b@0.01-0.02,factor=3").to_dict()
    {'sensor': 'b', 'kind': 'gain_step', 'start_s': 0.01, 'end_s': 0.02, 'factor': 3.0}

    Raises
    ------
    ScenarioError
        Naming ``--fault``, the text and what is allowed.
    """
    if not isinstance(text, str):
        raise ScenarioError("--fault", text, _CLI_FORM)
    # parameters after commas, or after '+' (a sweep's grid separates values by commas)
    head, *rest = re.split(r",|(?<![eE])\+", text.strip())
    m = _CLI.match(head)
    if m is None:
        raise ScenarioError("--fault", text, _CLI_FORM)
    table: dict = {"kind": m["kind"], "sensor": m["sensor"], "start_s": float(m["start"])}
    if m["end"] is not None:
        table["end_s"] = float(m["end"])
    for item in rest:
        key, eq, val = item.partition("=")
        key = key.strip()
        if not eq or not key or key in _KEYS:
            raise ScenarioError("--fault", text, f"parameters as param=value after the "
                                f"times; {_CLI_FORM}")
        try:
            table[key] = float(val)
        except ValueError:
            raise ScenarioError("--fault", text,
                                f"{key} a number (got {val.strip()!r})") from None
    return fault_from_dict(table, text, cli=True)


def fault_text(f: SensorFault) -> str:
    """The ``--fault`` form of a fault (:func:`parse_fault` reads it back)."""
    times = f"{f.start_s!r}" + ("" if f.end_s is None else f"-{f.end_s!r}")
    extra = "".join(f",{k}={v!r}" for k, v in f.params
                    if v != FAULT_PARAMETERS[f.kind][k])
    return f"{f.kind}:{f.sensor}@{times}{extra}"


def rail_level_m_s2(f: SensorFault, sensor_cfg) -> float:
    """The signed rail of a ``rail`` fault, m/s^2 (level 0: the sensor's own range)."""
    level = f.param("level_g")
    if level == 0.0:
        level = (sensor_cfg.range_g if sensor_cfg.range_g > 0 else
                 sensor_cfg.adc_range_g if sensor_cfg.adc_range_g > 0 else DEFAULT_RAIL_G)
    return f.param("sign") * level * STANDARD_GRAVITY_M_S2


class _Active:
    """One fault of one world, resolved to samples and numbers."""

    __slots__ = ("kind", "hits", "k0", "k1", "pre", "value", "rng", "held", "left",
                 "p", "length", "_t0", "_z")

    def __init__(self, f: SensorFault, cfg, seed: int, index: int):
        period = cfg.servo.sample_period_s
        self.kind = f.kind
        self.hits = (f.sensor in ("a", "both"), f.sensor in ("b", "both"))
        self.k0, self.k1 = f.active_samples(period)
        self.pre = f.kind in _PRE
        g = STANDARD_GRAVITY_M_S2
        self.value = {"gain_step": lambda: f.param("factor"),
                      "drift": lambda: f.param("rate_per_s"),
                      "bias_step": lambda: f.param("bias_g") * g,
                      "noise_burst": lambda: f.param("rms_g") * g,
                      "rail": lambda: rail_level_m_s2(f, cfg.sensor)}.get(
            f.kind, lambda: 0.0)()
        self.rng = (np.random.default_rng([int(seed), 20, index])
                    if f.kind in ("noise_burst", "intermittent") else None)
        self.p = f.param("rate_hz") * period if f.kind == "intermittent" else 0.0
        self.length = (max(1, int(round(f.param("length_s") / period)))
                       if f.kind == "intermittent" else 0)
        self.held = [0.0, 0.0]  # the stuck fault's frozen outputs (the sample before k0)
        self.left = 0           # samples of the intermittent dropout still to come
        self._t0 = (self.k0, period, f.start_s)
        self._z = (0.0, 0.0)

    def reading(self, k: int, x: float, which: int) -> float:
        """Sensor ``which`` (0: A, 1: B) at active sample ``k``, reading ``x``."""
        kind = self.kind
        if kind == "gain_step":
            return self.value * x
        if kind == "drift":
            _, period, start = self._t0
            return (1.0 + self.value * (k * period - start)) * x
        if kind == "bias_step":
            return x + self.value
        if kind == "noise_burst":
            return x + self.value * self._z[which]
        if kind == "stuck":
            if k == 0:  # a fault from the first sample freezes that sample's reading
                self.held[which] = x
            return self.held[which]
        if kind == "rail":
            return self.value
        if kind == "dropout":
            return 0.0
        return 0.0 if self.left > 0 else x  # intermittent

    def advance(self, k: int) -> None:
        """Draw what a seeded fault needs at active sample ``k`` (before its readings)."""
        if self.kind == "noise_burst":
            z = self.rng.standard_normal(2)
            self._z = (float(z[0]), float(z[1]))
        elif self.kind == "intermittent":
            if self.left > 0:
                self.left -= 1
            if self.left == 0 and self.rng.random() < self.p:
                self.left = self.length


class FaultInjector:
    """The faults of one world (floats) or N worlds (``(N,)`` arrays) of a channel.

    Parameters
    ----------
    cfgs : list of DriveConfig
        One per world (``sensor.faults`` of each).
    seeds : list of int
        Each world's seed (the seeded kinds' streams).
    batched : bool
        Readings are ``(N,)`` arrays (else floats, one world).
    """

    def __init__(self, cfgs, seeds, batched: bool):
        self.batched = batched
        self._cfgs, self._seeds = list(cfgs), [int(s) for s in seeds]
        self.reset()

    @property
    def any(self) -> bool:
        """Whether any world has a fault."""
        return any(c.sensor.faults for c in self._cfgs)

    def reset(self) -> None:
        """Start a run: sample 0, no fault active yet."""
        self._k = 0
        self._worlds = [[_Active(f, c, s, j) for j, f in enumerate(c.sensor.faults)]
                        for c, s in zip(self._cfgs, self._seeds, strict=True)]

    def _world(self, faults, k, a, b, pre):
        for f in faults:
            if f.pre != pre:
                continue
            if not f.k0 <= k < f.k1:
                continue
            if pre:
                f.advance(k)
            elif f.kind == "intermittent":
                f.advance(k)
            ha, hb = f.hits
            if ha:
                a = f.reading(k, a, 0)
            if hb:
                b = f.reading(k, b, 1)
        return a, b

    def _each(self, a, b, pre: bool):
        k = self._k
        if not self.batched:
            return self._world(self._worlds[0], k, a, b, pre)
        a, b = np.array(a, dtype=float), np.array(b, dtype=float)
        for j, faults in enumerate(self._worlds):
            if faults:
                a[j], b[j] = self._world(faults, k, float(a[j]), float(b[j]), pre)
        return a, b

    def before(self, a, b):
        """The transducer faults at this sample (before noise, range and converter)."""
        return self._each(a, b, True)

    def after(self, a, b):
        """The output faults at this sample; records the output a stuck fault freezes,
        then moves on to the next sample."""
        a, b = self._each(a, b, False)
        k = self._k
        for j, faults in enumerate(self._worlds):
            for f in faults:
                if f.kind == "stuck" and k < f.k0:  # the last healthy output, held
                    f.held = ([a, b] if not self.batched else [float(a[j]), float(b[j])])
        self._k = k + 1
        return a, b
