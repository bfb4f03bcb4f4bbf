"""Issue 21, class 3: ``docs/ranges.md`` covers every field, from the code's declarations.

The page's generated tables must equal :func:`adcs_mj.field_ranges.markdown`; every
field of a drive file, of ``[[sensor.faults]]`` and of ``[rack]`` has a row; each
declared bound is probed against the validation itself (a closed bound accepted, an
open one and a value beyond refused naming the field), and each declared check that
ties fields together is tripped by an example whose refusal names that field and reads
the declared fields.
"""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import pytest

from adcs_mj import config as c
from adcs_mj import field_ranges as fr
from adcs_mj.config import default_config, with_overrides
from adcs_mj.errors import ConfigError

PAGE = Path(__file__).resolve().parents[1] / "docs" / "ranges.md"


def test_the_page_holds_the_generated_tables():
    text = PAGE.read_text()
    start, end = text.index(fr.BEGIN), text.index(fr.END) + len(fr.END)
    assert text[start:end] == fr.markdown(), \
        "docs/ranges.md is stale: python -m adcs_mj.field_ranges docs/ranges.md"


def test_every_field_has_a_row():
    drive = [n for n, _ in fr.drive_rows()]
    assert sorted(drive) == sorted([*c.config_fields(), *c.flexible_fields()])
    assert len(drive) == len(set(drive))
    from adcs_mj.physics.rack import RackConfig

    assert [n for n, _ in fr.rack_rows()] == [f"rack.{f.name}" for f in fields(RackConfig)]
    from adcs_mj.fault_table import _KEYS, FAULT_PARAMETERS

    params = {p for ps in FAULT_PARAMETERS.values() for p in ps}
    assert {n for n, _ in fr.fault_rows()} == set(_KEYS) | params


def _accepts(name, value, base=()):
    cfg = with_overrides(default_config(), dict(base)) if base else default_config()
    got = with_overrides(cfg, {name: value})
    sec, _, key = name.partition(".")
    assert getattr(getattr(got, sec), key) == value


def _refuses(name, value, base=()):
    cfg = with_overrides(default_config(), dict(base)) if base else default_config()
    with pytest.raises(ConfigError) as info:
        with_overrides(cfg, {name: value})
    assert info.value.field == name, str(info.value)


#: what a field needs to be accepted at its bound (the checks that tie it to another)
NEEDS = {"sensor.adc_bits": {"sensor.adc_range_g": 10.0}}

BOUNDS = sorted({**fr._sensor_bounds(), **fr.INLINE}.items())


@pytest.mark.parametrize("name,bound", BOUNDS, ids=[b[0] for b in BOUNDS])
def test_each_declared_bound_is_the_validations(name, bound):
    lo, hi, lo_in, hi_in = bound
    base = tuple(NEEDS.get(name, {}).items())
    span = 1.0 if hi is None else hi - lo
    for edge, included, beyond in ((lo, lo_in, lo - 0.1 * span),
                                   (hi, hi_in, None if hi is None else hi + 0.1 * span)):
        if edge is None:
            continue
        (_accepts if included else _refuses)(name, edge, base)
        _refuses(name, beyond, base)
    inside = lo + 0.5 * span if hi is not None else lo + 1e-5  # a whole physics step
    if name == "sensor.adc_bits":
        inside = 16.0
    _accepts(name, inside, base)


@pytest.mark.parametrize("name", sorted(c._POSITIVE))
def test_the_positive_fields_refuse_zero(name):
    _refuses(name, 0.0)


@pytest.mark.parametrize("name", sorted(c._UNIT_INTERVAL))
def test_the_ratios_refuse_both_ends(name):
    _refuses(name, 0.0)
    _refuses(name, 1.0)


def test_the_lowest_sample_rate():
    _accepts("servo.sample_rate_hz", c.MIN_SAMPLE_RATE_HZ)  # 25 steps of 1e-5 s
    _refuses("servo.sample_rate_hz", c.MIN_SAMPLE_RATE_HZ / 1.25)


FLEX = {"hda.flexible.enabled": True}
ANALOG = {"adcs.path": "analog"}
STUCK = [{"sensor": "a", "kind": "stuck", "start_s": 0.01}]

#: one example per row of cross_checks(), in its order
TRIPS = [
    {"hda.com_x_m": 0.05},
    {"hda.frequency_convention": "modal", "hda.translation_freq_hz": 75.0},
    {**FLEX, "hda.flexible.mass_kg": 3.0},
    {**FLEX, "hda.flexible.mass_kg": 0.01},
    {**FLEX, "hda.flexible.translation_freq_hz": 500.0},
    {**FLEX, "hda.rotation_freq_hz": 300.0},
    {**FLEX, "simulation.timestep_s": 5e-5},
    {"actuator.mass_kg": 3.0},
    {"servo.detent_lead_num": [1.0, 2.0, 3.0]},
    {"servo.sample_rate_hz": 30000.0},
    {"adcs.compensator_num": [1.0, 0.5]},
    {"actuator.current_loop_bandwidth_hz": 1000.0},
    {**ANALOG, "sensor.delay_s": 1e-5},
    {**ANALOG, "adcs.compensator_num": [1.0, 0.5], "adcs.compensator_den": [1.0, 0.2]},
    {"hda.translation_freq_hz": 6000.0},
    {"snubber.mode": "on", "snubber.stiffness_n_per_m": 1e15},
    {"sensor.adc_bits": 12.0},
    {"adcs.supervisor": "on", "adcs.path": "decoupled"},
    {"adcs.supervisor_better_ratio": 2.0},
    {**ANALOG, "sensor.faults": STUCK},
    {"sensor.delay_s": 1.5e-5},
    {"sensor.delay_s": 0.02},
]


def test_one_example_per_cross_check():
    assert len(TRIPS) == len(fr.cross_checks())


@pytest.mark.parametrize("i", range(len(TRIPS)))
def test_each_cross_check_is_the_validations(i):
    field, reads, _ = fr.cross_checks()[i]
    with pytest.raises(ConfigError) as info:
        with_overrides(default_config(), TRIPS[i])
    err = info.value
    assert err.field == field, str(err)
    assert set(err.related) == set(reads), str(err)


def test_the_numbers_of_the_page_are_the_codes():
    """Constants quoted by the generated rows (not typed in the page)."""
    from adcs_mj.physical_ranges import STEP_SHARE
    from adcs_mj.physics.rack import MAX_DRIVES, MIN_DRIVE_SPACING_M

    text = PAGE.read_text()
    for quoted in (f"at most {c.MAX_DELAY_PERIODS} servo periods",
                   f"at most {c.MAX_STEPS_PER_SAMPLE} steps per sample",
                   f">= {c.MIN_SAMPLE_RATE_HZ:g} Hz", f"< {STEP_SHARE:.0%} of the physics",
                   f"from 1 to {MAX_DRIVES}", f"least {MIN_DRIVE_SPACING_M:g} m apart"):
        assert quoted in text, quoted
    assert math.isclose(STEP_SHARE, 0.05)  # the flexible modes' rule, 5 % of 1/h


#: (a fault table, the field refused or None when accepted): the rows of fault_rows()
FAULTS = [
    ({"sensor": "c", "kind": "stuck", "start_s": 0.0}, "sensor"),
    ({"sensor": "a", "kind": "melt", "start_s": 0.0}, "kind"),
    ({"sensor": "a", "kind": "stuck", "start_s": -0.001}, "start_s"),
    ({"sensor": "a", "kind": "stuck", "start_s": 0.0}, None),
    ({"sensor": "a", "kind": "stuck", "start_s": 0.01, "end_s": 0.01}, "end_s"),
    ({"sensor": "b", "kind": "gain_step", "start_s": 0.0, "factor": 1.0}, "factor"),
    ({"sensor": "b", "kind": "gain_step", "start_s": 0.0, "factor": 0.0}, "factor"),
    ({"sensor": "b", "kind": "gain_step", "start_s": 0.0, "factor": 0.5}, None),
    ({"sensor": "a", "kind": "rail", "start_s": 0.0, "sign": 2.0}, "sign"),
    ({"sensor": "a", "kind": "rail", "start_s": 0.0, "sign": -1.0, "level_g": 0.0}, None),
    ({"sensor": "a", "kind": "rail", "start_s": 0.0, "level_g": -1.0}, "level_g"),
    ({"sensor": "both", "kind": "noise_burst", "start_s": 0.0, "rms_g": 0.0}, "rms_g"),
    ({"sensor": "a", "kind": "intermittent", "start_s": 0.0, "length_s": 0.0}, "length_s"),
    ({"sensor": "a", "kind": "intermittent", "start_s": 0.0, "rate_hz": 0.0}, "rate_hz"),
    ({"sensor": "a", "kind": "drift", "start_s": 0.0, "rate_per_s": -5.0}, None),
    ({"sensor": "a", "kind": "stuck", "start_s": 0.0, "factor": 2.0}, "factor"),
]


@pytest.mark.parametrize("table,refused", FAULTS, ids=[str(i) for i in range(len(FAULTS))])
def test_the_fault_rows_are_the_validations(table, refused):
    from adcs_mj.fault_table import fault_from_dict

    if refused is None:
        assert fault_from_dict(table).kind == table["kind"]
        return
    with pytest.raises(ConfigError) as info:
        fault_from_dict(table)
    assert info.value.field == f"sensor.faults[0].{refused}"


def _two(dx):
    return {"drives": 2, "positions_m": ((0.0, 0.0, 0.0), (dx, 0.0, 0.0))}


#: (RackConfig fields, the field refused or None): the rows of rack_rows()
RACKS = [
    ({"drives": 0}, "drives"), ({"drives": 17}, "drives"), ({"drives": 16}, None),
    (_two(0.039), "positions_m"), (_two(0.04), None),
    ({"drives": 1, "angles_deg": (0.0, 1.0)}, "angles_deg"),
    ({"cage": "loose"}, "cage"), ({"hda_mounting": "glued"}, "hda_mounting"),
    ({"cage_mass_kg": 0.0}, "cage_mass_kg"), ({"rotation_freq_hz": -1.0}, "rotation_freq_hz"),
    ({"translation_damping_ratio": 1.0}, "translation_damping_ratio"),
    ({"rotation_damping_ratio": 0.0}, None),
]


@pytest.mark.parametrize("kw,refused", RACKS, ids=[str(i) for i in range(len(RACKS))])
def test_the_rack_rows_are_the_validations(kw, refused):
    from adcs_mj.physics.rack import RackConfig

    if refused is None:
        RackConfig(**kw)
        return
    with pytest.raises(ConfigError) as info:
        RackConfig(**kw)
    assert info.value.field == f"rack.{refused}"
