"""The rows of ``[[sensor.faults]]``: what a scheduled accelerometer fault is, checked.

Every drive file may hold the table, so its rows live with the foundation (like the
modal tables of :mod:`adcs_mj.modal_tables`): :class:`SensorFault`, its TOML table
(:func:`fault_from_dict`) and its command-line form (:func:`parse_fault`,
``--fault KIND:SENSOR@START[-END][,param=value]``). What a fault does to the readings
is the sensor chain's (:mod:`adcs_mj.physics.faults`, ``docs/faults.md``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

from adcs_mj.errors import ConfigError, ScenarioError

__all__ = [
    "FAULT_KINDS",
    "FAULT_SENSORS",
    "FAULT_PARAMETERS",
    "ABRUPT_KINDS",
    "DEFAULT_RAIL_G",
    "SensorFault",
    "check_fault",
    "fault_from_dict",
    "faults_from_value",
    "parse_fault",
    "fault_text",
    "PARAMETER_BOUNDS",
    "check_faults_for_run",
    "fault_divergence_cause",
    "add_fault_arguments",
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

_KEYS = ("sensor", "kind", "start_s", "end_s")

#: Largest size of each parameter: an order of magnitude beyond any real part (as the
#: sensor's own ranges, :data:`adcs_mj.physical_ranges.SENSOR_BOUNDS`), so that only a
#: value that would mean nothing is refused.
PARAMETER_BOUNDS = {
    "factor": (100.0, "a sensitivity factor up to 100 (a part that fails: 0.5-3)"),
    "rate_per_s": (1e3, "a sensitivity drift of at most 1000 per s in size"),
    "bias_g": (1e5, "a bias of at most 1e5 g in size (the largest sensor.range_g)"),
    "rms_g": (1e5, "a noise burst of at most 1e5 g rms (the largest sensor.range_g)"),
    "level_g": (1e5, "a rail level of at most 1e5 g (the largest sensor.range_g)"),
    "length_s": (1.0, "a dropout of at most 1 s (longer: a dropout fault)"),
}


def _err(where: str, field: str, value, allowed: str, cli: bool):
    if cli:
        return ScenarioError("fault", where, f"{field} {allowed} (got {value!r})")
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
        if name in PARAMETER_BOUNDS and not abs(v) <= PARAMETER_BOUNDS[name][0]:
            raise _err(where, name, value, PARAMETER_BOUNDS[name][1], cli)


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
        raise (ScenarioError("fault", table, "KIND:SENSOR@START[-END][,param=value]")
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
    normalised = _normalised(kind, params, where, cli)  # an unknown name before its value
    for name, value in params.items():
        _number(where, name, value, cli)
    f = object.__new__(SensorFault)  # checked below with its own name for the message
    for name, value in (("sensor", sensor), ("kind", kind), ("start_s", start),
                        ("end_s", end), ("params", normalised)):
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
        raise ScenarioError("fault", text, _CLI_FORM)
    # parameters after commas, or after '+' (a sweep's grid separates values by commas)
    head, *rest = re.split(r",|(?<![eE])\+", text.strip())
    m = _CLI.match(head)
    if m is None:
        loose = re.match(r"^[a-z_]+:[a-z]+@(?P<start>[^-]*|-[^-]*)(?:-(?P<end>.*))?$", head)
        if loose is not None:  # the form is right, a time is not: say which and why
            for field, value in (("start_s", loose["start"]), ("end_s", loose["end"])):
                try:
                    number = float(value) if value is not None else 0.0
                except ValueError:
                    continue
                if not (math.isfinite(number) and number >= 0):
                    raise ScenarioError("fault", text,
                                        f"{field} a finite time >= 0 s (got {value}); "
                                        f"{_CLI_FORM}")
        raise ScenarioError("fault", text, _CLI_FORM)
    table: dict = {"kind": m["kind"], "sensor": m["sensor"], "start_s": float(m["start"])}
    if m["end"] is not None:
        table["end_s"] = float(m["end"])
    for item in rest:
        key, eq, val = item.partition("=")
        key = key.strip()
        if key in table and key not in _KEYS:
            raise ScenarioError("fault", text, f"each parameter once ({key} is given twice)")
        if not eq or not key or key in _KEYS:
            raise ScenarioError("fault", text, f"parameters as param=value after the "
                                f"times; {_CLI_FORM}")
        try:
            table[key] = float(val)
        except ValueError:
            raise ScenarioError("fault", text,
                                f"{key} a number (got {val.strip()!r})") from None
    return fault_from_dict(table, text, cli=True)


def fault_text(f: SensorFault) -> str:
    """The ``--fault`` form of a fault (:func:`parse_fault` reads it back)."""
    times = f"{f.start_s!r}" + ("" if f.end_s is None else f"-{f.end_s!r}")
    extra = "".join(f",{k}={v!r}" for k, v in f.params
                    if v != FAULT_PARAMETERS[f.kind][k])
    return f"{f.kind}:{f.sensor}@{times}{extra}"


def check_faults_for_run(faults, *, duration_s: float, period_s: float,
                         open_loop: bool = False, name: str = "sensor.faults") -> None:
    """Refuse a fault table the run cannot act on (one error naming the field).

    Parameters
    ----------
    faults : sequence of SensorFault
    duration_s : float
        The run's length, s.
    period_s : float
        The servo period, s.
    open_loop : bool
        The run drives the coil with a set current (``windup``): no ADCS feed to fault.
    name : str
        The table's name in the message.

    Raises
    ------
    ScenarioError
        ``sensor.faults`` on an open-loop run; ``sensor.faults[i].start_s`` for a fault
        starting at or after the run's last servo sample (it would never act);
        ``sensor.faults[i].rate_hz`` beyond the servo rate (``rate_hz T`` is a chance
        per sample).
    """
    if not faults:
        return
    how = " (--fault KIND:SENSOR@START)"
    if open_loop:
        raise ScenarioError(name, fault_text(faults[0]),
                            "no fault on an open-loop run (windup drives the coil with a "
                            "set current: there is no ADCS feed to fault)" + how)
    n = int(round(duration_s / period_s))
    for i, f in enumerate(faults):
        k0, _ = f.active_samples(period_s)
        if k0 >= n:
            raise ScenarioError(f"{name}[{i}].start_s", f.start_s,
                                f"a time before the end of the run ({duration_s:g} s; the "
                                f"last servo sample is at {(n - 1) * period_s:g} s), or the "
                                "fault never acts" + how)
        if f.kind == "intermittent" and not f.param("rate_hz") * period_s <= 1.0:
            raise ScenarioError(f"{name}[{i}].rate_hz", f.param("rate_hz"),
                                f"a dropout rate at most the servo rate ({1 / period_s:g} Hz: "
                                "rate_hz T is a chance per sample)")


def fault_divergence_cause(faults, gain: float, supervised: bool, t_s: float) -> str | None:
    """Why a run with a railed accelerometer diverged, if it is that: ``None`` otherwise.

    A rail fault active before the divergence, the feed on (``gain != 0``) and no
    supervisor: the railed reading went through the ADCS gain into the coil.
    """
    if supervised or gain == 0.0:
        return None
    for i, f in enumerate(faults):
        if f.kind == "rail" and f.start_s <= t_s and (f.end_s is None or f.end_s > f.start_s):
            return (f"the railed accelerometer of sensor.faults[{i}] ({fault_text(f)}) drove "
                    "the coil through the ADCS feed (adcs.supervisor = 'off'; --supervisor on "
                    "fades a failing sensor's feed out)")
    return None


def add_fault_arguments(parser, default=None) -> None:
    """``--supervisor`` and ``--fault`` (repeatable) on an :mod:`argparse` parser.

    The flags of ``simulate``, ``render`` and ``seek-stats``: configuration fields
    (``adcs.supervisor``, ``sensor.faults``) set from the command line, read by
    :func:`adcs_mj.cli.simulate.config_overrides`.
    """
    parser.add_argument("--supervisor", dest="supervisor", choices=["off", "on"],
                        default=default,
                        help="the ADCS supervisor that fades a failing sensor's feed out "
                             "(default: the configuration's adcs.supervisor)")
    # repeatable: each is one scheduled accelerometer fault
    parser.add_argument("--fault", dest="fault", action="append", default=default,
                        metavar="KIND:SENSOR@START[-END][,PARAM=VALUE]",
                        help="inject an accelerometer fault (repeatable; replaces the "
                             "configuration's [[sensor.faults]]), e.g. stuck:a@0.02-0.03")
