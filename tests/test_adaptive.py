"""The self-calibrating ADCS gain (``--gain adaptive``, controllers/adaptive.py).

Targets of issue 10, section 3, from a 30 % sensor sensitivity error: under 80 Hz,
0.5 g frame x vibration the effective gain within 2 % of L_opt within 0.5 s and the
steady track error over the last 0.1 s at least 15x below L = 0's; under random
vibration the PES sigma within 10 % of the calibrated drive's after 1 s; a 1300-track
seek stays stable and settles while adapting; batch equals single bit for bit; the
same seed gives the same adaptation.
"""

from __future__ import annotations

import numpy as np
import pytest

from adcs_mj.analytic import (
    sampled_closed_loop_matrices,
    sampled_closed_loop_poles,
    sampled_track_error_response,
    sampled_voltage_path,
)
from adcs_mj.analytic.response import freqresp
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.controllers.adaptive import (
    SETTLE_BAND,
    AdaptationSettings,
    AdaptiveDriveServo,
    adaptation_metrics,
    secondary_path,
)
from adcs_mj.errors import ScenarioError
from adcs_mj.scale.batch import BatchSimulator
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.engine import World, resolve_gain
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
ERRORS = (0.3, -0.3)


def _drive(e: float, **over) -> DriveConfig:
    return with_overrides(CFG, {"sensor.gain_error": e, **over})


def _effective(res, e: float) -> np.ndarray:
    """The effective gain L (1 + e) over L_opt, per sample."""
    return res.signals["ctl_adcs_gain"] * (1.0 + e) / CFG.l_opt


# -- the secondary path, analytically -------------------------------------------------------
@pytest.mark.parametrize("path", ["digital", "decoupled"])
def test_secondary_path_is_the_gain_derivative(path):
    """d Xe / d L at 80 Hz equals H_sec applied to the unit-gain ADCS voltage r."""
    cfg = _drive(0.3, **{"adcs.path": path})
    L, f = 0.9 * cfg.l_opt, [80.0]
    d = 1e-4 * L
    fd = (sampled_track_error_response(cfg, L + d, "none", f)
          - sampled_track_error_response(cfg, L - d, "none", f)) / (2 * d)
    A, B, C, D, T = sampled_closed_loop_matrices(cfg, L, "none",
                                                 outputs=("theta_hda_dd_meas", "current"))
    z = np.exp(2j * np.pi * 80.0 * T)
    m, i = freqresp(A, B[:, :1], C, D[:, :1], np.array([z]))[0, :, 0]
    q = cfg.sensor.gain_v_per_rad_s2
    r = q * (1.0 + cfg.sensor.gain_error) * m
    if path == "decoupled":  # r = Q (theta_est - c' i_k), theta_est = (1+e) m + c' i_(k-1)
        from adcs_mj.analytic.loop import coil_coupling

        r = r + q * coil_coupling(cfg) * (1.0 / z - 1.0) * i
    Av, Bv, Cv, Dv, _ = sampled_voltage_path(cfg, L, "none")
    h = freqresp(Av, Bv, Cv, Dv, np.array([z]))[0, 0, 0]
    assert abs(h * r - fd[0]) <= 1e-5 * abs(fd[0])


@pytest.mark.parametrize("corner", [None, 400.0])
@pytest.mark.parametrize("path", ["digital", "decoupled"])
def test_reduced_secondary_path_matches_the_sampled_loop(path, corner):
    cfg = _drive(0.0, **{"adcs.path": path})
    sp = secondary_path(cfg, cfg.l_opt, corner)
    A, B, C, D, T = sampled_voltage_path(cfg, cfg.l_opt, "none" if corner is None else corner)
    assert D[0, 0] == 0.0  # the PES at t_k cannot see the voltage applied after it
    z = np.exp(2j * np.pi * np.array([5.0, 80.0, 500.0, 2000.0, 9000.0]) * T)
    full = freqresp(A, B, C, D, z)[:, 0, 0]
    assert np.max(np.abs(sp.response(z) - full) / np.abs(full)) < 1e-4
    assert sp.order <= 10


def test_secondary_path_ignores_the_sensor_error():
    """The controller cannot know the error it calibrates: H_sec is the nominal drive's."""
    assert secondary_path(_drive(0.3), CFG.l_opt) is secondary_path(CFG, CFG.l_opt)


def test_bound_is_below_the_stability_limit():
    s = AdaptationSettings()
    # at L_max the unfiltered digital loop is stable with sensitivity errors up to +100 %
    assert np.abs(sampled_closed_loop_poles(_drive(1.0), s.max_gain_factor * CFG.l_opt,
                                            "none")).max() < 1.0


def test_gain_option_and_settings():
    assert resolve_gain(CFG, "adaptive") == CFG.l_opt
    with pytest.raises(ScenarioError, match="adaptive"):
        resolve_gain(CFG, "adapt")
    with pytest.raises(ScenarioError):
        AdaptationSettings(time_constant_s=0.0)
    out = adaptation_metrics(np.arange(4) * 0.1, np.array([1.3, 1.1, 1.01, 0.99]) * CFG.l_opt,
                             CFG, CFG.l_opt)
    assert out["adaptation_settle_s"] == pytest.approx(0.2)
    assert SETTLE_BAND == 0.02


# -- 80 Hz vibration ----------------------------------------------------------------------------
VIB = scenarios.vibration("x", 80.0, 0.5, duration_s=0.5)


@pytest.fixture(scope="module")
def uncompensated():
    """Steady 80 Hz amplitude at L = 0 (it does not depend on the sensor)."""
    res = Simulator(CFG, scenarios.vibration("x", 80.0, 0.5, duration_s=0.3), gain=0.0).run()
    return res.metrics["pes_amplitude_tracks"]


@pytest.fixture(scope="module")
def adapted():
    return {e: Simulator(_drive(e), VIB, gain="adaptive").run() for e in ERRORS}


@pytest.mark.parametrize("e", ERRORS)
def test_converges_from_30_percent(adapted, uncompensated, e):
    res = adapted[e]
    m = res.metrics
    assert m["adcs_gain_initial"] == CFG.l_opt
    assert m["adaptation_settle_s"] is not None and m["adaptation_settle_s"] <= 0.5
    assert abs(_effective(res, e)[-1] - 1.0) <= SETTLE_BAND
    assert m["adcs_gain_final"] == pytest.approx(CFG.l_opt / (1 + e), rel=SETTLE_BAND)
    # the steady metrics are those of the last 0.1 s
    assert uncompensated / m["pes_amplitude_tracks"] >= 15.0
    t = res.signals["time_s"]
    last = res.signals["pes_tracks"][t >= VIB.duration_s - 0.1]
    assert m["pes_peak_tracks"] == pytest.approx(np.abs(last).max())


def test_frozen_at_the_start(adapted):
    """The first hold_s keep L_0: the power estimate is not yet meaningful."""
    hold = int(round(AdaptationSettings().hold_s * CFG.servo.sample_rate_hz))
    g = adapted[0.3].signals["ctl_adcs_gain"]
    assert np.all(g[:hold] == CFG.l_opt) and g[hold + 1] != CFG.l_opt


# -- seeks --------------------------------------------------------------------------------------
def test_seek_while_adapting():
    """A 1300-track seek during vibration: frozen while seeking, then calibrating."""
    e = 0.3
    scn = scenarios.compose(scenarios.seek(1300, duration_s=0.4, frame="mounted"),
                            scenarios.vibration("x", 80.0, 0.5, duration_s=0.4))
    res = Simulator(_drive(e), scn, gain="adaptive").run()
    g, mode = res.signals["ctl_adcs_gain"], res.signals["mode"]
    assert np.all(g[mode == 0.0] == CFG.l_opt)  # seek mode: frozen
    assert res.metrics["settle_ms"] is not None
    assert abs(_effective(res, e)[-1] - 1.0) <= SETTLE_BAND


@pytest.mark.parametrize("hold_s", [0.04, 0.0])
def test_seek_stays_stable_and_bounded(hold_s):
    """A plain 1300-track seek: with the default hold the settle sees L_0; without it
    the settle's transient drives L to its bounds, and the loop stays stable there."""
    cfg = _drive(0.3)
    ctl = AdaptiveDriveServo(cfg, settings=AdaptationSettings(hold_s=hold_s))
    res = Simulator(cfg, scenarios.seek(1300, duration_s=0.06), controller=ctl).run()
    g = res.signals["ctl_adcs_gain"]
    assert g.min() >= 0.0 and g.max() <= ctl.max_gain
    assert res.metrics["settle_ms"] is not None
    assert np.abs(res.signals["pes_tracks"][-100:]).max() < 0.1


# -- batch and determinism ------------------------------------------------------------------------
@pytest.mark.parametrize(("path", "filt"), [("digital", "none"), ("decoupled", "lp400")])
def test_batch_equals_single(path, filt):
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.08)
    worlds = [World(_drive(e, **{"adcs.path": path}), scn, gain="adaptive", filter=filt,
                    seed=i) for i, e in enumerate((0.3, -0.3, 0.0))]
    batch = BatchSimulator(worlds).run()
    for w, rb in zip(worlds, batch.results, strict=True):
        rs = Simulator(w.cfg, w.scenario, gain=w.gain, filter=w.filter, seed=w.seed).run()
        for key in ("pes_tracks", "current_a", "ctl_adcs_gain", "ctl_adcs_v"):
            assert np.array_equal(rs.signals[key], rb.signals[key]), key
        assert rs.metrics == rb.metrics


def test_deterministic_per_seed():
    cfg = _drive(0.3, **{"sensor.noise_density_g_rthz": 2e-4})
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.06)
    runs = [Simulator(cfg, scn, gain="adaptive", seed=s).run().signals["ctl_adcs_gain"]
            for s in (3, 3, 4)]
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


# -- random vibration -----------------------------------------------------------------------------
RV_DURATION_S = 1.1


def _random_scenario():
    """rv-enterprise (on main since this test was written), else a stand-in.

    The stand-in: 11 log-spaced rotational sines from 20 to 1500 Hz (rv-enterprise's
    band) with equal amplitudes and rv-enterprise's 12.5 rad/s^2 rms.
    """
    try:
        from adcs_mj.simulation.random_vibration import random_vibration
    except ImportError:
        freqs = np.geomspace(20.0, 1500.0, 11)
        amp = 12.5 * np.sqrt(2.0 / len(freqs))
        return scenarios.compose(*(scenarios.vibration("theta", float(f), float(amp),
                                                       duration_s=RV_DURATION_S)
                                   for f in freqs))
    return random_vibration("rv-enterprise", duration_s=RV_DURATION_S, seed=1)


def test_random_vibration_sigma_after_one_second():
    scn = _random_scenario()

    def sigma(res):
        t = res.signals["time_s"]
        return float(np.std(res.signals["pes_tracks"][t >= 1.0]))

    calibrated = Simulator(CFG, scn, gain="opt").run()
    adaptive = Simulator(_drive(0.3), scn, gain="adaptive").run()
    assert sigma(adaptive) <= 1.1 * sigma(calibrated)
