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

The ``rack`` scenario (``adcs-mj rack``: N drives on one cage, one MuJoCo world per row;
registered like the others, :mod:`adcs_mj.simulation.rack_scenario`) takes
:data:`RACK_OPTIONS`: ``workload``, ``victim``, ``seek_rate``, ``max_tracks``,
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
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from adcs_mj.config import DriveConfig, config_from_dict, with_overrides
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.scale.factors import (  # noqa: F401 (the factors' names, re-exported)
    _SPECIAL,
    _WORD_GAINS,
    ALIASES,
    DEFAULT_METRIC,
    NO_FAULT,
    SCENARIO_OPTIONS,
    SWEEP_SCENARIOS,
    Distribution,
    _allowed_names,
    _is_word,
    _kind,
    _number,
    _truncated_normal,
    _value,
    canonical_name,
    parse_assignment,
    parse_grid,
    parse_set,
    parse_vary,
    stepper_of,
)
from adcs_mj.simulation import registry, scenarios
from adcs_mj.simulation.rack_scenario import (  # noqa: F401 (kept importable here)
    RACK,
    RACK_ALIASES,
    RACK_METRIC,
    RACK_OPTIONS,
    rack_row_setup,
    spec_rack,
)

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
        The base table of a scenario on its own stepper that declares one
        (:attr:`~adcs_mj.simulation.scenario_data.OwnStepper.table`: the rack's
        ``[rack]``; ``None``: the default rack); recorded (and fingerprinted) for such a
        scenario only.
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
            raise ScenarioError("scenario", self.scenario, f"one of {list(SWEEP_SCENARIOS)}")
        if isinstance(self.mc, bool) or not isinstance(self.mc, int) or self.mc < 1:
            raise ScenarioError("mc", self.mc, "a whole number of samples >= 1")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError("seed", self.seed, "an integer >= 0")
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
        } | ({"rack": self.rack} if _has_table(self.scenario) else {})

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


def _has_table(scenario: str) -> bool:
    """Whether the scenario takes a base table (``SweepSpec.rack``)."""
    own = stepper_of(scenario)
    return own is not None and own.table == "rack"


def _nominal(spec: SweepSpec, cfg: DriveConfig, name: str):
    """The un-varied value of a factor (for ``tol``)."""
    kind = _kind(name, spec.scenario)
    if kind == "config":
        sec, key = name.split(".")
        return getattr(getattr(cfg, sec), key)
    if kind == "scenario":
        default = SCENARIO_OPTIONS[spec.scenario][name][1]
        value = spec.fixed.get(name, default)
        own = stepper_of(spec.scenario)
        return value if own is None else own.nominal(spec, name, value)
    if kind == "gain":
        g = spec.fixed.get("gain", "opt")
        return cfg.l_opt if g in _WORD_GAINS else g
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
            raise ScenarioError("vary", f"{n}={d.text}",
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
        elif kind == "scenario":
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
    a bad value fails before any run. A scenario on its own stepper makes its own
    (the rack's is a bare ``Scenario("rack")`` of its duration; its workload is its
    stepper's ``setup``)."""
    return registry.get(name, "--scenario").make(registry.sweep_values(name, opts), cfg)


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
    from adcs_mj.adcs_paths import path_strategy
    from adcs_mj.filter_value import Filter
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
            own = stepper_of(spec.scenario)
            if own is not None:
                own.check(spec, opts, cfg, row.seed, g)
            if path_strategy(cfg.adcs.path).runs_in_amplifier:  # the engine's steppers only
                check_analog_run(rack=own is not None, adaptive=g == "adaptive")
            resolve_gain(cfg, g)
            Filter.resolve(cfg, filt)
        except ConfigError as exc:
            raise ConfigError(exc.field, exc.value, exc.allowed + where, exc.related,
                              exc.set_by) from None
        except ScenarioError as exc:
            raise ScenarioError(exc.option, exc.value, exc.allowed + where) from None
