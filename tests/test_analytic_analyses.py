"""Analyses of the ADCS loop: stability limit, root locus, gain error, optimal gains."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from adcs_mj.analytic import (
    band_error,
    closed_loop_poles,
    improvement_at_lopt,
    improvement_vs_gain_error,
    l_opt,
    optimal_gain_vs_frequency,
    root_locus,
    stability_limit,
    track_error_response,
)
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ConfigError, ScenarioError

CFG = DriveConfig()
HZ = np.arange(10.0, 201.0, 10.0)


def test_l_opt_is_actuator_inertia_over_torque_gain():
    a = CFG.actuator
    assert l_opt(CFG) == CFG.l_opt
    assert_allclose(l_opt(CFG), a.inertia_kg_m2 / (a.torque_constant_n_m_per_a
                                                   * a.amplifier_a_per_v
                                                   * CFG.sensor.gain_v_per_rad_s2), rtol=1e-15)
    assert_allclose(l_opt(CFG), 3.7974e-4, rtol=1e-4, err_msg="docs/model.md's value")


@pytest.mark.parametrize("filter_", ["none", "lp200", "lp400"])
def test_stability_limit_is_the_root_locus_crossing(filter_):
    limit = stability_limit(CFG, filter_)
    assert math.isfinite(limit) and limit > CFG.l_opt
    at = closed_loop_poles(CFG, limit, filter_).real.max()
    # At the crossing the critical pair sits on the imaginary axis (|Re| << |Im| ~ 800 rad/s).
    assert abs(at) < 1e-3, f"{filter_}: max Re(pole) at the limit = {at}"
    below = closed_loop_poles(CFG, limit * (1 - 1e-5), filter_).real.max()
    above = closed_loop_poles(CFG, limit * (1 + 1e-5), filter_).real.max()
    assert below < 0 < above, f"{filter_}: {below} (below), {above} (above)"
    # The smallest such L: every gain of a fine grid below it is stable.
    for g in np.linspace(0.0, limit * (1 - 1e-4), 60):
        assert closed_loop_poles(CFG, g, filter_).real.max() < 0, f"{filter_}: unstable at {g}"


def test_stability_limit_needs_a_stable_loop_at_zero_gain():
    # A negative detent gain is not representable; make the lead unstable instead.
    bad = with_overrides(CFG, {"servo.detent_lead_den": [1.0, -4628.9]})
    with pytest.raises(ConfigError, match="stable without ADCS"):
        stability_limit(bad, "none")


def test_root_locus_rows_are_the_poles_per_gain():
    gains = np.array([0.0, CFG.l_opt, 10 * CFG.l_opt])
    rl = root_locus(CFG, "lp400", gains)
    assert rl.shape == (3, 11)  # 3 mount modes, arm, lead, filter: 2 + 2 + 2 + 2 + 1 + 2
    for row, g in zip(rl, gains, strict=True):
        assert_allclose(row, closed_loop_poles(CFG, g, "lp400"), rtol=1e-12)


def test_gain_error_leaves_an_error_proportional_to_e():
    # docs/model.md: L = (1 + e) L_opt leaves an error proportional to e.
    f = np.array([25.0, 80.0, 160.0])
    for e in (0.01, 0.02, -0.02):
        xe1 = np.abs(track_error_response(CFG, (1 + e) * CFG.l_opt, "none", f))
        xe2 = np.abs(track_error_response(CFG, (1 + 2 * e) * CFG.l_opt, "none", f))
        assert_allclose(xe2 / xe1, 2.0, rtol=0.03, err_msg=f"error(2e)/error(e), e = {e}")


def test_improvement_versus_gain_error():
    errors = np.round(np.arange(0.05, 0.51, 0.05), 2)
    fac = improvement_vs_gain_error(CFG, errors)
    assert np.all(np.diff(fac) < 0), "improvement falls as the gain error grows"
    assert_allclose(fac, 1 / errors, rtol=0.05, err_msg="factor ~ 1/e")
    # e = 1, L = 2 L_opt: as bad as no compensation; e = 0: exact cancellation (inf).
    two, zero = improvement_vs_gain_error(CFG, [1.0, 0.0])
    assert_allclose(two, 1.0, rtol=0.02)
    assert zero == math.inf
    rms = improvement_vs_gain_error(CFG, [0.1], measure="rms")
    assert_allclose(rms, 10.0, rtol=0.05)
    with pytest.raises(ScenarioError, match="measure"):
        improvement_vs_gain_error(CFG, [0.1], measure="mean")


def test_band_error_peak_is_the_max_of_the_response():
    f = np.linspace(10.0, 200.0, 191)
    mag = np.abs(track_error_response(CFG, 0.0, "none", f))
    assert band_error(CFG, 0.0, "none", f) == pytest.approx(mag.max(), rel=1e-12)
    assert band_error(CFG, 0.0, "none", f, measure="rms") == pytest.approx(
        np.sqrt(np.mean(mag**2)), rel=1e-12)


def test_optimal_gain_unfiltered_is_l_opt_everywhere():
    lstar = optimal_gain_vs_frequency(CFG, "none", HZ)
    assert_allclose(lstar, CFG.l_opt, rtol=1e-6, err_msg="unfiltered L_star = L_opt")


@pytest.mark.parametrize("filter_", ["lp200", "lp400"])
def test_optimal_gain_filtered_minimises_the_error(filter_):
    f = np.array([20.0, 90.0, 170.0])
    lstar = optimal_gain_vs_frequency(CFG, filter_, f)
    for fk, lk in zip(f, lstar, strict=True):
        best = abs(track_error_response(CFG, lk, filter_, [fk])[0])
        for g in lk * np.array([0.98, 0.995, 1.005, 1.02]):
            other = abs(track_error_response(CFG, g, filter_, [fk])[0])
            assert best <= other * (1 + 1e-9), f"{filter_} {fk} Hz: L={g} beats L*={lk}"
    # With a low-pass the phase lag grows with frequency and the best static gain falls.
    assert np.all(np.diff(lstar) < 0) and lstar[0] < CFG.l_opt


def test_improvement_at_lopt():
    assert improvement_at_lopt(CFG, "none", HZ) == [None] * len(HZ)
    for name, wc in (("lp200", 2 * np.pi * 200), ("lp400", 2 * np.pi * 400)):
        fac = improvement_at_lopt(CFG, name, HZ)
        assert all(isinstance(v, float) for v in fac)
        # At low frequency the residual is (F - 1) theta_dd: factor ~ 1 / |1 - F(jw)|.
        w = 2 * np.pi * 10.0
        one_minus_f = abs(1 - wc**2 / ((1j * w) ** 2 + 2 * 0.7 * wc * 1j * w + wc**2))
        assert_allclose(fac[0], 1 / one_minus_f, rtol=0.01, err_msg=f"{name} at 10 Hz")
        assert np.all(np.diff(fac) < 0)
