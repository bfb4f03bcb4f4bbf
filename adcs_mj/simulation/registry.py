"""The scenario registry: one home per scenario, from which the command line and sweeps
are generated.

Each scenario (in the manner of dm_control's suite registry) is one
:class:`ScenarioDef`: its option schema (:class:`Option`: name, type, default, unit,
allowed range, help), a ``build`` function that turns option values into a
:class:`~adcs_mj.simulation.scenarios.Scenario` (frame drive, hammer taps or open-loop
current, and its default duration), whether the servo runs (``closed_loop``), the
scenario-specific metrics it reports (:class:`Metric`) and the error measure a sweep
judges it by. From that one definition:

- ``adcs-mj simulate NAME --OPTION ...`` gets its subcommand and options
  (:func:`add_cli_options`, :func:`cli_values`), with the defaults, units and help of
  the schema; options the scenario does not take are refused (:func:`cli_values`);
- ``adcs-mj sweep --scenario NAME`` gets its factors (:func:`sweep_options`; a point
  option ``at`` becomes the factors ``at_x`` and ``at_y``);
- :func:`~adcs_mj.simulation.results.compute_metrics` adds the scenario's metrics.

Library code raises :class:`~adcs_mj.errors.ScenarioError` naming the *parameter*
(``freq_hz``); the command line shows the flag the user typed (``--freq``) through the
one mapping :func:`cli_error`.

Adding a scenario
-----------------
Touch one file, :mod:`adcs_mj.simulation.scenarios`, plus its test. Write the factory
(keyword arguments named like the parameters of the schema), then register it::

    RAMP_RATE = Option("rate", float, 1.0, param="rate_g_per_s", unit="g/s",
                       low=0.0, allowed="a ramp rate > 0 g/s", help="ramp rate")

    def ramp(rate_g_per_s=1.0, *, duration_s=None):
        rate = RAMP_RATE.validate(rate_g_per_s)
        ...
        return Scenario("ramp", duration_s, frame="mounted", frame_motion=(...,),
                        options={"rate_g_per_s": rate})

    register(ScenarioDef(
        "ramp", "a frame acceleration ramp",
        options=(RAMP_RATE, DURATION),
        build=lambda o, cfg: ramp(o["rate"], duration_s=o["duration"]),
        metrics=(), sweep_metric="pes_peak_tracks"))

``adcs-mj simulate ramp --rate 2`` and ``adcs-mj sweep --scenario ramp --grid
rate=1,2`` then exist; a metric only this scenario reports is a :class:`Metric` in
``metrics``. The test registers nothing new: it runs the scenario and checks its
physics, its defaults and a bad value of each option (see ``tests/test_registry.py``).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from adcs_mj.adcs_paths import PATH_NAMES
from adcs_mj.errors import ScenarioError

__all__ = [
    "Option",
    "Metric",
    "ScenarioDef",
    "RUN_OPTIONS",
    "register",
    "unregister",
    "get",
    "names",
    "sweep_names",
    "all_defs",
    "sweep_options",
    "metric_keys",
    "add_cli_options",
    "add_leading_cli_options",
    "cli_values",
    "cli_error",
    "flag_of",
    "COMMON_METRICS",
]

#: Metrics every run reports (:func:`adcs_mj.simulation.results.compute_metrics`).
COMMON_METRICS = ("pes_peak_tracks", "pes_rms_tracks", "hda_theta_peak_rad", "current_peak_a")


def _is_number(value) -> bool:
    return (not isinstance(value, bool) and isinstance(value, (int, float))
            and math.isfinite(value))


@dataclass(frozen=True)
class Option:
    """One option of a scenario: the same object drives the factory's check, the
    command-line option and the sweep factor.

    Attributes
    ----------
    name : str
        The option's name as a sweep factor and argparse destination (``"freq"``).
    type : type or str
        ``float``, ``int``, ``str``, ``"point"`` (an ``(x, y)`` pair, ``--at X,Y`` on
        the command line and the factors ``at_x``, ``at_y`` in sweeps) or a callable
        that parses the command-line text (command line only).
    default : object
        Default value, in ``unit``; ``None``: the factory decides (``default_text``
        says how).
    param : str
        The factory's keyword and the name library errors carry (``"freq_hz"``).
    unit : str
        Unit of the value (``"Hz"``, ``"g"``, ``"ms"``); empty for words.
    help : str
        One line for ``--help``.
    choices : tuple of str
        Allowed words of a ``str`` option.
    low, high : float or None
        Allowed range of a number; ``low_open``/``high_open`` exclude the end.
    nonzero : bool
        Zero is not allowed.
    allowed : str
        The allowed range in words, for the error message (default generated).
    default_text : str
        What ``None`` means as a default (``"the seek plus 30 ms"``).
    flag : str
        Command-line flag; default ``--`` plus ``name`` with dashes.
    metavar : str or None
        Placeholder in ``--help``.
    cli, sweep : bool
        Whether the command line / sweeps offer the option.
    leading : bool
        Also accepted before the scenario name (``simulate --duration 0.1 seek``), as
        the command line always allowed for ``--duration`` and ``--settle-tracks``.
    """

    name: str
    type: Any
    default: Any
    param: str = ""
    unit: str = ""
    help: str = ""
    choices: tuple = ()
    low: float | None = None
    high: float | None = None
    low_open: bool = True
    high_open: bool = False
    nonzero: bool = False
    allowed: str = ""
    default_text: str = ""
    flag: str = ""
    metavar: str | None = None
    cli: bool = True
    sweep: bool = True
    leading: bool = False

    def __post_init__(self):
        if not self.param:
            object.__setattr__(self, "param", self.name)
        if not self.flag:
            object.__setattr__(self, "flag", "--" + self.name.replace("_", "-"))

    # -- checking ------------------------------------------------------------------
    def allowed_text(self) -> str:
        """What the option allows, in words."""
        if self.allowed:
            return self.allowed
        if self.choices:
            return f"one of {list(self.choices)}"
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        unit = f" {self.unit}" if self.unit else ""
        what = "a finite number" + (" " + " and ".join(parts) if parts else "")
        return what + (unit if parts else "") + (", not 0" if self.nonzero else "")

    def validate(self, value):
        """The value, checked against type and range and normalised (``float``, tuple).

        Raises
        ------
        ScenarioError
            Naming :attr:`param`, the value and :meth:`allowed_text`.
        """
        if self.type == "point":
            try:
                x, y = value
            except (TypeError, ValueError):
                raise ScenarioError(self.param, value, "a point (x, y) in metres") from None
            if not (_is_number(x) and _is_number(y)):
                raise ScenarioError(self.param, value, "a finite point (x, y) in metres")
            if self.high is not None and math.hypot(x, y) > self.high:  # a radius
                raise ScenarioError(self.param, value, self.allowed_text())
            return (float(x), float(y))
        if self.type is str:
            if self.choices and value not in self.choices:
                raise ScenarioError(self.param, value, self.allowed_text())
            return value
        if self.type not in (float, int):  # a command-line-only composite: its factory checks
            return value
        if not _is_number(value):
            raise ScenarioError(self.param, value, self.allowed_text() if self.allowed
                                and "finite" in self.allowed else "a finite number")
        v = float(value)
        if (self.low is not None and (v < self.low or (self.low_open and v == self.low))) \
                or (self.high is not None
                    and (v > self.high or (self.high_open and v == self.high))) \
                or (self.nonzero and v == 0):
            raise ScenarioError(self.param, value, self.allowed_text())
        return int(v) if self.type is int else v

    def described(self) -> str:
        """Help text with unit and default."""
        if self.default is None:
            dflt = self.default_text or "chosen by the scenario"
        elif self.type == "point":
            dflt = ",".join(f"{v:g}" for v in self.default)
        else:
            dflt = f"{self.default:g}" if isinstance(self.default, float) else str(self.default)
        unit = f", {self.unit}" if self.unit and self.unit not in self.help else ""
        return f"{self.help}{unit} (default {dflt})"


@dataclass(frozen=True)
class Metric:
    """Metrics one scenario adds to the common ones.

    Attributes
    ----------
    keys : tuple of str
        The keys ``fn`` may return (``fn`` returns ``{}`` when the run's data do not
        call for them, e.g. a steady amplitude during a seek).
    fn : callable
        ``fn(signals, scenario, window) -> dict``; ``window`` is the boolean mask of
        the samples the common metrics use (the steady part of periodic scenarios).
    """

    keys: tuple
    fn: Callable


@dataclass(frozen=True)
class ScenarioDef:
    """Everything about one scenario.

    Attributes
    ----------
    name : str
        ``adcs-mj simulate NAME``, ``sweep --scenario NAME``, ``Scenario.name``.
    help : str
        One line for ``--help``.
    options : tuple of Option
        The schema, in the order ``--help`` and sweep option lists show it.
    build : callable
        ``build(values, cfg) -> Scenario`` with ``values`` the option values by
        :attr:`Option.name` (defaults filled in, not yet checked: the factory checks).
    closed_loop : bool
        Whether the servo (and so ``gain``, ``filter``, ``seed``) runs at all.
    metrics : tuple of Metric
        Scenario-specific metrics, beyond :data:`COMMON_METRICS`.
    sweep_metric : str or None
        The error measure of a sweep's improvement factor; ``None``: not sweepable.
    """

    name: str
    help: str
    options: tuple
    build: Callable
    closed_loop: bool = True
    metrics: tuple = ()
    sweep_metric: str | None = None

    def option(self, name: str) -> Option:
        for o in self.options:
            if o.name == name:
                return o
        raise KeyError(name)

    def defaults(self) -> dict:
        """Default value of every option, by name."""
        return {o.name: o.default for o in self.options}

    def make(self, values: Mapping | None = None, cfg=None):
        """The scenario for these option values (defaults for the rest), checked
        against the drive ``cfg`` if given (:func:`~adcs_mj.simulation.scenarios.check_for_drive`).

        Raises
        ------
        ScenarioError
            Naming the parameter; also for a name that is no option of this scenario.
        """
        from adcs_mj.simulation.scenarios import check_for_drive

        o = self.defaults()
        for k, v in (values or {}).items():
            if k not in o:
                raise ScenarioError(k, v, f"an option of {self.name}: {list(o)}")
            o[k] = v
        scn = self.build(o, cfg)
        if cfg is not None:
            check_for_drive(scn, cfg)
        return scn


_REGISTRY: dict[str, ScenarioDef] = {}


def register(sdef: ScenarioDef, *, replace_existing: bool = False) -> ScenarioDef:
    """Add a scenario; every command line built and sweep planned afterwards offers it."""
    if sdef.name in _REGISTRY and not replace_existing:
        raise ValueError(f"scenario {sdef.name!r} is already registered")
    seen = [o.name for o in sdef.options]
    if len(set(seen)) != len(seen):
        raise ValueError(f"scenario {sdef.name!r}: duplicate option names {seen}")
    _REGISTRY[sdef.name] = sdef
    return sdef


def unregister(name: str) -> None:
    """Remove a scenario (for tests that register a toy one)."""
    _REGISTRY.pop(name, None)


def _loaded() -> dict[str, ScenarioDef]:
    # the built-ins register themselves when their module is imported
    import adcs_mj.simulation.scenarios  # noqa: F401

    return _REGISTRY


def get(name: str, option: str = "scenario") -> ScenarioDef:
    """The scenario called ``name`` (ScenarioError naming ``option`` if there is none)."""
    reg = _loaded()
    if name not in reg:
        raise ScenarioError(option, name, f"one of {list(reg)}")
    return reg[name]


def names() -> tuple[str, ...]:
    """Every registered scenario, in registration order."""
    return tuple(_loaded())


def sweep_names() -> tuple[str, ...]:
    """Scenarios a sweep can run (those with a ``sweep_metric``)."""
    return tuple(n for n, d in _loaded().items() if d.sweep_metric)


def all_defs() -> tuple[ScenarioDef, ...]:
    return tuple(_loaded().values())


# -- sweeps ----------------------------------------------------------------------------
def sweep_options(name: str) -> dict[str, tuple[type, Any]]:
    """A scenario's sweep factors: name -> (type, default); a point ``at`` gives ``at_x``
    and ``at_y``."""
    out: dict[str, tuple[type, Any]] = {}
    for o in get(name).options:
        if not o.sweep:
            continue
        if o.type == "point":
            out[f"{o.name}_x"] = (float, o.default[0])
            out[f"{o.name}_y"] = (float, o.default[1])
        else:
            out[o.name] = (o.type, o.default)
    return out


def sweep_values(name: str, opts: Mapping) -> dict:
    """Sweep factor values (``at_x``, ``at_y``, ...) -> option values (``at``)."""
    sdef = get(name)
    values = dict(opts)
    for o in sdef.options:
        if o.type == "point" and o.sweep:
            x = values.pop(f"{o.name}_x", o.default[0])
            y = values.pop(f"{o.name}_y", o.default[1])
            values[o.name] = (x, y)
    return values


def metric_keys(name: str) -> tuple[str, ...]:
    """Every metric key a run of scenario ``name`` may report."""
    keys = list(COMMON_METRICS)
    for part in name.split("+"):
        for m in get(part).metrics:
            keys += [k for k in m.keys if k not in keys]
    return tuple(keys)


class SweepOptionsView(Mapping):
    """``{scenario: sweep_options(scenario)}`` for the sweepable scenarios, read live
    from the registry (so a scenario registered later appears too)."""

    def __getitem__(self, name):
        if name not in sweep_names():
            raise KeyError(name)
        return sweep_options(name)

    def __iter__(self) -> Iterator[str]:
        return iter(sweep_names())

    def __len__(self) -> int:
        return len(sweep_names())


class SweepNamesView(Sequence):
    """:func:`sweep_names`, read live."""

    def __getitem__(self, i):
        return sweep_names()[i]

    def __len__(self) -> int:
        return len(sweep_names())

    def __repr__(self) -> str:
        return repr(sweep_names())


class SweepMetricView(Mapping):
    """``{scenario: its sweep_metric}``, read live."""

    def __getitem__(self, name):
        if name not in sweep_names():
            raise KeyError(name)
        return get(name).sweep_metric

    def __iter__(self):
        return iter(sweep_names())

    def __len__(self) -> int:
        return len(sweep_names())


# -- the command line ------------------------------------------------------------------
#: Options of every simulation that belong to the run, not the scenario. ``servo``:
#: meaningless without the servo, so refused for open-loop scenarios.
RUN_OPTIONS = (
    (Option("gain", str, "opt", metavar="{0,opt,adaptive,FLOAT}",
            help="ADCS gain L (opt = L_opt of the configured drive; adaptive = start at "
                 "L_opt and calibrate L online, see docs/adaptive.md)"), True),
    (Option("filter", str, None, choices=("none", "lp200", "lp400"),
            help="ADCS sensor filter (default: the configuration's sensor.filter)"), True),
    (Option("sample_rate", float, None, metavar="HZ",
            help="servo sample rate, Hz (default 20000)"), False),
    (Option("timestep", float, None, metavar="S",
            help="physics timestep, s (default 1e-5)"), False),
    (Option("seed", int, 0, metavar="N", help="random seed (of the sensor noise)"), True),
    (Option("adcs_path", str, None, choices=PATH_NAMES,
            help="how the ADCS signal reaches the coil (default: the configuration's "
                 "adcs.path; see docs/compensators.md)"), True),
)


def _add(p: argparse.ArgumentParser, o: Option, help_: str) -> None:
    kw: dict[str, Any] = {"dest": o.name, "default": argparse.SUPPRESS, "help": help_}
    if o.choices:
        kw["choices"] = list(o.choices)
    elif o.type == "point":
        kw["type"] = _parse_point
        kw["metavar"] = o.metavar or "X,Y"
    elif o.type is str:
        kw["metavar"] = o.metavar
    else:
        kw["type"] = o.type
        kw["metavar"] = o.metavar or (o.unit.upper() if o.unit and o.unit.isalpha() else "V")
    p.add_argument(o.flag, **kw)


def _parse_point(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--at = {text!r} is not allowed: expected X,Y in metres, e.g. 0.05,0") from None
    return x, y


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The run options (:data:`RUN_OPTIONS`), all defaulting to 'not given'."""
    for o, _ in RUN_OPTIONS:
        _add(p, o, o.help)
    # the sensor faults and the supervisor (docs/faults.md): configuration fields, set
    # from the command line like --adcs-path (adcs_mj.cli.simulate.config_overrides)
    p.add_argument("--supervisor", dest="supervisor", choices=["off", "on"],
                   default=argparse.SUPPRESS,
                   help="the ADCS supervisor that fades a failing sensor's feed out "
                        "(default: the configuration's adcs.supervisor)")
    # repeatable: each is one scheduled accelerometer fault
    p.add_argument("--fault", dest="fault", action="append", default=argparse.SUPPRESS,
                   metavar="KIND:SENSOR@START[-END][,PARAM=VALUE]",
                   help="inject an accelerometer fault (repeatable; replaces the "
                        "configuration's [[sensor.faults]]), e.g. stuck:a@0.02-0.03")


def add_leading_cli_options(p: argparse.ArgumentParser) -> None:
    """Scenario options also accepted before the scenario name (``leading``)."""
    seen: dict[str, tuple[Option, list]] = {}
    for sdef in all_defs():
        for o in sdef.options:
            if o.leading and o.cli:
                seen.setdefault(o.name, (o, []))[1].append(sdef.name)
    for o, owners in seen.values():
        where = ("default: chosen per scenario" if len(owners) == len(all_defs())
                 else f"{', '.join(owners)} only; default {o.default:g}"
                 if len(owners) == 1 and isinstance(o.default, float)
                 else f"{', '.join(owners)} only")
        _add(p, o, f"{o.help} ({where})")


def add_cli_options(p: argparse.ArgumentParser, sdef: ScenarioDef) -> None:
    """The scenario's options on its subcommand, with help from the schema."""
    for o in sdef.options:
        if o.cli:
            _add(p, o, o.described())


def cli_values(args: argparse.Namespace, sdef: ScenarioDef) -> tuple[dict, dict]:
    """The scenario option values and the run option values of a parsed command line.

    Options the user did not give take the schema's defaults.

    Raises
    ------
    ScenarioError
        Naming the flag, if the user gave an option this scenario does not take (it
        would be ignored, and recorded as if it mattered).
    """
    given = vars(args)
    own = {o.name for o in sdef.options if o.cli}
    everything = {o.name: o for d in all_defs() for o in d.options}
    for name, value in given.items():
        if name in everything and name not in own:
            raise ScenarioError(everything[name].flag, value,
                                f"no {everything[name].flag} with {sdef.name}: "
                                + _takes(sdef))
    for o, servo in RUN_OPTIONS:
        if servo and not sdef.closed_loop and o.name in given:
            raise ScenarioError(o.flag, given[o.name],
                                f"no {o.flag} with {sdef.name} (an open-loop current: no "
                                "servo, no ADCS, no sensor noise); " + _takes(sdef))
    values = {o.name: given.get(o.name, o.default) for o in sdef.options if o.cli}
    values.update({o.name: o.default for o in sdef.options if not o.cli})
    run = {o.name: given.get(o.name, o.default) for o, _ in RUN_OPTIONS}
    return values, run


def _takes(sdef: ScenarioDef) -> str:
    flags = [o.flag for o in sdef.options if o.cli]
    flags += [o.flag for o, servo in RUN_OPTIONS if sdef.closed_loop or not servo]
    return f"{sdef.name} takes {', '.join(flags)}"


def flag_of(param: str) -> str | None:
    """The command-line flag of a scenario parameter (``freq_hz`` -> ``--freq``)."""
    for sdef in all_defs():
        for o in sdef.options:
            if param in (o.param, o.name):
                return o.flag
    return None


def cli_error(exc: ScenarioError) -> ScenarioError:
    """The same error naming the flag the user typed instead of the library parameter
    (the one place that maps them); other errors unchanged."""
    flag = flag_of(exc.option)
    if flag is None:
        return exc
    return ScenarioError(flag, exc.value, exc.allowed)


def with_default(option: Option, default, **kw) -> Option:
    """A copy of ``option`` with another default (e.g. the impulse's 0.1 s run)."""
    return replace(option, default=default, **kw)

