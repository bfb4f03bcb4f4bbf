"""Issue 18's sections read by the thesis loader (adcs_mj.config_sections).

``load_config`` reads ``[[actuator.modes]]``, ``[microactuator]``, the multirate
``[servo]`` fields and ``[benchmark]`` with the validation the benchmark's own loader
runs (one function, so the two agree field by field), keeps them out of the thesis
fields, and the thesis models refuse a drive that has them in one line naming the
first and ``adcs-mj score ieej-2022``. A file without them is the thesis drive as
before (the golden runs and the rest of the suite hold that).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from adcs_mj.benchmarks.ieej_2022.drive import load_benchmark_drive
from adcs_mj.config import config_to_dict, default_config, load_config
from adcs_mj.errors import ConfigError
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]
IEEJ = ROOT / "models" / "ieej_2022.toml"
TEXT = IEEJ.read_text()


def test_the_benchmark_drive_loads_with_the_benchmark_loaders_values():
    cfg = load_config(IEEJ)
    bench = load_benchmark_drive(IEEJ)
    s = cfg.sections
    assert s.actuator_modes == bench.actuator_modes and len(s.actuator_modes) == 16
    assert s.microactuator_modes == bench.microactuator_modes
    assert (s.microactuator_static_gain, s.stroke_limit_m) == (1.0, 5.0e-8)
    assert (s.multirate_factor, s.plant_substeps, s.track_pitch_m) == (2, 20, 5.2697e-8)
    assert s.cases == tuple(vars(c) for c in bench.cases) and len(s.cases) == 9
    np.testing.assert_array_equal(np.array(s.run_out_m), bench.run_out_m)
    assert s.rotational_vibration == vars(bench.rotational_vibration)
    # the thesis fields the file sets: the servo's rate and kind; h = Ts / Mr_p
    assert cfg.servo.sample_rate_hz == 50400.0 and cfg.servo.kind == "state_space"
    assert cfg.servo.controller_file == str(bench.controller_file.resolve())
    assert cfg.simulation.timestep_s == 1.0 / (50400.0 * 20)
    assert cfg.steps_per_sample == 20
    assert s.present() == ("actuator.modes", "microactuator", "servo.multirate_factor",
                           "servo.plant_substeps", "servo.track_pitch_m", "benchmark")


def test_a_file_without_the_sections_has_none():
    assert default_config().sections is None
    assert load_config(ROOT / "models" / "flexible_hda.toml").sections is None


def _write(tmp_path, text):
    (tmp_path / "ieej_2022").mkdir(exist_ok=True)
    for f in (ROOT / "models" / "ieej_2022").iterdir():
        (tmp_path / "ieej_2022" / f.name).write_bytes(f.read_bytes())
    path = tmp_path / "drive.toml"
    path.write_text(text)
    return path


def _first_mode_row(text, field, value):
    """Set ``field`` of the second [[actuator.modes]] row."""
    rows = text.split("[[actuator.modes]]")
    rows[2] = re.sub(rf"{field} = [^\n]*", f"{field} = {value}", rows[2], count=1)
    return "[[actuator.modes]]".join(rows)


@pytest.mark.parametrize("edit,field,words", [
    (lambda t: _first_mode_row(t, "damping_ratio", "-0.02"), "actuator.modes[1].damping_ratio",
     ">= 0"),
    (lambda t: t.replace("freq_hz = 0.0\ndamping_ratio = 0.0\nresidue = 37976000.0",
                         "freq_hz = 10.0\ndamping_ratio = 0.0\nresidue = 37976000.0"),
     "actuator.modes[0].freq_hz", "rigid-body term"),
    (lambda t: t.replace("stroke_limit_m = 5.0e-8", "stroke_limit_m = 0.0"),
     "microactuator.stroke_limit_m", "> 0"),
    (lambda t: t.replace("plant_substeps = 20", "plant_substeps = 21"),
     "servo.plant_substeps", "a multiple of servo.multirate_factor"),
    (lambda t: t.replace("track_pitch_m = 5.2697e-8", "track_pitch_m = -1.0"),
     "servo.track_pitch_m", "> 0"),
    (lambda t: t.replace("duration_s = 1.1", "duration_s = 100.0"),
     "benchmark.duration_s", "at most 10 s"),
])
def test_a_bad_section_is_one_line_from_both_loaders(tmp_path, edit, field, words):
    path = _write(tmp_path, edit(TEXT))
    errors = []
    for loader in (load_config, load_benchmark_drive):
        with pytest.raises(ConfigError) as info:
            loader(path)
        msg = str(info.value)
        assert info.value.field == field and words in msg and "\n" not in msg
        errors.append(msg)
    assert errors[0] == errors[1], "one validation: the same refusal from both loaders"


def test_a_thesis_file_with_only_a_modal_table_loads_and_is_refused_by_the_models(tmp_path):
    rows = TEXT.split("[microactuator]")[0]  # [actuator] and its [[actuator.modes]]
    cfg = load_config(_write(tmp_path, rows))
    assert cfg.sections.present() == ("actuator.modes",)
    assert cfg.servo == default_config().servo  # nothing else of the thesis drive moves
    for run in (lambda: Simulator(cfg, scenarios.vibration("x", 80.0, 0.5, duration_s=0.01)),
                lambda: __import__("adcs_mj.analytic", fromlist=["x"]).plant_matrices(cfg)):
        with pytest.raises(ConfigError) as info:
            run()
        assert info.value.field == "actuator.modes"
        assert "adcs-mj score ieej-2022" in str(info.value)


def test_the_tables_of_a_drive_are_not_recorded_as_thesis_fields():
    rec = config_to_dict(load_config(IEEJ))
    assert "microactuator" not in rec and "benchmark" not in rec
    assert "modes" not in rec["actuator"] and "plant_substeps" not in rec["servo"]


def test_a_table_given_as_a_mapping_names_the_reader_that_parses_it():
    from adcs_mj.config import config_from_dict

    for data, field in (({"microactuator": {"static_gain": 1.0}}, "microactuator"),
                        ({"actuator": {"modes": []}}, "actuator.modes"),
                        ({"servo": {"plant_substeps": 20}}, "servo.plant_substeps")):
        with pytest.raises(ConfigError) as info:
            config_from_dict(data)
        assert info.value.field == field and "load_config(FILE)" in str(info.value)
