"""The Python API and the command line give the same result for the same TOML: the
configuration's ``sensor.filter`` is the default of both, and so is every scenario
default (the impulse's 0.5 ms hammer contact)."""

from __future__ import annotations

import json

import pytest

from adcs_mj import Simulator, load_config, scenarios
from adcs_mj.cli import main

TOML = '[sensor]\nfilter = "lp400"\n'


@pytest.fixture
def toml(tmp_path):
    path = tmp_path / "lp400.toml"
    path.write_text(TOML)
    return path


def _cli_json(argv, capsys) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("argv,scenario", [
    (["vibration", "--duration", "0.1"],
     lambda: scenarios.vibration("x", 80.0, 0.5, duration_s=0.1)),
    (["impulse", "--duration", "0.03"],
     lambda: scenarios.impulse("theta", 1e-4, duration_s=0.03)),
])
def test_same_toml_same_metrics(argv, scenario, toml, capsys):
    cfg = load_config(toml)
    assert cfg.sensor.filter == "lp400"
    res = Simulator(cfg, scenario()).run()  # no filter argument: the configuration's
    rec = _cli_json(["simulate", *argv, "--config", str(toml), "--json", "--quiet"], capsys)
    assert rec["filter"] == res.filter == "lp400"
    assert rec["gain"] == pytest.approx(res.gain, rel=0, abs=0)
    for key, value in res.metrics.items():
        assert rec[key] == value, key  # bit for bit: one engine behind both
    assert rec["scenario_options"] == res.scenario.options
