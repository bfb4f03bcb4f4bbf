"""The drive servo on the pure-inertia arm: detent lead and loop against closed forms,
seek calibration, bumpless switch, velocity profile, protocol and argument checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import signal

from adcs_mj.config import DriveConfig, ServoConfig, default_config, with_overrides
from adcs_mj.controllers import (
    Controller,
    DriveServo,
    PureInertiaArm,
    SeekProfile,
    check_controller,
    run_reference,
)
from adcs_mj.controllers.examples import PDTrackFollower
from adcs_mj.errors import ConfigError, ScenarioError

CFG = DriveConfig()
S, A = CFG.servo, CFG.actuator
T = S.sample_period_s
KTPD = S.tracks_per_rad
ACC_PER_A = A.torque_constant_n_m_per_a / A.inertia_kg_m2  # rad/s^2 per A


# -- detent lead and loop --------------------------------------------------------------------

def test_lead_coefficients_are_the_closed_form_bilinear_lead():
    (c1, c0), (_, p) = S.detent_lead_num, S.detent_lead_den
    k = 2.0 / T
    b, a = DriveServo(CFG).lead_coefficients
    # (c1 s + c0)/(s + p) with s = k (z - 1)/(z + 1)
    assert_allclose(b, [(c1 * k + c0) / (k + p), (c0 - c1 * k) / (k + p)], rtol=1e-12,
                    err_msg="lead numerator")
    assert_allclose(a, [1.0, (p - k) / (k + p)], rtol=1e-12, err_msg="lead denominator")


def test_detent_lead_difference_equation_is_lfilter():
    servo = DriveServo(CFG, gain=0.0, start="detent")
    servo.reset(target_tracks=0.0)
    pes = 0.02 * np.random.default_rng(0).standard_normal(2000)  # small: never clipped
    cur = np.array([servo.update(p, 0.0, 0.0, 0.0) for p in pes.tolist()])
    b, a = servo.lead_coefficients
    ref = A.amplifier_a_per_v * (-S.detent_gain * signal.lfilter(b, a, pes) + 0.0)
    assert np.abs(cur).max() < S.current_limit_a
    assert_array_equal(cur, ref, err_msg="detent current must be -K_amp K_p,det lfilter(b, a, pes)")


def _detent_loop_matrix():
    """Closed detent loop on the bare arm, state [phi, v, lead state], target 0, L = 0."""
    b, a = DriveServo(CFG).lead_coefficients
    g = -S.detent_gain * A.amplifier_a_per_v * ACC_PER_A  # arm accel per unit lead output
    c = np.array([b[0] * KTPD, 0.0, 1.0])  # lead output y = s + b0 pes
    # phi' = phi + T v + T^2/2 g y,  v' = v + T g y,  s' = b1 pes - a1 y
    free = np.array([[1.0, T, 0.0], [0.0, 1.0, 0.0], [b[1] * KTPD, 0.0, 0.0]])
    return free + np.outer([0.5 * T * T * g, T * g, -a[1]], c)


def test_detent_closed_loop_poles_are_the_characteristic_roots():
    b, a = DriveServo(CFG).lead_coefficients
    poles = np.sort_complex(np.linalg.eigvals(_detent_loop_matrix()))
    # 1 + K_p C(z) P(z) = 0, P(z) = G T^2 (z + 1) / (2 (z - 1)^2) (ZOH of G / s^2)
    gt = S.detent_gain * A.amplifier_a_per_v * ACC_PER_A * KTPD * T * T / 2.0
    char = np.polyadd(np.polymul(np.polymul([1, -1], [1, -1]), a), gt * np.polymul(b, [1, 1]))
    assert_allclose(poles, np.sort_complex(np.roots(char)), rtol=1e-9,
                    err_msg="state-space and transfer-function poles must agree")
    assert np.abs(poles).max() < 0.96, f"detent loop must be stable: |z| = {np.abs(poles)}"


def test_detent_loop_margin_and_bandwidth_are_the_theses():
    b, a = DriveServo(CFG).lead_coefficients
    f = np.linspace(100.0, 2000.0, 190_001)
    z = np.exp(2j * np.pi * f * T)
    loop = (S.detent_gain * A.amplifier_a_per_v * (b[0] * z + b[1]) / (z + a[1])
            * ACC_PER_A * KTPD * T * T * (z + 1) / (2 * (z - 1) ** 2))
    k = np.argmin(np.abs(np.abs(loop) - 1.0))
    pm = 180.0 + np.degrees(np.angle(loop[k]))
    assert 350.0 < f[k] < 450.0, f"crossover {f[k]:.0f} Hz, docs/model.md says about 400 Hz"
    assert 25.0 < pm < 35.0, f"phase margin {pm:.1f} deg, docs/model.md says about 30 deg"


def test_detent_step_response_is_the_matrix_power_and_decays_at_the_slowest_pole():
    n, pes0 = 400, 0.2
    run = run_reference(CFG, DriveServo(CFG, gain=0.0, start="detent"), target_tracks=0.0,
                        n_samples=n, phi_rad=pes0 / KTPD)
    mat = _detent_loop_matrix()
    x, ref = np.array([pes0 / KTPD, 0.0, 0.0]), np.empty(n)
    for k in range(n):
        ref[k] = KTPD * x[0]
        x = mat @ x
    assert_allclose(run.pes_tracks, ref, rtol=1e-9, atol=1e-12 * pes0,
                    err_msg="simulated detent loop vs closed-form A^k x0")
    zmax = np.abs(np.linalg.eigvals(mat)).max()
    # for x_k = A r^k cos(theta k + phi), x_k^2 - x_{k-1} x_{k+1} = A^2 sin^2(theta) r^(2k):
    # a phase-free envelope (the faster real pole has faded by (0.887/0.953)^100 < 1e-3)
    p = run.pes_tracks
    q = p[1:-1] ** 2 - p[:-2] * p[2:]
    assert_allclose(math.sqrt(q[200 - 1] / q[100 - 1]), zmax ** 100, rtol=0.01,
                    err_msg="decay over 100 samples is |z_max|^100")
    assert -0.6 * pes0 < run.pes_tracks.min() < 0, "overshoot of a 30-degree-margin loop"


# -- seek calibration -------------------------------------------------------------------------

def _seek_metrics(run):
    pes = run.pes_tracks
    k_arr = int(np.argmax(np.abs(pes) < 0.5))
    k_set = int(np.nonzero(np.abs(pes) >= 0.1)[0][-1]) + 1
    return {"arrival_ms": 1e3 * k_arr * T, "settle_ms": 1e3 * k_set * T,
            "overshoot_tracks": float(np.abs(pes[k_arr:]).max()), "k_arrival": k_arr}


@pytest.fixture(scope="module")
def seeks():
    out = {}
    for tracks in (400, 1300, 2000):
        run = run_reference(CFG, DriveServo(CFG, gain=0.0), target_tracks=float(tracks),
                            n_samples=1600)
        out[tracks] = (run, _seek_metrics(run))
    return out


def _ideal_seek_ms(tracks):
    """Accelerate at K_t I_lim / I_act, decelerate at a_d, coast at v_coast if reached."""
    a_m = ACC_PER_A * S.current_limit_a
    a_d = S.seek_decel_fraction * a_m
    dist = tracks / KTPD
    v_peak = math.sqrt(2.0 * dist / (1.0 / a_m + 1.0 / a_d))
    if v_peak <= S.coast_velocity_rad_s:
        return 1e3 * (v_peak / a_m + v_peak / a_d)
    vc = S.coast_velocity_rad_s
    return 1e3 * (vc / a_m + vc / a_d + (dist - vc * vc / (2 * a_m) - vc * vc / (2 * a_d)) / vc)


def test_1300_track_seek_arrives_in_about_14_ms(seeks):
    m = seeks[1300][1]
    assert 13.5 <= m["arrival_ms"] <= 14.5, f"1300-track arrival {m['arrival_ms']:.2f} ms"
    assert m["settle_ms"] - m["arrival_ms"] <= 2.5, f"settles {m['settle_ms']:.2f} ms"
    assert m["overshoot_tracks"] < 0.5, "the heads never leave the arrival band"


@pytest.mark.parametrize("tracks", [400, 1300, 2000])
def test_seek_time_follows_the_bang_coast_bang_closed_form(seeks, tracks):
    m = seeks[tracks][1]
    # the loop's lag (1/w_v = 0.23 ms) and the 0.5-track arrival band shift it a little
    assert_allclose(m["arrival_ms"], _ideal_seek_ms(tracks), atol=0.4,
                    err_msg=f"{tracks}-track arrival vs the ideal profile's seek time")
    assert m["overshoot_tracks"] < 0.5
    assert m["settle_ms"] - m["arrival_ms"] <= 2.5


def test_seek_time_grows_with_length_and_long_seeks_coast(seeks):
    arr = [seeks[n][1]["arrival_ms"] for n in (400, 1300, 2000)]
    sett = [seeks[n][1]["settle_ms"] for n in (400, 1300, 2000)]
    assert arr == sorted(arr) and sett == sorted(sett), f"monotone: {arr}, {sett}"
    vmax = {n: seeks[n][0].velocity_rad_s.max() for n in (1300, 2000)}
    assert vmax[1300] < S.coast_velocity_rad_s, "1300 tracks do not reach the coast velocity"
    assert_allclose(vmax[2000], S.coast_velocity_rad_s, rtol=1e-3, err_msg="2000 tracks coast")
    run = seeks[1300][0]
    assert np.abs(run.current_a).max() == S.current_limit_a, "the seek accelerates at the limit"


def test_shipped_toml_carries_the_calibrated_defaults():
    shipped, code = default_config().servo, ServoConfig()
    for name in ("current_limit_a", "seek_decel_fraction", "coast_velocity_rad_s"):
        assert getattr(shipped, name) == getattr(code, name), name


def test_bare_sqrt_profile_overshoots_which_is_why_ptos_is_default():
    run = run_reference(CFG, DriveServo(CFG, gain=0.0, profile="sqrt"), target_tracks=1300.0,
                        n_samples=1600)
    m = _seek_metrics(run)
    # the proportional loop lags sqrt(2 a x) by a_d / w_v: the arm arrives too fast
    assert m["overshoot_tracks"] > 1.0


# -- bumpless switch ---------------------------------------------------------------------------

def test_switch_to_detent_is_bumpless(seeks):
    run, m = seeks[1300]
    ks = int(np.argmax(run.mode == 1.0))
    assert ks == m["k_arrival"], "switches at the first sample within detent_switch_tracks"
    assert np.all(run.mode[ks:] == 1.0), "once in detent, stays in detent"
    cur = run.current_a
    # at the switch, the current is the seek law's
    vref = SeekProfile(CFG)(-run.pes_tracks[ks])
    u = S.seek_gain_a_per_rad_s * (vref - run.velocity_rad_s[ks])
    assert cur[ks] == A.amplifier_a_per_v * (u + 0.0)
    natural = np.abs(np.diff(cur[ks - 10:ks])).max()
    jumps = np.abs(np.diff(cur[ks - 1:ks + 4]))
    assert jumps.max() <= 1.2 * natural, f"jumps {jumps} vs the seek's own change {natural}"
    # a detent loop started at rest instead would have jumped by K_p,det b0 |pes| + |i|
    b0 = DriveServo(CFG).lead_coefficients[0][0]
    naive = abs(-S.detent_gain * b0 * run.pes_tracks[ks] - cur[ks - 1])
    assert naive > 5 * natural


def test_on_track_servo_starts_in_detent_with_zero_current():
    servo = DriveServo(CFG, gain="opt")
    servo.reset(target_tracks=0.0)
    assert servo.update(0.0, 0.0, 0.0, 0.0) == 0.0
    assert servo.mode == 1.0 and servo.velocity_ref_rad_s == 0.0
    # and it holds the track against an HDA rotation, with ADCS, in detent
    i = servo.update(0.0, 0.0, 0.05, 0.0)  # theta_dd = 1 rad/s^2
    assert servo.mode == 1.0
    assert i == pytest.approx(A.amplifier_a_per_v * CFG.l_opt, rel=1e-15)


def test_adcs_acts_during_seeks():
    servo = DriveServo(CFG, gain="opt")
    servo.reset(target_tracks=1300.0)
    vref = SeekProfile(CFG)(1300.0)
    v = vref - 0.01  # a small velocity error: the loop is not saturated
    i0 = servo.update(-1300.0, v, 0.0, 0.0)
    i1 = servo.update(-1300.0, v, 0.05, 0.0)
    assert servo.mode == 0.0
    assert_allclose(i1 - i0, CFG.l_opt, rtol=1e-9, err_msg="ADCS adds L Q theta_dd in seek")


# -- velocity profile ---------------------------------------------------------------------------

def test_ptos_profile_is_c1_at_the_linear_zone_and_offset_by_the_loop_lag():
    p = SeekProfile(CFG)
    x0, a_d, w = p.linear_zone_tracks, p.decel_rad_s2, p.loop_bandwidth_rad_s
    assert_allclose(p.lag_rad_s, a_d / w, rtol=1e-15)
    assert_allclose(w, S.seek_gain_a_per_rad_s * A.amplifier_a_per_v * ACC_PER_A, rtol=1e-15)
    eps = 1e-6 * x0
    lo, hi = p(x0 - eps), p(x0 + eps)
    assert_allclose(lo, hi, rtol=1e-5, err_msg="continuous at the junction")
    slope_lin = (p(x0 - eps) - p(x0 - 3 * eps)) / (2 * eps)
    slope_sqrt = (p(x0 + 3 * eps) - p(x0 + eps)) / (2 * eps)
    assert_allclose(slope_lin, slope_sqrt, rtol=1e-4, err_msg="same slope at the junction")
    far = 1000.0
    assert_allclose(p(far), math.sqrt(2 * a_d * far / KTPD) - a_d / w, rtol=1e-15)
    assert p(-far) == -p(far) and p(0.0) == 0.0
    assert p(1e6) == S.coast_velocity_rad_s


@pytest.mark.parametrize("profile", ["ptos", "sqrt"])
def test_profile_used_in_update_is_seekprofile(profile):
    servo = DriveServo(CFG, gain=0.0, profile=profile)
    prof = SeekProfile(CFG, profile)
    for d in (1300.0, -800.0, 2.0, 0.9, -1.7, 1e5):
        servo.reset(target_tracks=d)
        servo.update(-d, 0.0, 0.0, 0.0)
        assert servo.velocity_ref_rad_s == prof(d), f"distance {d}"


# -- protocol and examples ------------------------------------------------------------------

def test_servo_and_example_follow_the_protocol():
    for ctl in (DriveServo(CFG), PDTrackFollower(CFG)):
        assert isinstance(ctl, Controller)
        check_controller(ctl)
    with pytest.raises(TypeError, match="lacks reset\\(\\), update\\(\\), mode"):
        check_controller(object())


def test_pd_example_places_its_poles():
    bw, zeta = 300.0, 0.7
    run = run_reference(CFG, PDTrackFollower(CFG, bandwidth_hz=bw, damping_ratio=zeta),
                        target_tracks=0.0, n_samples=600, phi_rad=0.5 / KTPD)
    # continuous step-from-offset response of s^2 + 2 zeta w s + w^2; sampling at 67 x
    # the bandwidth changes it by ~wT = 10 %
    w = 2 * math.pi * bw
    wd = w * math.sqrt(1 - zeta * zeta)
    t = run.time_s
    ref = 0.5 * np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))
    assert_allclose(run.pes_tracks, ref, atol=0.05 * 0.5, err_msg="PD loop vs continuous design")
    assert abs(run.pes_tracks[-1]) < 1e-4


def test_pure_inertia_arm_integrates_exactly():
    arm = PureInertiaArm(CFG, phi_rad=0.0, velocity_rad_s=1.0)
    for _ in range(100):
        arm.step(0.2)
    t, acc = 100 * T, ACC_PER_A * 0.2
    assert_allclose(arm.phi_rad, 1.0 * t + 0.5 * acc * t * t, rtol=1e-12)
    assert_allclose(arm.velocity_rad_s, 1.0 + acc * t, rtol=1e-12)


# -- bad arguments -------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs,match", [
    ({"profile": "linear"},
     r"profile = 'linear' is not allowed: expected one of \['ptos', 'sqrt'\]"),
    ({"start": "track"}, r"start = 'track' is not allowed: expected one of \['seek', 'detent'\]"),
    ({"gain": "opt2"}, r"gain = 'opt2' is not allowed: expected 'opt'"),
    ({"filter": "lp100"}, r"filter = 'lp100' is not allowed: expected one of \['none'"),
    ({"filter": -50.0}, r"filter = -50\.0 is not allowed"),
])
def test_servo_bad_arguments(kwargs, match):
    with pytest.raises(ScenarioError, match=match):
        DriveServo(CFG, **kwargs)


@pytest.mark.parametrize("kwargs,reset,match", [
    ({}, {"target_tracks": float("nan")},
     r"target_tracks = nan is not allowed: expected a finite number of tracks"),
    ({}, {"target_tracks": [1.0, 2.0]}, r"target_tracks = \[1\.0, 2\.0\] is not allowed"),
    ({}, {"target_tracks": np.zeros(3), "n_worlds": 4},
     r"target_tracks = .* expected a finite number of tracks or an array of shape \(4,\); "
     r"got shape \(3,\)"),
    ({"gain": [0.0, 1e-4]}, {"target_tracks": 0.0},
     r"n_worlds = None is not allowed: expected 2 \(gain has one value per world\)"),
])
def test_servo_bad_reset(kwargs, reset, match):
    servo = DriveServo(CFG, **kwargs)
    with pytest.raises(ScenarioError, match=match):
        servo.reset(**reset)


def test_higher_order_lead_is_refused_with_the_field_name():
    cfg = with_overrides(CFG, {"servo.detent_lead_num": [1.0, 2.0, 3.0],
                               "servo.detent_lead_den": [1.0, 5.0, 6.0]})
    with pytest.raises(ConfigError, match=r"servo\.detent_lead_den = \[1\.0, 5\.0, 6\.0\] is not "
                                          r"allowed: expected at most 2 coefficients"):
        DriveServo(cfg)


# -- the per-sample variant ------------------------------------------------------------------

@pytest.mark.parametrize("filt", ["none", "lp400"])
def test_per_sample_update_is_update_bit_for_bit(filt):
    """The inlined variant the engine calls gives update's currents and states exactly,
    through a seek, the switch to detent and the detent lead, with ADCS on."""
    rng = np.random.default_rng(7)
    ref, fast = (DriveServo(CFG, gain=3.0 * CFG.l_opt, filter=filt) for _ in range(2))
    for s in (ref, fast):
        s.reset(target_tracks=0.0)
    step = fast.per_sample_update()
    assert step != fast.update  # the inlined variant is the one in use
    pes = 40.0
    for _ in range(3000):
        a, b = rng.normal(0.0, 0.5, 2)
        vel = rng.normal(0.0, 0.2)
        i_ref, i_fast = ref.update(pes, vel, a, b), step(pes, vel, a, b)
        assert i_ref == i_fast
        assert (ref.mode, ref.adcs_v, ref.velocity_ref_rad_s) == \
            (fast.mode, fast.adcs_v, fast.velocity_ref_rad_s)
        pes *= 0.995  # a seek coming in: the servo switches to detent on the way
    assert ref.mode == fast.mode == 1.0  # detent reached (the lead's branch was compared)


def test_per_sample_update_is_update_where_nothing_is_inlined():
    """A batch, the decoupled path, a C(z), and a subclass with its own update run
    update itself."""
    from adcs_mj.controllers.adaptive import AdaptiveDriveServo

    batch = DriveServo.for_worlds([CFG, CFG], gain=[0.0, CFG.l_opt])
    batch.reset(target_tracks=np.zeros(2), n_worlds=2)
    dec = DriveServo(with_overrides(CFG, {"adcs.path": "decoupled"}))
    dec.reset(target_tracks=0.0)
    cz = DriveServo(with_overrides(CFG, {"adcs.compensator_num": [1.0, -0.5],
                                         "adcs.compensator_den": [1.0, 0.2]}))
    cz.reset(target_tracks=0.0)
    ada = AdaptiveDriveServo(CFG)
    ada.reset(target_tracks=0.0)
    class OwnLead(DriveServo):  # overrides a method the variant would inline
        __slots__ = ()

        def _servo_voltage(self, pes, vel):
            return 2.0 * super()._servo_voltage(pes, vel)

    own = OwnLead(CFG)
    own.reset(target_tracks=0.0)
    for s in (batch, dec, cz, ada, own):
        assert s.per_sample_update() == s.update, type(s).__name__
    plain = DriveServo(CFG)
    plain.reset(target_tracks=0.0)
    assert own.per_sample_update()(0.0, 0.0, 0.0, 0.0) == 0.0 == plain.update(0.0, 0.0, 0.0,
                                                                              0.0)
    assert own.update(1.0, 0.0, 0.0, 0.0) == 2.0 * plain.update(1.0, 0.0, 0.0, 0.0)
