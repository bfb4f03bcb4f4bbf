"""Random vibration: PSD profiles, the seeded generator, the analytic sigma, MuJoCo vs analytic.

References are independent of the code under test: numerical quadrature (scipy.quad) for
the closed-form integrals, a Monte Carlo of the generator for the standard-error formula,
a midpoint sum on a fine linear grid for the log-grid Simpson quadrature, and the
analytic prediction for the MuJoCo runs.
"""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch

from adcs_mj.analytic.discrete import sampled_track_error_response
from adcs_mj.analytic.random_vibration import (
    AXIS_INPUTS,
    pes_sigma_prediction,
    sigma_relative_standard_error,
)
from adcs_mj.config import default_config
from adcs_mj.errors import ScenarioError
from adcs_mj.scale.batch import BatchSimulator
from adcs_mj.simulation.engine import World
from adcs_mj.simulation.random_vibration import (
    PROFILES,
    FrameRandom,
    RandomProfile,
    bin_powers,
    generate_sequence,
    get_profile,
    parse_psd,
    random_metrics,
    random_vibration,
)
from adcs_mj.simulation.results import _scenario_record
from adcs_mj.simulation.scenarios import STANDARD_GRAVITY_M_S2, frame_acceleration
from adcs_mj.simulation.simulator import Simulator

FS = 20000.0
#: A profile with a falling -1 slope (the logarithmic case of the closed form), a rising
#: and a flat segment.
CUSTOM = "10:0.02,40:0.005,100:0.0005,300:0.002,800:0.002"


def _quad_power(profile: RandomProfile, power: int = 1) -> float:
    """int S^power df by adaptive quadrature, segment by segment (independent reference)."""
    total = 0.0
    for f0, f1 in zip(profile.freqs_hz[:-1], profile.freqs_hz[1:], strict=True):
        val, _ = quad(lambda f: float(profile.level(np.array([f]))[0]) ** power, f0, f1,
                      epsabs=0.0, epsrel=1e-12, limit=200)
        total += val
    return total


def _input_rse(profile: RandomProfile, record_s: float) -> float:
    return sigma_relative_standard_error(profile.mean_square,
                                         float(profile.band_power(profile.f_min_hz,
                                                                  profile.f_max_hz, 2)),
                                         record_s)


# -- profiles --------------------------------------------------------------------------------
@pytest.mark.parametrize("profile", [PROFILES["rv-enterprise"], PROFILES["btx"],
                                     parse_psd(CUSTOM)], ids=["rv-enterprise", "btx", "custom"])
def test_closed_form_integrals_match_quadrature(profile):
    assert profile.mean_square == pytest.approx(_quad_power(profile), rel=1e-10)
    sq = float(profile.band_power(profile.f_min_hz, profile.f_max_hz, 2))
    assert sq == pytest.approx(_quad_power(profile, 2), rel=1e-10)
    # a sub-band straddling breakpoints and the edges outside the profile
    lo, hi = 0.5 * profile.f_min_hz, 0.6 * profile.f_max_hz
    val, _ = quad(lambda f: float(profile.level(np.array([f]))[0]), profile.f_min_hz, hi,
                  points=profile.freqs_hz[1:-1], epsrel=1e-12, limit=200)
    assert float(profile.band_power(lo, hi)) == pytest.approx(val, rel=1e-9)


def test_builtin_profiles():
    rv = get_profile("rv-enterprise")
    assert rv.axis == "theta" and (rv.f_min_hz, rv.f_max_hz) == (20.0, 1500.0)
    assert rv.rms == pytest.approx(12.5, rel=1e-12)  # the rating the level is made from
    assert rv.levels[0] == rv.levels[1]  # flat
    btx = get_profile("btx")
    assert btx.axis == "x"
    assert btx.level(np.array([5.0, 20.0, 100.0, 500.0])) == pytest.approx(
        [0.001, 0.01, 0.01, 0.01], rel=1e-12)
    # log-log straight line between 5 and 20 Hz: the geometric mean at the geometric mean
    assert btx.level(np.array([10.0]))[0] == pytest.approx(math.sqrt(0.001 * 0.01), rel=1e-12)
    assert btx.level(np.array([4.99, 500.01])) == pytest.approx([0.0, 0.0])
    assert 2.15 < btx.rms < 2.25  # "about 2.2 g rms"


def test_profile_of_non_numbers_is_refused():
    with pytest.raises(ScenarioError) as err:
        RandomProfile("custom", (10.0, "x"), (1.0, 1.0))
    assert err.value.option == "psd"


def test_parse_psd_round_trip():
    p = parse_psd(" 20 : 0.1 , 100:0.2,1500:0.2 ")
    assert p.freqs_hz == (20.0, 100.0, 1500.0) and p.levels == (0.1, 0.2, 0.2)
    assert parse_psd(p.text) == p


@pytest.mark.parametrize("text", [
    "", "20:0.1", "20-0.1,30:0.1", "a:b,30:0.1", "20:0.1:3,30:0.1", "20:0.1,,30:0.1",
    "20:0.1,10:0.1", "20:0.1,20:0.1", "20:-0.1,30:0.1", "20:0,30:0.1", "-5:0.1,30:0.1",
    "20:nan,30:0.1", "20:0.1,inf:0.1",
])
def test_bad_psd_strings_name_the_option(text):
    with pytest.raises(ScenarioError) as err:
        parse_psd(text)
    assert err.value.option == "psd" and err.value.value == text
    assert "psd = " in str(err.value) and "expected" in str(err.value)
    if ":" in text:  # the scenario factory takes a --psd string too
        with pytest.raises(ScenarioError) as err:
            random_vibration(text, duration_s=0.2)
        assert err.value.option == "psd"


@pytest.mark.parametrize("text", ["20:0.1,10000:0.1", "20:0.1,12000:0.1"])
def test_psd_at_or_above_nyquist_is_refused(text):
    with pytest.raises(ScenarioError, match="Nyquist") as err:
        random_vibration(text, duration_s=0.2, sample_rate_hz=FS)
    assert err.value.option == "psd"
    # at a higher servo rate the same profile is fine
    random_vibration(text, duration_s=0.01, discard_s=0.0, sample_rate_hz=4 * FS)


@pytest.mark.parametrize("kwargs, option", [
    ({"profile": "rv-consumer"}, "profile"),
    ({"profile": "btx", "axis": "theta"}, "axis"),
    ({"profile": "rv-enterprise", "axis": "x"}, "axis"),
    ({"profile": "btx", "axis": "z"}, "axis"),
    ({"profile": "btx", "seed": -1}, "seed"),
    ({"profile": "btx", "seed": 1.5}, "seed"),
    ({"profile": "btx", "discard_s": 0.2}, "discard_s"),
    ({"profile": "btx", "discard_s": -0.01}, "discard_s"),
    ({"profile": "btx", "duration_s": 0.0}, "duration_s"),
])
def test_bad_scenario_options_name_the_option(kwargs, option):
    kwargs = {"duration_s": 0.2, **kwargs}
    with pytest.raises(ScenarioError) as err:
        random_vibration(**kwargs)
    assert err.value.option == option


@pytest.mark.parametrize("args, message", [
    ("--duration 0.1 --psd abc", "--psd = 'abc' is not allowed: expected breakpoints "
     "'F1:S1,F2:S2,...' (Hz:level); breakpoint 1, 'abc', is not two numbers F:S"),
    ("--duration 0.3 --psd 10:0.01,20000:0.01", "--psd = '10:0.01,20000:0.01' is not "
     "allowed: expected breakpoint frequencies below the servo's Nyquist frequency, 10000 Hz"),
    ("--duration 0.1 --profile btx --axis theta", "--axis = 'theta' is not allowed: "
     "expected one of ['x', 'y'] for profile 'btx' (in g^2/Hz)"),
    ("--duration 0.1 --profile btx --seed -1",
     "--seed = -1 is not allowed: expected an integer >= 0"),
    ("--duration 0.1 --profile btx --discard 0.1", "--discard = 0.1 is not allowed: "
     "expected a start-up time >= 0 s and below --duration (0.1 s)"),
    ("--duration -1 --profile btx",
     "--duration = -1.0 is not allowed: expected a simulated time > 0 s"),
    ("--duration 0.3 --write-fault-tracks 0",
     "--write-fault-tracks = 0.0 is not allowed: expected a number > 0 tracks"),
])
def test_the_command_line_names_the_flags_of_those_options(args, message, capsys):
    """The library names the parameter (above); ``simulate random`` its flag."""
    from adcs_mj.cli import main

    assert main(["simulate", "random", "--quiet", *args.split()]) == 2
    assert capsys.readouterr().err.strip() == f"adcs-mj simulate: error: {message}"


def test_scenario_shape_and_record():
    scn = random_vibration("btx", axis="y", duration_s=0.3, seed=5, discard_s=0.05)
    assert scn.name == "random" and scn.frame == "mounted" and scn.steady_from_s == 0.05
    (motion,) = scn.frame_motion
    assert isinstance(motion, FrameRandom) and motion.axis == "y"
    assert motion.n_samples == round(0.3 * FS)
    assert scn.options["unit"] == "g" and scn.options["input_rms"] == PROFILES["btx"].rms
    # the run record is JSON, and the motion is plain hashable, picklable data
    json.dumps(_scenario_record(scn))
    assert pickle.loads(pickle.dumps(motion)) == motion and hash(motion) == hash(
        FrameRandom("y", PROFILES["btx"], 5, motion.n_samples, FS))
    custom = random_vibration(CUSTOM, duration_s=0.2)
    assert custom.frame_motion[0].axis == "x" and custom.options["profile"] == "custom"


# -- the sequence ------------------------------------------------------------------------------
def test_same_seed_same_sequence_bit_for_bit():
    a = random_vibration("btx", duration_s=0.5, seed=3).frame_motion[0]
    b = random_vibration("btx", duration_s=0.5, seed=3).frame_motion[0]
    c = random_vibration("btx", duration_s=0.5, seed=4).frame_motion[0]
    t = np.arange(a.n_samples) / FS
    assert np.array_equal(a.accel(t), b.accel(t))
    assert np.array_equal(generate_sequence(a.psd, 3, 100, FS),
                          generate_sequence(a.psd, 3, 100, FS))
    assert not np.array_equal(a.accel(t), c.accel(t))
    # not the sensor-noise stream default_rng(seed) of a world with the same seed
    assert not np.allclose(np.corrcoef(np.random.default_rng(3).standard_normal(len(t)),
                                       a.sequence())[0, 1], 1.0)


def test_accel_is_the_sequence_at_the_sample_instants():
    m = random_vibration("rv-enterprise", duration_s=0.1, seed=1, discard_s=0.0).frame_motion[0]
    k = np.array([0, 7, 1999])
    acc = m.accel(k / FS)
    assert np.array_equal(acc[:, 2], m.sequence()[k]) and not acc[:, :2].any()
    # the engine's grid, k * T
    assert np.array_equal(m.accel(np.arange(m.n_samples) * (1.0 / FS))[:, 2], m.sequence())
    for bad in ([0.5 / FS], [m.n_samples / FS], [-1.0 / FS]):
        with pytest.raises(ScenarioError) as err:
            m.accel(np.array(bad))
        assert err.value.option == "t_s"
    # a run at another servo rate is refused instead of replaying the wrong samples
    scn = random_vibration("rv-enterprise", duration_s=0.1, seed=1, discard_s=0.0)
    with pytest.raises(ScenarioError):
        frame_acceleration(scn, np.arange(1600) / 16000.0)


def test_initial_velocity_gives_zero_mean_frame_velocity():
    m = random_vibration("btx", duration_s=1.0, seed=2).frame_motion[0]
    a = m.sequence()
    v = m.initial_velocity()[0] + (np.cumsum(a) - a) / FS
    assert abs(np.mean(v)) < 1e-12 * np.max(np.abs(v))


@pytest.mark.parametrize("name", ["rv-enterprise", "btx"])
def test_sequence_variance_is_the_psd_integral(name):
    p = PROFILES[name]
    record_s = 4.0
    scale = STANDARD_GRAVITY_M_S2 if p.axis == "x" else 1.0
    seq = random_vibration(name, duration_s=record_s, seed=11).frame_motion[0].sequence()
    rms = math.sqrt(np.mean((seq / scale) ** 2))
    assert abs(rms / p.rms - 1) < 4 * _input_rse(p, record_s)
    # the bins carry the PSD's integral exactly: the expected variance is the closed form
    m = 2 ** 16
    assert bin_powers(p, m, FS).sum() == pytest.approx(p.mean_square, rel=1e-12)


@pytest.mark.parametrize("name", ["rv-enterprise", "btx"])
def test_welch_psd_of_sequence_is_the_profile(name):
    p = PROFILES[name]
    nper, n_seeds, n = 8192, 24, 2 ** 16
    psd = np.mean([welch(generate_sequence(p, s, n, FS), fs=FS, nperseg=nper)[1]
                   for s in range(n_seeds)], axis=0)
    f = np.fft.rfftfreq(nper, 1 / FS)
    # Welch, Hann, 50 % overlap: K segments per record, each bin's relative s.e.
    # sqrt((1 + 2 * 0.167^2) / K) (Welch 1967); K * n_seeds segments in all
    k = n_seeds * ((n - nper) // (nper // 2) + 1)
    se_bin = math.sqrt((1 + 2 * 0.167 ** 2) / k)
    # two mainlobe widths of the Hann window away from the profile's edges
    df = FS / nper
    inner = (f > p.f_min_hz + 4 * df) & (f < p.f_max_hz - 4 * df)
    ratio = psd[inner] / p.level(f[inner])
    assert np.max(np.abs(ratio - 1)) < 5 * se_bin
    assert abs(np.mean(ratio) - 1) < 4 * se_bin * math.sqrt(1.5 / inner.sum())
    # zero outside the profile (the lowest bins carry Welch's per-segment mean removal)
    outside = ((f > 3 * df) & (f < 0.5 * p.f_min_hz)) | (f > 1.5 * p.f_max_hz)
    assert np.max(psd[outside]) < 1e-4 * max(p.levels)


@pytest.mark.parametrize("name, record_s", [("rv-enterprise", 0.25), ("btx", 0.25),
                                            ("custom", 0.5)])
def test_relative_standard_error_against_monte_carlo(name, record_s):
    p = parse_psd(CUSTOM) if name == "custom" else PROFILES[name]
    n, runs = int(record_s * FS), 300
    sig = np.array([math.sqrt(np.mean(generate_sequence(p, s, n, FS) ** 2))
                    for s in range(runs)])
    rse = _input_rse(p, record_s)
    mc = np.std(sig, ddof=1) / p.rms
    # s.e. of a Monte Carlo standard deviation: ~ 1 / sqrt(2 (runs - 1))
    assert abs(mc / rse - 1) < 4 / math.sqrt(2 * (runs - 1))
    assert abs(np.mean(sig) / p.rms - 1) < 4 * rse / math.sqrt(runs) + rse ** 2


# -- the analytic prediction ----------------------------------------------------------------
@pytest.mark.parametrize("name", ["rv-enterprise", "btx"])
@pytest.mark.parametrize("gain", [0.0, "opt"])
def test_prediction_quadrature_is_converged(name, gain):
    cfg = default_config()
    p = PROFILES[name]
    pred = pes_sigma_prediction(cfg, gain, "none", p)
    assert pred.quadrature_rel_error < 1e-9
    finer = pes_sigma_prediction(cfg, gain, "none", p, points_per_decade=4000)
    assert abs(finer.sigma_tracks / pred.sigma_tracks - 1) < max(pred.quadrature_rel_error,
                                                                 1e-12)
    # independent quadrature: the midpoint sum over 0.1 Hz bands (each with its exact power)
    m = int(FS / 0.1)
    pw = bin_powers(p, m, FS)
    j = np.flatnonzero(pw)
    H = sampled_track_error_response(cfg, pred.gain, "none", j * FS / m, AXIS_INPUTS[p.axis])
    scale = STANDARD_GRAVITY_M_S2 ** 2 if p.axis == "x" else 1.0
    ref = math.sqrt(np.sum(np.abs(H) ** 2 * pw[j]) * scale)
    assert pred.sigma_tracks == pytest.approx(ref, rel=2e-5)


def test_prediction_of_a_flat_response_is_the_white_band_formula():
    # a PES spectrum flat over B: rse = 1 / (2 sqrt(B T)) and B_eff = B
    p = RandomProfile("custom", (100.0, 1100.0), (1.0, 1.0))
    rse = sigma_relative_standard_error(p.mean_square, float(p.band_power(100, 1100, 2)), 4.0)
    assert rse == pytest.approx(1 / (2 * math.sqrt(1000 * 4.0)), rel=1e-12)
    pred = pes_sigma_prediction(default_config(), "opt", "none", PROFILES["btx"])
    assert pred.effective_bandwidth_hz == pytest.approx(
        pred.sigma_tracks ** 4 / pred.psd_square_integral)


# -- MuJoCo ---------------------------------------------------------------------------------
CASES = [(name, gain) for name in ("rv-enterprise", "btx") for gain in (0, "opt")]


@pytest.fixture(scope="module")
def four_second_runs():
    """The must-show runs: 4 s records, both profiles, L = 0 and L_opt.

    Seed 0, the factory's default. Each case passes with probability ~99.7 % over seeds
    (|dev| < 3 s.e.); the cases are correlated (one white stream shapes both profiles).
    Single-world runs: on this 2-core machine four 4 s worlds took longer through
    BatchSimulator (threads 1 or 2) than one after another; the batch gives the same
    numbers bit for bit (test_single_world_and_batch_are_bit_identical).
    """
    cfg = default_config()
    results = [Simulator(cfg, random_vibration(name, duration_s=4.1, seed=0, discard_s=0.1),
                         gain=gain, filter="none").run() for name, gain in CASES]
    return cfg, results


@pytest.mark.parametrize("case", range(len(CASES)), ids=[f"{n}-L{g}" for n, g in CASES])
def test_mujoco_sigma_agrees_with_analytic_within_its_standard_error(four_second_runs, case):
    cfg, results = four_second_runs
    name, gain = CASES[case]
    m = random_metrics(results[case].signals, 0.1)
    pred = pes_sigma_prediction(cfg, gain, "none", PROFILES[name])
    rse = pred.relative_standard_error(m["record_s"])
    dev = m["pes_sigma_tracks"] / pred.sigma_tracks - 1
    print(f"\n{name} L={gain}: MuJoCo sigma {m['pes_sigma_tracks']:.6g} tracks, analytic "
          f"{pred.sigma_tracks:.6g} (quadrature {pred.quadrature_rel_error:.1e}), "
          f"deviation {dev:+.4f}, rel. s.e. {rse:.4f} ({dev / rse:+.2f} s.e.); input rms "
          f"{m['input_rms']:.5g} of {PROFILES[name].rms:.5g}; peak {m['pes_peak_tracks']:.4g},"
          f" off-track {m['offtrack_fraction']:.4g}")
    assert m["record_s"] == pytest.approx(4.0)
    assert abs(dev) < 3 * rse
    assert abs(m["input_rms"] / PROFILES[name].rms - 1) < 4 * _input_rse(PROFILES[name], 4.0)
    assert m["pes_3sigma_tracks"] == 3 * m["pes_sigma_tracks"]
    assert m["pes_sigma_tracks"] <= m["pes_peak_tracks"]
    # the Welch spectrum carries the record's variance
    var_welch = np.trapezoid(m["pes_psd_tracks2_per_hz"], m["pes_psd_freq_hz"])
    assert var_welch == pytest.approx(m["pes_sigma_tracks"] ** 2, rel=0.05)


def test_offtrack_fraction_counts_track_following_samples_only():
    t = np.arange(10) * 1e-3
    pes = np.array([9.0, 0.0, 0.2, -0.2, 0.1, 0.0, 0.16, 0.0, 5.0, 0.0])
    mode = np.array([1, 1, 1, 1, 1, 1, 1, 1, 0, 0], dtype=float)
    cmd = np.zeros((10, 3))
    cmd[:, 1] = STANDARD_GRAVITY_M_S2 * np.array([3, 1, -1, 1, -1, 1, -1, 1, -1, 1])
    m = random_metrics({"time_s": t, "pes_tracks": pes, "mode": mode,
                        "frame_accel_cmd": cmd}, discard_s=1e-3)
    # after the discard: 7 track-following samples, 3 beyond 0.15 tracks
    assert m["offtrack_fraction"] == pytest.approx(3 / 7)
    assert m["input_axis"] == "y" and m["input_rms"] == pytest.approx(1.0)
    assert m["pes_peak_tracks"] == 5.0
    with pytest.raises(ScenarioError) as err:
        random_metrics({"time_s": t, "pes_tracks": pes, "mode": mode}, 0.0,
                       write_fault_tracks=0.0)
    assert err.value.option == "write_fault_tracks"


def test_single_world_and_batch_are_bit_identical():
    cfg = default_config()
    worlds = [World(cfg, random_vibration("rv-enterprise", duration_s=0.06, seed=9, discard_s=0.01),
                    gain="opt", filter="none"),
              World(cfg, random_vibration("btx", duration_s=0.06, seed=9, discard_s=0.01), gain=0,
                    filter="none")]
    batch = BatchSimulator(worlds, threads=2).run().results
    for w, b in zip(worlds, batch, strict=True):
        single = Simulator(cfg, w.scenario, gain=w.gain, filter=w.filter, seed=w.seed).run()
        for key in ("pes_tracks", "frame_accel_cmd", "current_a", "qpos"):
            assert np.array_equal(single.signals[key], b.signals[key]), key
        assert np.any(single.signals["pes_tracks"] != 0.0)
