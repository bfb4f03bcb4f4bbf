"""Accelerometer faults (``[[sensor.faults]]``, ``--fault``): each kind alone against its
closed form on the channel, the engine's readings with a fault, single against batched
engines bit for bit, and a one-line error for every bad field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from adcs_mj.config import DriveConfig, config_from_dict, config_to_dict, with_overrides
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.physics.faults import (
    DEFAULT_RAIL_G,
    FAULT_KINDS,
    fault_text,
    parse_fault,
)
from adcs_mj.physics.sensors import STANDARD_GRAVITY_M_S2, AccelerometerChannel
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
T = CFG.servo.sample_period_s
G = STANDARD_GRAVITY_M_S2
N = 400
K0, K1 = 100, 300  # the fault's samples: start 5 ms, end 15 ms


def _faulty(kind, sensor="a", base=CFG, end=True, **params):
    row = {"sensor": sensor, "kind": kind, "start_s": K0 * T, **params}
    if end:
        row["end_s"] = K1 * T
    return with_overrides(base, {"sensor.faults": [row]})


def _readings(n=N, seed=3):
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 2.0, n), rng.normal(0.0, 2.0, n)


def _run(cfg, aa, ab, seed=0):
    ch = AccelerometerChannel(cfg, seed)
    ch.reset(aa[0], ab[0])
    out = []
    for x, y in zip(aa.tolist(), ab.tolist(), strict=True):
        ch.push(x, y)
        out.append(ch.measure())
    return np.array(out)


def _healthy_outside(got, aa, ab):
    """Outside the fault's samples A is healthy; B (no fault) is healthy throughout."""
    outside = np.r_[0:K0, K1:N]
    assert_array_equal(got[outside, 0], aa[outside])
    assert_array_equal(got[:, 1], ab, err_msg="the other sensor is untouched")


@pytest.mark.parametrize("kind,params,expect", [
    ("stuck", {}, lambda a, k: np.full_like(a[k], a[K0 - 1])),
    ("dropout", {}, lambda a, k: np.zeros_like(a[k])),
    ("rail", {}, lambda a, k: np.full_like(a[k], DEFAULT_RAIL_G * G)),
    ("rail", {"sign": -1, "level_g": 50}, lambda a, k: np.full_like(a[k], -50 * G)),
    ("gain_step", {"factor": 3.0}, lambda a, k: 3.0 * a[k]),
    ("drift", {"rate_per_s": 20.0}, lambda a, k: (1.0 + 20.0 * (k * T - K0 * T)) * a[k]),
    ("bias_step", {"bias_g": 0.5}, lambda a, k: a[k] + 0.5 * G),
])
def test_each_deterministic_kind_reproduces_its_closed_form(kind, params, expect):
    aa, ab = _readings()
    got = _run(_faulty(kind, **params), aa, ab)
    k = np.arange(K0, K1)
    assert_allclose(got[K0:K1, 0], expect(aa, k), rtol=1e-15, atol=0)
    _healthy_outside(got, aa, ab)


def test_a_stuck_sensor_adds_the_frozen_values_error_to_the_angular_estimate():
    aa, ab = _readings()
    got = _run(_faulty("stuck"), aa, ab)
    sep = CFG.sensor.separation_m
    err = (got[:, 0] - got[:, 1]) / sep - (aa - ab) / sep
    assert_allclose(err[K0:K1], (aa[K0 - 1] - aa[K0:K1]) / sep, rtol=1e-12)


def test_rail_defaults_to_the_configured_range():
    cfg = with_overrides(CFG, {"sensor.range_g": 200.0})
    aa, ab = _readings()
    got = _run(_faulty("rail", sensor="both", base=cfg), aa, ab)
    assert_array_equal(got[K0:K1], 200.0 * G)


def test_noise_burst_adds_its_own_seeded_white_noise_of_the_given_rms():
    n = 20000
    aa, ab = np.zeros(n), np.zeros(n)
    cfg = with_overrides(CFG, {"sensor.faults": [
        {"sensor": "both", "kind": "noise_burst", "start_s": 0.0, "rms_g": 0.3}]})
    got = _run(cfg, aa, ab, seed=5)
    assert_allclose(got.std(axis=0), 0.3 * G, rtol=0.03)
    assert abs(np.corrcoef(got.T)[0, 1]) < 0.03
    z = np.random.default_rng([5, 20, 0]).standard_normal(2 * n)  # the documented stream
    assert_array_equal(got.reshape(-1), 0.3 * G * z)
    # on top of the channel's own noise, which it leaves alone
    noisy = with_overrides(cfg, {"sensor.noise_rms_g": 0.01})
    plain = with_overrides(CFG, {"sensor.noise_rms_g": 0.01})
    both = _run(noisy, aa, ab, seed=5)
    assert_allclose(both - _run(plain, aa, ab, seed=5), got, rtol=0, atol=1e-12)


def test_intermittent_dropouts_have_the_given_length_and_rate():
    n = 40000  # 2 s
    aa, ab = np.ones(n), np.ones(n)
    length_s, rate = 1e-3, 40.0
    cfg = with_overrides(CFG, {"sensor.faults": [
        {"sensor": "a", "kind": "intermittent", "start_s": 0.0, "length_s": length_s,
         "rate_hz": rate}]})
    got = _run(cfg, aa, ab, seed=2)
    a = got[:, 0]
    assert set(np.unique(a)) <= {0.0, 1.0} and np.all(got[:, 1] == 1.0)
    off = a == 0.0
    edges = np.flatnonzero(np.diff(np.r_[0, off.astype(int), 0]))
    starts, stops = edges[0::2], edges[1::2]
    runs = stops - starts
    L = round(length_s / T)
    # each dropout lasts L samples; two may abut (a new one drawn at the last sample)
    assert np.all(runs % L == 0)
    # a start has probability p = rate T at each sample outside a dropout: binomial count
    free = n - off.sum() + runs.size  # the samples at which a start could be drawn
    p = rate * T
    count = int(runs.sum() // L)
    assert abs(count - free * p) < 4 * math.sqrt(free * p * (1 - p))
    assert np.array_equal(got, _run(cfg, aa, ab, seed=2)), "seeded"
    assert not np.array_equal(got, _run(cfg, aa, ab, seed=3))


def test_faults_from_the_first_sample_and_without_an_end():
    aa, ab = _readings()
    cfg = with_overrides(CFG, {"sensor.faults": [{"sensor": "b", "kind": "stuck",
                                                  "start_s": 0.0}]})
    got = _run(cfg, aa, ab)
    assert_array_equal(got[:, 1], ab[0]), "frozen at the first sample's reading"
    assert_array_equal(got[:, 0], aa)


def test_faults_act_before_the_range_and_converter_or_on_the_output():
    cfg = with_overrides(CFG, {"sensor.range_g": 1.0, "sensor.adc_bits": 8,
                               "sensor.adc_range_g": 1.0})
    aa, ab = _readings()
    q = 2 * G / 2 ** 8
    got = _run(_faulty("bias_step", base=cfg, bias_g=5.0), aa, ab)
    assert_array_equal(got[K0:K1, 0], np.round(G / q) * q), "a bias beyond the range clips"
    got = _run(_faulty("rail", base=cfg, level_g=3.0), aa, ab)
    assert_array_equal(got[K0:K1, 0], 3.0 * G), "an output fault replaces the converter's"


def _engine_pair(cfgs, scn, seeds):
    worlds = [World(c, scn, gain="opt", seed=s) for c, s in zip(cfgs, seeds, strict=True)]
    batch = BatchSimulator(worlds, threads=2).run()
    for w, res in zip(worlds, batch.results, strict=True):
        one = Simulator(w.cfg, w.scenario, gain=w.gain, seed=w.seed).run()
        for name in ("pes_tracks", "accel_a_m_s2", "accel_b_m_s2", "current_a"):
            assert_array_equal(res.signals[name], one.signals[name], err_msg=name)
    return batch.results


def test_single_and_batched_engines_agree_bit_for_bit_with_faults():
    scn = scenarios.vibration("y", 80.0, 0.5, duration_s=0.02)
    rows = [{"sensor": "a", "kind": "noise_burst", "start_s": 0.005, "end_s": 0.01},
            {"sensor": "b", "kind": "intermittent", "start_s": 0.004, "rate_hz": 500.0}]
    cfgs = [with_overrides(CFG, {"sensor.faults": rows}),
            with_overrides(CFG, {"sensor.faults": [{"sensor": "both", "kind": "stuck",
                                                    "start_s": 0.01}]}),
            CFG]
    res = _engine_pair(cfgs, scn, [1, 2, 3])
    sig = res[1].signals
    k0 = round(0.01 / T)
    assert_array_equal(sig["accel_a_m_s2"][k0:], sig["accel_a_true_m_s2"][k0 - 1])
    # the healthy world is the run without any fault, bit for bit
    plain = Simulator(CFG, scn, gain="opt", seed=3).run()
    assert_array_equal(res[2].signals["pes_tracks"], plain.signals["pes_tracks"])


def test_a_stuck_sensor_feeds_its_frozen_error_into_the_coil():
    """In the engine, a stuck A makes the ADCS voltage L Q (a_frozen - a_B) / s."""
    scn = scenarios.vibration("y", 80.0, 0.5, duration_s=0.02)
    cfg = with_overrides(CFG, {"sensor.faults": [{"sensor": "a", "kind": "stuck",
                                                  "start_s": 0.01}]})
    sig = Simulator(cfg, scn, gain="opt").run().signals
    k0 = round(0.01 / T)
    frozen = sig["accel_a_true_m_s2"][k0 - 1]
    expect = CFG.l_opt * (frozen - sig["accel_b_true_m_s2"][k0:]) / CFG.sensor.separation_m
    assert_allclose(sig["ctl_adcs_v"][k0:], expect, rtol=1e-12, atol=1e-15)


def test_config_round_trip_and_cli_form():
    cfg = _faulty("gain_step", factor=2.5)
    assert config_from_dict(config_to_dict(cfg)) == cfg
    assert config_to_dict(CFG)["sensor"]["faults"] == []
    f = cfg.sensor.faults[0]
    assert parse_fault(fault_text(f)) == f
    assert parse_fault("drift:both@1e-3-2e-3,rate_per_s=5").to_dict() == {
        "sensor": "both", "kind": "drift", "start_s": 1e-3, "end_s": 2e-3, "rate_per_s": 5.0}
    assert set(FAULT_KINDS) == {"stuck", "dropout", "rail", "gain_step", "drift",
                                "bias_step", "noise_burst", "intermittent"}


@pytest.mark.parametrize("row,field", [
    ({"sensor": "c", "kind": "stuck", "start_s": 0.0}, "sensor"),
    ({"sensor": "a", "kind": "stick", "start_s": 0.0}, "kind"),
    ({"sensor": "a", "kind": "stuck", "start_s": -1.0}, "start_s"),
    ({"sensor": "a", "kind": "stuck", "start_s": "0"}, "start_s"),
    ({"sensor": "a", "kind": "stuck", "start_s": 0.1, "end_s": 0.1}, "end_s"),
    ({"sensor": "a", "kind": "stuck", "start_s": 0.0, "factor": 2.0}, "factor"),
    ({"sensor": "a", "kind": "gain_step", "start_s": 0.0, "factor": 0.0}, "factor"),
    ({"sensor": "a", "kind": "gain_step", "start_s": 0.0, "factor": 1.0}, "factor"),
    ({"sensor": "a", "kind": "rail", "start_s": 0.0, "sign": 2.0}, "sign"),
    ({"sensor": "a", "kind": "rail", "start_s": 0.0, "level_g": -1.0}, "level_g"),
    ({"sensor": "a", "kind": "noise_burst", "start_s": 0.0, "rms_g": -1.0}, "rms_g"),
    ({"sensor": "a", "kind": "intermittent", "start_s": 0.0, "rate_hz": 0.0}, "rate_hz"),
    ({"sensor": "a", "kind": "intermittent", "start_s": 0.0, "length_s": math.inf},
     "length_s"),
    ({"kind": "stuck", "start_s": 0.0}, "sensor"),
])
def test_every_bad_fault_field_is_one_error_naming_it(row, field):
    with pytest.raises(ConfigError) as exc:
        with_overrides(CFG, {"sensor.faults": [{"sensor": "a", "kind": "dropout",
                                                "start_s": 0.0}, row]})
    assert exc.value.field == f"sensor.faults[1].{field}"
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("text,word", [
    ("stuck", "KIND:SENSOR@START"), ("stuck:a", "KIND:SENSOR@START"),
    ("stuck:c@0.1", "sensor"), ("stok:a@0.1", "kind"), ("stuck:a@0.2-0.1", "end_s"),
    ("gain_step:a@0.1,factor", "param=value"), ("gain_step:a@0.1,factor=x", "a number"),
    ("gain_step:a@0.1,gain=2", "gain"),
])
def test_bad_cli_faults_name_the_flag(text, word):
    with pytest.raises(ScenarioError, match=word) as exc:
        parse_fault(text)
    assert exc.value.option == "fault"


@pytest.mark.parametrize("command", ["simulate vibration", "render vibration", "seek-stats"])
def test_the_command_line_names_the_fault_flag(command, tmp_path, monkeypatch, capsys):
    """parse_fault names ``fault`` (above); each command with ``--fault`` its flag."""
    from adcs_mj.cli import main

    monkeypatch.chdir(tmp_path)
    out = {"simulate": ["--out", "new/o.npz"], "render": ["--out", "new/o.mp4"]}
    argv = [*command.split(), "--quiet", "--fault", "stuck:c@0.1",
            *out.get(command.split()[0], [])]
    assert main(argv) == 2
    assert capsys.readouterr().err.strip() == (
        f"adcs-mj {argv[0]}: error: --fault = 'stuck:c@0.1' is not allowed: expected sensor "
        "one of ['a', 'b', 'both'] (got 'c')")
    assert not (tmp_path / "new").exists()


def test_analog_path_refuses_faults():
    with pytest.raises(ConfigError, match="sensor.faults"):
        with_overrides(_faulty("stuck"), {"adcs.path": "analog",
                                          "actuator.current_loop_bandwidth_hz": 1e4})
