"""The measurement seam: the accelerometer channel's noise stream, gain error and delay
against closed forms, and the readings' timing against the sampled analytic loop as the
physics step shrinks (no numerical setting may enter a result)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from adcs_mj.analytic.discrete import sampled_track_error_response, simulate_sampled_loop
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ConfigError
from adcs_mj.physics.sensors import (
    STANDARD_GRAVITY_M_S2,
    AccelerometerChannel,
    angular_acceleration,
    delay_split,
)
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.results import steady_amplitude
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
NOISY = with_overrides(CFG, {"sensor.noise_rms_g": 0.002})


def _channel_run(ch, aa, ab):
    ch.reset(aa[0], ab[0])
    out = []
    for x, y in zip(aa, ab, strict=True):
        ch.push(x, y)
        out.append(ch.measure())
    return np.array(out)


def _readings(n, seed=3):
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 2.0, n).tolist(), rng.normal(0.0, 2.0, n).tolist()


def test_noise_stream_follows_the_documented_scheme():
    n = 3000  # crosses the internal refill boundary (1024 samples) twice
    aa, ab = _readings(n)
    got = _channel_run(AccelerometerChannel(NOISY, 42), aa, ab)
    z = 0.002 * STANDARD_GRAVITY_M_S2 * np.random.default_rng(42).standard_normal(2 * n)
    assert_array_equal(got[:, 0], np.array(aa) + z[0::2], err_msg="A at sample k: sigma z[2k]")
    assert_array_equal(got[:, 1], np.array(ab) + z[1::2], err_msg="B at sample k: sigma z[2k+1]")


def test_noise_statistics_and_determinism():
    n = 20000
    zeros = [0.0] * n
    v = _channel_run(AccelerometerChannel(NOISY, 1), zeros, zeros)
    assert_allclose(v.std(axis=0), 0.002 * 9.80665, rtol=0.03,
                    err_msg="per-accelerometer rms (std error of the estimate 0.5 %)")
    assert abs(np.corrcoef(v.T)[0, 1]) < 0.03, "the two sensors' noises are independent"
    again = _channel_run(AccelerometerChannel(NOISY, 1), zeros, zeros)
    other = _channel_run(AccelerometerChannel(NOISY, 2), zeros, zeros)
    assert_array_equal(v, again, err_msg="same seed, same noise")
    assert not np.array_equal(v, other), "another seed, another noise"
    assert AccelerometerChannel(CFG, 3).passthrough, "an ideal channel draws nothing"


def test_batched_channel_world_i_equals_its_single_channel():
    n, seeds = 1500, [11, 3, 8]
    cfgs = [NOISY, with_overrides(NOISY, {"sensor.gain_error": 0.1}), CFG]
    aa = np.random.default_rng(0).normal(size=(n, 3))
    ab = np.random.default_rng(1).normal(size=(n, 3))
    batch = AccelerometerChannel(cfgs, seeds)
    batch.reset(aa[0], ab[0])
    got = []
    for k in range(n):
        batch.push(aa[k], ab[k])
        got.append(np.stack(batch.measure()))
    got = np.array(got)  # (n, 2, 3)
    for i, (c, s) in enumerate(zip(cfgs, seeds, strict=True)):
        ref = _channel_run(AccelerometerChannel(c, s), aa[:, i].tolist(), ab[:, i].tolist())
        assert_array_equal(got[:, :, i], ref, err_msg=f"world {i}")


def test_gain_error_scales_each_reading_and_the_angular_estimate():
    cfg = with_overrides(CFG, {"sensor.gain_error": 0.1})
    aa, ab = _readings(200)
    got = _channel_run(AccelerometerChannel(cfg, 0), aa, ab)
    assert_allclose(got, 1.1 * np.column_stack([aa, ab]), rtol=1e-15, atol=0)
    est = angular_acceleration(got[:, 0], got[:, 1], CFG.sensor.separation_m)
    assert_allclose(est, 1.1 * (np.array(aa) - np.array(ab)) / 0.05, rtol=1e-13)


def test_whole_period_delay_is_a_shift_register():
    cfg = with_overrides(CFG, {"sensor.delay_s": 3 * CFG.servo.sample_period_s})
    assert delay_split(cfg) == (3, 0)
    aa, ab = _readings(50)
    got = _channel_run(AccelerometerChannel(cfg, 0), aa, ab)
    assert_array_equal(got[3:, 0], aa[:-3], err_msg="sample k sees the reading of k - 3")
    assert_array_equal(got[:3, 0], [aa[0]] * 3, err_msg="before the run: the rest reading")


@pytest.mark.parametrize("delay,match", [
    (-1e-5, "sensor.delay_s = -1e-05"),
    (1.5e-5, "a whole number of physics steps"),
    (float("nan"), "sensor.delay_s"),
])
def test_bad_delay_is_refused_at_load(delay, match):
    with pytest.raises(ConfigError, match=match):
        with_overrides(CFG, {"sensor.delay_s": delay})


# -- timing: the readings are taken at t_k, so results converge as h -> 0 -----------------

def _vibration_error(cfg, gain, freq=80.0, amp_g=1.0, duration_s=0.2):
    scn = scenarios.vibration("x", freq, amp_g, duration_s=duration_s)
    res = Simulator(cfg, scn, gain=gain, filter="none").run()
    t, pes = res.signals["time_s"], res.signals["pes_tracks"]
    keep = t >= 0.1
    return steady_amplitude(t[keep], pes[keep], freq)


def test_residual_at_l_opt_converges_as_the_physics_step_shrinks():
    """The defect this seam fixes: read at t_k - h, the 80 Hz residual at L_opt moved by
    34 % between h = 1e-5 and 2.5e-6. Read at t_k it must agree within 3 % (it agrees to
    ~1e-6) and match the closed-form sampled loop at each h."""
    amps = {}
    for h in (1e-5, 2.5e-6):
        cfg = with_overrides(CFG, {"simulation.timestep_s": h})
        amps[h] = _vibration_error(cfg, "opt", duration_s=0.15)
        ref = abs(sampled_track_error_response(cfg, cfg.l_opt, "none", [80.0])[0]) \
            * 9.80665
        assert_allclose(amps[h], ref, rtol=0.01,
                        err_msg=f"MuJoCo vs the closed-form sampled loop at h = {h:g}")
    assert_allclose(amps[1e-5], amps[2.5e-6], rtol=0.03)
    # and the closed form itself no longer depends on h
    lo = [abs(sampled_track_error_response(
        with_overrides(CFG, {"simulation.timestep_s": h}), CFG.l_opt, "none", [80.0])[0])
        for h in (1e-5, 5e-6, 2.5e-6)]
    assert_allclose(lo, lo[-1], rtol=1e-4)


@pytest.mark.parametrize("delay_steps", [2, 7])
def test_delayed_readings_match_the_sampled_loop_with_that_delay(delay_steps):
    cfg = with_overrides(CFG, {"sensor.delay_s": delay_steps * CFG.simulation.timestep_s})
    scn = scenarios.vibration("x", 80.0, 1.0, duration_s=0.05)
    res = Simulator(cfg, scn, gain="opt", filter="none").run()
    ana = simulate_sampled_loop(cfg, cfg.l_opt, "none",
                                {"xs_dd": res.signals["frame_accel_cmd"][:, 0]})
    err = np.abs(ana.xe_tracks - res.signals["pes_tracks"]).max()
    assert err < 2e-3 * np.abs(ana.xe_tracks).max()
    # a delay costs compensation: the residual grows with it
    ideal = Simulator(CFG, scn, gain="opt", filter="none").run()
    assert np.abs(res.signals["pes_tracks"][-400:]).max() > \
        1.5 * np.abs(ideal.signals["pes_tracks"][-400:]).max()


def test_delay_noise_and_gain_error_agree_between_single_and_batched_engines():
    cfg = with_overrides(NOISY, {"sensor.delay_s": 7e-5, "sensor.gain_error": 0.05})
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.02)
    worlds = [World(cfg, scn, gain=g, filter="lp400", seed=s) for g, s in (("opt", 1), (0.0, 2))]
    batch = BatchSimulator(worlds, threads=2).run()
    for w, res in zip(worlds, batch.results, strict=True):
        one = Simulator(w.cfg, w.scenario, gain=w.gain, filter=w.filter, seed=w.seed).run()
        for name, sig in one.signals.items():
            assert_array_equal(res.signals[name], sig, err_msg=name)


def test_digital_limit_stays_physical_closed_form():
    """Read at t_k with the previous current held, the measured acceleration still holds
    that current's reaction: the unfiltered limit is 1 / (I_act (M^-1)_33) L_opt."""
    from adcs_mj.analytic import sampled_stability_limit
    from adcs_mj.analytic.hda import mass_matrix

    minv = np.linalg.inv(mass_matrix(CFG))
    closed = 1.0 / (CFG.actuator.inertia_kg_m2 * minv[2, 2])
    got = sampled_stability_limit(CFG, "none") / CFG.l_opt
    assert math.isclose(got, closed, rel_tol=0.02), (got, closed)


# -- the accelerometer chain, term by term against its closed form ------------------------

def _sine_through(cfg, freq_hz, n_periods=40, amp=1.0):
    """A sampled sine through one channel: (input, output of A) at the servo rate."""
    T = cfg.servo.sample_period_s
    k = np.arange(int(n_periods / (freq_hz * T)))
    x = amp * np.sin(2 * np.pi * freq_hz * k * T)
    out = _channel_run(AccelerometerChannel(cfg, 0), x.tolist(), np.zeros(len(k)).tolist())
    return k * T, x, out[:, 0]


def _gain_phase(t, y, freq_hz):
    w = 2 * np.pi * freq_hz
    basis = np.column_stack([np.sin(w * t), np.cos(w * t)])
    (s, c), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return math.hypot(s, c), math.degrees(math.atan2(c, s))


def test_ac_coupling_is_a_first_order_high_pass_with_the_discharge_time():
    cfg = with_overrides(CFG, {"sensor.discharge_time_s": 0.1})
    t, _, y = _sine_through(cfg, 5.0, n_periods=30)
    keep = t > 2.0  # five time constants: the start-up has decayed
    gain, phase = _gain_phase(t[keep], y[keep], 5.0)
    wt = 2 * np.pi * 5.0 * 0.1
    assert_allclose(gain, wt / math.hypot(1.0, wt), rtol=1e-3)
    assert_allclose(phase, math.degrees(math.atan(1.0 / wt)), atol=0.05)  # 17.66 deg lead
    # constant input at rest: the discharged amplifier reads zero
    const = _channel_run(AccelerometerChannel(cfg, 0), [3.0] * 100, [3.0] * 100)
    assert np.abs(const).max() < 1e-12


def test_resonance_far_above_nyquist_keeps_the_continuous_response_in_band():
    fn, zeta = 120e3, 0.025
    cfg = with_overrides(CFG, {"sensor.resonance_hz": fn, "sensor.resonance_damping_ratio": zeta})
    for f in (80.0, 1000.0):
        t, _, y = _sine_through(cfg, f, n_periods=60)
        gain, phase = _gain_phase(t[len(t) // 2:], y[len(t) // 2:], f)
        h = 1.0 / (1 - (f / fn) ** 2 + 2j * zeta * f / fn)
        assert_allclose(gain, abs(h), rtol=1e-4)
        assert_allclose(phase, math.degrees(np.angle(h)), atol=0.01)
    const = _channel_run(AccelerometerChannel(cfg, 0), [2.0] * 50, [2.0] * 50)
    assert_allclose(const, 2.0, rtol=1e-12, err_msg="unity DC gain from the first sample on")


def test_noise_density_adds_in_power_at_the_servo_rate():
    cfg = with_overrides(CFG, {"sensor.noise_density_g_rthz": 2e-4, "sensor.noise_rms_g": 0.01})
    n = 20000
    v = _channel_run(AccelerometerChannel(cfg, 4), [0.0] * n, [0.0] * n)
    expect = math.sqrt(0.01 ** 2 + (2e-4) ** 2 * 10000.0) * STANDARD_GRAVITY_M_S2
    assert_allclose(v.std(axis=0), expect, rtol=0.03)


def test_range_clips_and_the_adc_quantises():
    cfg = with_overrides(CFG, {"sensor.range_g": 1000.0, "sensor.adc_bits": 12,
                               "sensor.adc_range_g": 1000.0})
    x = np.linspace(-1500.0, 1500.0, 2001) * STANDARD_GRAVITY_M_S2
    out = _channel_run(AccelerometerChannel(cfg, 0), x.tolist(), x.tolist())[:, 0]
    q = 2 * 1000.0 * STANDARD_GRAVITY_M_S2 / 2 ** 12
    assert np.abs(out).max() <= 1000.0 * STANDARD_GRAVITY_M_S2 + q / 2
    inside = np.abs(x) < 990.0 * STANDARD_GRAVITY_M_S2
    assert np.abs(out[inside] - x[inside]).max() <= q / 2 + 1e-9
    assert_allclose(out / q, np.round(out / q), atol=1e-9, err_msg="multiples of the LSB")


def test_mismatched_pair_leaks_linear_acceleration_delta_a_over_s():
    """Frame y vibration moves both sensors along their sensing axis: a pair mismatched by
    delta reads delta * a_y / s of angular acceleration that is not there."""
    cfg = with_overrides(CFG, {"sensor.gain_error_a": 0.025, "sensor.gain_error_b": -0.025})
    scn = scenarios.vibration("y", 80.0, 0.5, duration_s=0.05)
    res = Simulator(cfg, scn, gain=0.0).run().signals
    sep = CFG.sensor.separation_m
    sensed = res["hda_theta_dd_sensed_rad_s2"]
    true = angular_acceleration(res["accel_a_true_m_s2"], res["accel_b_true_m_s2"], sep)
    common = 0.5 * (res["accel_a_true_m_s2"] + res["accel_b_true_m_s2"])
    assert_allclose(sensed - true, 0.05 * common / sep, rtol=1e-9, atol=1e-12)
    # the common acceleration is the HDA's own y acceleration: at 80 Hz, above the 35 Hz
    # mount mode, a fraction of the frame's 0.5 g, but far from nothing
    assert 0.1 * 9.80665 < np.abs(common[200:]).max() < 0.5 * 9.80665


def test_transverse_sensitivity_reads_the_perpendicular_axis_in_the_engine():
    cfg = with_overrides(CFG, {"sensor.transverse_sensitivity": 0.05})
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.03)
    sig = Simulator(cfg, scn, gain=0.0).run().signals
    for s in ("a", "b"):
        assert_allclose(sig[f"accel_{s}_m_s2"],
                        sig[f"accel_{s}_true_m_s2"] + 0.05 * sig[f"accel_{s}_perp_m_s2"],
                        rtol=1e-12, atol=1e-12)
    assert np.abs(sig["accel_a_perp_m_s2"]).max() > 0.3 * 9.80665, "x shakes across the axis"


def test_every_chain_term_agrees_between_single_and_batched_engines():
    spec = {"sensor.gain_error_a": 0.025, "sensor.gain_error_b": -0.025,
            "sensor.transverse_sensitivity": 0.05, "sensor.discharge_time_s": 0.1,
            "sensor.resonance_hz": 120e3, "sensor.noise_density_g_rthz": 2e-4,
            "sensor.range_g": 1000.0, "sensor.adc_bits": 16, "sensor.adc_range_g": 1000.0}
    full = with_overrides(CFG, spec)
    scn = scenarios.vibration("y", 80.0, 0.5, duration_s=0.02)
    worlds = [World(full, scn, gain="opt", seed=3), World(CFG, scn, gain="opt", seed=3)]
    batch = BatchSimulator(worlds, threads=2).run()
    for w, res in zip(worlds, batch.results, strict=True):
        one = Simulator(w.cfg, w.scenario, gain=w.gain, seed=w.seed).run()
        for name in ("pes_tracks", "accel_a_m_s2", "accel_b_m_s2", "current_a"):
            assert_array_equal(res.signals[name], one.signals[name], err_msg=name)
