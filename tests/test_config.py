"""Drive configuration: every validation error of adcs_mj/config.py, from a table."""

from __future__ import annotations

import math
import re

import pytest

from adcs_mj.config import (
    _POSITIVE,
    _UNIT_INTERVAL,
    DriveConfig,
    config_fields,
    config_from_dict,
    config_to_dict,
    default_config,
    load_config,
    with_overrides,
)
from adcs_mj.errors import ConfigError


def _msg(field: str, value, allowed: str = "") -> str:
    """The start of ConfigError's message, as a regular expression."""
    return re.escape(f"{field} = {value!r} is not allowed: expected {allowed}")


# (nested TOML-like data, expected message pattern)
TABLE = [
    # structure
    ({"hdaa": {"mass_kg": 2.0}}, _msg("hdaa", {"mass_kg": 2.0}, "a known section")),
    ({"hda": 3.0}, _msg("hda", 3.0, "a table of fields")),
    ({"hda": {"mass": 2.0}}, _msg("hda.mass", 2.0, "a known field of [hda]")),
    ({"sensor": {"gain": 1.0}}, _msg("sensor.gain", 1.0, "a known field of [sensor]")),
    # types
    ({"hda": {"mass_kg": "2.54"}}, _msg("hda.mass_kg", "2.54", "a number")),
    ({"hda": {"mass_kg": True}}, _msg("hda.mass_kg", True, "a number")),
    ({"servo": {"detent_gain": False}}, _msg("servo.detent_gain", False, "a number")),
    ({"hda": {"com_x_m": [0.0]}}, _msg("hda.com_x_m", [0.0], "a number")),
    ({"sensor": {"filter": 200}}, _msg("sensor.filter", 200, "one of ['none', 'lp200'")),
    ({"sensor": {"filter": True}}, _msg("sensor.filter", True, "one of")),
    ({"servo": {"detent_lead_num": 0.6}}, _msg("servo.detent_lead_num", 0.6,
                                               "a non-empty list of finite numbers")),
    ({"servo": {"detent_lead_num": []}}, _msg("servo.detent_lead_num", [], "a non-empty list")),
    ({"servo": {"detent_lead_num": [0.6, "x"]}}, _msg("servo.detent_lead_num[1]", "x",
                                                      "a number")),
    ({"servo": {"detent_lead_den": [1.0, True]}}, _msg("servo.detent_lead_den[1]", True,
                                                       "a number")),
    # non-finite
    ({"hda": {"mass_kg": math.inf}}, _msg("hda.mass_kg", math.inf, "a finite number")),
    ({"hda": {"com_y_m": math.nan}}, r"hda\.com_y_m = nan is not allowed: expected a finite"),
    ({"servo": {"detent_lead_den": [1.0, -math.inf]}},
     _msg("servo.detent_lead_den[1]", -math.inf, "a finite number")),
    # choices
    ({"hda": {"frequency_convention": "exact"}},
     _msg("hda.frequency_convention", "exact", "one of ['damped', 'natural', 'modal']")),
    ({"sensor": {"filter": "lp300"}}, _msg("sensor.filter", "lp300",
                                           "one of ['none', 'lp200', 'lp400']")),
    ({"simulation": {"integrator": "rk4"}}, _msg("simulation.integrator", "rk4", "one of")),
    # coupling, inertia, arm mass
    ({"hda": {"stiffness_coupling": 1.0}}, _msg("hda.stiffness_coupling", 1.0, "|c| < 1")),
    ({"hda": {"stiffness_coupling": -1.5}}, _msg("hda.stiffness_coupling", -1.5, "|c| < 1")),
    ({"hda": {"damping_coupling": -1.0}}, _msg("hda.damping_coupling", -1.0, "|c| < 1")),
    ({"hda": {"inertia_kg_m2": 1.27e-4}}, _msg("hda.inertia_kg_m2", 1.27e-4,
                                               "> mass_kg * |com|^2 = 0.000127 kg m^2")),
    ({"hda": {"com_x_m": 0.05, "com_y_m": 0.0}}, _msg("hda.inertia_kg_m2", 9.34e-4,
                                                      "> mass_kg * |com|^2")),
    ({"actuator": {"mass_kg": 2.54}}, _msg("actuator.mass_kg", 2.54, "< hda.mass_kg = 2.54")),
    # lead compensator
    ({"servo": {"detent_lead_num": [1.0, 2.0, 3.0]}},
     _msg("servo.detent_lead_num", [1.0, 2.0, 3.0], "a proper lead compensator")),
    ({"servo": {"detent_lead_den": [0.0, 4628.9]}},
     _msg("servo.detent_lead_den", [0.0, 4628.9], "a non-zero leading coefficient")),
    # sampling
    ({"servo": {"sample_rate_hz": 3999.0}}, _msg("servo.sample_rate_hz", 3999.0, ">= 4000 Hz")),
    ({"simulation": {"timestep_s": 3e-5}}, _msg("simulation.timestep_s", 3e-5,
                                                "a whole fraction of the servo sample period")),
    ({"simulation": {"timestep_s": 1e-4}}, _msg("simulation.timestep_s", 1e-4,
                                                "a whole fraction")),
    # sensor
    ({"sensor": {"gain_error": -1.0}}, _msg("sensor.gain_error", -1.0, "a relative error > -1")),
    ({"sensor": {"noise_rms_g": -0.001}}, _msg("sensor.noise_rms_g", -0.001, "a number >= 0")),
]


@pytest.mark.parametrize("data,match", TABLE, ids=[str(i) for i in range(len(TABLE))])
def test_validation_table(data, match):
    with pytest.raises(ConfigError, match=match):
        config_from_dict(data)


@pytest.mark.parametrize("name", sorted(_POSITIVE))
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_fields(name, value):
    sec, key = name.split(".")
    with pytest.raises(ConfigError, match=_msg(name, value, "a finite number > 0")):
        config_from_dict({sec: {key: value}})


@pytest.mark.parametrize("name", sorted(_UNIT_INTERVAL))
@pytest.mark.parametrize("value", [0.0, 1.0, 1.5, -0.2])
def test_ratios_outside_the_open_unit_interval(name, value):
    sec, key = name.split(".")
    allowed = "a number in the open interval (0, 1)"
    with pytest.raises(ConfigError, match=_msg(name, value, allowed)):
        config_from_dict({sec: {key: value}})


def test_positive_set_covers_the_physical_quantities():
    must = {"hda.mass_kg", "hda.inertia_kg_m2", "hda.translation_freq_hz",
            "hda.rotation_freq_hz", "actuator.inertia_kg_m2",
            "actuator.torque_constant_n_m_per_a", "servo.detent_gain",
            "servo.seek_gain_a_per_rad_s", "sensor.gain_v_per_rad_s2"}
    assert must <= _POSITIVE
    assert _POSITIVE <= set(config_fields())


def test_error_is_a_value_error_with_fields():
    with pytest.raises(ValueError) as info:
        config_from_dict({"hda": {"mass_kg": -2.0}})
    err = info.value
    assert isinstance(err, ConfigError)
    assert (err.field, err.value, err.allowed) == ("hda.mass_kg", -2.0, "a finite number > 0")


def test_top_level_must_be_a_table():
    with pytest.raises(ConfigError, match=re.escape("<config> = [1] is not allowed")):
        config_from_dict([1])


def test_with_overrides_errors_and_success():
    cfg = DriveConfig()
    with pytest.raises(ConfigError, match="mass_kg = 2.0 is not allowed: expected a dotted"):
        with_overrides(cfg, {"mass_kg": 2.0})
    with pytest.raises(ConfigError, match=_msg("hda.mass_kg", 0.0, "a finite number > 0")):
        with_overrides(cfg, {"hda.mass_kg": 0.0})
    new = with_overrides(cfg, {"hda.mass_kg": 2.6, "sensor.filter": "lp400",
                               "servo.detent_lead_num": [0.5, 800]})
    assert new.hda.mass_kg == 2.6 and new.sensor.filter == "lp400"
    assert new.servo.detent_lead_num == (0.5, 800.0)
    assert cfg.hda.mass_kg == 2.54, "the original is unchanged (frozen)"


def test_ints_become_floats_and_untouched_fields_keep_defaults():
    cfg = config_from_dict({"hda": {"mass_kg": 3}})
    assert cfg.hda.mass_kg == 3.0 and isinstance(cfg.hda.mass_kg, float)
    assert cfg.hda.inertia_kg_m2 == DriveConfig().hda.inertia_kg_m2


def test_direct_construction_is_validated_too():
    from adcs_mj.config import HDAConfig, ServoConfig

    with pytest.raises(ConfigError, match="hda.rotation_damping_ratio"):
        DriveConfig(hda=HDAConfig(rotation_damping_ratio=1.2))
    # Empty coefficient tuples used to escape as an IndexError.
    with pytest.raises(ConfigError, match=_msg("servo.detent_lead_num", [], "a non-empty list")):
        DriveConfig(servo=ServoConfig(detent_lead_num=(), detent_lead_den=()))
    with pytest.raises(ConfigError, match=_msg("hda.mass_kg", "2", "a number")):
        DriveConfig(hda=HDAConfig(mass_kg="2"))


def test_shipped_toml_equals_the_defaults_and_round_trips():
    assert default_config() == DriveConfig()
    assert config_from_dict(config_to_dict(DriveConfig())) == DriveConfig()
    # the ideal current loop (inf, the default) is left out of the dict: no strict-JSON form
    assert set(config_fields()) - {"actuator.current_loop_bandwidth_hz"} == {
        f"{s}.{k}" for s, t in config_to_dict(DriveConfig()).items() for k in t}
    finite = with_overrides(DriveConfig(), {"adcs.path": "analog",
                                            "actuator.current_loop_bandwidth_hz": 1e4})
    assert set(config_fields()) == {f"{s}.{k}" for s, t in config_to_dict(finite).items()
                                    for k in t}


@pytest.mark.parametrize("content,match", [
    (b"[hda\nmass_kg = 2\n", "expected valid TOML"),
    (b"\xff\xfe not utf-8", "expected valid TOML"),
    (b"[hda]\nmass_kg = inf\n", _msg("hda.mass_kg", math.inf, "a finite number")),
    (b"[hda]\nmass_kg = -2.54\n", _msg("hda.mass_kg", -2.54, "a finite number > 0")),
    (b"[servo]\nsample_rate_hz = 20000.0\nbogus = 1\n", "servo.bogus = 1 is not allowed"),
])
def test_load_config_file_errors(tmp_path, content, match):
    p = tmp_path / "drive.toml"
    p.write_bytes(content)
    with pytest.raises(ConfigError, match=match):
        load_config(p)


def test_load_config_missing_file(tmp_path):
    with pytest.raises(ConfigError, match=r"--config = .*nope\.toml.* a readable TOML file"):
        load_config(tmp_path / "nope.toml")


def test_derived_quantities():
    cfg = DriveConfig()
    assert cfg.steps_per_sample == 5
    assert cfg.servo.sample_period_s == pytest.approx(5e-5, rel=1e-15)
    nat = with_overrides(cfg, {"hda.frequency_convention": "natural"})
    assert nat.hda.rotation_omega_rad_s == pytest.approx(
        2 * math.pi * 75.0 / math.sqrt(1 - 0.225**2), rel=1e-15)
    assert with_overrides(cfg, {"simulation.timestep_s": 5e-5}).steps_per_sample == 1
