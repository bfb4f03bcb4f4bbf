"""``adcs-mj analyze``: the JSON contract of docs/commands.md and clean errors."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from adcs_mj.analytic import closed_loop_poles, hda_tf_row3, stability_limit
from adcs_mj.cli import main
from adcs_mj.config import DriveConfig

SCRIPT = Path(sys.executable).with_name("adcs-mj")
HZ = [float(f) for f in range(10, 201, 10)]


def _strict(text: str):
    def no_constant(name):
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=no_constant)


def _check_contract(doc):
    cfg = DriveConfig()
    assert set(doc) >= {"L_opt", "filters", "gain_error_improvement", "hda_tf"}
    assert_allclose(doc["L_opt"], cfg.l_opt, rtol=1e-15)
    assert set(doc["filters"]) == {"none", "lp200", "lp400"}
    for name, f in doc["filters"].items():
        assert set(f) >= {"stability_limit", "poles_L0", "poles_Lopt", "optimal_gain_hz",
                          "improvement_at_Lopt_hz"}, name
        assert_allclose(f["stability_limit"], stability_limit(cfg, name), rtol=1e-6)
        for key, gain in (("poles_L0", 0.0), ("poles_Lopt", cfg.l_opt)):
            poles = np.array([complex(re, im) for re, im in f[key]])
            assert_allclose(poles, closed_loop_poles(cfg, gain, name), rtol=1e-12,
                            err_msg=f"{name} {key}")
        assert [h for h, _ in f["optimal_gain_hz"]] == HZ
        assert [h for h, _ in f["improvement_at_Lopt_hz"]] == HZ
        assert all(isinstance(g, float) and 0 <= g for _, g in f["optimal_gain_hz"])
    assert all(v is None for _, v in doc["filters"]["none"]["improvement_at_Lopt_hz"])
    assert all(v > 0 for _, v in doc["filters"]["lp400"]["improvement_at_Lopt_hz"])
    es = [e for e, _ in doc["gain_error_improvement"]]
    assert_allclose(es, np.arange(1, 11) * 0.05, rtol=1e-12)
    assert_allclose([f for _, f in doc["gain_error_improvement"]], 1 / np.array(es), rtol=0.05)
    ref = hda_tf_row3(cfg)
    assert list(doc["hda_tf"]) == [f"T3{j}" for j in range(1, 7)]
    for k, tf in doc["hda_tf"].items():
        assert tf["den"][0] == 1.0
        assert_allclose(tf["num"], ref[k].num, rtol=1e-15)
        assert_allclose(tf["den"], ref[k].den, rtol=1e-15)


def test_analyze_json_in_process(capsys):
    assert main(["analyze", "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1, "one JSON object on one line, nothing else on stdout"
    _check_contract(_strict(out))


def test_analyze_json_via_console_script():
    assert SCRIPT.exists(), f"console script missing: {SCRIPT}"
    res = subprocess.run([str(SCRIPT), "analyze", "--json"], capture_output=True, text=True,
                         timeout=60, check=False)
    assert res.returncode == 0, res.stderr
    doc = _strict(res.stdout)
    _check_contract(doc)
    # Extra keys this implementation adds.
    assert len(doc["modes"]) == 3 and doc["config"]["hda"]["mass_kg"] == 2.54
    assert doc["sampled"]["sample_rate_hz"] == 20000.0


def test_analyze_summary_is_readable(capsys):
    assert main(["analyze"]) == 0
    out = capsys.readouterr().out
    assert "L_opt = 0.00037974" in out
    for name in ("none", "lp200", "lp400"):
        assert name in out
    assert "Gain error" in out


def test_analyze_with_a_user_drive(tmp_path, capsys):
    p = tmp_path / "drive.toml"
    p.write_text("[actuator]\ninertia_kg_m2 = 2.0e-4\n[hda]\nmass_kg = 3.0\n")
    assert main(["analyze", "--json", "--config", str(p)]) == 0
    doc = _strict(capsys.readouterr().out)
    assert_allclose(doc["L_opt"], 2.0e-4 / 0.25839, rtol=1e-12)
    assert doc["config"]["hda"]["mass_kg"] == 3.0
    assert all(v is None for _, v in doc["filters"]["none"]["improvement_at_Lopt_hz"])
    assert math.isfinite(doc["filters"]["none"]["stability_limit"])


@pytest.mark.parametrize("text,field", [
    ("[hda]\nmass_kgg = 2.0\n", "hda.mass_kgg"),
    ("[hda]\nmass_kg = -2.0\n", "hda.mass_kg"),
    ("this is = not [toml\n", "--config"),
    ("[sensorx]\ngain = 1\n", "sensorx"),
    ("[servo]\nsample_rate_hz = 1000.0\n", "servo.sample_rate_hz"),
])
def test_bad_toml_exits_2_with_one_line(tmp_path, capsys, text, field):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    assert main(["analyze", "--json", "--config", str(p)]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert field in lines[0] and "Traceback" not in cap.err


def test_bad_toml_via_console_script(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[hda]\nmass_kg = -2.0\n")
    res = subprocess.run([str(SCRIPT), "analyze", "--config", str(p)], capture_output=True,
                         text=True, timeout=60, check=False)
    assert res.returncode == 2
    assert res.stdout == ""
    assert len(res.stderr.strip().splitlines()) == 1 and "hda.mass_kg" in res.stderr


def test_missing_config_file(capsys, tmp_path):
    assert main(["analyze", "--config", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert "--config" in err and len(err.strip().splitlines()) == 1
