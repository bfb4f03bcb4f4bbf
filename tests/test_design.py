"""The designed ADCS compensator C(z): the servo's stage against scipy's lfilter (one
drive and a batch), the sampled analytic loop with C against MuJoCo, the design's
targets in the analytic loop, simulated runs against their predictions, the command
end to end and its refusals."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.signal import lfilter

from adcs_mj.analytic.design import (
    _SampledBuilder,
    adcs_loop_gain,
    adcs_margins,
    predicted_improvement,
    with_compensator,
)
from adcs_mj.analytic.discrete import (
    sampled_closed_loop_poles,
    sampled_track_error_response,
    simulate_sampled_loop,
)
from adcs_mj.cli import main
from adcs_mj.config import DriveConfig, config_from_dict, load_config, with_overrides
from adcs_mj.controllers import DriveServo
from adcs_mj.controllers.adcs import (
    AdcsPath,
    compensator_coefficients,
    sensor_filter_coefficients,
)
from adcs_mj.errors import ConfigError
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.results import steady_amplitude
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
G = 9.80665
#: a third-order C(z) with a lead, stable poles (0.5, 0.3 +- 0.4j), not normalised
NUM3, DEN3 = [2.0, -1.6, 0.3, 0.05], [2.0, -2.2, 1.0, -0.25]
#: a biquad like the design's (a lead that undoes part of lp400)
NUM2, DEN2 = [3.0, -5.2, 2.3], [1.0, -0.6, 0.1]


def _accels(n, nw=None, seed=0):
    rng = np.random.default_rng(seed)
    shape = (n,) if nw is None else (n, nw)
    return rng.normal(0.0, 0.5, shape), rng.normal(0.0, 0.5, shape)


@pytest.fixture(scope="module")
def design(tmp_path_factory):
    """One run of ``adcs-mj design --json`` (the command the user runs)."""
    out = tmp_path_factory.mktemp("design") / "DESIGN.toml"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(["design", "--quiet", "--json", "--out", str(out)])
    assert status == 0
    rec = json.loads(buf.getvalue())
    return rec, load_config(out), out


# -- the servo's stage ------------------------------------------------------------------
@pytest.mark.parametrize("filt", ["none", "lp400"])
def test_compensator_stage_is_lfilter_after_the_sensor_filter(filt):
    cfg = with_compensator(CFG, NUM3, DEN3)
    path = AdcsPath(cfg, gain="opt", filter=filt)
    aa, ab = _accels(3000)
    got = np.array([path.voltage(float(x), float(y)) for x, y in zip(aa, ab, strict=True)])
    x = CFG.l_opt * CFG.sensor.gain_v_per_rad_s2 * (aa - ab) / CFG.sensor.separation_m
    if filt != "none":
        x = lfilter(*sensor_filter_coefficients(CFG, 400.0), x)
    assert_allclose(got, lfilter(NUM3, DEN3, x), rtol=1e-12, atol=1e-15)


def test_batched_stage_per_world_compensators_equal_their_scalar_runs():
    cfgs = [with_compensator(CFG, NUM3, DEN3), CFG, with_compensator(CFG, NUM2, DEN2),
            with_compensator(CFG, [0.5], [1.0])]
    n, nw = 1500, len(cfgs)
    aa, ab = _accels(n, nw, seed=4)
    filt = ["lp400", "none", "lp200", "lp400"]
    batch = AdcsPath(CFG, gain=[CFG.l_opt] * nw, filter=filt)
    batch.set_compensators([compensator_coefficients(c) for c in cfgs])  # orders 3, -, 2, 0
    got = np.array([batch.voltage(aa[k], ab[k]) for k in range(n)])
    for i, c in enumerate(cfgs):
        one = AdcsPath(c, gain="opt", filter=filt[i])
        ref = [one.voltage(float(aa[k, i]), float(ab[k, i])) for k in range(n)]
        assert_array_equal(got[:, i], ref, err_msg=f"world {i}")


@pytest.mark.parametrize("path", ["digital", "decoupled"])
def test_servo_for_worlds_with_compensators_equals_single_servos(path):
    base = with_overrides(CFG, {"adcs.path": path})
    cfgs = [with_compensator(base, NUM2, DEN2), base, with_compensator(base, NUM3, DEN3)]
    gains = [CFG.l_opt, 0.7 * CFG.l_opt, 2.0 * CFG.l_opt]
    n, nw = 800, len(cfgs)
    rng = np.random.default_rng(7)
    pes, vel = rng.normal(0, 0.2, (n, nw)), rng.normal(0, 1e-3, (n, nw))
    aa, ab = _accels(n, nw, seed=8)
    batch = DriveServo.for_worlds(cfgs, gain=gains, filter="lp400")
    batch.reset(target_tracks=0.0, n_worlds=nw)
    got = np.array([batch.update(pes[k], vel[k], aa[k], ab[k]) for k in range(n)])
    for i, c in enumerate(cfgs):
        one = DriveServo(c, gain=gains[i], filter="lp400")
        one.reset(target_tracks=0.0)
        ref = [one.update(float(pes[k, i]), float(vel[k, i]), float(aa[k, i]),
                          float(ab[k, i])) for k in range(n)]
        assert_array_equal(got[:, i], ref, err_msg=f"world {i}")
    assert np.abs(got).max() > 0


# -- the sampled analytic loop ----------------------------------------------------------
@pytest.mark.parametrize("path,filt", [("digital", "lp400"), ("decoupled", "lp400"),
                                       ("decoupled", "none")])
def test_mujoco_matches_the_sampled_loop_with_a_compensator(path, filt):
    cfg = with_compensator(CFG, NUM2, DEN2, path=path)
    scn = scenarios.vibration("x", 150.0, 1.0, duration_s=0.06)
    res = Simulator(cfg, scn, gain="opt", filter=filt).run().signals
    ana = simulate_sampled_loop(cfg, cfg.l_opt, filt, {"xs_dd": res["frame_accel_cmd"][:, 0]})
    assert np.abs(ana.xe_tracks - res["pes_tracks"]).max() < 0.01 * np.abs(ana.xe_tracks).max()
    assert_allclose(res["current_a"], ana.current_a, rtol=0,
                    atol=0.01 * np.abs(ana.current_a).max())


@pytest.mark.parametrize("path", ["digital", "decoupled"])
def test_closing_the_broken_loop_gives_the_closed_loop(path):
    cfg = with_compensator(CFG, NUM3, DEN3, path=path, filter="lp400")
    b = _SampledBuilder(cfg, None)
    A, B, C, D = b.open_matrices(3 * cfg.l_opt)
    closed = A + B[:, 6:7] @ np.linalg.solve(1.0 - D[1:2, 6:7], C[1:2])
    want = np.sort(np.abs(np.linalg.eigvals(b.matrices(3 * cfg.l_opt)[0])))
    assert_allclose(np.sort(np.abs(np.linalg.eigvals(closed))), want, atol=1e-7)
    # the loop gain's Nyquist margin is the stability-limit scan's
    m = adcs_margins(cfg)
    assert_allclose(m["gain_margin_nyquist_db"], m["gain_margin_db"], atol=0.05)


# -- the design -------------------------------------------------------------------------
def test_design_meets_its_targets_in_the_analytic_loop(design):
    rec, cfg, _ = design
    assert rec["meets_targets"] and rec["adcs_path"] == cfg.adcs.path == "decoupled"
    assert cfg.sensor.filter == "lp400" and cfg.adcs.has_compensator
    band = np.arange(20.0, 200.5, 1.0)
    ext = np.arange(200.0, 300.5, 1.0)
    assert predicted_improvement(cfg, band).min() >= 10.0
    assert predicted_improvement(cfg, ext).min() >= 5.0
    assert rec["gain_margin_db"] >= 6.0
    pm = rec["phase_margin_deg"]
    if pm is None:  # no gain crossover: |loop gain| < 1 at every frequency
        f = np.geomspace(1.0, 9999.0, 4000)
        assert np.abs(adcs_loop_gain(cfg, f)).max() < 1.0
    else:
        assert pm >= 30.0
    assert np.abs(sampled_closed_loop_poles(cfg, cfg.l_opt)).max() < 1.0
    # the static L_opt behind lp400 stays far from the target: the design is what helps
    static = dict((round(f), v) for f, v in rec["static_improvement_hz"])
    assert static[80] < 4.0
    for key in ("compensator", "improvement_hz", "method", "config", "versions"):
        assert key in rec


def test_simulated_runs_match_the_design_prediction(design):
    _, cfg, _ = design
    freqs = (40.0, 80.0, 150.0, 300.0)
    worlds = [World(cfg, scenarios.vibration("x", f, 0.5, duration_s=0.2), gain="opt")
              for f in freqs]
    batch = BatchSimulator(worlds, threads=2).run()
    for f, res in zip(freqs, batch.results, strict=True):
        s = res.signals
        t = s["time_s"]
        keep = t >= 0.12
        got = steady_amplitude(t[keep], s["pes_tracks"][keep], f)
        want = abs(sampled_track_error_response(cfg, cfg.l_opt, None, [f])[0]) * 0.5 * G
        assert_allclose(got, want, rtol=0.02, err_msg=f"{f} Hz")


def test_design_toml_then_simulate_end_to_end(design, capsys):
    rec, cfg, out = design
    assert load_config(out) == cfg
    capsys.readouterr()
    for gain, lval in (("opt", cfg.l_opt), ("0", 0.0)):  # the design, and ADCS off
        status = main(["simulate", "vibration", "--config", str(out), "--freq", "80",
                       "--gain", gain, "--duration", "0.2", "--json", "--quiet"])
        assert status == 0
        sim = json.loads(capsys.readouterr().out)
        want = abs(sampled_track_error_response(cfg, lval, None, [80.0])[0]) * 0.5 * G
        assert_allclose(sim["pes_amplitude_tracks"], want, rtol=0.02, err_msg=gain)
    assert sim["filter"] == "lp400"


# -- configuration and refusals ---------------------------------------------------------
def test_compensator_tables_and_validation():
    nested = config_from_dict({"adcs": {"compensator": {"num": NUM2, "den": DEN2}}})
    flat = config_from_dict({"adcs": {"compensator_num": NUM2, "compensator_den": DEN2}})
    assert nested == flat and nested.adcs.has_compensator and not CFG.adcs.has_compensator
    bad = [({"den": [0.0, 1.0]}, r"adcs\.compensator_den = \[0\.0, 1\.0\]"),
           ({"num": [1.0, 2.0, 3.0], "den": [1.0, 0.5]}, r"adcs\.compensator_num"),
           ({"num": [1.0], "den": [1.0, -1.2]}, r"adcs\.compensator_den.*unit circle"),
           ({"num": [1.0], "den": [1.0, float("nan")]}, r"adcs\.compensator_den\[1\]"),
           ({"gain": [1.0]}, r"adcs\.compensator\.gain")]
    for table, match in bad:
        with pytest.raises(ConfigError, match=match):
            config_from_dict({"adcs": {"compensator": table}})


@pytest.mark.parametrize("argv,flag", [
    (["--band", "200,20"], "--band"), (["--band", "abc"], "--band"),
    (["--band", "20,20000"], "--band"), (["--order", "0"], "--order"),
    (["--order", "9"], "--order"), (["--order", "two"], "--order"),
    (["--extend-to", "100"], "--extend-to"),
])
def test_bad_design_options_exit_2_naming_the_option(argv, flag, tmp_path, capsys):
    status = main(["design", "--quiet", "--out", str(tmp_path / "d.toml")] + argv) \
        if "two" not in argv else None
    if status is None:
        with pytest.raises(SystemExit) as exc:
            main(["design", "--out", str(tmp_path / "d.toml")] + argv)
        status = exc.value.code
    err = capsys.readouterr().err
    assert status == 2 and flag in err and err.count("\n") == 1, err
    assert not (tmp_path / "d.toml").exists()


def test_unstable_compensator_in_toml_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[adcs.compensator]\nnum = [1.0]\nden = [1.0, -1.5]\n")
    for argv in (["design", "--out", str(tmp_path / "d.toml")],
                 ["simulate", "vibration", "--duration", "0.01"]):
        status = main(argv[:1] + ["--config", str(bad), "--quiet"] + argv[1:])
        err = capsys.readouterr().err
        assert status == 2 and "adcs.compensator_den" in err and err.count("\n") == 1, err
