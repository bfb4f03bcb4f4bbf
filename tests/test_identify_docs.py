"""docs/identify.md's worked example runs and does what the page says."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np

from adcs_mj.cli import main
from adcs_mj.config import load_config

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DOC = (Path(__file__).resolve().parents[1] / "docs" / "identify.md").read_text()
ROOT = Path(__file__).resolve().parents[1]


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", DOC, re.S)


def test_worked_example_identifies_the_drive_it_made(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    exec(compile(_blocks("python")[0], "identify.md", "exec"), {})
    cmd = next(line for line in DOC.splitlines()
               if line.startswith("adcs-mj identify --shaker x=shaker_x.csv"))
    argv = cmd.split()[1:] + ["--quiet", "--json"]
    assert main(argv) == 0
    rec = json.loads(capsys.readouterr().out)
    # what the page says comes back
    assert abs(rec["fitted"]["translation_freq_hz"] / 42.0 - 1) < 1e-4
    assert abs(rec["fitted"]["rotation_damping_ratio"] / 0.18 - 1) < 1e-4
    assert abs(rec["fitted"]["com_y_m"] - 7e-3) < 1e-6
    thesis = load_config(None).hda
    assert abs(rec["fitted"]["stiffness_coupling"] - thesis.stiffness_coupling) < 1e-4
    assert load_config(tmp_path / "my_drive.toml").hda.com_y_m == rec["fitted"]["com_y_m"]
    assert (tmp_path / "fit.png").exists()


def test_actuator_example_writes_the_benchmark_response(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the example reads models/ieej_2022.toml
    code = _blocks("python")[1].replace('"vcm.csv"', repr(str(tmp_path / "vcm.csv")))
    exec(compile(code, "identify.md", "exec"), {})
    data = np.loadtxt(tmp_path / "vcm.csv", delimiter=",", skiprows=1)
    assert data.shape == (1000, 3) and data[0, 0] == 100.0
    # the documented command on that file finds what the page says: 15 resonances
    monkeypatch.chdir(tmp_path)
    assert main(["identify", "--actuator-frf", "vcm.csv", "--out", "vcm_modes.toml",
                 "--quiet"]) == 0
    rows = tomllib.loads((tmp_path / "vcm_modes.toml").read_text())["actuator"]["modes"]
    assert rows[0]["freq_hz"] == 0.0 and len(rows) == 16
