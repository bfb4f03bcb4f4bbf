"""The continuous detent loop with ADCS: the central cancellation claim, poles from an
independently derived characteristic polynomial, sensor filters and bad inputs."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from adcs_mj.analytic import (
    LOOP_INPUTS,
    closed_loop,
    closed_loop_poles,
    resolve_filter,
    sensor_filter,
    track_error_response,
)
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ScenarioError

DENSE_HZ = np.logspace(0.0, 3.0, 301)  # 1 Hz - 1 kHz


def _assert_cancelled(cfg, ratio=1e-9, mismatch=1e-6):
    """|Xe| at L_opt <= ratio |Xe| at L = 0, and proportional to a small gain mismatch."""
    for inp in LOOP_INPUTS:
        e0 = np.abs(track_error_response(cfg, 0.0, "none", DENSE_HZ, inp))
        e1 = np.abs(track_error_response(cfg, cfg.l_opt, "none", DENSE_HZ, inp))
        assert np.all(e0 > 0), f"{inp}: the uncompensated error must not vanish"
        worst = float(np.max(e1 / e0))
        assert worst <= ratio, f"{inp}: |Xe(L_opt)| / |Xe(0)| = {worst:.3g} > {ratio:g}"
        # Not a special case at one point: just off L_opt the error is of the order of
        # the mismatch (docs/model.md: the error is proportional to the gain error).
        near = np.abs(track_error_response(cfg, cfg.l_opt * (1 + mismatch), "none", DENSE_HZ,
                                           inp)) / e0 / mismatch
        assert 0.05 < near.min() and near.max() < 20.0, \
            f"{inp}: |Xe(L_opt (1 + {mismatch:g}))| / |Xe(0)| / mismatch in " \
            f"[{near.min():.3g}, {near.max():.3g}]"


def test_lopt_cancels_every_disturbance_on_the_thesis_drive():
    cfg = DriveConfig()
    assert_allclose(cfg.l_opt, 3.7974e-4, rtol=1e-4, err_msg="L_opt of docs/model.md")
    _assert_cancelled(cfg)
    _assert_cancelled(cfg, mismatch=1e-9)


@st.composite
def drives(draw):
    sign = st.sampled_from([-1.0, 1.0])
    m = draw(st.floats(1.0, 6.0))
    cx = draw(sign) * draw(st.floats(1e-3, 1.2e-2))
    cy = draw(sign) * draw(st.floats(1e-3, 1.2e-2))
    inertia = m * (cx * cx + cy * cy) + draw(st.floats(2e-4, 5e-3))
    return with_overrides(DriveConfig(), {
        "hda.mass_kg": m, "hda.inertia_kg_m2": inertia, "hda.com_x_m": cx, "hda.com_y_m": cy,
        "hda.translation_freq_hz": draw(st.floats(10.0, 120.0)),
        "hda.rotation_freq_hz": draw(st.floats(20.0, 300.0)),
        "hda.translation_damping_ratio": draw(st.floats(0.02, 0.6)),
        "hda.rotation_damping_ratio": draw(st.floats(0.02, 0.6)),
        "hda.stiffness_coupling": draw(sign) * draw(st.floats(0.01, 0.6)),
        "hda.damping_coupling": draw(sign) * draw(st.floats(0.01, 0.6)),
        "hda.frequency_convention": draw(st.sampled_from(["damped", "natural"])),
    })


@settings(max_examples=25, deadline=None)
@given(cfg=drives())
def test_lopt_cancels_every_disturbance_whatever_the_hda(cfg):
    # The claim of docs/model.md section 4: independent of mass, inertia, mounts and CoM.
    _assert_cancelled(cfg)


def _poly_mat_det_and_cof33(M, B, K):
    P = [[np.array([M[i, j], B[i, j], K[i, j]]) for j in range(3)] for i in range(3)]
    def minor(r, c):
        rr = [k for k in range(3) if k != r]
        cc = [k for k in range(3) if k != c]
        return np.polysub(np.polymul(P[rr[0]][cc[0]], P[rr[1]][cc[1]]),
                          np.polymul(P[rr[0]][cc[1]], P[rr[1]][cc[0]]))
    det = np.polyadd(np.polysub(np.polymul(P[0][0], minor(0, 0)),
                                np.polymul(P[0][1], minor(0, 1))),
                     np.polymul(P[0][2], minor(0, 2)))
    return det, minor(2, 2)


@pytest.mark.parametrize("filter_,gain_factor,gain_error", [
    ("none", 0.0, 0.0), ("none", 1.0, 0.0), ("none", 20.0, 0.1),
    ("lp200", 1.0, 0.0), ("lp400", 30.0, -0.2), (250.0, 3.0, 0.0),
])
def test_poles_are_roots_of_the_characteristic_polynomial(filter_, gain_factor, gain_error):
    """Derived by hand from theta_dd = -T36 tau_m, tau_m = K_t amp u, Xe = K_tpd (th_act - th):

    1 + ka L Q' F T36 + ka Kp K_tpd C_det (1/I_act + T36) / s^2 = 0,  T36 = s^2 cof33 / det P.
    """
    cfg = with_overrides(DriveConfig(), {"sensor.gain_error": gain_error})
    from adcs_mj.analytic.hda import damping_matrix, mass_matrix, stiffness_matrix

    det, cof = _poly_mat_det_and_cof33(mass_matrix(cfg), damping_matrix(cfg), stiffness_matrix(cfg))
    n36 = np.polymul([1.0, 0.0, 0.0], cof)   # T36 = n36 / det
    a, sv = cfg.actuator, cfg.servo
    ka = a.torque_constant_n_m_per_a * a.amplifier_a_per_v
    lq = gain_factor * cfg.l_opt * cfg.sensor.gain_v_per_rad_s2 * (1 + gain_error)
    c, q = np.array(sv.detent_lead_num), np.array(sv.detent_lead_den)
    if filter_ == "none":
        fn, fd = np.array([1.0]), np.array([1.0])
    else:
        corner = {"lp200": 200.0, "lp400": 400.0}.get(filter_, filter_)
        wc = 2 * math.pi * corner
        fn, fd = np.array([wc * wc]), np.array([1.0, 2 * 0.7 * wc, wc * wc])
    s2 = np.array([1.0, 0.0, 0.0])
    char = np.polyadd(
        np.polyadd(np.polymul(np.polymul(s2, q), np.polymul(det, fd)),
                   ka * lq * np.polymul(np.polymul(s2, q), np.polymul(n36, fn))),
        ka * sv.detent_gain * sv.tracks_per_rad
        * np.polymul(np.polymul(c, fd), np.polyadd(det / a.inertia_kg_m2, n36)))
    roots = np.roots(char)
    poles = closed_loop_poles(cfg, gain_factor * cfg.l_opt, filter_)
    assert len(poles) == len(roots)
    for p in poles:
        d = np.min(np.abs(roots - p))
        assert d <= 1e-6 * abs(p), f"pole {p} not a root of the characteristic polynomial ({d})"


def test_poles_at_l0_and_lopt_are_stable_and_keep_the_decoupled_mode():
    cfg = DriveConfig()
    for L in (0.0, cfg.l_opt):
        for f in ("none", "lp200", "lp400"):
            p = closed_loop_poles(cfg, L, f)
            assert p.real.max() < -30.0, f"L={L}, {f}: slowest pole {p.real.max()}"
            # The x - y mount mode does not couple with theta: it is a loop pole untouched.
            assert np.min(np.abs(p - (-45.52167755 + 220.69637858j))) < 1e-6


def test_unfiltered_algebraic_loop_is_the_limit_of_a_very_fast_filter():
    # A filtered loop has no algebraic loop; as its corner rises, F -> 1 with
    # |1 - F| ~ 2 zeta f / f_c, and its response must converge to the exact unfiltered one.
    cfg = DriveConfig()
    f = np.array([20.0, 80.0, 300.0])
    for L in (0.5 * cfg.l_opt, 3.0 * cfg.l_opt):
        exact = track_error_response(cfg, L, "none", f)
        rel = [np.max(np.abs(track_error_response(cfg, L, fc, f) - exact) / np.abs(exact))
               for fc in (2e4, 2e5, 2e6)]
        assert rel[1] < rel[0] / 5 and rel[2] < rel[1] / 5, f"L = {L}: no convergence {rel}"
        assert rel[2] < 3 * 2 * 0.7 * 300.0 / 2e6, f"L = {L}: {rel[2]:.3g}"


def test_closed_loop_named_signals():
    cfg = DriveConfig()
    sys = closed_loop(cfg, cfg.l_opt, "lp400")
    assert sys.input_labels == list(LOOP_INPUTS)
    assert sys.output_labels[:3] == ["Xe", "current", "theta_hda_dd"]
    assert sys.state_labels[12:] == ["phi", "phi_d", "lead_1", "filt_1", "filt_2"]
    # filter=None takes the configuration's filter.
    cfg400 = with_overrides(cfg, {"sensor.filter": "lp400"})
    assert closed_loop(cfg400, 0.0, None).nstates == sys.nstates


def test_current_output_is_consistent_with_the_arm():
    # I_act theta_act_dd = K_t i  =>  theta_act / i = K_t / (I_act (jw)^2).
    cfg = DriveConfig()
    f = np.array([15.0, 150.0])
    i = track_error_response(cfg, 2 * cfg.l_opt, "lp200", f, "Fy", output="current")
    th = track_error_response(cfg, 2 * cfg.l_opt, "lp200", f, "Fy", output="theta_act")
    w2 = (2 * np.pi * f) ** 2
    assert_allclose(th, -cfg.actuator.torque_constant_n_m_per_a * i / (cfg.actuator.inertia_kg_m2
                                                                       * w2), rtol=1e-9)


def test_sensor_filters_dc_gain_and_corner():
    for name, corner in (("lp200", 200.0), ("lp400", 400.0), (123.0, 123.0)):
        for zeta in (0.7, 0.5):
            F = sensor_filter(name, damping_ratio=zeta)
            assert_allclose(abs(complex(F(1e-6j))), 1.0, rtol=1e-9, err_msg="unity DC gain")
            assert_allclose(abs(complex(F(2j * np.pi * corner))), 1 / (2 * zeta), rtol=1e-9,
                            err_msg=f"{name}: |F(j wc)| = 1 / (2 zeta)")
    assert sensor_filter("none").nstates == 0
    user = control.tf([1.0], [1e-3, 1.0])
    sf = resolve_filter(user)
    assert sf.label == "user" and sf.nstates == 1
    assert_allclose(sf.num, [1.0]) and assert_allclose(sf.den, [1e-3, 1.0])
    sf2 = resolve_filter(control.ss(user))
    assert_allclose(np.array(sf2.num) / sf2.den[0], np.array(sf.num) / sf.den[0], atol=1e-12)


@pytest.mark.parametrize("bad,match", [
    ("lp300", "filter = 'lp300'"),
    (-5.0, "corner frequency in Hz, finite and > 0"),
    (float("inf"), "finite and > 0"),
    (True, "filter = True"),
    (control.tf([1.0], [1.0, 1.0], 0.1), "continuous-time SISO"),
    (control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2))), "continuous-time SISO"),
    (control.tf([1.0, 0.0, 0.0], [1.0, 1.0]), "proper"),
    ([200.0], "filter = \\[200.0\\]"),
])
def test_bad_filters(bad, match):
    with pytest.raises(ScenarioError, match=match):
        closed_loop(DriveConfig(), 0.0, bad)


def test_bad_gain_input_and_ill_posed_algebraic_loop():
    cfg = DriveConfig()
    for bad in (float("nan"), "opt", True):
        with pytest.raises(ScenarioError, match="gain"):
            closed_loop(cfg, bad)
    with pytest.raises(ScenarioError, match="input = 'zs_dd'"):
        track_error_response(cfg, 0.0, "none", [10.0], "zs_dd")
    from adcs_mj.analytic.hda import mass_matrix

    d33 = np.linalg.inv(mass_matrix(cfg))[2, 2]
    a = cfg.actuator
    singular = -1.0 / (cfg.sensor.gain_v_per_rad_s2 * a.torque_constant_n_m_per_a
                       * a.amplifier_a_per_v * d33)
    with pytest.raises(ScenarioError, match="well posed"):
        closed_loop(cfg, singular, "none")
    closed_loop(cfg, singular, "lp400")  # filtered: no algebraic loop, nothing singular
