"""The benchmark drive file and the state-space controller file: every new field checked,
one-line errors naming the field, the value and what is allowed; the CLI exits 2."""

from __future__ import annotations

import copy
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from adcs_mj.benchmarks.ieej_2022.drive import (
    default_drive_path,
    drive_from_dict,
    load_benchmark_drive,
)
from adcs_mj.controllers.state_space import load_state_space_servo
from adcs_mj.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BASE = default_drive_path().parent


@pytest.fixture(scope="module")
def data():
    with open(default_drive_path(), "rb") as fh:
        return tomllib.load(fh)


def _set(d, path, value):
    keys = path.split("/")
    for k in keys[:-1]:
        d = d[int(k)] if isinstance(d, list) else d[k]
    last = keys[-1]
    if value is _DELETE:
        del d[last]
    elif isinstance(d, list):
        d[int(last)] = value
    else:
        d[last] = value


_DELETE = object()

BAD = [
    ("benchmark/duration_s", 30.0, "benchmark.duration_s", "at most 10 s"),  # memory
    # (where in the TOML, the value, the field the message names, a word it says)
    ("actuator/modes/3/damping_ratio", -0.02, "actuator.modes[3].damping_ratio", ">= 0"),
    ("actuator/modes/0/freq_hz", 5.0, "actuator.modes[0].freq_hz", "rigid-body"),
    ("actuator/modes/2/freq_hz", 0.0, "actuator.modes[2].freq_hz", "rigid-body"),
    ("actuator/modes/4/residue", 0.0, "actuator.modes[4].residue", "!= 0"),
    ("actuator/modes/0/residue", -1.0, "actuator.modes[0].residue", "> 0"),
    ("actuator/modes/1/freq_hz", float("nan"), "actuator.modes[1].freq_hz", "finite"),
    ("actuator/modes/1/mass", 1.0, "actuator.modes[1].mass", "known field"),
    ("actuator/modes", [], "actuator.modes", "non-empty"),
    ("microactuator/modes/0/freq_hz", 0.0, "microactuator.modes[0].freq_hz",
     "no rigid-body term"),
    ("microactuator/modes/2/damping_ratio", -0.1, "microactuator.modes[2].damping_ratio",
     ">= 0"),
    ("microactuator/stroke_limit_m", 0.0, "microactuator.stroke_limit_m", "> 0"),
    ("microactuator/static_gain", -1.0, "microactuator.static_gain", "> 0"),
    ("microactuator/stroke_limit_m", _DELETE, "microactuator.stroke_limit_m", "required"),
    ("servo/kind", "lead_lag", "servo.kind", "state_space"),
    ("servo/sample_rate_hz", 0.0, "servo.sample_rate_hz", "> 0"),
    ("servo/multirate_factor", 3, "servo.plant_substeps", "multiple"),
    ("servo/multirate_factor", 0, "servo.multirate_factor", ">= 1"),
    ("servo/plant_substeps", 2.5, "servo.plant_substeps", "integer"),
    ("servo/track_pitch_m", -5e-8, "servo.track_pitch_m", "> 0"),
    ("servo/controller_file", "missing.npz", "servo.controller_file", "existing file"),
    ("benchmark/score_start_s", 2.0, "benchmark.score_start_s", "before"),
    ("benchmark/score_revolutions", 500, "benchmark.score_revolutions", "at most"),
    ("benchmark/sectors_per_revolution", 400, "benchmark.run_out.file", "400 finite"),
    ("benchmark/rotational_vibration/seed", -1, "benchmark.rotational_vibration.seed",
     ">= 0"),
    ("benchmark/rotational_vibration/pole_hz", 0.0, "benchmark.rotational_vibration.pole_hz",
     "> 0"),
    ("benchmark/fan/modes/5/damping_ratio", 0.0, "benchmark.fan.modes[5].damping_ratio",
     "> 0"),
    ("benchmark/fan/modes/5/seed", 1.5, "benchmark.fan.modes[5].seed", "integer"),
    ("benchmark/cases/1/case", 1, "benchmark.cases[1].case", "not used before"),
    ("benchmark/cases/4/microactuator_gain", 0.0, "benchmark.cases[4].microactuator_gain",
     "> 0"),
    ("benchmark/cases/4/pzt_gain", 1.0, "benchmark.cases[4].pzt_gain", "known field"),
]


@pytest.mark.parametrize("where,value,field,word", BAD, ids=[b[0] for b in BAD])
def test_bad_field_is_one_line_naming_it(data, where, value, field, word):
    d = copy.deepcopy(data)
    _set(d, where, value)
    with pytest.raises(ConfigError) as err:
        drive_from_dict(d, base_dir=BASE)
    msg = str(err.value)
    assert err.value.field == field, msg
    assert "\n" not in msg and word in msg, msg


def test_shipped_drive_has_the_benchmark_facts():
    d = load_benchmark_drive()
    assert d.actuator_modes[0].residue == pytest.approx(3.7976e7)
    assert len(d.actuator_modes) == 16 and len(d.microactuator_modes) == 8
    assert d.servo_period_s == pytest.approx(1 / 50400)
    assert d.fast_period_s == pytest.approx(1 / 50400 / 20)
    assert [c.case for c in d.cases] == list(range(1, 10))
    assert d.fan_seeds == tuple(range(2, 15)) and d.rotational_vibration.seed == 1
    assert d.run_out_m.shape == (420,)


def _write_controller(tmp_path, **changes):
    src = np.load(BASE / "ieej_2022" / "baseline_controller.npz")
    arrays = {k: src[k] for k in src.files}
    for k, v in changes.items():
        if v is None:
            del arrays[k]
        else:
            arrays[k] = v
    path = tmp_path / "ctrl.npz"
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize("key,value,word", [
    ("Cd_vcm_B", np.zeros(9), "Cd_vcm_B = shape (9,)"),
    ("Cd_pzt_C", np.zeros((1, 4)), "Cd_pzt_C = shape (1, 4)"),
    ("Fm_vcm_A", np.zeros((24, 23)), "Fm_vcm_A"),
    ("Cd_vcm_D", np.full((1, 1), np.inf), "non-finite"),
    ("Fm_pzt_D", None, "lacks Fm_pzt_D"),
    ("Cd_xyz_A", np.zeros((1, 1)), "'Cd_xyz_A'"),
])
def test_controller_file_with_wrong_shapes_is_refused(tmp_path, key, value, word):
    path = _write_controller(tmp_path, **{key: value})
    with pytest.raises(ValueError) as err:
        load_state_space_servo(path)
    assert word in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ConfigError) as err:  # through the drive: named as its field
        load_benchmark_drive().servo(path)
    assert err.value.field == "servo.controller_file"


@pytest.mark.parametrize("content,word", [
    (b"", "No data left in file"),                      # an empty file
    (b"not an archive at all", "not an .npz archive"),   # text named .npz
])
def test_an_unreadable_controller_file_is_one_refusal(tmp_path, content, word):
    path = tmp_path / "ctl.npz"
    path.write_bytes(content)
    with pytest.raises(ValueError) as err:
        load_state_space_servo(path)
    assert word in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("value,dtype", [(np.array([["a"]]), "<U1"),
                                         (np.zeros((9, 9), complex), "complex128")])
def test_a_controller_of_text_or_complex_numbers_is_refused(tmp_path, value, dtype):
    path = _write_controller(tmp_path, Cd_vcm_A=value)
    with pytest.raises(ValueError) as err:
        load_state_space_servo(path)
    assert f"'Cd_vcm_A' of dtype {dtype}" in str(err.value) and "real numbers" in str(err.value)


def test_controller_without_multirate_filters_holds_its_output(tmp_path):
    path = _write_controller(tmp_path, Fm_vcm_A=None, Fm_vcm_B=None, Fm_vcm_C=None,
                             Fm_vcm_D=None)
    servo = load_state_space_servo(path)
    assert servo.channel("vcm").multirate is None
    fb = servo.channel("vcm").feedback
    out = servo.outputs_per_period(1e-9)
    # zero state: the first output is the controller's direct term, held twice
    assert np.allclose(out["vcm"], [fb.D[0, 0] * 1e-9] * 2, rtol=1e-15)


def _cli(args):
    from adcs_mj.cli import main

    return main(args)


def test_cli_bad_inputs_exit_2_one_line(tmp_path, capsys):
    assert _cli(["score", "ieej-2022", "--case", "12"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--case = 12" in err[0]
    bad = _write_controller(tmp_path, Cd_vcm_B=np.zeros((8, 1)))
    assert _cli(["score", "ieej-2022", "--case", "2", "--controller", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Cd_vcm_B" in err[0]
    # a drive file with a zero stroke limit, beside copies of the data files
    shutil.copytree(BASE / "ieej_2022", tmp_path / "ieej_2022")
    text = default_drive_path().read_text().replace("stroke_limit_m = 5.0e-8",
                                                    "stroke_limit_m = 0.0")
    cfg = tmp_path / "drive.toml"
    cfg.write_text(text)
    assert _cli(["score", "ieej-2022", "--config", str(cfg), "--case", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "microactuator.stroke_limit_m = 0.0" in err[0]
    assert not list(Path(tmp_path).glob("*.png"))


def test_cli_bad_sensor_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "sensor.toml"
    bad.write_text("[sensor]\nnoise_density_g_rthz = -1\n")
    assert _cli(["score", "ieej-2022", "--case", "2", "--adcs", "accelerometer",
                 "--sensor-config", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sensor.noise_density_g_rthz = -1.0" in err[0]


@pytest.mark.parametrize("args,word", [
    (["--adcs", "off", "--sensor-config", "EMPTY"],
     "is not allowed: expected given with --adcs accelerometer only"),
    (["--adcs", "accelerometer", "--sensor-config", "EMPTY"], "a drive file with a [sensor]"),
    (["--adcs", "accelerometer", "--sensor-config", "NOPE"], "--sensor-config = "),
])
def test_cli_sensor_file_refusals_name_the_option(tmp_path, capsys, args, word):
    (tmp_path / "empty.toml").write_text("# no sensor here\n")
    args = [str(tmp_path / "empty.toml") if a == "EMPTY" else
            str(tmp_path / "nope.toml") if a == "NOPE" else a for a in args]
    assert _cli(["score", "ieej-2022", "--case", "2", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0], err


def test_cli_unstable_controller_is_reported_not_simulated(tmp_path, capsys):
    # a VCM controller of 30x the gain: the loop's period map has |z| > 1
    import json

    src = np.load(BASE / "ieej_2022" / "baseline_controller.npz")
    path = _write_controller(tmp_path, Cd_vcm_C=30 * src["Cd_vcm_C"],
                             Cd_vcm_D=30 * src["Cd_vcm_D"])
    assert _cli(["score", "ieej-2022", "--case", "2", "--controller", str(path),
                 "--json", "--quiet"]) == 1
    rec = json.loads(capsys.readouterr().out)
    case = rec["cases"][0]
    assert case["stable"] is False and case["spectral_radius"] > 1.0
    assert case["three_sigma_percent_track"] is None and not case["pzt_stroke_ok"]
    assert rec["worst_case"] == 2 and rec["worst_three_sigma_percent_track"] is None
    assert rec["all_stable"] is False
    # the linear loop the engine would run does diverge: the radius tells the truth
    from adcs_mj.benchmarks.ieej_2022.engine import Excitation, simulate_linear
    from adcs_mj.benchmarks.ieej_2022.score import case_loop
    from adcs_mj.errors import SimulationDiverged

    drive = load_benchmark_drive()
    loop = case_loop(drive, drive.case(2), drive.servo(path))
    with pytest.raises(SimulationDiverged, match="unstable"):
        simulate_linear(loop, 20 * 20000, {"rro": Excitation(rro_m=drive.run_out_m)})


def test_a_thesis_drive_file_is_not_a_benchmark_drive(capsys):
    assert _cli(["score", "ieej-2022", "--config", str(BASE / "thesis_drive.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "benchmark drive file" in err[0] and len(err[0]) < 300
