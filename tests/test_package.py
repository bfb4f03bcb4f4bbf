"""The package as its ecosystem expects it: version, ``python -m``, ``config --dump``,
metadata, citation, one ``controllers``, data files that load with the usual tools."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import adcs_mj
from adcs_mj.cli import main
from adcs_mj.config import (
    config_from_dict,
    config_to_dict,
    default_config,
    load_config,
    tomllib,
    with_overrides,
)

ROOT = Path(__file__).resolve().parents[1]


def test_version_everywhere_is_one(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"adcs-mj {adcs_mj.__version__}"
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert meta["version"] == adcs_mj.__version__
    cff = (ROOT / "CITATION.cff").read_text()
    assert f'version: "{adcs_mj.__version__}"' in cff


def test_python_dash_m_is_the_command(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "adcs_mj", "--version"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == f"adcs-mj {adcs_mj.__version__}"
    proc = subprocess.run([sys.executable, "-m", "adcs_mj", "nosuch"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "invalid choice: 'nosuch'" in proc.stderr


def test_license_is_an_spdx_string_with_its_file():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    project = meta["project"]
    assert project["license"] == "Apache-2.0"  # PEP 639: a string, not the table
    assert project["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text()
    assert "Apache License" in text and "Version 2.0, January 2004" in text
    assert "license: Apache-2.0" in (ROOT / "CITATION.cff").read_text()
    assert "Typing :: Typed" in project["classifiers"]
    assert any(c.startswith("Programming Language :: Python :: 3.10")
               for c in project["classifiers"])
    assert (ROOT / "adcs_mj" / "py.typed").exists()
    build = meta["build-system"]["requires"]
    assert any(r.startswith("setuptools>=77") for r in build)  # the string form's first


def test_citation_cff_parses_and_cites_the_thesis():
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["authors"] and cff["title"].startswith("adcs-mj")
    thesis = cff["references"][0]
    assert thesis["type"] == "thesis" and thesis["year"] == 1991
    assert thesis["authors"][0]["family-names"] == "Davies"


#: configurations whose dump must load back equal: every kind of value a field holds
DUMPS = {
    "thesis": {},
    "flexible": {"hda.flexible.enabled": True},
    "analog finite loop": {"adcs.path": "analog",
                           "actuator.current_loop_bandwidth_hz": 1e4},
    "compensator": {"adcs.path": "decoupled", "adcs.compensator_num": [0.5, -0.25],
                    "adcs.compensator_den": [1.0, -0.3]},
    "sensor chain": {"sensor.gain_error_a": 0.01, "sensor.noise_density_g_rthz": 1e-5,
                     "sensor.adc_bits": 12.0, "sensor.adc_range_g": 10.0,
                     "sensor.filter": "lp400", "sensor.delay_s": 5e-5},
    "snubbers": {"snubber.mode": "on"},
    "timestep": {"simulation.timestep_s": 2.5e-6, "simulation.integrator": "implicitfast"},
}


@pytest.mark.parametrize("name", list(DUMPS))
def test_config_dump_round_trips(name, tmp_path, monkeypatch, capsys):
    cfg = with_overrides(default_config(), DUMPS[name])
    from adcs_mj.tomlio import config_toml

    src = tmp_path / "src.toml"
    src.write_text(config_toml(cfg))
    monkeypatch.chdir(tmp_path)
    assert main(["config", "--dump", "--config", str(src), "--quiet"]) == 0
    text = capsys.readouterr().out
    (tmp_path / "dump.toml").write_text(text)
    back = load_config(tmp_path / "dump.toml")
    assert back == cfg
    # every field is there: the dump is the full table, not the changes
    doc = tomllib.loads(text)
    from adcs_mj.config import config_fields

    for dotted in config_fields():
        sec, _, key = dotted.partition(".")
        node = doc[sec]
        for part in key.split("."):
            node = node[part]
    assert config_from_dict(doc) == cfg


def test_config_dump_of_a_rack_file_keeps_its_rack(tmp_path, monkeypatch, capsys):
    from adcs_mj.physics.rack import load_rack

    (tmp_path / "r.toml").write_text("[rack]\ndrives = 3\ncage = 'rigid'\n[hda]\n"
                                     "mass_kg = 2.6\n")
    monkeypatch.chdir(tmp_path)
    assert main(["config", "--dump", "--config", "r.toml", "--quiet"]) == 0
    (tmp_path / "d.toml").write_text(capsys.readouterr().out)
    assert load_rack(tmp_path / "d.toml") == load_rack(tmp_path / "r.toml")


def test_import_controllers_from_a_checkout_is_one_copy():
    from adcs_mj._aliases import same_folder

    if not same_folder("adcs_mj.controllers", str(ROOT / "controllers")):
        pytest.skip("adcs_mj.controllers is installed from another folder than this "
                    "checkout's controllers/ (another worktree or a wheel): two trees")
    code = ("import controllers, adcs_mj.controllers as real\n"
            "from controllers.servo import DriveServo as S\n"
            "import controllers.examples.pd_controller as pd\n"
            "import adcs_mj.controllers.examples.pd_controller as pd2\n"
            "assert controllers is real\n"
            "assert controllers.DriveServo is real.DriveServo is S\n"
            "assert pd is pd2\n"
            "print('one copy')\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "one copy"


def test_typed_public_api():
    import inspect
    import typing

    import adcs_mj.simulation.results as results
    from adcs_mj.simulation.simulator import Simulator

    assert adcs_mj.Simulator is Simulator
    src = inspect.getsource(adcs_mj)
    assert "if TYPE_CHECKING:" in src and "import Simulator" in src
    params = inspect.signature(Simulator.__init__).parameters
    assert params["gain"].annotation == "float | str"
    assert params["filter"].annotation == "str | float | None"
    hints = typing.get_type_hints(results.SimulationResult)
    assert hints["signals"] == dict[str, np.ndarray]


def test_csv_output_loads_with_plain_tools(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "seek", "--tracks", "40", "--duration", "0.004", "--out",
                 "run.csv", "--quiet"]) == 0
    capsys.readouterr()
    # the stdlib reads it: a header, then one row of numbers per sample
    with open(tmp_path / "run.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    assert header[0] == "time_s" and len(body) == 80  # 4 ms at 20 kHz
    side = json.loads((tmp_path / "run.csv.json").read_text())
    assert side["csv"]["columns"] == header and side["seed"] == 0
    assert side["config"] == config_to_dict(default_config())  # the record, beside it
    assert "mode" in side["csv"]["integer_columns"]
    mode = header.index("mode")
    assert all(r[mode].lstrip("-").isdigit() for r in body)  # integers stay integers
    pd = pytest.importorskip("pandas")
    df = pd.read_csv(tmp_path / "run.csv")  # no skiprows, no comment=
    assert list(df.columns) == header and len(df) == len(body)
    assert df["mode"].dtype.kind == "i"
    assert df["time_s"].dtype.kind == "f"
    # the same numbers as the .npz of the same run, bit for bit
    assert main(["simulate", "seek", "--tracks", "40", "--duration", "0.004", "--out",
                 "run.npz", "--quiet"]) == 0
    z = np.load(tmp_path / "run.npz")
    np.testing.assert_array_equal(df["pes_tracks"].to_numpy(), z["pes_tracks"])
    np.testing.assert_array_equal(df["mode"].to_numpy(), z["mode"].astype(int))


def test_readme_pes_example_runs_and_plots(tmp_path, monkeypatch):
    import re

    text = (ROOT / "README.md").read_text()
    block = re.search(r"### The PES without and with ADCS, from the arrays\s+```python\n"
                      r"(.*?)```", text, re.S)
    assert block, "README has the PES example"
    monkeypatch.chdir(tmp_path)
    env: dict = {}
    exec(compile(block.group(1), "README.md", "exec"), env)
    ax = env["ax"]
    lines = ax.get_lines()
    assert len(lines) == 2
    # the plotted arrays are the runs' own: ADCS makes the 80 Hz error smaller
    without, with_ = (np.max(np.abs(ln.get_ydata()[len(ln.get_ydata()) // 2:])) for ln in lines)
    assert with_ < without / 2
    assert "tracks" in ax.get_ylabel() and "ms" in ax.get_xlabel()
    assert (tmp_path / "pes.png").stat().st_size > 1000
