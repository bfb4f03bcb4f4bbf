"""Every command of the README's table runs with every model file the loader accepts.

``adcs-mj analyze --config models/flexible_hda.toml``, advertised in the README, ended
in a traceback (the HDA's rational transfer row had no flexible form). Each README
command now runs, with its cheapest options, on each ``models/*.toml``: it must exit
with its documented status, print one strict JSON object, and every configuration it
records must carry the model file's HDA (not the shipped drive's).

Two explicit exceptions, both named here (every model file now loads: the last one the
loader refused, the IEEJ 2022 drive, moved into :data:`BENCHMARK_DRIVES`):

- a file listed in :data:`BENCHMARK_DRIVES` loads (issue 18's sections, parsed by
  ``adcs_mj.config_sections``) but describes a drive the thesis commands do not model
  (the IEEJ 2022 benchmark drive: a modal dual-stage actuator and a multirate
  state-space servo; ``adcs-mj score ieej-2022`` runs it): each command has its
  documented status there, a refusal in one line naming a field and what to use,
  before any work;
- ``thesis_drive.toml`` is the file ``default_config()`` reads, the drive every
  command's own test module already runs: its rows are marked ``slow`` (``pytest -m
  slow`` runs them), except ``config --dump``, so the default run pays for the other
  model files only.
"""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from adcs_mj.cli import main
from adcs_mj.config import config_to_dict, load_config

ROOT = Path(__file__).resolve().parents[1]
MODELS = sorted((ROOT / "models").glob("*.toml"))
#: model files the thesis loader reads whose drive the thesis commands refuse, with the
#: expected (status, word of the one-line refusal) per command (``*``: the others). The
#: benchmark drive's arm is modal with two actuators: the MuJoCo and analytic models of
#: the thesis drive and the dump of its fields refuse its sections naming the first,
#: ``actuator.modes``, and ``adcs-mj score ieej-2022``; the state-space servo kind runs
#: on the digital ADCS path only (``--adcs-path``, and ``design``, which tries the
#: decoupled path); a sweep records each point's refusal (of the dual-stage
#: ``servo.controller_file``) and exits 1.
BENCHMARK_DRIVES = {"ieej_2022.toml": {
    "*": (2, "adcs-mj score ieej-2022"),
    "simulate vibration --adcs-path decoupled": (2, "--adcs-path = 'decoupled'"),
    "simulate vibration --adcs-path analog": (2, "--adcs-path = 'analog'"),
    "design": (2, "adcs.path = 'decoupled'"),
    "sweep": (1, "adcs-mj score ieej-2022"),
}}

#: the README's commands with their cheapest options (``--json --quiet`` added)
CASES = [
    "analyze",
    "simulate seek --tracks 50 --gain opt --duration 0.01",
    "simulate vibration --axis x --freq 80 --amp 0.5 --filter lp400 --duration 0.02",
    "simulate shock --axis x --amp 300 --duration-ms 2 --snubbers on --duration 0.01",
    "simulate random --profile rv-enterprise --duration 0.05 --discard 0.01 --seed 0",
    "simulate impulse --axis x --amp 1e-3 --at 0.05,0 --contact-ms 0.5 --duration 0.01",
    "simulate windup --seek-ms 14",
    "simulate vibration --adcs-path decoupled --duration 0.02",
    "simulate vibration --adcs-path analog --duration 0.02",
    "simulate vibration --gain adaptive --duration 0.02",
    "simulate vibration --duration 0.01 --out run.npz",
    "simulate vibration --duration 0.01 --out run.csv",
    "simulate vibration --duration 0.005 --render run.mp4",
    "design --filter lp400 --out DESIGN.toml",
    "rack --drives 2 --workload idle-victim --duration 0.02 --seed 0",
    "render rack --drives 2 --duration 0.01 --width 160 --height 150 --out rack.mp4",
    "render windup --tracks 50 --compare --width 160 --height 150 --out w.mp4",
    "validate --quick",
    "seek-stats --mix 2 --max-tracks 100 --seed 0",
    "reproduce --quick --only 1 --out rep",
    "sweep --scenario vibration --grid gain=0,opt --set duration=0.02 --workers 1 --out sw",
    "bench --duration 0.005 --worlds 2 --repeats 1 --batched-repeats 1",
    "demo --quick --out dm",
    "config --dump",
]


def _readme_commands() -> set[str]:
    text = (ROOT / "README.md").read_text()
    table = re.search(r"## What you can do\n(.*?)\n\n", text, re.S).group(1)
    found = set(re.findall(r"`adcs-mj ([a-z-]+)", table))
    return found | {"demo"}  # "The demo" has its own section


#: README commands that read their own kind of input rather than a drive file of models/
#: for every case: ``score`` its benchmark's drive, ``identify`` measurements (made in
#: the test from the analytic model of the drive it then fits)
OWN_INPUT_CASES = ["score ieej-2022 --case 2", "identify --shaker x=x.csv --out FIT.toml"]


def _benchmark_expected(name: str, case: str) -> tuple[int, str]:
    table = BENCHMARK_DRIVES[name]
    keys = [k for k in table if k != "*" and case.startswith(k)]
    return table[max(keys, key=len)] if keys else table["*"]


@pytest.mark.parametrize("name,case", [(n, c) for n in sorted(BENCHMARK_DRIVES)
                                       for c in CASES], ids=lambda v: str(v))
def test_benchmark_drive_status_per_command(name, case, tmp_path, monkeypatch, capsys):
    """The benchmark drive loads, and each thesis command gives its documented status:
    a refusal in one line naming the field and what to use, nothing written; a sweep
    records every point's refusal."""
    model = ROOT / "models" / name
    assert load_config(model).sections is not None
    monkeypatch.chdir(tmp_path)
    status = main(shlex.split(case) + ["--config", str(model), "--json", "--quiet"])
    out, err = capsys.readouterr()
    expected, word = _benchmark_expected(name, case)
    assert status == expected, err
    if expected == 2:
        lines = err.strip().splitlines()
        assert out == "" and len(lines) == 1, err
        assert lines[0].startswith(f"adcs-mj {case.split()[0]}: error:") and word in lines[0]
        assert len(lines[0]) < 400
        assert list(tmp_path.iterdir()) == [], "a refused command wrote nothing"
    else:
        result = json.loads(out)
        assert result["ok"] == 0 and result["failed_chunks"]
        assert all(word in c["error"] for c in result["failed_chunks"])


def test_every_readme_command_has_a_case():
    covered = {c.split()[0] for c in CASES + OWN_INPUT_CASES}
    missing = _readme_commands() - covered
    assert not missing, f"README commands without a case here: {sorted(missing)}"


def _params():
    for model in MODELS:
        if model.name in BENCHMARK_DRIVES:  # test_benchmark_drive_status_per_command
            continue
        for case in CASES:
            marks = []
            if model.name == "thesis_drive.toml" and not case.startswith("config"):
                marks.append(pytest.mark.slow)
            yield pytest.param(model, case, marks=marks, id=f"{model.stem}:{case}")


def _configs(node):
    """Every recorded configuration (a dict with an ``hda`` section) in a JSON result."""
    if isinstance(node, dict):
        if "hda" in node and isinstance(node["hda"], dict) and "mass_kg" in node["hda"]:
            yield node
        for v in node.values():
            yield from _configs(v)
    elif isinstance(node, list):
        for v in node:
            yield from _configs(v)


@pytest.mark.parametrize(("model", "case"), list(_params()))
def test_readme_command_runs_with_model(model, case, tmp_path, monkeypatch, capsys):
    cfg = load_config(model)
    monkeypatch.chdir(tmp_path)
    status = main(shlex.split(case) + ["--config", str(model), "--json", "--quiet"])
    out, err = capsys.readouterr()
    result = json.loads(out)  # one strict JSON object, nothing else
    expected = 0
    if case.startswith("design"):  # documented: 1 when the targets are not met
        expected = 0 if result["meets_targets"] else 1
    assert status == expected, err
    hda = config_to_dict(cfg)["hda"]
    for rec in _configs(result):
        assert rec["hda"] == hda, f"{case}: recorded a configuration of another drive"
    if case.startswith("config"):
        (tmp_path / "dump.toml").write_text(result["toml"])
        assert load_config(tmp_path / "dump.toml") == cfg


def test_flexible_rational_row_matches_the_state_space_model():
    """The flexible HDA's T31..T36 (from its 6x6 polynomial matrix) against the 18-state
    realisation's frequency response, across both mount and flexible modes."""
    from adcs_mj.analytic import hda_tf_row3, hda_transfer_matrix

    cfg = load_config(ROOT / "models" / "flexible_hda.toml")
    tfs = hda_tf_row3(cfg)
    f = np.array([1.0, 12.5, 35.0, 79.0, 300.0, 540.0, 1000.0, 1650.0, 1750.0, 5000.0])
    T = hda_transfer_matrix(cfg, f)
    s = 2j * np.pi * f
    for j, (name, tf) in enumerate(tfs.items()):
        scale = np.abs(T[:, 2, j]).max()
        assert_allclose(tf(s) / scale, T[:, 2, j] / scale, rtol=0, atol=1e-8, err_msg=name)
        assert tf.den[0] == 1.0 and len(tf.num) <= len(tf.den), name
    # six second-order modes: at most a 12th-order denominator, the mount and flexible
    # poles among its roots
    poles_hz = np.abs(np.roots(tfs["T36"].den)) / (2 * np.pi)
    assert len(tfs["T36"].den) <= 13
    assert np.any(np.abs(poles_hz - 540.1) < 1.0)


def test_score_runs_on_its_benchmark_drive(capsys):
    """``score`` reads the benchmark's own drive file: case 2 within the published table."""
    status = main(shlex.split(OWN_INPUT_CASES[0]) + ["--config", str(ROOT / "models" /
                  "ieej_2022.toml"), "--json", "--quiet"])
    result = json.loads(capsys.readouterr().out)
    assert status == 0
    (case,) = result["cases"]
    assert case["case"] == 2 and abs(case["three_sigma_percent_track"] - 13.17) < 0.03


@pytest.mark.parametrize("model", [m for m in MODELS if m.name not in BENCHMARK_DRIVES
                                   and not load_config(m).hda.flexible.enabled],
                         ids=lambda m: m.stem)
def test_identify_runs_on_measurements_of_a_model(model, tmp_path, monkeypatch, capsys):
    """``identify`` with a model file as its base, fed that drive's own analytic shaker
    response along x: the fitted file loads and gives back the drive's x-axis modes."""
    from adcs_mj.identify.measurements import SHAKER_OUTPUTS, MeasuredFRF
    from adcs_mj.identify.mounts import model_response

    cfg = load_config(model)
    freqs = np.geomspace(5.0, 300.0, 200)
    m0 = MeasuredFRF("x", freqs, tuple(SHAKER_OUTPUTS),
                     np.zeros((len(freqs), len(SHAKER_OUTPUTS)), complex))
    H = model_response(cfg, m0)
    cols, names = [freqs], ["freq_hz"]
    for j, o in enumerate(SHAKER_OUTPUTS):
        cols += [H[:, j].real, H[:, j].imag]
        names += [f"{o}_re", f"{o}_im"]
    monkeypatch.chdir(tmp_path)
    np.savetxt("x.csv", np.column_stack(cols), delimiter=",", header=",".join(names),
               comments="", fmt="%.17g")
    status = main(shlex.split(OWN_INPUT_CASES[1]) + ["--config", str(model), "--json",
                                                       "--quiet"])
    result = json.loads(capsys.readouterr().out)
    assert status == 0
    fitted = load_config(tmp_path / "FIT.toml")
    for k in ("translation_freq_hz", "rotation_freq_hz"):
        assert getattr(fitted.hda, k) == pytest.approx(getattr(cfg.hda, k), rel=1e-3), k
        assert result["fitted"][k] == pytest.approx(getattr(cfg.hda, k), rel=1e-3), k
