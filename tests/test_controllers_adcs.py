"""The ADCS path: exact unfiltered gain, Tustin low-pass against closed forms and scipy,
argument checks (the sensor's gain error and noise: tests/test_sensors.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import signal

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.controllers.adcs import (
    AdcsPath,
    resolve_filter_corners,
    sensor_filter_coefficients,
)
from adcs_mj.errors import ScenarioError

CFG = DriveConfig()
FS = CFG.servo.sample_rate_hz
T = CFG.servo.sample_period_s
SEP = CFG.sensor.separation_m


def _readings(n, seed=3):
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 2.0, n), rng.normal(0.0, 2.0, n)


def _run(path, aa, ab):
    return np.array([path.voltage(x, y) for x, y in zip(aa.tolist(), ab.tolist(), strict=True)])


# -- unfiltered: exactly L Q theta_dd ------------------------------------------------------

@pytest.mark.parametrize("gain", ["opt", 0.0, 1.0e-3])
def test_unfiltered_term_is_exactly_l_q_theta_dd(gain):
    path = AdcsPath(CFG, gain=gain, filter="none")
    aa, ab = _readings(500)
    got = _run(path, aa, ab)
    big_l = CFG.l_opt if gain == "opt" else gain
    q = CFG.sensor.gain_v_per_rad_s2
    theta_dd = (aa - ab) / SEP
    assert_array_equal(got, big_l * q * theta_dd,
                       err_msg="unfiltered ADCS voltage must be L*Q*theta_dd bit for bit")


# -- the two-pole low-pass ---------------------------------------------------------------

@pytest.mark.parametrize("corner_hz", [200.0, 400.0, 1000.0])
def test_filter_coefficients_match_closed_form_bilinear(corner_hz):
    b, a = sensor_filter_coefficients(CFG, corner_hz)
    wc, z, k = 2 * math.pi * corner_hz, CFG.sensor.filter_damping_ratio, 2.0 / T
    d = k * k + 2 * z * wc * k + wc * wc
    assert_allclose(b, wc * wc / d * np.array([1.0, 2.0, 1.0]), rtol=1e-12,
                    err_msg="numerator of wc^2/(s^2+2 z wc s+wc^2) with s = (2/T)(z-1)/(z+1)")
    assert_allclose(a, [1.0, 2 * (wc * wc - k * k) / d, (k * k - 2 * z * wc * k + wc * wc) / d],
                    rtol=1e-12, err_msg="denominator of the bilinear transform")


@pytest.mark.parametrize("filt", ["lp200", "lp400", 750.0])
def test_filtered_path_is_lfilter_of_the_scaled_sensor(filt):
    path = AdcsPath(CFG, gain=2.0e-4, filter=filt)
    aa, ab = _readings(3000, seed=7)
    got = _run(path, aa, ab)
    b, a = path.filter_b, path.filter_a
    # same direct form II transposed, same order of operations as scipy
    ref = signal.lfilter(b, a, 2.0e-4 * CFG.sensor.gain_v_per_rad_s2 * ((aa - ab) / SEP))
    assert_array_equal(got, ref, err_msg="filtered ADCS differs from scipy.signal.lfilter")


@pytest.mark.parametrize("filt", ["lp200", "lp400"])
def test_filter_has_unity_dc_gain(filt):
    path = AdcsPath(CFG, gain="opt", filter=filt)
    aa = np.full(1500, 0.5)  # 10 rad/s^2 held; the slowest transient decays as exp(-0.044 k)
    got = _run(path, aa, np.zeros_like(aa))
    assert_allclose(path.filter_b.sum() / path.filter_a.sum(), 1.0, rtol=1e-12,
                    err_msg="Tustin keeps the DC gain of the continuous filter")
    assert_allclose(got[-1], CFG.l_opt * 10.0, rtol=1e-12,
                    err_msg="step response settles on L Q theta_dd")


@pytest.mark.parametrize("filt,corner_hz", [("lp200", 200.0), ("lp400", 400.0), (1500.0, 1500.0)])
def test_response_at_corner_matches_freqz_and_continuous_filter(filt, corner_hz):
    path = AdcsPath(CFG, gain=1.0, filter=filt)
    n = 4000
    t = np.arange(n) * T
    aa = SEP * np.sin(2 * math.pi * corner_hz * t)  # theta_dd = sin(wc t), Q L = 1
    y = _run(path, aa, np.zeros(n))
    late = slice(n // 2, n)  # transient gone: |pole|^2000 < 1e-30
    basis = np.column_stack([np.sin(2 * math.pi * corner_hz * t[late]),
                             np.cos(2 * math.pi * corner_hz * t[late])])
    (c_sin, c_cos), *_ = np.linalg.lstsq(basis, y[late], rcond=None)
    measured = complex(c_sin, c_cos)  # y = Im(H e^{jwt}) = |H| sin(wt + arg H)
    _, h = signal.freqz(path.filter_b, path.filter_a, worN=[corner_hz], fs=FS)
    assert_allclose(abs(measured), abs(h[0]), rtol=1e-9, err_msg="amplitude vs freqz")
    assert_allclose(np.angle(measured), np.angle(h[0]), atol=1e-9, err_msg="phase vs freqz")
    # continuous filter at its corner: 1 / (2 j zeta), i.e. -2.9 dB and -90 deg;
    # Tustin's frequency warping stays below 1 % up to f = fs/13
    zeta = CFG.sensor.filter_damping_ratio
    assert_allclose(abs(measured), 1.0 / (2.0 * zeta), rtol=0.01 if corner_hz < 1000 else 0.03,
                    err_msg="|H(j wc)| of the continuous low-pass")
    assert_allclose(np.degrees(np.angle(measured)), -90.0, atol=1.0 if corner_hz < 1000 else 3.0,
                    err_msg="phase at the corner")


# -- bad arguments ---------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs,match", [
    ({"gain": "max"}, r"gain = 'max' is not allowed: expected 'opt', a finite number >= 0"),
    ({"gain": "0.5"}, r"gain = '0\.5' is not allowed: expected 'opt'"),
    ({"gain": -1e-4}, r"gain = -0\.0001 is not allowed: expected 'opt', a finite number >= 0"),
    ({"gain": float("nan")}, r"gain = nan is not allowed"),
    ({"gain": True}, r"gain = True is not allowed"),
    ({"gain": [[1e-4, 2e-4]]}, r"gain = \[\[.*shape \(1, 2\)"),
    ({"gain": []}, r"gain = \[\] is not allowed.*shape \(0,\)"),
    ({"filter": "lp300"}, r"filter = 'lp300' is not allowed: expected one of "
                          r"\['none', 'lp200', 'lp400'\], a corner frequency in Hz"),
    ({"filter": -200.0}, r"filter = -200\.0 is not allowed: expected .* 0 < f < 10000"),
    ({"filter": 0.0}, r"filter = 0\.0 is not allowed"),
    ({"filter": 10000.0}, r"filter = 10000\.0 is not allowed: .*half the servo rate"),
    ({"filter": []}, r"filter = \[\] is not allowed"),
    ({"gain": [1e-4, 2e-4, 3e-4], "filter": ["lp200", "lp400"]},
     r"filter = \[200\.0, 400\.0\] is not allowed: expected 3 per-world values, like gain; got 2"),
])
def test_bad_arguments_name_the_option_and_what_is_allowed(kwargs, match):
    kwargs = dict(kwargs)
    cfg = with_overrides(CFG, kwargs.pop("cfg", {}))
    with pytest.raises(ScenarioError, match=match):
        AdcsPath(cfg, **kwargs)


@pytest.mark.parametrize("kwargs,n_worlds,match", [
    ({"gain": [1e-4, 2e-4]}, None, r"n_worlds = None is not allowed: expected 2 \(gain has one"),
    ({"gain": [1e-4, 2e-4]}, 3, r"n_worlds = 3 is not allowed: expected 2 \(gain has one"),
    ({}, 0, r"n_worlds = 0 is not allowed: expected None \(one drive\) or an integer >= 1"),
    ({}, 2.0, r"n_worlds = 2\.0 is not allowed"),
])
def test_bad_n_worlds(kwargs, n_worlds, match):
    path = AdcsPath(CFG, **kwargs)
    with pytest.raises(ScenarioError, match=match):
        path.reset(n_worlds=n_worlds)


def test_resolve_filter_defaults_to_the_configured_filter():
    cfg = with_overrides(CFG, {"sensor.filter": "lp400"})
    assert resolve_filter_corners(cfg) == 400.0
    assert resolve_filter_corners(cfg, "none") is None
    assert resolve_filter_corners(cfg, ["lp200", 123.0, "none"]) == [200.0, 123.0, None]
