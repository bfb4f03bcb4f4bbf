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
(``freq_hz``); the command line shows the flag the user typed (``--freq``) through
``adcs_mj.cli._flags``, which reads each scenario option's flag here (:func:`flag_of`).
:func:`cli_error` is that renaming for a scenario's parameters alone, for callers of the
library that show flags without the command line.

The data types (:class:`~adcs_mj.simulation.scenario_data.Scenario`,
:class:`ScenarioDef`) and the schema (:class:`Option`, :class:`Metric`) sit below this
module and are re-exported here; the built-in scenarios are defined in modules that
import only those (``SCENARIOS`` of :mod:`adcs_mj.simulation.scenarios` and of
:mod:`adcs_mj.simulation.random_vibration`), and the registry registers them on first
use, so the registry and its scenarios form no import cycle.

Adding a scenario
-----------------
Touch one file, :mod:`adcs_mj.simulation.scenarios`, plus its test. Write the factory
(keyword arguments named like the parameters of the schema), then add its definition
to ``SCENARIOS`` there (a scenario of another package calls :func:`register`)::

    RAMP_RATE = Option("rate", float, 1.0, param="rate_g_per_s", unit="g/s",
                       low=0.0, allowed="a ramp rate > 0 g/s", help="ramp rate")

    def ramp(rate_g_per_s=1.0, *, duration_s=None):
        rate = RAMP_RATE.validate(rate_g_per_s)
        ...
        return Scenario("ramp", duration_s, frame="mounted", frame_motion=(...,),
                        options={"rate_g_per_s": rate})

    SCENARIOS = (
        ...,
        ScenarioDef(
            "ramp", "a frame acceleration ramp",
            options=(RAMP_RATE, DURATION),
            build=lambda o, cfg: ramp(o["rate"], duration_s=o["duration"]),
            metrics=(), sweep_metric="pes_peak_tracks"),
    )

``adcs-mj simulate ramp --rate 2`` and ``adcs-mj sweep --scenario ramp --grid
rate=1,2`` then exist; a metric only this scenario reports is a :class:`Metric` in
``metrics``. The test registers nothing new: it runs the scenario and checks its
physics, its defaults and a bad value of each option (see ``tests/test_registry.py``).
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from adcs_mj.adcs_paths import PATH_NAMES
from adcs_mj.errors import ScenarioError
from adcs_mj.filter_value import FILTER_NAMES
from adcs_mj.simulation.scenario_data import ScenarioDef
from adcs_mj.simulation.schema import Metric, Option, with_default  # noqa: F401 (re-exported)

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
    "sweep_scenarios",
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

_REGISTRY: dict[str, ScenarioDef] = {}




def register(sdef: ScenarioDef, *, replace_existing: bool = False) -> ScenarioDef:
    """Add a scenario; every command line built and sweep planned afterwards offers it
    (after the built-ins, which are registered first)."""
    _loaded()
    return _add_def(sdef, replace_existing)


def _add_def(sdef: ScenarioDef, replace_existing: bool = False) -> ScenarioDef:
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


_BUILTINS_LOADED = False


def _loaded() -> dict[str, ScenarioDef]:
    """The registry, with the built-in scenarios registered first (once, on first use).

    The registry imports the modules that define them; those modules import the data
    types below it (:mod:`~adcs_mj.simulation.scenario_data`,
    :mod:`~adcs_mj.simulation.schema`), never the registry, so there is no cycle."""
    global _BUILTINS_LOADED
    if not _BUILTINS_LOADED:
        _BUILTINS_LOADED = True
        from adcs_mj.simulation import rack_scenario, random_vibration, scenarios

        for sdef in scenarios.SCENARIOS + random_vibration.SCENARIOS + rack_scenario.SCENARIOS:
            _add_def(sdef)
    return _REGISTRY


def get(name: str, option: str = "scenario") -> ScenarioDef:
    """The scenario called ``name`` (ScenarioError naming ``option`` if there is none)."""
    reg = _loaded()
    if name not in reg:
        raise ScenarioError(option, name, f"one of {list(reg)}")
    return reg[name]


def _played(sdef: ScenarioDef) -> bool:
    # the engine plays it as one drive (a scenario on its own stepper is swept only)
    return sdef.stepper is None


def names() -> tuple[str, ...]:
    """Every registered scenario the simulator plays (``adcs-mj simulate NAME``), in
    registration order; a scenario on its own stepper (the rack) is in
    :func:`sweep_scenarios` only."""
    return tuple(n for n, d in _loaded().items() if _played(d))


def sweep_names() -> tuple[str, ...]:
    """Scenarios of :func:`names` a sweep can run too (those with a ``sweep_metric``):
    the ones ``simulate`` and ``sweep`` share."""
    return tuple(n for n, d in _loaded().items() if d.sweep_metric and _played(d))


def sweep_scenarios() -> tuple[str, ...]:
    """Every scenario a sweep can run, in registration order: :func:`sweep_names` and
    the sweepable scenarios on their own stepper (the rack, registered last)."""
    return tuple(n for n, d in _loaded().items() if d.sweep_metric)


def all_defs() -> tuple[ScenarioDef, ...]:
    """The definitions of :func:`names`, in order."""
    return tuple(d for d in _loaded().values() if _played(d))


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
        if name not in sweep_scenarios():
            raise KeyError(name)
        return sweep_options(name)

    def __iter__(self) -> Iterator[str]:
        return iter(sweep_scenarios())

    def __len__(self) -> int:
        return len(sweep_scenarios())


class SweepNamesView(Sequence):
    """:func:`sweep_scenarios`, read live."""

    def __getitem__(self, i):
        return sweep_scenarios()[i]

    def __len__(self) -> int:
        return len(sweep_scenarios())

    def __repr__(self) -> str:
        return repr(sweep_scenarios())


class SweepMetricView(Mapping):
    """``{scenario: its sweep_metric}``, read live."""

    def __getitem__(self, name):
        if name not in sweep_scenarios():
            raise KeyError(name)
        return get(name).sweep_metric

    def __iter__(self):
        return iter(sweep_scenarios())

    def __len__(self) -> int:
        return len(sweep_scenarios())


# -- the command line ------------------------------------------------------------------
#: Options of every simulation that belong to the run, not the scenario. ``servo``:
#: meaningless without the servo, so refused for open-loop scenarios.
RUN_OPTIONS = (
    (Option("gain", str, "opt", metavar="{0,opt,adaptive,FLOAT}",
            help="ADCS gain L (opt = L_opt of the configured drive; adaptive = start at "
                 "L_opt and calibrate L online, see docs/adaptive.md)"), True),
    (Option("filter", str, None, choices=FILTER_NAMES,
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
    from adcs_mj.fault_table import add_fault_arguments

    add_fault_arguments(p, default=argparse.SUPPRESS)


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
