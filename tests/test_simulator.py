"""The simulator against the sampled analytic loop, and its guarantees (determinism,
saved provenance, error paths)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adcs_mj.analytic import sampled_stability_limit, sampled_track_error_response
from adcs_mj.config import default_config, with_overrides
from adcs_mj.errors import ScenarioError, SimulationDiverged
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.scenarios import STANDARD_GRAVITY_M_S2
from adcs_mj.simulation.simulator import Simulator

CFG = default_config()


def _vibration(cfg, freq_hz, gain, amp_g=0.5, **kw):
    return Simulator(cfg, scenarios.vibration("x", freq_hz, amp_g), gain=gain, **kw).run()


@pytest.mark.parametrize("freq_hz", [40.0, 150.0])
@pytest.mark.parametrize("gain", [0.0, "opt"])
def test_vibration_error_matches_sampled_analytic_loop(freq_hz, gain):
    res = _vibration(CFG, freq_hz, gain)
    analytic = abs(sampled_track_error_response(CFG, res.gain, "none", [freq_hz])[0])
    analytic *= 0.5 * STANDARD_GRAVITY_M_S2
    measured = res.metrics["pes_amplitude_tracks"]
    np.testing.assert_allclose(measured, analytic, rtol=0.02,
                               err_msg=f"{freq_hz} Hz, L = {res.gain:.3g}")


def test_adcs_cuts_80hz_vibration_error_20x_and_more_at_higher_rate():
    base = _vibration(CFG, 80.0, 0.0).metrics["pes_amplitude_tracks"]
    factors = []
    for rate in (20000.0, 50000.0):
        cfg = with_overrides(CFG, {"servo.sample_rate_hz": rate})
        factors.append(base / _vibration(cfg, 80.0, "opt").metrics["pes_amplitude_tracks"])
    assert factors[0] >= 20, f"improvement at 20 kHz is only {factors[0]:.1f}x"
    assert factors[1] > factors[0], f"improvement did not grow with sample rate: {factors}"


def test_seek_with_adcs_settles_sooner():
    without = Simulator(CFG, scenarios.seek(1300), gain=0.0).run().metrics
    with_ = Simulator(CFG, scenarios.seek(1300), gain="opt").run().metrics
    assert with_["settle_ms"] < without["settle_ms"] - 5.0, (without, with_)
    assert 13.0 <= without["arrival_ms"] <= 15.0, without


def test_windup_hda_angle_matches_quasi_static_estimate():
    # While the current is held, the HDA leans against its rotational mount stiffness:
    # the angle rings about -K_t I / k_r, so its peak lies between 1x and 2x of that.
    res = Simulator(CFG, scenarios.windup(14.0, amp_a=0.3), gain=0.0).run()
    static = CFG.actuator.torque_constant_n_m_per_a * 0.3 / CFG.hda.rotation_stiffness_n_m_per_rad
    peak = res.metrics["hda_theta_peak_rad"]
    assert static <= peak <= 2.0 * static, (peak, static)


def test_same_seed_same_arrays():
    cfg = with_overrides(CFG, {"sensor.noise_rms_g": 0.002})
    a = Simulator(cfg, scenarios.seek(400), gain="opt", seed=3).run()
    b = Simulator(cfg, scenarios.seek(400), gain="opt", seed=3).run()
    for key in a.signals:
        np.testing.assert_array_equal(a.signals[key], b.signals[key], err_msg=key)
    c = Simulator(cfg, scenarios.seek(400), gain="opt", seed=4).run()
    assert not np.array_equal(a.signals["current_a"], c.signals["current_a"])


def test_npz_records_configuration_seed_and_versions(tmp_path):
    res = Simulator(CFG, scenarios.impulse("theta", 1e-4), gain="opt", seed=7).run()
    path = res.save_npz(tmp_path / "run.npz")
    with np.load(path) as z:
        meta = json.loads(str(z["metadata"]))
        np.testing.assert_array_equal(z["pes_tracks"], res.signals["pes_tracks"])
    assert meta["seed"] == 7
    assert meta["config"]["hda"]["mass_kg"] == CFG.hda.mass_kg
    assert "mujoco" in meta["versions"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]  # no temporary left


def test_gain_beyond_stability_limit_raises_with_time_and_cause():
    gain = 1.5 * sampled_stability_limit(CFG, "none")
    with pytest.raises(SimulationDiverged, match="stability limit") as info:
        _vibration(CFG, 80.0, gain)
    assert 0 < info.value.time_s <= 0.3


def test_digital_stability_limit_holds_in_mujoco():
    # just below the sampled loop's limit MuJoCo stays on track; just above it diverges
    limit = sampled_stability_limit(CFG, "none")
    stable = Simulator(CFG, scenarios.impulse("theta", 1e-4, duration_s=0.1),
                       gain=0.9 * limit).run()
    assert stable.metrics["pes_peak_tracks"] < 10
    with pytest.raises(SimulationDiverged):
        Simulator(CFG, scenarios.impulse("theta", 1e-4, duration_s=0.3), gain=1.1 * limit).run()


@pytest.mark.parametrize("make, match", [
    (lambda: scenarios.vibration("z", 80, 0.5), "^axis = "),
    (lambda: scenarios.vibration("x", -5, 0.5), "^freq_hz = "),
    (lambda: scenarios.vibration("x", 80, float("nan")), "^amp = "),
    (lambda: scenarios.shock("x", 5, 0), "^duration_ms = "),
    (lambda: scenarios.seek(0), "^tracks = "),
    (lambda: scenarios.windup(-1), "^seek_ms = "),
    (lambda: Simulator(CFG, scenarios.seek(10), gain="best"), "^gain = "),
    (lambda: Simulator(CFG, scenarios.seek(10), gain=-1e-4), "gain"),
    (lambda: Simulator(CFG, scenarios.seek(10), seed=-1), "^seed = "),
    (lambda: scenarios.Scenario("x", 0.01, frame="rigid",
                                frame_motion=(scenarios.FrameSine("x", 80, 1.0),)), "^frame = "),
])
def test_bad_scenario_arguments_are_named(make, match):
    with pytest.raises(ScenarioError, match=match):
        make()


@pytest.mark.parametrize("argv, message", [
    (["simulate", "seek", "--gain", "best"], "--gain = 'best' is not allowed: expected "
     "'opt', 'adaptive', 0 or a finite number >= 0"),
    (["simulate", "seek", "--seed", "-1"], "--seed = -1 is not allowed: expected an "
     "integer >= 0"),
])
def test_the_command_line_names_the_flag_of_the_parameter(argv, message, capsys):
    """The library names ``gain`` / ``seed`` (above); the command line its flag."""
    from adcs_mj.cli import main

    assert main([*argv, "--quiet"]) == 2
    assert capsys.readouterr().err.strip() == f"adcs-mj simulate: error: {message}"


def test_one_drive_refuses_a_sequence_of_gains():
    with pytest.raises(ScenarioError) as info:
        Simulator(CFG, scenarios.seek(10), gain=[1.0])
    assert info.value.option == "gain"
    assert str(info.value) == ("gain = [1.0] is not allowed: expected 'opt', 'adaptive', 0 or "
                               "a finite number >= 0 (one drive: one gain, not a sequence)")


def test_seek_during_vibration_composes_and_adcs_rejects_both():
    seek = scenarios.seek(400, duration_s=0.04)
    vib = scenarios.vibration("x", 80.0, 0.5, duration_s=0.04)
    both = scenarios.compose(seek, vib)
    assert both.frame == "mounted" and both.target_tracks == 400
    alone = Simulator(CFG, seek, gain=0.0).run().metrics
    shaken = Simulator(CFG, both, gain=0.0).run().metrics
    shaken_adcs = Simulator(CFG, both, gain="opt").run().metrics
    # the vibration adds track error after arrival unless ADCS cancels it
    assert shaken["pes_peak_after_arrival_tracks"] > alone["pes_peak_after_arrival_tracks"]
    assert shaken_adcs["settle_ms"] < shaken["settle_ms"]
    with pytest.raises(ScenarioError, match="at most one seek"):
        scenarios.compose(seek, scenarios.seek(10))


def test_cli_seek_with_vibration_json(capsys):
    from adcs_mj.cli import main

    assert main(["simulate", "seek", "--tracks", "200", "--vibration", "x,80,0.5",
                 "--duration", "0.03", "--json", "--quiet"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["scenario"] == "seek+vibration"
    for key in ("gain", "filter", "sample_rate_hz", "pes_peak_tracks", "pes_rms_tracks",
                "arrival_ms", "settle_ms", "pes_peak_after_arrival_tracks",
                "hda_theta_peak_rad"):
        assert key in rec, key


def test_shock_beyond_the_actuator_says_it_saturated():
    with pytest.raises(SimulationDiverged, match="current limit") as info:
        Simulator(CFG, scenarios.shock("x", 200.0, 2.0), gain="opt").run()
    assert info.value.time_s < 0.05


def test_chatter_detector_on_synthetic_currents():
    from adcs_mj.simulation.engine import current_chatter

    lim = 0.35
    flip = np.tile([lim, -lim], 100)
    assert current_chatter(flip, np.ones(200), lim) is not None
    assert current_chatter(flip, np.zeros(200), lim) is None       # seeking: allowed
    assert current_chatter(np.full(200, lim), np.ones(200), lim) is None  # one-sided
    assert current_chatter(0.5 * flip, np.ones(200), lim) is None  # below the limit
