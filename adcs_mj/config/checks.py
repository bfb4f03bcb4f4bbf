"""The configuration's checks: field types, ranges and the rules that tie fields together.

:func:`_coerce` turns a TOML value into a field's type; :func:`_validate` checks a whole
:class:`~adcs_mj.config.DriveConfig` when it is made (every range, then every
cross-field rule), raising :class:`~adcs_mj.errors.ConfigError` naming the first field
that fails. The ranges declared here are what ``docs/ranges.md`` shows
(:mod:`adcs_mj.field_ranges`). Nothing here imports the dataclasses: they call in.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import fields
from typing import TYPE_CHECKING, Any

from adcs_mj import config_servo  # servo.kind, servo.controller_file
from adcs_mj.adcs_paths import PATH_NAMES, path_strategy  # the registered paths (a live view)
from adcs_mj.errors import ConfigError
from adcs_mj.filter_value import FILTER_NAMES

if TYPE_CHECKING:
    from adcs_mj.config.sections import AdcsConfig, DriveConfig


#: Most physics steps per servo sample (1e5: h >= 5e-10 s at 20 kHz). The sampled
#: analytic model composes them one by one and MuJoCo takes each: 1e-12 s hung at load.
MAX_STEPS_PER_SAMPLE = 100_000
#: Longest ``sensor.delay_s``, servo periods (10 ms at 20 kHz; an ADC's conversion and
#: transfer take a fraction of one). A delay line of ``delay_s / T`` states is built.
MAX_DELAY_PERIODS = 200

#: The nested table ``[hda.flexible]``: dotted names ``hda.flexible.<field>``.
_FLEX = "hda.flexible"

_CHOICES = {
    "hda.frequency_convention": ("damped", "natural", "modal"),
    "hda.flexible.carries": ("arm", "sensors"),
    "sensor.filter": FILTER_NAMES,
    "simulation.integrator": ("Euler", "implicitfast", "implicit", "RK4"),
    "adcs.path": PATH_NAMES,
    "adcs.supervisor": ("off", "on"),
    "snubber.mode": ("off", "on"),
}

#: Fields that must be strictly positive.
_POSITIVE = {
    "hda.mass_kg", "hda.inertia_kg_m2", "hda.translation_freq_hz", "hda.rotation_freq_hz",
    "actuator.inertia_kg_m2", "actuator.torque_constant_n_m_per_a",
    "actuator.amplifier_a_per_v", "actuator.mass_kg",
    "servo.sample_rate_hz", "servo.tracks_per_rad", "servo.detent_gain",
    "servo.seek_gain_a_per_rad_s", "servo.current_limit_a", "servo.coast_velocity_rad_s",
    "servo.detent_switch_tracks",
    "sensor.gain_v_per_rad_s2", "sensor.separation_m",
    "frame.mass_kg", "frame.inertia_kg_m2", "simulation.timestep_s",
    "snubber.gap_m", "snubber.stiffness_n_per_m", "snubber.lever_arm_m",
    "adcs.supervisor_common_bound_g",
    "adcs.supervisor_angular_bound_rad_s2", "adcs.supervisor_frozen_s",
    "adcs.supervisor_motion_g", "adcs.supervisor_window_s", "adcs.supervisor_worse_ratio",
    "adcs.supervisor_jump_g", "adcs.supervisor_feed_error",
    "adcs.supervisor_settle_s",
    "adcs.supervisor_better_ratio", "adcs.supervisor_pes_floor_tracks",
    "adcs.supervisor_hold_s", "adcs.supervisor_fade_out_s", "adcs.supervisor_fade_in_s",
    "adcs.supervisor_reaction_error", "adcs.supervisor_reaction_floor_rad_s2",
    "adcs.supervisor_fade_out_slow_s",
}

#: Fields that are ratios in the open interval (0, 1).
_UNIT_INTERVAL = {
    "hda.translation_damping_ratio", "hda.rotation_damping_ratio",
    "servo.seek_decel_fraction", "sensor.filter_damping_ratio",
    # a share of the sensor's range, a correlation coefficient: above 1 they never fire
    "adcs.supervisor_rail_fraction", "adcs.supervisor_correlation",
}

#: The same two kinds of field in the nested table ``[hda.flexible]`` (kept apart: the
#: flat sets above hold ``section.field`` names only).
_FLEX_POSITIVE = {"hda.flexible.mass_kg", "hda.flexible.inertia_kg_m2",
                  "hda.flexible.rotation_freq_hz", "hda.flexible.translation_freq_hz"}
_FLEX_UNIT_INTERVAL = {"hda.flexible.rotation_damping_ratio",
                       "hda.flexible.translation_damping_ratio"}

#: Lowest servo rate accepted: ten times the ~400 Hz position-loop bandwidth.
MIN_SAMPLE_RATE_HZ = 4000.0


def _check_number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(name, value, "a number")
    if not math.isfinite(value):
        raise ConfigError(name, value, "a finite number")
    return float(value)


#: The one field that may be infinite (an ideal current source); JSON writes it as null.
_MAY_BE_INF = "actuator.current_loop_bandwidth_hz"
_BANDWIDTH_ALLOWED = "a bandwidth in Hz > 0, or inf (an ideal current source)"


#: The list of tables ``[[sensor.faults]]`` (adcs_mj.fault_table checks its rows).
_FAULTS = "sensor.faults"


def _coerce(name: str, default: Any, value: Any) -> Any:
    """Convert a TOML value to the type of the field's default, or raise ConfigError."""
    if name in config_servo.FIELDS:
        return config_servo.coerce(name, value)
    if name == _FAULTS:
        from adcs_mj.fault_table import faults_from_value

        return faults_from_value(value)
    if name == _MAY_BE_INF:
        if value is None:  # strict JSON's form of inf (adcs_mj.jsonio)
            return math.inf
        if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "infinity"):
            return math.inf
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or math.isnan(value) or not value > 0:
            raise ConfigError(name, value, _BANDWIDTH_ALLOWED)
        return float(value)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(name, value, "true or false")
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(name, value, f"one of {list(_CHOICES.get(name, ()))}")
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) == 0:
            raise ConfigError(name, value, "a non-empty list of finite numbers")
        return tuple(_check_number(f"{name}[{i}]", v) for i, v in enumerate(value))
    return _check_number(name, value)


def _validate(cfg: DriveConfig) -> None:
    """Check every range and cross-field constraint; raise ConfigError on the first failure."""
    # the sections in DriveConfig's order (the order of adcs_mj.config.sections._SECTIONS)
    parts = [(f.name, getattr(cfg, f.name)) for f in fields(cfg)
             if f.name not in ("sections", "sensor_terms")]  # issue 18's; the plug-ins
    parts += [(_FLEX, cfg.hda.flexible)]
    for sec, part in parts:
        if not dataclasses.is_dataclass(part):
            raise ConfigError(sec, part, "a table of fields")
        for f in fields(part):
            name = f"{sec}.{f.name}"
            v = getattr(part, f.name)
            if name == _FLEX or name in config_servo.FIELDS:
                continue  # checked as its own table; by config_servo.validate
            if name == _FAULTS:
                if v != ():
                    _coerce(name, (), v)  # each row, naming sensor.faults[i].field
                continue
            if isinstance(f.default, bool):
                if not isinstance(v, bool):
                    raise ConfigError(name, v, "true or false")
                continue
            if name in _CHOICES:
                if v not in _CHOICES[name]:
                    raise ConfigError(name, v, f"one of {list(_CHOICES[name])}")
                continue
            if isinstance(v, tuple):
                if len(v) == 0:  # direct construction bypasses _coerce's check
                    raise ConfigError(name, list(v), "a non-empty list of finite numbers")
                for i, x in enumerate(v):
                    _check_number(f"{name}[{i}]", x)
                continue
            if name == _MAY_BE_INF:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                    raise ConfigError(name, v, _BANDWIDTH_ALLOWED)
                continue
            _check_number(name, v)
            if name in _POSITIVE | _FLEX_POSITIVE and not v > 0:
                raise ConfigError(name, v, "a finite number > 0")
            if name in _UNIT_INTERVAL | _FLEX_UNIT_INTERVAL and not 0 < v < 1:
                raise ConfigError(name, v, "a number in the open interval (0, 1)")

    h = cfg.hda
    # K and B have x-y blocks [[k, -c k], [-c k, k]]: positive definite iff |c| < 1.
    for name, c, what in (
        ("hda.stiffness_coupling", h.stiffness_coupling, "K"),
        ("hda.damping_coupling", h.damping_coupling, "B"),
    ):
        if not -1 < c < 1:
            raise ConfigError(name, c,
                              f"|c| < 1 so that the mount matrix {what} is positive definite")
    r2 = h.com_x_m**2 + h.com_y_m**2
    if not h.inertia_kg_m2 > h.mass_kg * r2:
        raise ConfigError(
            "hda.inertia_kg_m2", h.inertia_kg_m2,
            f"> mass_kg * |com|^2 = {h.mass_kg * r2:.6g} kg m^2 "
            "(the inertia about the mount centre includes the CoM's parallel-axis term)",
            related=("hda.mass_kg", "hda.com_x_m", "hda.com_y_m"),
        )
    if h.frequency_convention == "modal":
        h.translation_stiffness_n_per_m  # noqa: B018 - solve now: fail at load, not later
    if h.flexible.enabled:
        _validate_flexible(cfg)
    a = cfg.actuator
    if not a.mass_kg < h.mass_kg:
        raise ConfigError("actuator.mass_kg", a.mass_kg,
                          f"< hda.mass_kg = {h.mass_kg} (the arm is part of the HDA)",
                          related=("hda.mass_kg",))
    s = cfg.servo
    if len(s.detent_lead_den) < len(s.detent_lead_num):
        raise ConfigError("servo.detent_lead_num", list(s.detent_lead_num),
                          "a proper lead compensator: no more numerator than denominator "
                          "coefficients", related=("servo.detent_lead_den",))
    if s.detent_lead_den[0] == 0:
        raise ConfigError("servo.detent_lead_den", list(s.detent_lead_den),
                          "a non-zero leading coefficient")
    if s.sample_rate_hz < MIN_SAMPLE_RATE_HZ:
        raise ConfigError(
            "servo.sample_rate_hz", s.sample_rate_hz,
            f">= {MIN_SAMPLE_RATE_HZ:g} Hz (ten times the ~400 Hz position-loop bandwidth)",
        )
    n = 1.0 / (s.sample_rate_hz * cfg.simulation.timestep_s)
    if round(n) < 1 or abs(n - round(n)) > 1e-6 * n:
        raise ConfigError(
            "simulation.timestep_s", cfg.simulation.timestep_s,
            f"a whole fraction of the servo sample period {1.0 / s.sample_rate_hz:.6g} s "
            f"(got {n:.6g} physics steps per sample)",
            related=("servo.sample_rate_hz",),
        )
    if round(n) > MAX_STEPS_PER_SAMPLE:  # every model (MuJoCo's, the sampled one) steps them
        raise ConfigError(
            "simulation.timestep_s", cfg.simulation.timestep_s,
            f"at most {MAX_STEPS_PER_SAMPLE} physics steps per servo sample (a timestep >= "
            f"{1.0 / (s.sample_rate_hz * MAX_STEPS_PER_SAMPLE):.3g} s at "
            f"{s.sample_rate_hz:g} Hz; got {n:.3g} steps)", related=("servo.sample_rate_hz",))
    if cfg.sensor.gain_error <= -1:
        raise ConfigError("sensor.gain_error", cfg.sensor.gain_error, "a relative error > -1")
    if cfg.sensor.noise_rms_g < 0:
        raise ConfigError("sensor.noise_rms_g", cfg.sensor.noise_rms_g, "a number >= 0")
    if cfg.adcs.coupling_error <= -1:
        raise ConfigError("adcs.coupling_error", cfg.adcs.coupling_error, "a relative error > -1")
    _validate_compensator(cfg.adcs)
    _validate_analog(cfg)
    config_servo.validate(cfg)
    from adcs_mj import physical_ranges

    physical_ranges.check(cfg)  # beyond any real part, or beyond what h integrates
    if cfg.sensor_terms:
        from adcs_mj import sensor_terms

        sensor_terms.validate(cfg)  # each registered term's fields and its own rules
    se = cfg.sensor
    for name in ("gain_error_a", "gain_error_b"):
        if getattr(se, name) <= -1:
            raise ConfigError(f"sensor.{name}", getattr(se, name), "a relative error > -1")
    if not abs(se.transverse_sensitivity) < 1:
        raise ConfigError("sensor.transverse_sensitivity", se.transverse_sensitivity,
                          "a share of the perpendicular acceleration with |t| < 1")
    for name in ("discharge_time_s", "noise_density_g_rthz", "range_g", "adc_range_g"):
        if getattr(se, name) < 0:
            raise ConfigError(f"sensor.{name}", getattr(se, name), "a number >= 0 (0: off)")
    if se.resonance_hz < 0:
        raise ConfigError("sensor.resonance_hz", se.resonance_hz, "a frequency >= 0 Hz (0: none)")
    if not 0 < se.resonance_damping_ratio < 1:
        raise ConfigError("sensor.resonance_damping_ratio", se.resonance_damping_ratio,
                          "a number in the open interval (0, 1)")
    if se.adc_bits < 0 or se.adc_bits != int(se.adc_bits) or se.adc_bits > 32:
        raise ConfigError("sensor.adc_bits", se.adc_bits, "a whole number of bits, 0 (ideal) to 32")
    if se.adc_bits > 0 and se.adc_range_g <= 0:
        raise ConfigError("sensor.adc_range_g", se.adc_range_g,
                          "a full scale > 0 g when sensor.adc_bits > 0",
                          related=("sensor.adc_bits",))
    if not 0 <= cfg.snubber.damping_ratio < 1:
        raise ConfigError("snubber.damping_ratio", cfg.snubber.damping_ratio,
                          "a contact damping ratio in [0, 1)")
    for name in ("translation_length_m", "rotation_angle_rad"):
        if getattr(cfg.hardening, name) < 0:
            raise ConfigError(f"hardening.{name}", getattr(cfg.hardening, name),
                              "a hardening deflection > 0, or 0 for a linear mount")
    if cfg.adcs.supervisor == "on" and cfg.adcs.path != "digital":
        raise ConfigError("adcs.supervisor", "on", f"'off' with adcs.path = "
                          f"{cfg.adcs.path!r} (the supervisor scales the digital path's feed)",
                          related=("adcs.path",))
    if not cfg.adcs.supervisor_better_ratio <= cfg.adcs.supervisor_worse_ratio:
        raise ConfigError("adcs.supervisor_better_ratio", cfg.adcs.supervisor_better_ratio,
                          f"<= adcs.supervisor_worse_ratio = {cfg.adcs.supervisor_worse_ratio}"
                          " (the hysteresis between fading out and back in)",
                          related=("adcs.supervisor_worse_ratio",))
    if se.faults and path_strategy(cfg.adcs.path).runs_in_amplifier:
        raise ConfigError("sensor.faults", [f.to_dict() for f in se.faults],
                          "none with adcs.path = 'analog' (faults act on the sampled "
                          "channel; the analog path reads the sensors continuously)",
                          related=("adcs.path",))
    delay, h = cfg.sensor.delay_s, cfg.simulation.timestep_s
    steps = delay / h
    if delay < 0 or abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise ConfigError(
            "sensor.delay_s", delay,
            f"0 or a whole number of physics steps >= 0 (a multiple of "
            f"simulation.timestep_s = {h:g} s)", related=("simulation.timestep_s",))
    if delay > MAX_DELAY_PERIODS / cfg.servo.sample_rate_hz:  # one state per period held
        raise ConfigError(
            "sensor.delay_s", delay,
            f"a conversion delay of at most {MAX_DELAY_PERIODS} servo periods "
            f"({MAX_DELAY_PERIODS / cfg.servo.sample_rate_hz:g} s at "
            f"{cfg.servo.sample_rate_hz:g} Hz): the sampled model and the sensor channel "
            "hold one state per period of delay", related=("servo.sample_rate_hz",))


def _validate_flexible(cfg: DriveConfig) -> None:
    """Cross-field checks of ``[hda.flexible]`` (only when it is enabled)."""
    h, fx = cfg.hda, cfg.hda.flexible
    if not fx.mass_kg < h.mass_kg:
        raise ConfigError("hda.flexible.mass_kg", fx.mass_kg,
                          f"< hda.mass_kg = {h.mass_kg} (the core is part of the HDA)",
                          related=("hda.mass_kg",))
    if fx.carries == "arm" and not fx.mass_kg > cfg.actuator.mass_kg:
        raise ConfigError("hda.flexible.mass_kg", fx.mass_kg,
                          f"> actuator.mass_kg = {cfg.actuator.mass_kg} (the core carries the arm)",
                          related=("actuator.mass_kg", "hda.flexible.carries"))
    if not fx.translation_freq_hz > fx.rotation_freq_hz:
        raise ConfigError("hda.flexible.translation_freq_hz", fx.translation_freq_hz,
                          f"> hda.flexible.rotation_freq_hz = {fx.rotation_freq_hz} Hz "
                          "(the modes are told apart by frequency order)",
                          related=("hda.flexible.rotation_freq_hz",))
    if not min(fx.rotation_freq_hz, fx.translation_freq_hz) > 3 * max(
            h.translation_freq_hz, h.rotation_freq_hz):
        raise ConfigError("hda.flexible.rotation_freq_hz", fx.rotation_freq_hz,
                          "well above the mount modes (> 3 times hda.*_freq_hz)",
                          related=("hda.flexible.translation_freq_hz", "hda.translation_freq_hz",
                                   "hda.rotation_freq_hz"))
    step_hz = 1.0 / cfg.simulation.timestep_s
    if not fx.translation_freq_hz < 0.05 * step_hz:
        raise ConfigError("hda.flexible.translation_freq_hz", fx.translation_freq_hz,
                          f"< {0.05 * step_hz:g} Hz (5 % of the physics step rate, so that "
                          "RK4 resolves the mode)", related=("simulation.timestep_s",))
    h.flexible_joints  # noqa: B018 - solve now: fail at load, not later


def _validate_analog(cfg: DriveConfig) -> None:
    """What the analog ADCS path can model, and the current loop only with it.

    The analog path reads the accelerometer pair continuously (through the analog
    sensor filter): a conversion delay, a converter, noise streams, a range clip, the
    accelerometers' resonance and AC coupling, their mismatch and transverse
    sensitivity, and a digital ``C(z)`` belong to a sampled channel. A finite current
    loop is modelled in the analog path's hybrid loop only.
    """
    se, bw = cfg.sensor, cfg.actuator.current_loop_bandwidth_hz
    if not path_strategy(cfg.adcs.path).runs_in_amplifier:
        if bw != math.inf:
            raise ConfigError("actuator.current_loop_bandwidth_hz", bw,
                              f"inf with adcs.path = {cfg.adcs.path!r} (a finite current "
                              "loop is modelled with adcs.path = 'analog' only)",
                              related=("adcs.path",))
        return
    why = "0 with adcs.path = 'analog' (it reads the accelerometers continuously, not "
    for name, what in (("delay_s", "through a sampled channel)"),
                       ("adc_bits", "through a converter)"),
                       ("noise_rms_g", "with the sampled channel's noise streams)"),
                       ("noise_density_g_rthz", "with the sampled channel's noise streams)"),
                       ("range_g", "through a clipping range)"),
                       ("resonance_hz", "through the sampled resonance model)"),
                       ("discharge_time_s", "through the sampled AC coupling)"),
                       ("gain_error_a", "with a mismatched pair)"),
                       ("gain_error_b", "with a mismatched pair)"),
                       ("transverse_sensitivity", "with a transverse sensitivity)")):
        if getattr(se, name) != 0:
            raise ConfigError(f"sensor.{name}", getattr(se, name), why + what,
                              related=("adcs.path",))
    if cfg.adcs.has_compensator:
        raise ConfigError("adcs.compensator_num", list(cfg.adcs.compensator_num),
                          "[1.0] / [1.0] (no C(z)) with adcs.path = 'analog': C(z) is a "
                          "digital filter, the analog path has none",
                          related=("adcs.path", "adcs.compensator_den"))


def _validate_compensator(adcs: AdcsConfig) -> None:
    """A causal, stable ``C(z)``: the servo runs it as a difference equation."""
    num, den = adcs.compensator_num, adcs.compensator_den
    if den[0] == 0:
        raise ConfigError("adcs.compensator_den", list(den),
                          "a non-zero leading coefficient (descending powers of z)")
    if len(num) > len(den):
        raise ConfigError("adcs.compensator_num", list(num),
                          f"at most {len(den)} coefficients (as many as compensator_den): "
                          "a causal filter", related=("adcs.compensator_den",))
    if len(den) > 1:
        import numpy as np

        radius = float(np.abs(np.roots(den)).max())
        if not radius < 1.0:
            raise ConfigError("adcs.compensator_den", list(den),
                              f"poles strictly inside the unit circle (a stable filter; "
                              f"the largest |z| is {radius:.6g})")
