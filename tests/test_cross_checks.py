"""Issue 21, class 5: a check between two fields names the field the user set.

Each row starts from a valid drive (``base``: overrides of the thesis drive), changes
ONE field (``change``) so that a check tying it to another field fails, and states
which field the check raises on (``check``). The refusal must name the changed field
first (``set_by``), then the check's own message, unchanged. The last rows change
both fields, or the check's own field: the message is the check's alone.
"""

from __future__ import annotations

import pytest
from test_bad_inputs import _error_line, _run, workdir  # noqa: F401 - the fixture

from adcs_mj.config import default_config, load_config, with_overrides
from adcs_mj.errors import ConfigError

ANALOG = {"adcs.path": "analog"}

#: (base overrides, the one change, the field the check raises on)
ROWS = [
    ({}, {"hda.mass_kg": 1e-30}, "actuator.mass_kg"),
    ({}, {"hda.com_x_m": 0.05}, "hda.inertia_kg_m2"),
    ({}, {"servo.sample_rate_hz": 30000.0}, "simulation.timestep_s"),
    ({}, {"adcs.supervisor_worse_ratio": 0.5}, "adcs.supervisor_better_ratio"),
    ({"hda.translation_freq_hz": 2000.0, "hda.rotation_freq_hz": 2500.0},
     {"simulation.timestep_s": 5e-5}, "hda.translation_freq_hz"),
    ({**ANALOG, "actuator.current_loop_bandwidth_hz": 2000.0}, {"adcs.path": "decoupled"},
     "actuator.current_loop_bandwidth_hz"),
    ({"sensor.delay_s": 1e-5}, ANALOG, "sensor.delay_s"),
    ({}, {"sensor.adc_bits": 12.0}, "sensor.adc_range_g"),
    ({"snubber.mode": "on"}, {"snubber.lever_arm_m": 1.0}, "snubber.stiffness_n_per_m"),
    ({"snubber.mode": "on"}, {"simulation.timestep_s": 5e-5}, "snubber.stiffness_n_per_m"),
    ({"hda.flexible.enabled": True}, {"hda.mass_kg": 1.0}, "hda.flexible.mass_kg"),
    ({"hda.flexible.enabled": True}, {"actuator.mass_kg": 1.5}, "hda.flexible.mass_kg"),
    ({"adcs.supervisor": "on"}, {"adcs.path": "decoupled"}, "adcs.supervisor"),
    ({"adcs.compensator_num": [1.0, 0.5], "adcs.compensator_den": [1.0, 0.2]},
     {"adcs.compensator_den": [1.0]}, "adcs.compensator_num"),
    ({"sensor.delay_s": 1e-5}, {"simulation.timestep_s": 2.5e-5}, "sensor.delay_s"),
    ({}, {"sensor.delay_s": 0.0, "servo.sample_rate_hz": 4000.0, "sensor.adc_bits": 0.0},
     None),  # valid: a control row, nothing refused
]


def _refusal(base, change) -> ConfigError:
    cfg = with_overrides(default_config(), base) if base else default_config()
    with pytest.raises(ConfigError) as info:
        with_overrides(cfg, change)
    return info.value


@pytest.mark.parametrize("base,change,check", ROWS, ids=[str(i) for i in range(len(ROWS))])
def test_the_refusal_names_the_field_that_was_changed(base, change, check):
    if check is None:
        cfg = with_overrides(with_overrides(default_config(), base), change)
        assert cfg.servo.sample_rate_hz == 4000.0
        return
    err = _refusal(base, change)
    (name, value), = change.items()
    assert err.field == check  # the check itself is unchanged
    assert err.set_by == (name, value)
    own = f"{check} = {err.value!r} is not allowed: expected {err.allowed}"
    assert str(err) == f"{name} = {value!r} conflicts with {check} (not set here): {own}"


def test_enough_rows():
    assert len({r[2] for r in ROWS if r[2]}) >= 10


@pytest.mark.parametrize("change", [
    {"hda.mass_kg": 1e-30, "actuator.mass_kg": 0.03 * 2},  # both changed
    {"actuator.mass_kg": 3.0},  # the check's own field
])
def test_when_the_checked_field_was_set_the_message_is_the_checks_own(change):
    err = _refusal({}, change)
    assert err.field == "actuator.mass_kg" and err.set_by is None
    assert str(err).startswith(f"actuator.mass_kg = {change['actuator.mass_kg']!r} is not "
                               "allowed: expected < hda.mass_kg")


def test_a_file_that_copies_the_shipped_drive_blames_the_value_it_changed(tmp_path):
    """Every field present, one changed: the changed one is named (``load_config``)."""
    from adcs_mj.config import _shipped_toml

    text = _shipped_toml().read_text().replace("mass_kg = 2.54", "mass_kg = 1e-30", 1)
    assert "1e-30" in text
    (tmp_path / "d.toml").write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(tmp_path / "d.toml")
    assert info.value.set_by == ("hda.mass_kg", 1e-30)


TINY = ("hda.mass_kg = 1e-30 conflicts with actuator.mass_kg (not set here): "
        "actuator.mass_kg = 0.03 is not allowed: expected < hda.mass_kg = 1e-30")
#: (command line, the start of its error after "adcs-mj CMD: error: ")
COMMANDS = [
    ("analyze --config tiny.toml", TINY),
    ("config --dump --config tiny.toml", TINY),
    ("simulate vibration --config tiny.toml", TINY),
    ("sweep --scenario vibration --grid hda.mass_kg=1e-30,1 --out sw", TINY),
    ("simulate vibration --config com.toml",
     "hda.com_x_m = 0.05 conflicts with hda.inertia_kg_m2 (not set here)"),
    ("analyze --config bits.toml",
     "sensor.adc_bits = 12.0 conflicts with sensor.adc_range_g (not set here)"),
    # a flag's field: the flag is named (the file only turns the stops on)
    ("simulate shock --timestep 5e-5 --config snub.toml",
     "--timestep = 5e-05 is not allowed: expected a value for which "
     "snubber.stiffness_n_per_m = 10000000.0 is a stop whose contact rings below 1000 Hz"),
]


@pytest.mark.parametrize("line,start", COMMANDS, ids=[c[0] for c in COMMANDS])
def test_the_command_line_names_the_field_of_the_file(line, start, workdir, capsys):  # noqa: F811
    import shlex

    from test_bad_inputs import _tree

    (workdir / "tiny.toml").write_text("[hda]\nmass_kg = 1e-30\n")
    (workdir / "com.toml").write_text("[hda]\ncom_x_m = 0.05\n")
    (workdir / "bits.toml").write_text("[sensor]\nadc_bits = 12\n")
    (workdir / "snub.toml").write_text("[snubber]\nmode = \"on\"\n")
    before = _tree(workdir)
    code, out, err = _run(shlex.split(line) + ["--quiet"], capsys)
    assert code == 2 and out == ""
    cmd = line.split()[0]
    assert _error_line(err).startswith(f"adcs-mj {cmd}: error: {start}"), err
    assert _tree(workdir) == before


def test_the_refusal_survives_a_worker_process():
    import pickle

    err = _refusal({}, {"hda.mass_kg": 1e-30})
    back = pickle.loads(pickle.dumps(err))
    assert (str(back), back.set_by, back.related) == (str(err), err.set_by, err.related)
