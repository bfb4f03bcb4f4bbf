"""The ADCS supervisor (adcs.supervisor = "on"): bit for bit the unsupervised run with
healthy sensors, its model of the loop against the real ADCS-off run, detection within
2 ms of the abrupt faults, never worse than ADCS off, recovery within 20 ms, smooth
fades, and its errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from scipy import signal

from adcs_mj.analytic.discrete import sampled_voltage_path
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.controllers.supervisor import FADING_IN, FADING_OUT, OFF, TRUSTED
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.random_vibration import random_vibration
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
SUP = with_overrides(CFG, {"adcs.supervisor": "on"})
T = CFG.servo.sample_period_s
START = 0.02  # the fault, after the supervisor's window has filled
VIB = scenarios.vibration("x", 80.0, 0.5, duration_s=0.05)


def _with(cfg, kind, sensor="a", start=START, end=None, **params):
    row = {"sensor": sensor, "kind": kind, "start_s": start, **params}
    if end is not None:
        row["end_s"] = end
    return with_overrides(cfg, {"sensor.faults": [row]})


@pytest.mark.parametrize("scn", [
    VIB,
    scenarios.seek(100, duration_s=0.02),
    random_vibration("rv-enterprise", duration_s=0.04, discard_s=0.01),
    scenarios.shock("y", 10.0, 2.0, snubbers="on", duration_s=0.03),
    scenarios.shock("theta", 1000.0, 2.0, snubbers="on", duration_s=0.02),
    random_vibration("btx", duration_s=0.04, discard_s=0.01),
    "tap",
    "sheet",
], ids=["vibration", "seek", "rv-enterprise", "shock-y-10g-snubbers",
        "shock-theta-1000-snubbers", "btx", "hammer-tap", "realistic-sheet-rv"])
def test_healthy_sensors_leave_every_signal_bit_for_bit_unchanged(scn):
    """The census's hard cases, short (scripts/fault_targets.py runs them all)."""
    cfg = CFG
    if scn == "tap":  # a tap's onset from rest moves both sensors, in proportion
        scn = scenarios.impulse("theta", 1e-4, time_s=0.002, duration_s=0.02)
    elif scn == "sheet":  # noise, mismatch, AC coupling, converter
        from adcs_mj.studies.faults import SPEC_SHEET

        cfg = with_overrides(CFG, SPEC_SHEET)
        scn = random_vibration("rv-enterprise", duration_s=0.1, discard_s=0.01)
    off = Simulator(cfg, scn).run()
    on = Simulator(with_overrides(cfg, {"adcs.supervisor": "on"}), scn).run()
    for name, sig in off.signals.items():
        assert_array_equal(on.signals[name], sig, err_msg=name)
    assert on.metrics["supervisor_events"] == [] and on.metrics["adcs_off_fraction"] == 0.0
    assert np.all(on.signals["ctl_adcs_fade"] == 1.0)
    assert "supervisor_events" not in off.metrics, "an unsupervised record is as it was"


def test_the_model_knows_the_track_error_without_the_feed():
    """The rule 'worse than off' rests on superposition: the PES minus the sampled loop's
    response to the applied feed is the PES of the same run with ADCS off."""
    on = Simulator(CFG, VIB).run().signals
    off = Simulator(CFG, VIB, gain=0.0).run().signals
    A, B, C, D, _ = sampled_voltage_path(CFG, 0.0, "none", outputs=("Xe",))
    y = signal.dlsim((A, B, C, D, T), on["ctl_adcs_v"])[1][:, 0]
    # y[k] is the response to the feeds held before sample k (D = 0), as in the rule
    est = on["pes_tracks"] - y
    err = est - off["pes_tracks"]
    assert np.abs(err).max() < 0.03 * np.abs(off["pes_tracks"]).max()


@pytest.mark.parametrize("kind,params", [
    ("stuck", {}), ("dropout", {}), ("rail", {}), ("bias_step", {"bias_g": 1.0}),
    ("noise_burst", {"rms_g": 1.0}),
])
def test_abrupt_faults_are_detected_within_2_ms_and_never_worse_than_off(kind, params):
    cfg = _with(CFG, kind, **params)
    off = Simulator(cfg, VIB, gain=0.0).run()
    sup = Simulator(with_overrides(cfg, {"adcs.supervisor": "on"}), VIB).run()
    m = sup.metrics
    assert m["fault_detected_s"] is not None and m["fault_detected_s"] - START <= 2e-3
    assert m["pes_peak_after_fault_tracks"] <= 1.1 * off.metrics["pes_peak_after_fault_tracks"]
    tail = slice(-int(0.02 / T), None)
    assert sup.signals["pes_tracks"][tail].std() <= 1.1 * off.signals["pes_tracks"][tail].std()
    first = m["supervisor_events"][0]
    assert first["state"] == "fading_out" and first["reason"] != "none"


def test_without_the_supervisor_the_same_fault_is_worse_than_off():
    """The reference the supervisor is judged by: a stuck-at bias writes off-track."""
    cfg = _with(CFG, "bias_step", bias_g=1.0)
    off = Simulator(cfg, VIB, gain=0.0).run().metrics["pes_peak_after_fault_tracks"]
    raw = Simulator(cfg, VIB).run().metrics["pes_peak_after_fault_tracks"]
    assert raw > 3.0 * off


def test_recovery_within_20_ms_of_the_sensor_healthy_again():
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.07)
    cfg = with_overrides(_with(CFG, "stuck", start=START, end=0.03), {"adcs.supervisor": "on"})
    sig = Simulator(cfg, scn).run().signals
    t, fade, state = sig["time_s"], sig["ctl_adcs_fade"], sig["ctl_supervisor_state"]
    assert state[int(START / T) + 20] != TRUSTED, "off during the fault"
    back = np.flatnonzero((t >= 0.03) & (fade == 1.0))
    assert back.size and t[back[0]] - 0.03 <= 0.02
    assert np.all(fade[back[0]:] == 1.0), "and stays there"


def test_fades_are_raised_cosines_without_a_step():
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.07)
    cfg = with_overrides(_with(CFG, "dropout", start=START, end=0.03), {"adcs.supervisor": "on"})
    sig = Simulator(cfg, scn).run().signals
    fade, state = sig["ctl_adcs_fade"], sig["ctl_supervisor_state"]
    n_out = round(CFG.adcs.supervisor_fade_out_s / T)
    n_in = round(CFG.adcs.supervisor_fade_in_s / T)
    k = np.flatnonzero(state == FADING_OUT)[0]
    expect = 0.5 * (1 + np.cos(np.pi * np.arange(1, n_out) / n_out))
    assert np.allclose(fade[k:k + n_out - 1], expect, rtol=0, atol=1e-15)
    assert state[k + n_out - 1] == OFF and fade[k + n_out - 1] == 0.0
    j = np.flatnonzero(state == FADING_IN)[0]
    expect = 0.5 * (1 - np.cos(np.pi * np.arange(1, n_in) / n_in))
    assert np.allclose(fade[j:j + n_in - 1], expect, rtol=0, atol=1e-15)
    assert np.abs(np.diff(fade)).max() <= math.pi / (2 * n_out) + 1e-12


def test_single_and_batched_supervised_runs_agree_bit_for_bit():
    cfgs = [with_overrides(_with(CFG, k, end=0.03), {"adcs.supervisor": "on"})
            for k in ("stuck", "noise_burst")] + [SUP]
    worlds = [World(c, VIB, gain="opt", seed=s) for s, c in enumerate(cfgs)]
    batch = BatchSimulator(worlds, threads=2).run()
    for w, res in zip(worlds, batch.results, strict=True):
        one = Simulator(w.cfg, w.scenario, gain=w.gain, seed=w.seed).run()
        for name in ("pes_tracks", "current_a", "ctl_adcs_fade", "ctl_supervisor_state"):
            assert_array_equal(res.signals[name], one.signals[name], err_msg=name)
        assert res.metrics["supervisor_events"] == one.metrics["supervisor_events"]


@pytest.mark.parametrize("over,field", [
    ({"adcs.supervisor": "maybe"}, "adcs.supervisor"),
    ({"adcs.supervisor": "on", "adcs.path": "decoupled"}, "adcs.supervisor"),
    ({"adcs.supervisor_better_ratio": 2.0}, "adcs.supervisor_better_ratio"),
    ({"adcs.supervisor_window_s": 0.0}, "adcs.supervisor_window_s"),
    ({"adcs.supervisor_jump_g": -1.0}, "adcs.supervisor_jump_g"),
])
def test_bad_supervisor_settings_are_one_error_naming_the_field(over, field):
    with pytest.raises(ConfigError) as exc:
        with_overrides(CFG, over)
    assert exc.value.field == field


def test_an_adaptive_gain_is_refused_with_the_supervisor():
    with pytest.raises(ScenarioError, match="adcs.supervisor"):
        Simulator(SUP, VIB, gain="adaptive").run()


def test_a_railed_sensor_of_a_ranged_chain_trips_the_rail_rule_at_once():
    """With sensor.range_g the rail is the range: the reading at it is rule 1's."""
    cfg = with_overrides(CFG, {"sensor.range_g": 50.0, "adcs.supervisor": "on"})
    sig = Simulator(_with(cfg, "rail", sign=-1.0), VIB).run()
    first = sig.metrics["supervisor_events"][0]
    assert first == {"t_s": pytest.approx(START), "state": "fading_out", "reason": "rail"}
    k = round(START / T)
    assert np.all(sig.signals["accel_a_m_s2"][k:] == -50.0 * 9.80665)
