"""Ranges no real part exceeds, and what the physics step can integrate (issue 21).

:func:`check` runs with every configuration's validation (:mod:`adcs_mj.config`) and
refuses, naming the field, what the other checks let through: a sensor sensitivity
error of 1e6, 1e6 g of noise, a mount mode at 1 GHz that RK4 at ``h = 1e-5 s`` cannot
resolve (it diverged at exit 3, blamed on the gain), a snubber contact that rings
faster than the step. Each bound is generous -- an order of magnitude beyond any real
part -- so that it only refuses what would mean nothing. ``docs/ranges.md`` lists them.
"""

from __future__ import annotations

import math

from adcs_mj.errors import ConfigError

__all__ = ["check", "SENSOR_BOUNDS", "STEP_SHARE"]

#: (field, lowest, highest, what): a real accelerometer pair and its converter
SENSOR_BOUNDS = (
    ("gain_error", -1.0, 1.0, "a relative sensitivity error within (-1, 1] (real parts: "
                              "a few %)"),
    ("gain_error_a", -1.0, 1.0, "a relative sensitivity error within (-1, 1]"),
    ("gain_error_b", -1.0, 1.0, "a relative sensitivity error within (-1, 1]"),
    ("noise_rms_g", 0.0, 10.0, "a noise of 0 to 10 g rms (a noisy MEMS part: ~0.01 g)"),
    ("noise_density_g_rthz", 0.0, 0.1, "a noise density of 0 to 0.1 g/sqrt(Hz) (real "
                                       "parts: 1e-5 to 1e-3)"),
    ("resonance_hz", 0.0, 1e6, "0 (none) or a resonance up to 1 MHz (real parts: 10-120 kHz)"),
    ("discharge_time_s", 0.0, 1e3, "0 (DC coupled) or an AC-coupling time constant up to "
                                   "1000 s"),
    ("separation_m", 0.0, 0.5, "a separation up to 0.5 m (the HDA is ~0.2 m across)"),
    ("range_g", 0.0, 1e5, "0 (unlimited) or a full scale up to 1e5 g"),
    ("adc_range_g", 0.0, 1e5, "0 or a converter full scale up to 1e5 g"),
)
#: Highest mode a physics step integrates: this share of the step rate ``1/h`` (the rule
#: the flexible modes already follow).
STEP_SHARE = 0.05


def check(cfg) -> None:
    """Refuse a field beyond its physical range or beyond what ``h`` integrates.

    Raises
    ------
    ConfigError
        Naming the field, its value and the range.
    """
    se = cfg.sensor
    for name, lo, hi, what in SENSOR_BOUNDS:
        v = getattr(se, name)
        if not (lo <= v <= hi) or (lo == -1.0 and v == -1.0):
            raise ConfigError(f"sensor.{name}", v, what)
    c = cfg.adcs.coupling_error
    if not -1.0 < c <= 10.0:  # analyze's robustness table goes to +200 %
        raise ConfigError("adcs.coupling_error", c,
                          "a relative coupling error within (-1, 10] (-100 % to +1000 %)")
    h = cfg.simulation.timestep_s
    top = STEP_SHARE / h
    for name in ("translation_freq_hz", "rotation_freq_hz"):
        f = getattr(cfg.hda, name)
        if not f < top:
            raise ConfigError(
                f"hda.{name}", f,
                f"< {top:g} Hz ({STEP_SHARE:.0%} of the physics step rate 1/h at "
                f"simulation.timestep_s = {h:g} s, so that the integrator resolves the mount "
                "mode; or a smaller timestep)", related=("simulation.timestep_s",))
    sn = cfg.snubber
    if sn.mode == "on":
        m, inertia = cfg.hda.mass_kg, cfg.hda.inertia_kg_m2
        for label, omega in (
                ("translation", math.sqrt(sn.stiffness_n_per_m / m)),
                ("rotation", sn.lever_arm_m * math.sqrt(sn.stiffness_n_per_m / inertia))):
            f = omega / (2 * math.pi)
            if not f < top:
                raise ConfigError(
                    "snubber.stiffness_n_per_m", sn.stiffness_n_per_m,
                    f"a stop whose contact rings below {top:g} Hz ({STEP_SHARE:.0%} of 1/h at "
                    f"h = {h:g} s; its {label} contact rings at {f:.3g} Hz): a softer stop "
                    "or a smaller simulation.timestep_s",
                    related=("hda.mass_kg", "hda.inertia_kg_m2", "snubber.lever_arm_m",
                             "simulation.timestep_s", "snubber.mode"))
