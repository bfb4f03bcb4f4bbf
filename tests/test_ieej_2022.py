"""The IEEJ 2022 benchmark: the linear engine against the published table, an independent
per-fast-step simulation, closed forms, and the generator the benchmark seeds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from adcs_mj.benchmarks.ieej_2022.disturbances import filter_held, uniform_noise
from adcs_mj.benchmarks.ieej_2022.drive import default_drive_path, load_benchmark_drive
from adcs_mj.benchmarks.ieej_2022.engine import Excitation, simulate_linear
from adcs_mj.benchmarks.ieej_2022.plants import Mode, modal_state_space, zoh
from adcs_mj.benchmarks.ieej_2022.score import (
    PUBLISHED,
    case_loop,
    case_plants,
    run_case,
    score_window,
)


@pytest.fixture(scope="module")
def drive():
    return load_benchmark_drive()


@pytest.fixture(scope="module")
def servo(drive):
    return drive.servo()


# The benchmark's own Python port (macs-lab/PyHDDBenchmark) gives these for its cases.
PORT = {2: 13.1727, 9: 14.5424}


@pytest.mark.parametrize("case", [2, 9])
def test_cases_reproduce_the_published_table(drive, servo, case):
    s = run_case(drive, case, servo).summary
    published_3s, published_stroke = PUBLISHED[case]
    assert abs(s["three_sigma_percent_track"] - published_3s) < 0.03
    assert abs(s["pzt_stroke_max_nm"] - published_stroke) < 0.05
    # and the port's unrounded figure (its per-sample loop differs from ours in rounding)
    assert abs(s["three_sigma_percent_track"] - PORT[case]) < 0.002
    assert s["stable"] and s["pzt_stroke_ok"]
    # the three disturbances' runs add up (the loop is linear): RV alone is part of it
    assert s["rv_only_three_sigma_percent_track"] < s["three_sigma_percent_track"]


def test_matlab_generator_first_values():
    # MATLAB: rng(1, 'twister'); rand(1, 3) -> 0.417022004702574 0.720324493442158
    # 1.143748173448866e-04 (the benchmark's RV noise, before the -0.5 shift)
    assert np.allclose(uniform_noise(1, 3) + 0.5,
                       [0.417022004702574, 0.720324493442158, 1.143748173448866e-04],
                       rtol=0, atol=1e-15)


def test_zoh_of_a_mode_matches_scipy():
    A, B, C = modal_state_space((Mode(5300.0, 0.02, -3.7976e7),))
    Ad, Bd = zoh(A, B, 1e-6)
    ref = signal.cont2discrete((A, B, C, np.zeros((1, 1))), 1e-6, method="zoh")
    assert np.allclose(Ad, ref[0], rtol=1e-12, atol=1e-14)
    assert np.allclose(Bd, ref[1], rtol=1e-10, atol=0)


def test_filter_held_matches_a_state_space_recursion():
    rng = np.random.default_rng(3)
    u = rng.uniform(-0.5, 0.5, 3000)
    num = 3e-10 * np.polymul([1, 2 * np.pi * 50], [1, 2 * 20 * 2 * np.pi * 2000,
                                                   (2 * np.pi * 2000) ** 2])
    den = np.polymul([1, 2 * np.pi * 3], [1, 2 * 0.1 * 2 * np.pi * 250, (2 * np.pi * 250) ** 2])
    A, B, C, _ = signal.tf2ss(num, den)
    dt = 1 / 1008000
    Ad, Bd = zoh(A, B, dt)
    x = np.zeros(3)
    ref = np.empty(len(u))
    for n, un in enumerate(u):  # y[n] = C x[n], the state before the update
        ref[n] = C[0] @ x
        x = Ad @ x + Bd[:, 0] * un
    assert np.allclose(filter_held(A, B, C, u, dt), ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def _per_fast_step(drive, servo, tables, n, df, dp, rro):
    """The benchmark's algorithm, one fast step at a time (independent of the lifting)."""
    dt = drive.fast_period_s
    M, hold = drive.plant_substeps, drive.plant_substeps // drive.multirate_factor
    plants = {}
    for name, modes in tables.items():
        A, B, C = modal_state_space(modes)
        Ad, Bd = zoh(A, B, dt)
        plants[name] = (Ad, Bd[:, 0], C[0], np.zeros(A.shape[0]))
    states = {}
    uc = {"vcm": 0.0, "pzt": 0.0}
    ud = {}
    y = np.empty(n)
    for k in range(n):
        yk = sum(c @ x for (_, _, c, x) in plants.values()) + dp[k]
        y[k] = yk
        if k % M == 0:
            e = rro[k // M] - yk
            for ch in servo.channels:
                fb = ch.feedback
                xc = states.setdefault(ch.name, np.zeros(fb.order))
                ud[ch.name] = float(fb.C[0] @ xc + fb.D[0, 0] * e)
                states[ch.name] = fb.A @ xc + fb.B[:, 0] * e
        if k % hold == 0:
            for ch in servo.channels:
                fm = ch.multirate
                xf = states.setdefault("F" + ch.name, np.zeros(fm.order))
                uc[ch.name] = float(fm.C[0] @ xf + fm.D[0, 0] * ud[ch.name])
                states["F" + ch.name] = fm.A @ xf + fm.B[:, 0] * ud[ch.name]
        for name, (Ad, Bd, c, x) in plants.items():
            u = uc[name] + (df[k] if name == "vcm" else 0.0)
            plants[name] = (Ad, Bd, c, Ad @ x + Bd * u)
    return y


def test_lifted_engine_equals_the_fast_step_loop(drive, servo):
    case = drive.case(3)
    n = 4000  # 200 servo samples
    rng = np.random.default_rng(7)
    df = 1e-3 * rng.uniform(-0.5, 0.5, n)
    dp = 1e-9 * rng.uniform(-0.5, 0.5, n)
    rro = drive.run_out_m[: n // drive.plant_substeps]
    run = simulate_linear(case_loop(drive, case, servo), n,
                          {"all": Excitation(rro_m=rro, plant_input={"vcm": df}, head_m=dp)})
    ref = _per_fast_step(drive, servo, case_plants(drive, case), n, df, dp, rro)
    assert np.max(np.abs(run["all"].y_m - ref)) < 1e-9 * np.max(np.abs(ref))


def test_ideal_feedforward_cancels_a_piecewise_constant_rv(drive, servo):
    # an RV held constant over each servo period is cancelled exactly by -d_f at the samples
    loop = case_loop(drive, drive.case(2), servo)
    n = 20 * 3000
    d = np.repeat(np.random.default_rng(1).uniform(-1e-4, 1e-4, n // 20), 20)
    runs = simulate_linear(loop, n, {
        "off": Excitation(plant_input={"vcm": d}),
        "ideal": Excitation(plant_input={"vcm": d}, feedforward={"vcm": -d[::20]})})
    assert np.std(runs["off"].y_m) > 1e-10
    assert np.max(np.abs(runs["ideal"].y_m)) < 1e-9 * np.max(np.abs(runs["off"].y_m))


def test_sensitivity_function_matches_the_run_out_response(drive, servo):
    # the run-out is periodic (one revolution): in steady state the error's harmonics are
    # S(f) times the run-out's, at the multiples of the 120 Hz rotation
    loop = case_loop(drive, drive.case(2), servo)
    sectors = drive.sectors_per_revolution
    revs = 30
    n = revs * sectors * drive.plant_substeps
    run = simulate_linear(loop, n, {"rro": Excitation(rro_m=drive.run_out_m)})["rro"]
    e = run.error_m[-sectors:]
    E = np.fft.rfft(e)
    R = np.fft.rfft(drive.run_out_m)
    harmonics = np.array([1, 3, 10, 40, 100, 150, 200])
    f = harmonics * drive.sample_rate_hz / sectors
    S = loop.sensitivity(f, drive.servo_period_s)
    assert np.allclose(E[harmonics] / R[harmonics], S, rtol=1e-6, atol=1e-9)


def test_sampled_head_position_is_what_the_loop_saw(drive, servo):
    loop = case_loop(drive, drive.case(1), servo)
    n = 20 * 500
    rng = np.random.default_rng(2)
    dp = 1e-9 * rng.standard_normal(n)
    run = simulate_linear(loop, n, {"x": Excitation(rro_m=drive.run_out_m, head_m=dp)})["x"]
    k = np.arange(n // 20)
    assert np.allclose(run.error_m, np.resize(drive.run_out_m, len(k)) - run.y_m[::20],
                       rtol=0, atol=1e-22)


def test_score_window_is_the_benchmarks(drive):
    n = round(drive.duration_s / drive.fast_period_s) + 1
    w = score_window(drive, n)
    assert n == 1108801
    t = drive.fast_period_s * (np.arange(n) - 1)
    assert t[w.start] >= 0.1 > t[w.start - 1]
    assert w.stop == n  # 120 revolutions from there reach past the end by one sample


@pytest.fixture(scope="module")
def short_drive(drive):
    # 0.12 s, scored on the 2 revolutions after 0.1 s: the same loop, a shorter record
    import dataclasses

    return dataclasses.replace(drive, duration_s=0.12, score_revolutions=2)


def test_mujoco_engine_agrees_with_linear_and_converges_in_the_step(short_drive, servo):
    from adcs_mj.benchmarks.ieej_2022.mujoco_engine import run_case_mujoco

    lin = run_case(short_drive, 2, servo).summary["three_sigma_percent_track"]
    rk4 = run_case_mujoco(short_drive, 2, servo, integrator="RK4").summary
    # RK4 integrates the rigid arm under a piecewise-constant torque exactly
    assert abs(rk4["three_sigma_percent_track"] / lin - 1) < 1e-6
    errors = []
    for substeps in (1, 2, 4):
        s = run_case_mujoco(short_drive, 2, servo, integrator="Euler",
                            substeps=substeps).summary
        errors.append(abs(s["three_sigma_percent_track"] / lin - 1))
    assert errors[0] < 1e-3  # within 0.1 % of the linear engine at h = Tsc
    # first order in h: halving the step halves the error
    assert 1.6 < errors[0] / errors[1] < 2.4 and 1.6 < errors[1] / errors[2] < 2.4


def test_mujoco_accelerometers_read_the_base_rotation(short_drive, servo):
    # with a noiseless, exact pair the MuJoCo accelerometers' ADCS equals the ideal one
    from adcs_mj.benchmarks.ieej_2022.adcs import sensor_config
    from adcs_mj.benchmarks.ieej_2022.mujoco_engine import run_case_mujoco

    exact = sensor_config(short_drive, {})
    acc = run_case_mujoco(short_drive, 2, servo, adcs="accelerometer", sensor=exact).summary
    ideal = run_case_mujoco(short_drive, 2, servo, adcs="ideal").summary
    off = run_case(short_drive, 2, servo).summary
    assert ideal["rv_only_three_sigma_percent_track"] < \
        0.05 * off["rv_only_three_sigma_percent_track"]
    assert acc["rv_only_three_sigma_percent_track"] == pytest.approx(
        ideal["rv_only_three_sigma_percent_track"], rel=1e-4)


def test_an_exact_accelerometer_pair_is_the_ideal_feedforward(short_drive, servo):
    # the thesis drive's [sensor] is the ideal pair: through the chain, the measured alpha
    # is the true one, and the sheet of docs/sensors.md is what the default uses
    from adcs_mj.benchmarks.ieej_2022.adcs import SENSOR_SHEET, sensor_from_file
    from adcs_mj.config import config_to_dict

    exact = sensor_from_file(short_drive, default_drive_path().parent / "thesis_drive.toml")
    acc = run_case(short_drive, 2, servo, adcs="accelerometer", sensor=exact).summary
    ideal = run_case(short_drive, 2, servo, adcs="ideal").summary
    assert acc["three_sigma_percent_track"] == pytest.approx(
        ideal["three_sigma_percent_track"], rel=1e-12)
    from adcs_mj.benchmarks.ieej_2022.adcs import sensor_config

    sheet = config_to_dict(sensor_config(short_drive))["sensor"]
    assert all(sheet[k.split(".")[1]] == v for k, v in SENSOR_SHEET.items())


@pytest.mark.slow  # ~15 s: the scores themselves are tested above, fast
def test_report_section_tables_are_the_scores(tmp_path):
    # the benchmark's report section, built in the report's own context (quick: cases 2, 9)
    from adcs_mj.config import default_config
    from adcs_mj.progress import Progress
    from adcs_mj.studies.report import ReportSettings
    from adcs_mj.studies.report.core import Context
    from adcs_mj.studies.report.registry import SECTIONS

    section = SECTIONS[14]
    ctx = Context(default_config(), tmp_path, ReportSettings(quick=True), True,
                  "adcs-mj reproduce --quick", Progress("t", quiet=True)).for_section(section)
    sec = section.run(ctx)
    assert (section.key, section.title) == ("ieej_benchmark", "The IEEJ 2022 HDD benchmark: "
                                            "the published table, disturbances, ADCS")
    published, adcs = sec["tables"]
    for row in published["rows"]:
        case, ours, pub, stroke, pub_stroke, stable = row
        assert (pub, pub_stroke) == PUBLISHED[case]
        assert abs(ours - pub) < 0.03 and abs(stroke - pub_stroke) < 0.05 and stable
    for row in adcs["rows"]:  # off, ideal, accelerometer; RV alone for each; fan; run-out
        off, rv_off, fan, rro = row[1], row[4], row[7], row[8]
        assert row[5] < 0.05 * rv_off  # ideal ADCS removes the RV but for its hold
        # independent noises: their 3 sigmas add in quadrature, but for the sample's
        # chance correlation
        assert abs(np.sqrt(rv_off**2 + fan**2 + rro**2) / off - 1) < 0.03
    assert (tmp_path / sec["figures"][0]["file"]).stat().st_size > 5000


def test_pzt_is_normalised_to_its_static_gain_then_scaled(drive):
    from adcs_mj.benchmarks.ieej_2022.plants import static_gain

    for number in (3, 6):  # high temperature, PZT gain 1 and 1.05
        case = drive.case(number)
        pzt = case_plants(drive, case)["pzt"]
        assert abs(static_gain(pzt)) == pytest.approx(case.microactuator_gain, rel=1e-12)
        # the frequencies and dampings carry the case's factors, the residues' ratios stay
        assert pzt[3].freq_hz == pytest.approx(40200.0 * 0.94)
        assert pzt[3].damping_ratio == pytest.approx(0.008 * 1.2)
        assert pzt[3].residue / pzt[7].residue == pytest.approx(0.8 / 10.0)


def test_cli_out_files_recompute_the_score(tmp_path, capsys):
    import json
    import shutil

    from adcs_mj.cli import main

    # the shipped drive, run for 0.12 s and scored on 2 revolutions (a short record)
    shutil.copytree(default_drive_path().parent / "ieej_2022", tmp_path / "ieej_2022")
    text = default_drive_path().read_text().replace("duration_s = 1.1", "duration_s = 0.12")
    cfg = tmp_path / "short.toml"
    cfg.write_text(text.replace("score_revolutions = 120", "score_revolutions = 2"))
    out = tmp_path / "score"
    assert main(["score", "ieej-2022", "--config", str(cfg), "--case", "2", "--out",
                 str(out), "--json", "--quiet"]) == 0
    rec = json.loads(capsys.readouterr().out)
    case = rec["cases"][0]
    assert rec["config"]["benchmark"]["duration_s"] == 0.12
    with np.load(out / "case2.npz") as f:
        y, pzt = f["y_m"], f["y_pzt_m"]
        assert len(y) == 2 * 420 * 20  # two revolutions of fast samples
        assert 3 * np.std(y) / 5.2697e-8 * 100 == pytest.approx(
            case["three_sigma_percent_track"], rel=1e-12)
        assert np.max(np.abs(pzt)) * 1e9 == pytest.approx(case["pzt_stroke_max_nm"],
                                                         rel=1e-12)
        # the disturbances' shares at the servo samples add up to the head position
        m = 20
        k0 = -(-100802 // m) * m - 100802
        assert np.allclose(f["y_rv_m"] + f["y_fan_m"] + f["y_rro_m"], y[k0::m],
                           rtol=0, atol=1e-20)
        meta = json.loads(str(f["metadata"]))
        assert meta["case"] == 2 and meta["controller"] == "baseline"
        assert meta["config"]["benchmark"]["rotational_vibration"]["seed"] == 1
        assert meta["versions"]["numpy"] == np.__version__
    assert (out / "ieej_2022.png").stat().st_size > 5000
    assert rec["worst_case"] == 2 and rec["config"]["servo"]["sample_rate_hz"] == 50400.0
