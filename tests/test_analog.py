"""The analog ADCS path: the accelerometer signal in the current amplifier continuously.

The hybrid analytic loop against closed forms and the continuous loop; MuJoCo (at the
physics rate) against the hybrid loop, converging as h -> 0; the analytic stability
limits per current-loop bandwidth against simulated growth and decay; one drive against
a batch bit for bit; the configuration's checks; analyze's table and a sweep's grid.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from adcs_mj.analytic import sampled_closed_loop_poles, sampled_stability_limit, stability_limit
from adcs_mj.analytic.discrete import sampled_track_error_response, simulate_sampled_loop
from adcs_mj.config import DriveConfig, config_from_dict, config_to_dict, with_overrides
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.engine import LoopStabilityWarning
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
LOPT = CFG.l_opt
G = 9.80665
BANDWIDTHS = (2000.0, 5000.0, 10000.0, math.inf)


def analog(bw=math.inf, **over):
    return with_overrides(CFG, {"adcs.path": "analog",
                                "actuator.current_loop_bandwidth_hz": bw, **over})


def residual_ratio(cfg, freq=80.0, gain=LOPT):
    """|Xe(L)| / |Xe(0)| of the hybrid loop at one frequency."""
    e0, e1 = (abs(sampled_track_error_response(cfg, g, "none", [freq])[0]) for g in (0.0, gain))
    return e1 / e0


# -- configuration --------------------------------------------------------------------
def test_the_ideal_amplifier_is_the_default_and_leaves_records_as_they_were():
    assert CFG.actuator.current_loop_bandwidth_hz == math.inf
    assert "current_loop_bandwidth_hz" not in config_to_dict(CFG)["actuator"]
    finite = analog(5000.0)
    assert config_to_dict(finite)["actuator"]["current_loop_bandwidth_hz"] == 5000.0
    assert config_from_dict(config_to_dict(finite)) == finite
    # strict JSON writes inf as null; reading it back is the ideal amplifier
    back = config_from_dict(json.loads(json.dumps(
        {"actuator": {"current_loop_bandwidth_hz": None}})))
    assert back.actuator.current_loop_bandwidth_hz == math.inf


@pytest.mark.parametrize("over,field,phrase", [
    ({"actuator.current_loop_bandwidth_hz": 0.0}, "actuator.current_loop_bandwidth_hz", "> 0"),
    ({"actuator.current_loop_bandwidth_hz": -1e3}, "actuator.current_loop_bandwidth_hz", "> 0"),
    ({"actuator.current_loop_bandwidth_hz": float("nan")}, "actuator.current_loop_bandwidth_hz",
     "or inf"),
    ({"actuator.current_loop_bandwidth_hz": "fast"}, "actuator.current_loop_bandwidth_hz",
     "or inf"),
    ({"sensor.delay_s": 5e-5}, "sensor.delay_s", "continuously"),
    ({"sensor.adc_bits": 12.0, "sensor.adc_range_g": 10.0}, "sensor.adc_bits", "converter"),
    ({"sensor.noise_rms_g": 0.002}, "sensor.noise_rms_g", "noise"),
    ({"sensor.gain_error_a": 0.01}, "sensor.gain_error_a", "mismatched"),
    ({"adcs.compensator_num": [0.5], "adcs.compensator_den": [1.0]}, "adcs.compensator_num",
     "C(z)"),
])
def test_what_the_analog_path_cannot_do_is_refused_by_name(over, field, phrase):
    with pytest.raises(ConfigError) as exc:
        analog(10000.0, **over)
    assert exc.value.field == field and phrase in str(exc.value)


def test_a_finite_current_loop_needs_the_analog_path():
    with pytest.raises(ConfigError, match="adcs.path = 'analog' only"):
        with_overrides(CFG, {"actuator.current_loop_bandwidth_hz": 1e4})


def test_the_adaptive_gain_and_the_digital_analyses_refuse_the_analog_path():
    with pytest.raises(ScenarioError, match="adapts a digital path"):
        Simulator(analog(), scenarios.vibration("x", 80.0, 0.5, duration_s=0.005),
                  gain="adaptive")
    from adcs_mj.analytic.design import adcs_loop_gain

    with pytest.raises(ScenarioError, match="'digital' or 'decoupled'"):
        adcs_loop_gain(analog(), [80.0])


# -- the hybrid loop against closed forms --------------------------------------------
def test_the_hybrid_loop_tends_to_the_continuous_limit_as_the_servo_rate_rises():
    cont = stability_limit(CFG, "none")
    lims = []
    for rate in (20e3, 80e3, 320e3):
        c = with_overrides(analog(), {"servo.sample_rate_hz": rate,
                                      "simulation.timestep_s": 1.0 / (5 * rate)})
        lims.append(sampled_stability_limit(c, "none"))
    assert lims[0] < lims[1] < lims[2] < cont
    assert abs(lims[2] - cont) / cont < 0.003
    # the gap falls about as T (ZOH of the position loop)
    gaps = cont - np.array(lims)
    assert 3.0 < gaps[0] / gaps[1] < 5.0 and 3.0 < gaps[1] / gaps[2] < 5.0


def test_the_ideal_analog_path_cancels_and_a_current_loop_leaves_its_lag():
    """At L_opt the arm follows the HDA through the current loop w_b / (s + w_b): the
    residual is the loop's lag, |Xe / Xe0| ~ |s / (s + w_b)|; the ideal one cancels."""
    assert residual_ratio(analog()) < 1e-12
    for bw in BANDWIDTHS[:3]:
        expected = 1.0 / math.hypot(1.0, bw / 80.0)
        assert_allclose(residual_ratio(analog(bw)), expected, rtol=0.02)


# -- MuJoCo against the hybrid loop ----------------------------------------------------
@pytest.mark.parametrize("bw,factor,filt", [(10000.0, 1.0, "none"), (2000.0, 1.0, "none"),
                                            (10000.0, 1.0, "lp400"), (math.inf, 15.0, "none")])
def test_mujoco_matches_the_hybrid_loop(bw, factor, filt):
    """Within 1 % of the error's scale over the whole run (transient included); 15 L_opt
    is beyond the digital path's limit of 8.3 (at 0.1 g: over-compensated 15-fold the
    track error is 14 times the uncompensated one, and the servo's own command would
    reach its current limit at 1 g)."""
    cfg = analog(bw)
    gain = factor * LOPT
    amp = 1.0 if factor == 1.0 else 0.1
    res = Simulator(cfg, scenarios.vibration("x", 80.0, amp, duration_s=0.06), gain=gain,
                    filter=filt).run().signals
    ana = simulate_sampled_loop(cfg, gain, filt, {"xs_dd": res["frame_accel_cmd"][:, 0]})
    scale = np.abs(ana.xe_tracks).max()
    assert np.abs(ana.xe_tracks - res["pes_tracks"]).max() < 0.01 * scale
    # the coil current (the amplifier's, not the servo's command) over the step after t_k
    i_scale = np.abs(ana.current_a).max()
    assert np.abs(ana.current_a - res["coil_current_a"]).max() < 0.01 * i_scale


@pytest.fixture(scope="module")
def h_runs():
    """The 80 Hz, 1 g run at L_opt at three physics steps, 10 kHz and ideal amplifiers."""
    out = {}
    scn = scenarios.vibration("x", 80.0, 1.0, duration_s=0.05)
    for bw in (10000.0, math.inf):
        for h in (1e-5, 5e-6, 2.5e-6):
            cfg = analog(bw, **{"simulation.timestep_s": h})
            out[bw, h] = Simulator(cfg, scn, gain="opt").run().signals
    return out


def test_the_10_khz_residual_converges_to_the_hybrid_loop_as_h_shrinks(h_runs):
    cfg = analog(10000.0)
    ana = simulate_sampled_loop(cfg, LOPT, "none",
                                {"xs_dd": h_runs[10000.0, 1e-5]["frame_accel_cmd"][:, 0]})
    scale = np.abs(ana.xe_tracks).max()
    errs = [np.abs(h_runs[10000.0, h]["pes_tracks"] - ana.xe_tracks).max() / scale
            for h in (1e-5, 5e-6, 2.5e-6)]
    assert errs[0] < 3e-3 and errs[0] > errs[1] > errs[2]


def test_the_ideal_residual_vanishes_as_h_squared(h_runs):
    """The ideal analog path cancels exactly in the hybrid loop; what MuJoCo leaves is
    the physics step's, and it falls as h^2."""
    ref = abs(sampled_track_error_response(analog(), 0.0, "none", [80.0])[0]) * G
    peaks = [np.abs(h_runs[math.inf, h]["pes_tracks"][-400:]).max()
             for h in (1e-5, 5e-6, 2.5e-6)]
    assert peaks[0] < 2e-5 * ref
    assert peaks[0] / peaks[1] > 3.0 and peaks[1] / peaks[2] > 3.0


# -- the limits, simulated ------------------------------------------------------------
@pytest.mark.parametrize("bw", BANDWIDTHS)
def test_the_analytic_limit_separates_decay_from_growth_in_mujoco(bw):
    """A tap at 0.9 and 1.1 times the limit: the envelope decays / grows at the rate of
    the hybrid loop's dominant pole (log |z| per sample) within 10 %."""
    cfg = analog(bw)
    lim = sampled_stability_limit(cfg, "none")
    for factor in (0.9, 1.1):
        gain = factor * lim
        logz = math.log(abs(sampled_closed_loop_poles(cfg, gain, "none")[-1]))
        tap = scenarios.impulse("theta", 1e-9, time_s=0.002, duration_s=0.1, contact_ms=0.0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", LoopStabilityWarning)
            pes = np.abs(Simulator(cfg, tap, gain=gain).run().signals["pes_tracks"])
        early, late = pes[600:1000].max(), pes[1600:].max()
        rate = math.log(late / early) / 1000.0  # window starts 1000 samples apart
        assert np.sign(rate) == np.sign(factor - 1.0)
        assert_allclose(rate, logz, rtol=0.1)


# -- engines ----------------------------------------------------------------------------
def test_a_batch_equals_each_single_run_bit_for_bit():
    other = analog(5000.0, **{"actuator.inertia_kg_m2": 1.03 * CFG.actuator.inertia_kg_m2,
                              "sensor.gain_error": 0.1})
    worlds = [
        World(analog(10000.0), scenarios.vibration("x", 80.0, 0.5, duration_s=0.015)),
        World(other, scenarios.vibration("y", 150.0, 0.5, duration_s=0.015), gain=3 * LOPT,
              filter="lp400"),
        World(analog(), scenarios.vibration("x", 40.0, 0.5, duration_s=0.015), gain=0.0),
        World(analog(2000.0), scenarios.impulse("x", 1e-4, at_m=(0.05, 0.0), time_s=0.002,
                                                duration_s=0.015, contact_ms=0.0)),
        World(analog(), scenarios.impulse("theta", 1e-5, time_s=0.002, duration_s=0.015)),
    ]
    batch = BatchSimulator(worlds).run()
    for i, w in enumerate(worlds):
        one = Simulator(w.cfg, w.scenario, gain=w.gain, filter=w.filter).run()
        for key in ("pes_tracks", "current_a", "qpos", "accel_a_m_s2"):
            assert_array_equal(batch.results[i].signals[key], one.signals[key], err_msg=key)
    # and the runs are not trivial: the ADCS acted
    assert np.abs(batch.results[0].signals["pes_tracks"]).max() > 0


def test_a_seek_settles_with_the_analog_path():
    res = Simulator(analog(10000.0), scenarios.seek(400), gain="opt").run()
    off = Simulator(analog(10000.0), scenarios.seek(400), gain=0.0).run()
    assert res.metrics["settle_ms"] < 0.5 * off.metrics["settle_ms"]


# -- analyze and the sweep ------------------------------------------------------------------
def test_analyze_reports_the_analog_table():
    from adcs_mj.studies.analysis import analog_path_figures

    table = analog_path_figures(CFG)
    assert list(table) == ["2000", "5000", "10000", "inf"]
    for label, row in table.items():
        bw = math.inf if label == "inf" else float(label)
        lim = sampled_stability_limit(analog(bw), "none")
        assert_allclose(row["limit"], lim, rtol=1e-12)
        assert_allclose(row["over_L_opt"], lim / LOPT, rtol=1e-12)
        if label == "inf":
            assert row["improvement_80hz"] is None and row["current_loop_bandwidth_hz"] is None
        else:
            assert_allclose(row["improvement_80hz"], math.hypot(1.0, bw / 80.0), rtol=0.02)


def test_a_file_with_a_current_loop_takes_the_path_from_the_command_line(tmp_path, capsys):
    """``--adcs-path analog`` is checked with the file it completes: the file's finite
    bandwidth alone would be refused, with the flag it is the analog drive."""
    from adcs_mj.cli import main

    (tmp_path / "bw.toml").write_text("[actuator]\ncurrent_loop_bandwidth_hz = 10000.0\n")
    (tmp_path / "both.toml").write_text("[actuator]\ncurrent_loop_bandwidth_hz = 10000.0\n"
                                        "[adcs]\npath = \"analog\"\n")
    run = ["simulate", "vibration", "--axis", "x", "--freq", "80", "--amp", "1",
           "--gain", "opt", "--duration", "0.01", "--json", "--quiet", "--config"]
    assert main(run + [str(tmp_path / "bw.toml"), "--adcs-path", "analog"]) == 0
    flag = json.loads(capsys.readouterr().out)
    assert main(run + [str(tmp_path / "both.toml")]) == 0
    file = json.loads(capsys.readouterr().out)
    assert flag["config"]["adcs"]["path"] == "analog"
    assert flag["config"]["actuator"]["current_loop_bandwidth_hz"] == 10000.0
    assert flag["pes_amplitude_tracks"] == file["pes_amplitude_tracks"]
    assert flag["config"] == file["config"]
    direct = Simulator(analog(10000.0), scenarios.vibration("x", 80.0, 1.0, duration_s=0.01),
                       gain="opt").run()
    assert flag["pes_amplitude_tracks"] == direct.metrics["pes_amplitude_tracks"]
    # the flag still refuses what the file cannot do with it
    assert main(run + [str(tmp_path / "bw.toml"), "--adcs-path", "decoupled"]) == 2
    assert "adcs.path = 'decoupled'" in capsys.readouterr().err
    # likewise a timestep that divides only the period of the --sample-rate given
    (tmp_path / "ts.toml").write_text("[simulation]\ntimestep_s = 4e-5\n")
    (tmp_path / "ts_rate.toml").write_text("[simulation]\ntimestep_s = 4e-5\n"
                                           "[servo]\nsample_rate_hz = 12500.0\n")
    assert main(run + [str(tmp_path / "ts.toml"), "--sample-rate", "12500"]) == 0
    flag = json.loads(capsys.readouterr().out)
    assert main(run + [str(tmp_path / "ts_rate.toml")]) == 0
    file = json.loads(capsys.readouterr().out)
    assert flag["config"] == file["config"] and flag["sample_rate_hz"] == 12500.0
    assert flag["pes_amplitude_tracks"] == file["pes_amplitude_tracks"]


def test_a_sweep_grid_reaches_the_analog_path(tmp_path, capsys):
    from adcs_mj.cli import main
    from adcs_mj.scale.sweep import read_table

    code = main(["sweep", "--scenario", "vibration", "--set", "duration=0.01",
                 "--set", "axis=x", "--set", "freq=80", "--set", "amp=0.5",
                 "--grid", "adcs.path=digital,analog", "--executor", "threads",
                 "--no-plots", "--no-reference", "--json", "--quiet", "--out", str(tmp_path)])
    assert code == 0
    assert json.loads(capsys.readouterr().out)["ok"] == 2
    cols, _ = read_table(tmp_path / "table.npz")
    assert list(cols["adcs.path"]) == ["digital", "analog"]
    direct = Simulator(analog(), scenarios.vibration("x", 80.0, 0.5, duration_s=0.01)).run()
    assert cols["pes_peak_tracks"][1] == direct.metrics["pes_peak_tracks"]


def test_the_path_tables_hold_for_drives_the_other_paths_refuse():
    """analyze on an analog drive with a current loop, and on a drive with a sampled
    channel (delay, noise): each path's row is its own path's loop on that drive."""
    from adcs_mj.studies.analysis import adcs_path_limits, analog_path_figures

    plain = analog_path_figures(CFG)
    chained = with_overrides(CFG, {"sensor.delay_s": 5e-5, "sensor.noise_rms_g": 0.002})
    assert analog_path_figures(chained) == plain  # the analog path has no sampled channel
    limits = adcs_path_limits(analog(10000.0))
    assert_allclose(limits["decoupled"]["none"]["limit"],
                    sampled_stability_limit(with_overrides(CFG, {"adcs.path": "decoupled"}),
                                            "none"), rtol=1e-12)


@pytest.mark.parametrize("carries", ["arm", "sensors"])
def test_mujoco_matches_the_hybrid_loop_with_the_flexible_hda(carries):
    from adcs_mj.config import load_config

    cfg = with_overrides(load_config("models/flexible_hda.toml"),
                         {"adcs.path": "analog", "actuator.current_loop_bandwidth_hz": 1e4,
                          "hda.flexible.carries": carries})
    res = Simulator(cfg, scenarios.vibration("x", 80.0, 1.0, duration_s=0.04),
                    filter="none").run().signals
    ana = simulate_sampled_loop(cfg, cfg.l_opt, "none", {"xs_dd": res["frame_accel_cmd"][:, 0]})
    assert np.abs(ana.xe_tracks - res["pes_tracks"]).max() < 0.01 * np.abs(ana.xe_tracks).max()
