"""The sampled loop: against a literal step-by-step run of the timing contract, against
its own frequency response, and converging to the continuous loop as T shrinks."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.signal import cont2discrete

from adcs_mj.analytic import (
    LOOP_INPUTS,
    PLANT_OUTPUTS,
    SAMPLED_OUTPUTS,
    closed_loop_poles,
    plant_matrices,
    sampled_closed_loop,
    sampled_closed_loop_poles,
    sampled_config,
    sampled_track_error_response,
    sampled_vs_continuous,
    simulate_sampled_loop,
    track_error_response,
)
from adcs_mj.config import DriveConfig
from adcs_mj.controllers.discretize import tustin
from adcs_mj.errors import ConfigError, ScenarioError

CFG = DriveConfig()


class _DirectForm:
    """y_k = (sum b_i x_{k-i} - sum_{i>0} a_i y_{k-i}) / a_0, as a digital servo runs it."""

    def __init__(self, b, a):
        self.b, self.a = np.asarray(b, float), np.asarray(a, float)
        self.x = np.zeros(len(b))
        self.y = np.zeros(len(a))

    def __call__(self, xk):
        self.x = np.roll(self.x, 1)
        self.x[0] = xk
        yk = (self.b @ self.x - self.a[1:] @ self.y[:len(self.a) - 1]) / self.a[0]
        self.y = np.roll(self.y, 1)
        self.y[0] = yk
        return yk


def _literal_timing_contract(cfg, gain, corner_hz, d):
    """docs/timing.md, step by step: ZOH at h, N sub-steps, accelerometer read at t_k
    with the previous sample's inputs still held."""
    p = plant_matrices(cfg)
    h, n_sub = cfg.simulation.timestep_s, cfg.steps_per_sample
    T = h * n_sub
    Bw = np.hstack([p.Bd, p.Bu])
    ia, ie = PLANT_OUTPUTS.index("theta_hda_dd"), PLANT_OUTPUTS.index("Xe")
    Ca, Da = p.C[ia], np.concatenate([p.Dd[ia], p.Du[ia]])
    Ad, Bd, *_ = cont2discrete((p.A, Bw, p.C, np.zeros((p.C.shape[0], 7))), h, method="zoh")
    lead = _DirectForm(*tustin(cfg.servo.detent_lead_num, cfg.servo.detent_lead_den, T))
    if corner_hz is None:
        filt = _DirectForm([1.0], [1.0])
    else:
        wc = 2 * np.pi * corner_hz
        zeta = cfg.sensor.filter_damping_ratio
        filt = _DirectForm(*tustin([wc * wc], [1.0, 2 * zeta * wc, wc * wc], T))
    amp, kp = cfg.actuator.amplifier_a_per_v, cfg.servo.detent_gain
    lq = gain * cfg.sensor.gain_v_per_rad_s2 * (1 + cfg.sensor.gain_error)
    x = np.zeros(p.A.shape[0])
    accel_seen = Ca @ x  # k = 0: mj_forward at t = 0 with zero inputs
    xe, cur = [], []
    for dk in d:
        pes = p.C[ie] @ x
        u = amp * (lq * filt(accel_seen) - kp * lead(pes))
        w = np.concatenate([dk, [u]])
        for _ in range(n_sub):
            x = Ad @ x + Bd @ w
        accel_seen = Ca @ x + Da @ w  # = theta_hda_dd(t_{k+1}) with inputs w_k held
        xe.append(pes)
        cur.append(u)
    return np.array(xe), np.array(cur)


@pytest.mark.parametrize("gain_factor,filter_,corner", [(1.0, "lp400", 400.0),
                                                         (2.0, "none", None),
                                                         (0.0, "lp200", 200.0)])
def test_sampled_loop_is_the_timing_contract(gain_factor, filter_, corner):
    rng = np.random.default_rng(7)
    d = rng.normal(size=(300, 6)) * np.array([9.81, 9.81, 50.0, 5.0, 5.0, 0.05])
    ref_xe, ref_i = _literal_timing_contract(CFG, gain_factor * CFG.l_opt, corner, d)
    run = simulate_sampled_loop(CFG, gain_factor * CFG.l_opt, filter_, d)
    assert_allclose(run.xe_tracks, ref_xe, rtol=0, atol=1e-9 * np.abs(ref_xe).max(),
                    err_msg="Xe at the samples")
    assert_allclose(run.current_a, ref_i, rtol=0, atol=1e-9 * np.abs(ref_i).max(),
                    err_msg="coil current")
    assert_allclose(run.time_s, np.arange(300) * 5e-5, rtol=0, atol=1e-15)


def test_timestep_equal_to_sample_period_also_matches():
    cfg = sampled_config(CFG, sample_rate_hz=10000.0, timestep_s=1e-4)
    assert cfg.steps_per_sample == 1
    d = np.zeros((200, 6))
    d[:50, 0] = 9.81
    ref_xe, _ = _literal_timing_contract(cfg, CFG.l_opt, None, d)
    run = simulate_sampled_loop(cfg, CFG.l_opt, "none", {"xs_dd": d[:, 0]})
    assert_allclose(run.xe_tracks, ref_xe, rtol=0, atol=1e-9 * np.abs(ref_xe).max())


def test_steady_state_sinusoid_matches_the_sampled_frequency_response():
    f, T = 80.0, CFG.servo.sample_period_s
    k = np.arange(int(0.6 / T))
    d = np.sin(2 * np.pi * f * k * T)
    run = simulate_sampled_loop(CFG, 0.5 * CFG.l_opt, "lp400", {"xs_dd": d})
    H = sampled_track_error_response(CFG, 0.5 * CFG.l_opt, "lp400", [f])[0]
    tail = k >= len(k) // 2  # the slowest loop pole (-40 rad/s) has decayed by then
    expected = np.imag(H * np.exp(2j * np.pi * f * k * T))
    assert_allclose(run.xe_tracks[tail], expected[tail], rtol=0, atol=1e-6 * abs(H))


@pytest.mark.parametrize("fixed", ["N", "h=T"])
def test_sampled_response_converges_to_the_continuous_one(fixed):
    f = [80.0]
    c0 = abs(track_error_response(CFG, 0.0, "none", f)[0])
    for gain in (0.0, CFG.l_opt):
        cont = track_error_response(CFG, gain, "none", f)[0]
        diffs = []
        for rate in (10e3, 40e3, 160e3):
            h = None if fixed == "N" else 1.0 / rate
            samp = sampled_track_error_response(CFG, gain, "none", f, sample_rate_hz=rate,
                                                timestep_s=h)[0]
            diffs.append(abs(samp - cont) / c0)
        # First order in T: a 4x faster servo cuts the difference about 4x.
        assert diffs[0] > diffs[1] > diffs[2], f"L = {gain}: {diffs}"
        assert diffs[1] < diffs[0] / 3 and diffs[2] < diffs[1] / 3, f"L = {gain}: {diffs}"
        assert diffs[2] < 5e-3
        table = sampled_vs_continuous(CFG, gain, "none", f, [10e3, 40e3, 160e3],
                                      timestep="fixed_n" if fixed == "N" else "T")
        assert_allclose(table[:, 0], diffs, rtol=1e-12)


def test_sampled_poles_inside_unit_circle_and_near_exp_pT():
    T = CFG.servo.sample_period_s
    for gain in (0.0, CFG.l_opt):
        z = sampled_closed_loop_poles(CFG, gain, "lp400")
        assert np.abs(z).max() < 1.0
        # The slow continuous poles (mount modes) map to z = exp(p T).
        for p in closed_loop_poles(CFG, gain, "lp400"):
            if abs(p) < 600.0:
                assert np.min(np.abs(z - np.exp(p * T))) < 2e-3, f"pole {p}"


def test_sampled_closed_loop_names_and_bad_rates():
    sys = sampled_closed_loop(CFG, CFG.l_opt, "lp200")
    assert sys.dt == pytest.approx(5e-5, rel=1e-15)
    assert sys.input_labels == list(LOOP_INPUTS)
    assert sys.output_labels == list(SAMPLED_OUTPUTS)
    assert "theta_dd_meas" in sys.state_labels
    with pytest.raises(ConfigError, match="servo.sample_rate_hz"):
        sampled_closed_loop(CFG, 0.0, sample_rate_hz=3000.0)
    with pytest.raises(ConfigError, match="simulation.timestep_s"):
        sampled_closed_loop(CFG, 0.0, sample_rate_hz=20000.0, timestep_s=3e-5)
    with pytest.raises(ScenarioError, match="disturbance_samples"):
        simulate_sampled_loop(CFG, 0.0, "none", np.zeros((10, 5)))
    with pytest.raises(ScenarioError, match="disturbance_samples"):
        simulate_sampled_loop(CFG, 0.0, "none", {"zs_dd": np.zeros(3)})


def test_sampled_run_is_deterministic():
    d = np.random.default_rng(0).normal(size=(100, 6))
    a = simulate_sampled_loop(CFG, CFG.l_opt, "lp400", d)
    b = simulate_sampled_loop(CFG, CFG.l_opt, "lp400", d)
    for name in SAMPLED_OUTPUTS:
        np.testing.assert_array_equal(a.outputs[name], b.outputs[name])


def test_sampled_stability_limit_is_the_one_sample_feedthrough_loop():
    """The digital loop's limit is not a sampling effect that vanishes with rate.

    The servo sees the HDA's angular acceleration one physics step late, and that
    reading already contains the reaction of the previous current: u_k = -x I_act
    (M^-1)_33 u_{k-1} + ..., with x = L / L_opt. That recursion leaves the unit circle
    at x = 1 / (I_act (M^-1)_33) whatever the sample rate -- about 8.2 for the thesis
    drive, four times below the continuous loop's limit (where the same loop is
    algebraic and well posed for every L > 0).
    """
    from adcs_mj.analytic import (
        mass_matrix,
        sampled_closed_loop_poles,
        sampled_stability_limit,
        stability_limit,
    )
    from adcs_mj.config import DriveConfig, with_overrides

    cfg = DriveConfig()
    limit = sampled_stability_limit(cfg, "none")
    assert np.abs(sampled_closed_loop_poles(cfg, 0.999 * limit, "none")).max() < 1.0
    assert np.abs(sampled_closed_loop_poles(cfg, 1.001 * limit, "none")).max() > 1.0
    closed_form = cfg.l_opt / (cfg.actuator.inertia_kg_m2 * np.linalg.inv(mass_matrix(cfg))[2, 2])
    errors = []
    for rate in (20000.0, 80000.0, 320000.0):
        fast = with_overrides(cfg, {"servo.sample_rate_hz": rate,
                                    "simulation.timestep_s": 1.0 / (5 * rate)})
        errors.append(abs(sampled_stability_limit(fast, "none", rtol=1e-7) / closed_form - 1))
    # converges like the sample period: 4x faster, 4x closer
    assert errors[0] < 0.01 and errors[0] / errors[-1] > 8 and errors[-1] < 5e-4, errors
    assert limit < 0.5 * stability_limit(cfg, "none")
