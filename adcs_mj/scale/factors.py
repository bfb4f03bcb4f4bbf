"""A sweep's factors: their names (configuration fields, aliases, scenario options,
``gain``, ``filter``, ``fault``), how a ``--grid``, ``--set`` or ``--vary`` value is
read, and the Monte Carlo distributions (the syntax is :mod:`adcs_mj.scale.spec`'s
docstring). Every scenario's factors come from the scenario registry
(:mod:`adcs_mj.simulation.registry`): its options and its aliases, for the rack as for
the single-drive scenarios.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from adcs_mj.config import config_fields
from adcs_mj.errors import ScenarioError
from adcs_mj.simulation import registry

__all__ = [
    "ALIASES",
    "SCENARIO_OPTIONS",
    "SWEEP_SCENARIOS",
    "DEFAULT_METRIC",
    "NO_FAULT",
    "Distribution",
    "parse_assignment",
    "parse_grid",
    "parse_vary",
    "parse_set",
    "canonical_name",
    "stepper_of",
]

#: Short names accepted for frequently swept configuration fields.
ALIASES = {
    "I_act": "actuator.inertia_kg_m2",
    "K_t": "actuator.torque_constant_n_m_per_a",
    "gain_error": "sensor.gain_error",
    "sample_rate": "servo.sample_rate_hz",
    "timestep": "simulation.timestep_s",
}

#: Scenario options per sweepable scenario: name -> (type, default), generated from the
#: registry's schema (:func:`adcs_mj.simulation.registry.sweep_options`; read live, so a
#: newly registered scenario appears). ``None`` defaults mean the scenario's own choice
#: (e.g. the run length; for the rack, the base rack's value).
SCENARIO_OPTIONS: Mapping[str, dict[str, tuple[type, Any]]] = registry.SweepOptionsView()
#: Scenarios a sweep can run: those with a sweep metric (not the open-loop wind-up,
#: which has no ADCS to judge), in registration order (the rack last).
SWEEP_SCENARIOS: Sequence[str] = registry.SweepNamesView()

#: The error measure of each scenario (the numerator and denominator of the
#: improvement factor), from the registry. ``pes_rms_post_arrival_tracks`` is defined
#: in :mod:`adcs_mj.scale.sweep`.
DEFAULT_METRIC: Mapping[str, str] = registry.SweepMetricView()

_SPECIAL = ("gain", "filter", "fault")
#: The ``fault`` factor: one accelerometer fault in the ``--fault`` form (parameters
#: joined by ``+``, since commas separate a grid's values), or ``none``.
NO_FAULT = "none"
_WORD_GAINS = ("opt", "nominal", "adaptive")


def _known(scenario: str):
    """The registered sweep scenario ``scenario``, or None (a name the caller checks)."""
    return registry.get(scenario) if scenario in registry.sweep_scenarios() else None


def stepper_of(scenario: str):
    """The scenario's own stepper (:class:`~adcs_mj.simulation.scenario_data.OwnStepper`,
    the rack's), or None for one drive of the batched engine."""
    sdef = _known(scenario)
    return None if sdef is None else sdef.stepper


def canonical_name(name: str, scenario: str, option: str) -> str:
    """The factor's canonical name (aliases resolved), or ScenarioError naming ``option``."""
    name = name.strip()
    name = ALIASES.get(name, name)
    sdef = _known(scenario)
    if sdef is not None:
        name = sdef.aliases.get(name, name)
    if name in _SPECIAL or name in SCENARIO_OPTIONS[scenario] or name in config_fields():
        if config_fields().get(name) is tuple:
            raise ScenarioError(option, name, "a scalar field (list-valued fields such as "
                                "the lead coefficients cannot be swept)")
        return name
    raise ScenarioError(option, name, _allowed_names(scenario))


def _allowed_names(scenario: str) -> str:
    opts = ", ".join(SCENARIO_OPTIONS[scenario])
    aliases = ", ".join(f"{k} ({v})" for k, v in ALIASES.items())
    fields = ", ".join(k for k, t in config_fields().items() if t is not tuple)
    return (f"gain, filter, a {scenario} option ({opts}), an alias ({aliases}) or a "
            f"configuration field ({fields})")


def _kind(name: str, scenario: str) -> str:
    if name in _SPECIAL:
        return name
    if name in SCENARIO_OPTIONS[scenario]:
        return "scenario"
    return "config"


def _is_word(name: str, scenario: str) -> bool:
    """Whether a factor takes words (axis, frame, sensor.filter, ...) rather than numbers."""
    if name in SCENARIO_OPTIONS[scenario]:
        return SCENARIO_OPTIONS[scenario][name][0] is str
    return config_fields().get(name) is str


def _number(text: str, option: str, allowed: str) -> float:
    """A finite number, possibly written as a fraction ``A/B``."""
    t = text.strip()
    try:
        if "/" in t:
            a, b = t.split("/")
            value = float(a) / float(b)
        else:
            value = float(t)
    except (ValueError, ZeroDivisionError):
        raise ScenarioError(option, text, allowed) from None
    if not math.isfinite(value):
        raise ScenarioError(option, text, allowed)
    return value


def _value(name: str, text: str, scenario: str, option: str):
    """One value of factor ``name`` parsed from text: a number, a word, or a gain word."""
    t = text.strip()
    if not t:
        raise ScenarioError(option, text, f"a value for {name}")
    if name == "gain":
        if t in _WORD_GAINS:
            return t
        return _number(t, option, "a gain: 'opt', 'nominal', 'adaptive' or a number >= 0")
    if name == "filter":
        try:
            return _number(t, option, "")
        except ScenarioError:
            return t
    if name == "fault":
        if t != NO_FAULT:
            from adcs_mj.physics.faults import parse_fault

            try:
                parse_fault(t)
            except ScenarioError as exc:
                raise ScenarioError(option, f"fault={t}", f"'none' or {exc.allowed}") from None
        return t
    if _is_word(name, scenario):
        return t
    if name == "actuator.current_loop_bandwidth_hz":
        # inf (the ideal current source) is the field's default, not a sweep value
        return _number(t, option, f"a finite bandwidth in Hz for {name} (inf, the ideal "
                       "current source, is the default: leave the factor out for it)")
    return _number(t, option, f"a number for {name} (fractions such as 0.05/3 allowed)")


def parse_assignment(text: str, option: str) -> tuple[str, str]:
    """Split ``NAME=SPEC`` (ScenarioError naming ``option`` if there is no '=')."""
    name, sep, rest = text.partition("=")
    if not sep or not name.strip() or not rest.strip():
        raise ScenarioError(option, text, "NAME=VALUE..., e.g. freq=40,80 or gain=0,opt")
    return name.strip(), rest.strip()


def parse_grid(text: str, scenario: str) -> tuple[str, tuple]:
    """``NAME=V1,V2,...`` or ``NAME=START:STOP:N`` -> (canonical name, values)."""
    name, rest = parse_assignment(text, "grid")
    name = canonical_name(name, scenario, "grid")
    if ":" in rest and "," not in rest and name != "fault":  # a fault's text has colons
        parts = rest.split(":")
        allowed = "START:STOP:N with numbers START, STOP and a whole N >= 2"
        if len(parts) != 3 or _is_word(name, scenario):
            raise ScenarioError("grid", text, allowed)
        lo, hi = (_number(p, "grid", allowed) for p in parts[:2])
        count = _number(parts[2], "grid", allowed)
        if count != int(count) or count < 2:
            raise ScenarioError("grid", text, allowed)
        from adcs_mj.budget import MAX_SWEEP_ROWS

        if count > MAX_SWEEP_ROWS:  # before np.linspace materialises it
            raise ScenarioError("grid", text, f"START:STOP:N with N <= {MAX_SWEEP_ROWS} "
                                f"(the most rows a sweep plans; N = {count:.3g})")
        return name, tuple(float(v) for v in np.linspace(lo, hi, int(count)))
    try:
        values = tuple(_value(name, v, scenario, "grid") for v in rest.split(","))
    except ScenarioError as exc:
        raise ScenarioError("grid", text, f"{exc.allowed} ({exc.value!r} is not)") from None
    if len(set(map(repr, values))) != len(values):
        raise ScenarioError("grid", text, "distinct values")
    return name, values


def parse_set(text: str, scenario: str) -> tuple[str, Any]:
    """``NAME=VALUE`` -> (canonical name, value): a fixed setting, not a factor."""
    name, rest = parse_assignment(text, "set")
    name = canonical_name(name, scenario, "set")
    try:
        return name, _value(name, rest, scenario, "set")
    except ScenarioError as exc:
        raise ScenarioError("set", text, exc.allowed) from None


@dataclass(frozen=True)
class Distribution:
    """A Monte Carlo distribution of one factor (see the module docstring).

    Attributes
    ----------
    kind : str
        ``"normal"``, ``"uniform"``, ``"tol-normal"``, ``"tol-uniform"`` or ``"choice"``.
    params : tuple
        normal: (mean, sd[, lo, hi]); uniform: (lo, hi); tol-*: (T,); choice: values.
    text : str
        The specification as written.
    """

    kind: str
    params: tuple
    text: str

    def draw(self, rng: np.random.Generator, nominal):
        """One value. ``nominal`` is the factor's un-varied value (for ``tol``)."""
        k, p = self.kind, self.params
        if k == "choice":
            return p[int(rng.integers(len(p)))]
        if k == "uniform":
            return float(rng.uniform(p[0], p[1]))
        if k in ("tol-normal", "tol-uniform"):
            t = p[0]
            e = (float(rng.uniform(-t, t)) if k == "tol-uniform"
                 else _truncated_normal(rng, 0.0, t / 3.0, -t, t, self.text))
            return float(nominal) * (1.0 + e)
        lo, hi = (p[2], p[3]) if len(p) == 4 else (-math.inf, math.inf)
        return _truncated_normal(rng, p[0], p[1], lo, hi, self.text)

    def describe(self) -> str:
        """The distribution in words (for records and plots)."""
        k, p = self.kind, self.params
        if k == "normal":
            tail = f", truncated to [{p[2]:g}, {p[3]:g}]" if len(p) == 4 else ""
            return f"normal(mean {p[0]:g}, sd {p[1]:g}){tail}"
        if k == "uniform":
            return f"uniform[{p[0]:g}, {p[1]:g}]"
        if k == "tol-normal":
            return (f"nominal x (1 + e), e ~ normal(0, {p[0] / 3:g}) truncated to "
                    f"+-{p[0]:g} (3 sigma = tolerance)")
        if k == "tol-uniform":
            return f"nominal x (1 + e), e ~ uniform[-{p[0]:g}, {p[0]:g}]"
        return f"one of {list(p)}, equally likely"


def _truncated_normal(rng, mean, sd, lo, hi, text) -> float:
    for _ in range(10000):
        x = float(rng.normal(mean, sd))
        if lo <= x <= hi:
            return x
    raise ScenarioError("vary", text, "a truncation interval holding some probability")


_DIST_ALLOWED = ("normal:MEAN:SD[:LO:HI], uniform:LO:HI, tol:T[:normal|:uniform] or "
                 "choice:V1,V2,... (numbers may be fractions such as 0.05/3)")


def parse_vary(text: str, scenario: str) -> tuple[str, Distribution]:
    """``NAME=DIST`` -> (canonical name, distribution); see the module docstring."""
    name, rest = parse_assignment(text, "vary")
    name = canonical_name(name, scenario, "vary")
    kind, _, args = rest.partition(":")
    if kind == "choice":
        if not args:
            raise ScenarioError("vary", text, _DIST_ALLOWED)
        values = tuple(_value(name, v, scenario, "vary") for v in args.split(","))
        return name, Distribution("choice", values, rest)
    if _is_word(name, scenario) or name == "filter":
        raise ScenarioError("vary", text, "choice:V1,V2,... (a word-valued factor)")
    parts = args.split(":") if args else []

    def numbers(items):
        try:
            return tuple(_number(v, "vary", _DIST_ALLOWED) for v in items)
        except ScenarioError:
            raise ScenarioError("vary", text, _DIST_ALLOWED) from None

    if kind == "normal" and len(parts) in (2, 4):
        nums = numbers(parts)
        if nums[1] <= 0 or (len(nums) == 4 and not nums[2] < nums[3]):
            raise ScenarioError("vary", text, "SD > 0 and LO < HI")
        return name, Distribution("normal", nums, rest)
    if kind == "uniform" and len(parts) == 2:
        nums = numbers(parts)
        if not nums[0] < nums[1]:
            raise ScenarioError("vary", text, "LO < HI")
        return name, Distribution("uniform", nums, rest)
    if kind == "tol" and len(parts) in (1, 2):
        allowed = "tol:T or tol:T:uniform with a relative tolerance 0 < T < 1"
        shape = parts[1] if len(parts) == 2 else "normal"
        if shape not in ("normal", "uniform"):
            raise ScenarioError("vary", text, allowed)
        (t,) = numbers(parts[:1])
        if not 0 < t < 1:
            raise ScenarioError("vary", text, allowed)
        return name, Distribution(f"tol-{shape}", (t,), rest)
    raise ScenarioError("vary", text, _DIST_ALLOWED)
