"""Scenarios as plug-ins: a scenario on its own stepper (as the rack is) is registered,
swept and reported through the same paths as the others; the registry's definitions
load without an import cycle and without MuJoCo.

The toy scenario here runs on a stepper defined in this file alone, whose "run" is a
closed form (a first-order loop's error amp / (1 + L), diverging above a limit), so
every column the sweep writes has an independent reference.
"""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from adcs_mj.config import config_to_dict, load_config
from adcs_mj.errors import ScenarioError
from adcs_mj.scale import spec as sweep_spec
from adcs_mj.scale.executors import InProcessExecutor
from adcs_mj.scale.sweep import Sweep, metric_columns, read_table, run_chunk
from adcs_mj.simulation import registry
from adcs_mj.simulation.rack_scenario import RACK_COLUMNS, RACK_OPTIONS
from adcs_mj.simulation.scenario_data import Scenario, ScenarioDef
from adcs_mj.simulation.schema import Option

CFG = load_config()
#: Above this amplitude the toy "diverges" (its run reports why, as a real one would).
LIMIT = 3.0


class ToyRuns:
    """A stepper of one closed-form number per run: the error amp / (1 + gain)."""

    table = None
    columns = ("err", "twice_err")
    us_per_drive_sample = 1.0

    def nominal(self, spec, name, fallback):
        return fallback

    def drives(self, spec, opts):
        return 1

    def setup(self, spec, opts, cfg, seed):
        amp = float(opts.get("amp", 1.0))
        if amp <= 0:
            raise ScenarioError("amp", amp, "an amplitude > 0")
        return amp

    def check(self, spec, opts, cfg, seed, gain):
        self.setup(spec, opts, cfg, seed)

    def run(self, cfg, setup, gain, filt, seed):
        if setup > LIMIT:
            return None, f"amp {setup:g} > {LIMIT:g}"
        return setup / (1.0 + gain), ""

    def metrics(self, result, setup):
        if result is None:
            return dict.fromkeys(self.columns, math.nan)
        return {"err": result, "twice_err": 2.0 * result}

    def improvement(self, e_with, e_without):
        return e_without / e_with


@pytest.fixture
def toy_own():
    sdef = registry.register(ScenarioDef(
        "toy_own", "a closed-form loop on its own stepper (test only)",
        options=(Option("amp", float, 1.0, cli=False), Option("duration", float, 0.1, cli=False)),
        build=lambda o, cfg: Scenario("toy_own", float(o["duration"])),
        sweep_metric="err", aliases={"a": "amp"}, stepper=ToyRuns()))
    yield sdef
    registry.unregister("toy_own")


def _spec(**kw) -> sweep_spec.SweepSpec:
    grid = (sweep_spec.parse_grid("a=1,2,5", "toy_own"),
            sweep_spec.parse_grid("gain=0,3", "toy_own"))
    return sweep_spec.SweepSpec("toy_own", config_to_dict(CFG), grid=grid, **kw)


def test_a_scenario_on_its_own_stepper_is_swept_not_simulated(toy_own):
    assert "toy_own" in sweep_spec.SWEEP_SCENARIOS
    assert "toy_own" not in registry.names()  # no `simulate toy_own`
    assert sweep_spec.SCENARIO_OPTIONS["toy_own"] == {"amp": (float, 1.0),
                                                      "duration": (float, 0.1)}
    assert sweep_spec.DEFAULT_METRIC["toy_own"] == "err"
    assert sweep_spec.canonical_name("a", "toy_own", "--grid") == "amp"  # its alias
    assert metric_columns("toy_own") == ToyRuns.columns
    # no base table declared: none recorded with the spec
    assert "rack" not in _spec().to_json()


def test_its_rows_run_through_the_one_chunk_runner(toy_own):
    """Every column against the closed form: error amp / (1 + L), the reference at
    L = 0, the stepper's improvement rule, and a diverged row with its cause."""
    spec = _spec()
    rows = sweep_spec.plan_rows(spec)
    out = run_chunk(spec.to_json(), [r.to_json() for r in rows])
    cols = out["columns"]
    assert out["rows"] == list(range(6))
    for j, row in enumerate(rows):
        amp, g = row.params["amp"], row.params["gain"]
        if amp > LIMIT:
            assert cols["status"][j] == "diverged"
            assert cols["cause"][j] == f"with ADCS: amp {amp:g} > {LIMIT:g}"
            assert math.isnan(cols["err"][j]) and math.isnan(cols["without_err"][j])
            continue
        assert cols["status"][j] == "ok" and cols["cause"][j] == ""
        assert cols["gain_L"][j] == g
        assert cols["err"][j] == cols["error"][j] == amp / (1.0 + g)
        assert cols["twice_err"][j] == 2.0 * amp / (1.0 + g)
        assert cols["without_err"][j] == cols["error_without"][j] == amp
        assert cols["improvement"][j] == 1.0 + g
    # each metric column is followed by its without_ twin, as a rack chunk's are
    assert list(cols)[6:] == ["err", "without_err", "twice_err", "without_twice_err"]


def test_a_sweep_of_it_writes_the_table_and_refuses_bad_rows_first(toy_own, tmp_path):
    with pytest.raises(ScenarioError, match="amp"):
        bad = sweep_spec.SweepSpec("toy_own", config_to_dict(CFG),
                                   grid=(sweep_spec.parse_grid("amp=1,-1", "toy_own"),))
        sweep_spec.validate_rows(bad, sweep_spec.plan_rows(bad))
    ex = InProcessExecutor(1)
    try:
        summary = Sweep(_spec(), tmp_path / "s", executor=ex, chunk_size=2, plots=False,
                        quiet=True).run()
    finally:
        ex.close()
    assert summary["ok"] == 4 and summary["diverged"] == 2
    table, record = read_table(tmp_path / "s" / "table.npz")
    assert record["scenario"] == "toy_own"
    assert list(table["error"][:2]) == [1.0, 0.25] and list(table["improvement"][:2]) == [1.0, 4.0]


def test_the_rack_is_registered_on_its_own_stepper():
    """The rack's definition: its factors as the sweep always took them, its metric and
    columns, and its place last among the sweep's scenarios."""
    sdef = registry.get("rack")
    assert sdef.stepper is not None and "rack" not in registry.names()
    assert tuple(sweep_spec.SWEEP_SCENARIOS)[-1] == "rack"
    assert sweep_spec.SCENARIO_OPTIONS["rack"] == RACK_OPTIONS
    assert list(RACK_OPTIONS)[:6] == ["workload", "victim", "seek_rate", "max_tracks",
                                      "duration", "write_fault"]
    assert metric_columns("rack") == RACK_COLUMNS
    assert sweep_spec.DEFAULT_METRIC["rack"] == "pes_sigma_tracks"
    assert sweep_spec.canonical_name("drives", "rack", "--grid") == "rack.drives"
    with pytest.raises(ScenarioError, match="duration"):
        sweep_spec.build_scenario("rack", {"duration": -1.0}, CFG)


def test_listing_the_scenarios_imports_neither_the_engine_nor_mujoco():
    """The definitions sit below the engine (the rack's stepper is bound at run time)."""
    code = ("import sys; from adcs_mj.simulation import registry; "
            "from adcs_mj.scale import spec; "
            "assert registry.names()[-1] == 'random' and spec.SWEEP_SCENARIOS[-1] == 'rack'; "
            "print(sorted(m for m in ('mujoco', 'adcs_mj.simulation.engine', "
            "'adcs_mj.simulation.rack') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"
