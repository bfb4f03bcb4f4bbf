"""What a sweep varies: the factors, their grid values or Monte Carlo distributions, and
the plan of rows (one simulated drive each) they expand to.

Factors
-------
A factor is named like an option of ``adcs-mj simulate``:

- any configuration field by its dotted TOML name (``hda.mass_kg``,
  ``sensor.gain_error``; see :func:`adcs_mj.config.config_fields`), or one of the
  short aliases of :data:`ALIASES` (``I_act``, ``K_t``, ``gain_error``,
  ``sample_rate``, ``timestep``);
- a scenario option (:data:`SCENARIO_OPTIONS`: ``freq``, ``amp``, ``axis``,
  ``duration`` for vibration; ``tracks``, ``frame`` for seeks; ...);
- ``gain`` -- the ADCS gain L: a number, ``opt`` (this drive's own ``L_opt``, i.e. a
  perfectly calibrated drive), ``nominal`` (``L_opt`` of the un-varied drive, what a
  production line programs into every unit) or ``adaptive`` (starts at the nominal
  ``L_opt`` and calibrates L online, ``docs/adaptive.md``; not for the rack);
- ``filter`` -- the sensor filter: ``none``, ``lp200``, ``lp400`` or a corner in Hz.

The ``rack`` scenario (``adcs-mj rack``: N drives on one cage, one MuJoCo world per row)
takes :data:`RACK_OPTIONS`: ``workload``, ``victim``, ``seek_rate``, ``max_tracks``,
``duration``, ``write_fault``, and the scalar ``[rack]`` fields as ``rack.drives``,
``rack.cage``, ``rack.rotation_freq_hz``, ... (aliases ``drives``, ``cage``); a row's
workload stream is seeded from its seed.

Grid values (``--grid NAME=SPEC``)
----------------------------------
``V1,V2,...`` (numbers, or words for word-valued factors), or ``START:STOP:N`` for N
evenly spaced numbers from START to STOP inclusive. Numbers may be written as
fractions (``0.05/3``). Several ``--grid`` options form their Cartesian product, the
last one varying fastest.

Monte Carlo distributions (``--mc N --vary NAME=DIST``)
-------------------------------------------------------
``normal:MEAN:SD``
    normal distribution;
``normal:MEAN:SD:LO:HI``
    the same, truncated to [LO, HI] (values outside are drawn again: a part outside
    its tolerance is rejected at incoming inspection);
``uniform:LO:HI``
    uniform on [LO, HI];
``tol:T`` / ``tol:T:uniform``
    a relative tolerance on the factor's nominal value v0: ``v0 (1 + e)`` with
    ``e ~ normal(0, T/3)`` truncated to [-T, T] (3 sigma = tolerance), or
    ``e ~ uniform(-T, T)``; needs v0 != 0 (for ``sensor.gain_error``, itself a
    relative error with nominal 0, use ``normal:0:T/3:-T:T``);
``choice:V1,V2,...``
    one of the listed values, equally likely.

Seeds
-----
Monte Carlo sample j draws its factor values from
``numpy.random.default_rng(SeedSequence(seed, spawn_key=(j, 0)))``, in the order the
``--vary`` options were given, and its sensor-noise seed from
``SeedSequence(seed, spawn_key=(j, 1))``. A grid point is crossed with every sample
(common random numbers: each grid point sees the same drives). Without ``--mc`` there is
one sample, j = 0. So a row's parameters depend on the sweep seed and its own indices
only -- never on chunking, executor or order of execution.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from adcs_mj.config import DriveConfig, config_fields, config_from_dict, with_overrides
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.simulation import registry, scenarios

__all__ = [
    "ALIASES",
    "SCENARIO_OPTIONS",
    "SWEEP_SCENARIOS",
    "DEFAULT_METRIC",
    "RACK",
    "RACK_OPTIONS",
    "RACK_METRIC",
    "rack_row_setup",
    "Distribution",
    "SweepSpec",
    "Row",
    "parse_assignment",
    "parse_grid",
    "parse_vary",
    "parse_set",
    "canonical_name",
    "plan_rows",
    "row_settings",
    "build_scenario",
    "resolve_row_gain",
    "validate_rows",
]

#: Short names accepted for frequently swept configuration fields.
ALIASES = {
    "I_act": "actuator.inertia_kg_m2",
    "K_t": "actuator.torque_constant_n_m_per_a",
    "gain_error": "sensor.gain_error",
    "sample_rate": "servo.sample_rate_hz",
    "timestep": "simulation.timestep_s",
}

#: The rack of drives (:mod:`adcs_mj.simulation.rack`): a sweep scenario, not a
#: registered single-drive one; a row is one rack run.
RACK = "rack"
#: The rack's sweep factors: name -> (type, default). ``None``: the base rack's value
#: (the ``[rack]`` table of ``--config``, else :class:`~adcs_mj.physics.rack.RackConfig`'s).
RACK_OPTIONS: dict[str, tuple[type, Any]] = {
    "workload": (str, "idle-victim"),
    "victim": (float, 0.0),
    "seek_rate": (float, 100.0),
    "max_tracks": (float, 1000.0),
    "duration": (float, 0.5),
    "write_fault": (float, 0.15),
    "rack.drives": (float, None),
    "rack.cage": (str, None),
    "rack.hda_mounting": (str, None),
    "rack.cage_mass_kg": (float, None),
    "rack.cage_inertia_kg_m2": (float, None),
    "rack.translation_freq_hz": (float, None),
    "rack.rotation_freq_hz": (float, None),
    "rack.translation_damping_ratio": (float, None),
    "rack.rotation_damping_ratio": (float, None),
}
#: Short names of the rack's factors.
RACK_ALIASES = {"drives": "rack.drives", "cage": "rack.cage"}
#: The rack's error measure: the victim's PES sigma while track following.
RACK_METRIC = "pes_sigma_tracks"


class _WithRack(Mapping):
    """A live registry view with the rack added last."""

    def __init__(self, view, rack_value):
        self._view, self._rack = view, rack_value

    def __getitem__(self, name):
        return self._rack if name == RACK else self._view[name]

    def __iter__(self):
        yield from self._view
        yield RACK

    def __len__(self) -> int:
        return len(self._view) + 1


class _NamesWithRack(Sequence):
    def __getitem__(self, i):
        return (*registry.sweep_names(), RACK)[i]

    def __len__(self) -> int:
        return len(registry.sweep_names()) + 1

    def __repr__(self) -> str:
        return repr((*registry.sweep_names(), RACK))


#: Scenario options per sweepable scenario: name -> (type, default), generated from the
#: registry's schema (:func:`adcs_mj.simulation.registry.sweep_options`; read live, so a
#: newly registered scenario appears), and the rack's. ``None`` defaults mean the
#: scenario factory's own choice (e.g. the run length).
SCENARIO_OPTIONS: Mapping[str, dict[str, tuple[type, Any]]] = _WithRack(
    registry.SweepOptionsView(), RACK_OPTIONS)
#: Scenarios a sweep can run: those with a sweep metric (not the open-loop wind-up,
#: which has no ADCS to judge), and the rack.
SWEEP_SCENARIOS: Sequence[str] = _NamesWithRack()

#: The error measure of each scenario (the numerator and denominator of the
#: improvement factor), from the registry. ``pes_rms_post_arrival_tracks`` is defined
#: in :mod:`adcs_mj.scale.sweep`.
DEFAULT_METRIC: Mapping[str, str] = _WithRack(registry.SweepMetricView(), RACK_METRIC)

_SPECIAL = ("gain", "filter", "fault")
#: The ``fault`` factor: one accelerometer fault in the ``--fault`` form (parameters
#: joined by ``+``, since commas separate a grid's values), or ``none``.
NO_FAULT = "none"
_WORD_GAINS = ("opt", "nominal", "adaptive")


def canonical_name(name: str, scenario: str, option: str) -> str:
    """The factor's canonical name (aliases resolved), or ScenarioError naming ``option``."""
    name = name.strip()
    name = ALIASES.get(name, name)
    if scenario == RACK:
        name = RACK_ALIASES.get(name, name)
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
    if scenario == RACK and name.startswith("rack."):
        return "rack"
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
    name, rest = parse_assignment(text, "--grid")
    name = canonical_name(name, scenario, "--grid")
    if ":" in rest and "," not in rest and name != "fault":  # a fault's text has colons
        parts = rest.split(":")
        allowed = "START:STOP:N with numbers START, STOP and a whole N >= 2"
        if len(parts) != 3 or _is_word(name, scenario):
            raise ScenarioError("--grid", text, allowed)
        lo, hi = (_number(p, "--grid", allowed) for p in parts[:2])
        count = _number(parts[2], "--grid", allowed)
        if count != int(count) or count < 2:
            raise ScenarioError("--grid", text, allowed)
        from adcs_mj.budget import MAX_SWEEP_ROWS

        if count > MAX_SWEEP_ROWS:  # before np.linspace materialises it
            raise ScenarioError("--grid", text, f"START:STOP:N with N <= {MAX_SWEEP_ROWS} "
                                f"(the most rows a sweep plans; N = {count:.3g})")
        return name, tuple(float(v) for v in np.linspace(lo, hi, int(count)))
    try:
        values = tuple(_value(name, v, scenario, "--grid") for v in rest.split(","))
    except ScenarioError as exc:
        raise ScenarioError("--grid", text, f"{exc.allowed} ({exc.value!r} is not)") from None
    if len(set(map(repr, values))) != len(values):
        raise ScenarioError("--grid", text, "distinct values")
    return name, values


def parse_set(text: str, scenario: str) -> tuple[str, Any]:
    """``NAME=VALUE`` -> (canonical name, value): a fixed setting, not a factor."""
    name, rest = parse_assignment(text, "--set")
    name = canonical_name(name, scenario, "--set")
    try:
        return name, _value(name, rest, scenario, "--set")
    except ScenarioError as exc:
        raise ScenarioError("--set", text, exc.allowed) from None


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
    raise ScenarioError("--vary", text, "a truncation interval holding some probability")


_DIST_ALLOWED = ("normal:MEAN:SD[:LO:HI], uniform:LO:HI, tol:T[:normal|:uniform] or "
                 "choice:V1,V2,... (numbers may be fractions such as 0.05/3)")


def parse_vary(text: str, scenario: str) -> tuple[str, Distribution]:
    """``NAME=DIST`` -> (canonical name, distribution); see the module docstring."""
    name, rest = parse_assignment(text, "--vary")
    name = canonical_name(name, scenario, "--vary")
    kind, _, args = rest.partition(":")
    if kind == "choice":
        if not args:
            raise ScenarioError("--vary", text, _DIST_ALLOWED)
        values = tuple(_value(name, v, scenario, "--vary") for v in args.split(","))
        return name, Distribution("choice", values, rest)
    if _is_word(name, scenario) or name == "filter":
        raise ScenarioError("--vary", text, "choice:V1,V2,... (a word-valued factor)")
    parts = args.split(":") if args else []

    def numbers(items):
        try:
            return tuple(_number(v, "--vary", _DIST_ALLOWED) for v in items)
        except ScenarioError:
            raise ScenarioError("--vary", text, _DIST_ALLOWED) from None

    if kind == "normal" and len(parts) in (2, 4):
        nums = numbers(parts)
        if nums[1] <= 0 or (len(nums) == 4 and not nums[2] < nums[3]):
            raise ScenarioError("--vary", text, "SD > 0 and LO < HI")
        return name, Distribution("normal", nums, rest)
    if kind == "uniform" and len(parts) == 2:
        nums = numbers(parts)
        if not nums[0] < nums[1]:
            raise ScenarioError("--vary", text, "LO < HI")
        return name, Distribution("uniform", nums, rest)
    if kind == "tol" and len(parts) in (1, 2):
        allowed = "tol:T or tol:T:uniform with a relative tolerance 0 < T < 1"
        shape = parts[1] if len(parts) == 2 else "normal"
        if shape not in ("normal", "uniform"):
            raise ScenarioError("--vary", text, allowed)
        (t,) = numbers(parts[:1])
        if not 0 < t < 1:
            raise ScenarioError("--vary", text, allowed)
        return name, Distribution(f"tol-{shape}", (t,), rest)
    raise ScenarioError("--vary", text, _DIST_ALLOWED)


@dataclass(frozen=True)
class Row:
    """One simulated drive of a sweep.

    Attributes
    ----------
    index : int
        Row number in the table.
    grid_index, mc_index : int
        Indices of its grid point and Monte Carlo sample (0 when absent).
    params : dict
        Value of every factor (grid and varied), by canonical name.
    seed : int
        Seed of the sensor-noise streams.
    """

    index: int
    grid_index: int
    mc_index: int
    params: dict
    seed: int

    def to_json(self) -> dict:
        return {"index": self.index, "grid_index": self.grid_index,
                "mc_index": self.mc_index, "params": self.params, "seed": self.seed}

    @classmethod
    def from_json(cls, d: dict) -> Row:
        return cls(int(d["index"]), int(d["grid_index"]), int(d["mc_index"]),
                   dict(d["params"]), int(d["seed"]))


@dataclass(frozen=True)
class SweepSpec:
    """Everything that decides a sweep's table (and nothing that does not).

    Attributes
    ----------
    scenario : str
        One of :data:`SWEEP_SCENARIOS`.
    config : dict
        The base drive configuration (``config_to_dict`` form).
    fixed : dict
        Fixed settings (``--set``) by canonical name.
    grid : tuple of (name, values)
        Grid factors in product order.
    vary : tuple of (name, Distribution)
        Monte Carlo factors in drawing order.
    mc : int
        Monte Carlo samples per grid point (1 without ``--mc``).
    seed : int
        Sweep seed.
    reference : bool
        Also simulate each drive without ADCS (``gain = 0``) for the improvement factor.
    reference_timestep_s : float or None
        Physics step of those reference runs (None: the drive's own).
    metric : str
        The error measure of the improvement factor.
    post_arrival_skip_ms, post_arrival_window_ms : float
        Window of ``pes_rms_post_arrival_tracks`` after the arrival, ms.
    label : str
        Free text for records (the study's case name).
    rack : dict or None
        The rack scenario's base ``[rack]`` table (``None``: the default rack); recorded
        (and fingerprinted) for the rack only.
    """

    scenario: str
    config: dict
    fixed: dict = field(default_factory=dict)
    grid: tuple = ()
    vary: tuple = ()
    mc: int = 1
    seed: int = 0
    reference: bool = True
    reference_timestep_s: float | None = None
    metric: str = ""
    post_arrival_skip_ms: float = 2.0
    post_arrival_window_ms: float = 20.0
    label: str = ""
    rack: dict | None = None

    def __post_init__(self):
        if self.scenario not in SWEEP_SCENARIOS:
            raise ScenarioError("--scenario", self.scenario, f"one of {list(SWEEP_SCENARIOS)}")
        if isinstance(self.mc, bool) or not isinstance(self.mc, int) or self.mc < 1:
            raise ScenarioError("--mc", self.mc, "a whole number of samples >= 1")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError("--seed", self.seed, "an integer >= 0")
        _check_rows(self.n_grid, self.mc)  # before any row is built
        names = [n for n, _ in self.grid] + [n for n, _ in self.vary]
        dup = sorted({n for n in names if names.count(n) > 1} | (set(names) & set(self.fixed)))
        if dup:
            raise ScenarioError("--grid/--vary/--set", dup[0],
                                "each factor in one --grid, --vary or --set only")
        if not self.metric:
            object.__setattr__(self, "metric", DEFAULT_METRIC[self.scenario])

    @property
    def factors(self) -> list[str]:
        """Names of the grid and varied factors, in table order."""
        return [n for n, _ in self.grid] + [n for n, _ in self.vary]

    @property
    def n_grid(self) -> int:
        return math.prod(len(v) for _, v in self.grid) if self.grid else 1

    @property
    def n_rows(self) -> int:
        return self.n_grid * self.mc

    def base_config(self) -> DriveConfig:
        """The base drive with the fixed configuration settings applied."""
        cfg = config_from_dict(self.config)
        over = {k: v for k, v in self.fixed.items() if _kind(k, self.scenario) == "config"}
        return with_overrides(cfg, over) if over else cfg

    def to_json(self) -> dict:
        """Plain data (also the input of :meth:`from_json` and of the fingerprint)."""
        return {
            "scenario": self.scenario, "config": self.config, "fixed": self.fixed,
            "grid": [[n, list(v)] for n, v in self.grid],
            "vary": [[n, d.text] for n, d in self.vary],
            "mc": self.mc, "seed": self.seed, "reference": self.reference,
            "reference_timestep_s": self.reference_timestep_s, "metric": self.metric,
            "post_arrival_skip_ms": self.post_arrival_skip_ms,
            "post_arrival_window_ms": self.post_arrival_window_ms, "label": self.label,
        } | ({"rack": self.rack} if self.scenario == RACK else {})

    @classmethod
    def from_json(cls, d: dict) -> SweepSpec:
        scn = d["scenario"]
        return cls(scn, d["config"], dict(d["fixed"]),
                   tuple((n, tuple(v)) for n, v in d["grid"]),
                   tuple((n, parse_vary(f"{n}={t}", scn)[1]) for n, t in d["vary"]),
                   int(d["mc"]), int(d["seed"]), bool(d["reference"]),
                   d["reference_timestep_s"], d["metric"],
                   float(d["post_arrival_skip_ms"]), float(d["post_arrival_window_ms"]),
                   d.get("label", ""), d.get("rack"))

    def fingerprint(self) -> str:
        """SHA-256 of the canonical JSON: equal specs, equal tables."""
        text = json.dumps(self.to_json(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def distributions(self) -> dict[str, str]:
        """Each varied factor's distribution, in words."""
        return {n: d.describe() for n, d in self.vary}


def _nominal(spec: SweepSpec, cfg: DriveConfig, name: str):
    """The un-varied value of a factor (for ``tol``)."""
    kind = _kind(name, spec.scenario)
    if kind == "config":
        sec, key = name.split(".")
        return getattr(getattr(cfg, sec), key)
    if kind == "scenario":
        default = SCENARIO_OPTIONS[spec.scenario][name][1]
        return spec.fixed.get(name, default)
    if kind == "gain":
        g = spec.fixed.get("gain", "opt")
        return cfg.l_opt if g in _WORD_GAINS else g
    if kind == "rack":
        return getattr(spec_rack(spec), name.partition(".")[2])
    return None


def _stream(seed: int, j: int, purpose: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(seed, spawn_key=(j, purpose))


def _check_rows(n_grid: int, mc: int) -> None:
    """Refuse a sweep of more rows (grid points x Monte Carlo draws) than
    :data:`~adcs_mj.budget.MAX_SWEEP_ROWS`, naming what makes it large."""
    from adcs_mj.budget import MAX_SWEEP_ROWS

    if n_grid * mc <= MAX_SWEEP_ROWS:
        return
    if n_grid > MAX_SWEEP_ROWS or mc == 1:
        option, value = "--grid", f"{n_grid} points"
    else:
        option, value = "--mc", mc
    raise ScenarioError(option, value,
                        f"a sweep of at most {MAX_SWEEP_ROWS} rows: {n_grid} grid point(s) "
                        f"x {mc} Monte Carlo draw(s) is {n_grid * mc:.3g} rows (every row "
                        "is planned in memory before the first run)")


def plan_rows(spec: SweepSpec) -> list[Row]:
    """Every row of the sweep, in table order (grid point major, Monte Carlo minor).

    Raises
    ------
    ScenarioError
        If a ``tol`` distribution is used on a factor whose nominal value is 0 or
        not a number.
    """
    cfg = spec.base_config()
    nominal = {n: _nominal(spec, cfg, n) for n, _ in spec.vary}
    for (n, d) in spec.vary:
        if d.kind.startswith("tol") and not (isinstance(nominal[n], (int, float))
                                             and nominal[n] != 0):
            raise ScenarioError("--vary", f"{n}={d.text}",
                                f"a factor with a non-zero nominal value for tol (nominal "
                                f"{nominal[n]!r}); use normal:MEAN:SD[:LO:HI] instead")
    draws = []
    for j in range(spec.mc):
        rng = np.random.default_rng(_stream(spec.seed, j, 0))
        values = {n: d.draw(rng, nominal[n]) for n, d in spec.vary}
        seed = int(_stream(spec.seed, j, 1).generate_state(1, np.uint32)[0])
        draws.append((values, seed))
    points = list(itertools.product(*[v for _, v in spec.grid])) if spec.grid else [()]
    rows = []
    for g, point in enumerate(points):
        gp = dict(zip([n for n, _ in spec.grid], point, strict=True))
        for j, (values, seed) in enumerate(draws):
            rows.append(Row(len(rows), g, j, {**gp, **values}, seed))
    return rows


def row_settings(spec: SweepSpec, row: Row) -> tuple[dict, dict, Any, Any]:
    """Split a row into configuration overrides, scenario options, gain and filter."""
    cfg_over, opts = {}, {}
    gain, filt = spec.fixed.get("gain", "opt"), spec.fixed.get("filter")
    for name, value in {**spec.fixed, **row.params}.items():
        kind = _kind(name, spec.scenario)
        if kind == "config":
            cfg_over[name] = value
        elif kind in ("scenario", "rack"):
            opts[name] = value
        elif kind == "gain":
            gain = value
        elif kind == "fault":  # the row's fault table (docs/faults.md)
            from adcs_mj.physics.faults import parse_fault

            cfg_over["sensor.faults"] = ([] if value == NO_FAULT
                                         else [parse_fault(value).to_dict()])
        else:
            filt = value
    return cfg_over, opts, gain, filt


def build_scenario(name: str, opts: dict, cfg: DriveConfig) -> scenarios.Scenario:
    """The scenario of a row from its options (defaults of :data:`SCENARIO_OPTIONS`),
    checked against the row's drive (e.g. a hammer contact the servo rate resolves), so
    a bad value fails before any run. The rack's is a bare ``Scenario("rack")`` of its
    duration (its workload is :func:`rack_row_setup`'s)."""
    if name == RACK:
        dur = float(opts.get("duration", RACK_OPTIONS["duration"][1]))
        if not (math.isfinite(dur) and dur > 0):
            raise ScenarioError("duration", dur, "a simulated time > 0 s")
        return scenarios.Scenario(name=RACK, duration_s=dur)
    return registry.get(name, "--scenario").make(registry.sweep_values(name, opts), cfg)


def spec_rack(spec: SweepSpec):
    """The base rack of a rack sweep (its ``rack`` table, else the default rack)."""
    from adcs_mj.physics.rack import RackConfig, rack_from_dict

    return RackConfig() if spec.rack is None else rack_from_dict(spec.rack)


def _whole(name: str, value, low: int, high: int | None = None) -> int:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and \
        math.isfinite(value) and value == int(value) and value >= low and \
        (high is None or value <= high)
    if not ok:
        raise ScenarioError(name, value, f"an integer from {low}"
                            + (f" to {high}" if high is not None else " up"))
    return int(value)


def rack_row_setup(spec: SweepSpec, opts: dict, cfg: DriveConfig, seed: int):
    """A rack row's rack, request streams and settings, checked.

    Parameters
    ----------
    spec : SweepSpec
        A rack sweep (its base rack).
    opts : dict
        The row's rack factors (:data:`RACK_OPTIONS` names).
    cfg : DriveConfig
        The row's drive (every drive of the rack).
    seed : int
        The row's seed: the workload's streams (and the sensors' noise).

    Returns
    -------
    rack : RackConfig
    schedules : list
        :func:`~adcs_mj.simulation.rack.workload_targets`.
    settings : dict
        ``workload``, ``victim``, ``seek_rate_hz``, ``max_tracks``, ``duration_s``,
        ``write_fault_tracks``.

    Raises
    ------
    ScenarioError, ConfigError
        Naming the factor and the value.
    """
    from dataclasses import replace

    from adcs_mj.physics.rack import MAX_DRIVES
    from adcs_mj.simulation.rack import check_rack_targets, workload_targets

    val = {k: opts.get(k, d) for k, (_, d) in RACK_OPTIONS.items()}
    rack = spec_rack(spec)
    over = {k.partition(".")[2]: v for k, v in val.items()
            if k.startswith("rack.") and v is not None}
    if "drives" in over:
        n = _whole("rack.drives", over.pop("drives"), 1, MAX_DRIVES)
        if n != rack.drives:
            rack = rack.with_drives(n)  # the default layout for that many
    rack = replace(rack, **over) if over else rack
    duration = build_scenario(RACK, opts, cfg).duration_s
    wf = float(val["write_fault"])
    if not (math.isfinite(wf) and wf > 0):
        raise ScenarioError("write_fault", wf, "a threshold > 0 tracks")
    settings = {"workload": str(val["workload"]),
                "victim": _whole("victim", val["victim"], 0, rack.drives - 1),
                "seek_rate_hz": float(val["seek_rate"]),
                "max_tracks": _whole("max_tracks", val["max_tracks"], 1),
                "duration_s": duration, "write_fault_tracks": wf}
    sched = workload_targets(settings["workload"], rack.drives,
                             seek_rate_hz=settings["seek_rate_hz"],
                             max_tracks=settings["max_tracks"], duration_s=duration,
                             sample_rate_hz=cfg.servo.sample_rate_hz, seed=seed,
                             victim=settings["victim"])
    check_rack_targets(cfg, sched)  # here, not in a worker
    return rack, sched, settings


def resolve_row_gain(gain, cfg: DriveConfig, nominal_cfg: DriveConfig):
    """``opt`` -> this drive's ``L_opt``; ``nominal`` -> the base drive's; else as given
    (numbers, ``"adaptive"``; a bad value is refused later, with its row named)."""
    from adcs_mj.controllers.gain import Gain

    try:
        resolved = Gain.resolve(cfg, gain, text=True, adaptive=True, nominal_cfg=nominal_cfg)
    except ScenarioError:
        return gain
    return resolved.value if resolved.kind in ("opt", "nominal") else gain


def validate_rows(spec: SweepSpec, rows: list[Row]) -> None:
    """Build every row's configuration and scenario once, so that bad values fail
    before any simulation, naming the factor and the value.

    Raises
    ------
    ConfigError, ScenarioError
    """
    from adcs_mj.controllers.adcs import resolve_filter_corners
    from adcs_mj.simulation.analog import check_analog_run
    from adcs_mj.simulation.simulator import resolve_gain

    base = spec.base_config()
    seen: set = set()
    for row in rows:
        cfg_over, opts, gain, filt = row_settings(spec, row)
        key = json.dumps([cfg_over, opts, gain, filt], sort_keys=True, default=str)
        if key in seen:
            continue
        seen.add(key)
        where = "; ".join(([f"row {row.index}: {row.params}"] if row.params else [])
                          + ([f"fixed: {spec.fixed}"] if spec.fixed else []))
        where = f" ({where})" if where else ""
        try:
            cfg = with_overrides(base, cfg_over) if cfg_over else base
            if spec.reference and spec.reference_timestep_s is not None:
                with_overrides(cfg, {"simulation.timestep_s": spec.reference_timestep_s})
            build_scenario(spec.scenario, opts, cfg)
            g = resolve_row_gain(gain, cfg, base)
            if spec.scenario == RACK:
                rack_row_setup(spec, opts, cfg, row.seed)
                if g == "adaptive":
                    raise ScenarioError("gain", g, "0, opt, nominal or a number for the rack "
                                        "(its drives run the static ADCS gain)")
            if cfg.adcs.path == "analog":
                check_analog_run(rack=spec.scenario == RACK, adaptive=g == "adaptive")
            resolve_gain(cfg, g)
            resolve_filter_corners(cfg, filt)
        except ConfigError as exc:
            raise ConfigError(exc.field, exc.value, exc.allowed + where, exc.related,
                              exc.set_by) from None
        except ScenarioError as exc:
            raise ScenarioError(exc.option, exc.value, exc.allowed + where) from None
