"""Sweeps: factor and distribution syntax, seeded plans, the table's independence from
executor and chunking (local processes, one process, a real Dask LocalCluster), resume
after an interruption, failed chunks reported with their parameters, the CLI."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

import adcs_mj.scale.sweep as sweep_mod
from adcs_mj.cli import main
from adcs_mj.config import config_to_dict, default_config, with_overrides
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.scale.executors import InProcessExecutor, ProcessExecutor
from adcs_mj.scale.spec import (
    SweepSpec,
    parse_grid,
    parse_set,
    parse_vary,
    plan_rows,
    validate_rows,
)
from adcs_mj.scale.sweep import Sweep, post_arrival_rms, read_table, study_tolerances
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

CFG = default_config()
DUR = 0.02


def _spec(**kw) -> SweepSpec:
    """A small vibration sweep: 2 gains x 2 frequencies x 2 drives = 8 rows."""
    args = dict(
        fixed=dict([parse_set(f"duration={DUR}", "vibration")]),
        grid=(parse_grid("gain=0,nominal", "vibration"), parse_grid("freq=40,80", "vibration")),
        vary=(parse_vary("sensor.gain_error=normal:0:0.05/3:-0.05:0.05", "vibration"),
              parse_vary("K_t=tol:0.03", "vibration")),
        mc=2, seed=11)
    args.update(kw)
    return SweepSpec("vibration", config_to_dict(CFG), **args)


def _table(path):
    return read_table(path / "table.npz")[0]


def _assert_same_table(a: dict, b: dict):
    assert sorted(a) == sorted(b)
    for k in a:
        assert_array_equal(a[k], b[k], err_msg=f"column {k}")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small sweep, uninterrupted, in this process, one row per chunk."""
    out = tmp_path_factory.mktemp("ref")
    ex = InProcessExecutor(2)
    summary = Sweep(_spec(), out, executor=ex, chunk_size=1, quiet=True).run()
    ex.close()
    return out, summary, _table(out)


# -- syntax --------------------------------------------------------------------------
@pytest.mark.parametrize("text, name, values", [
    ("gain=0,opt,nominal,2e-4", "gain", (0.0, "opt", "nominal", 2e-4)),
    ("freq=10:30:3", "freq", (10.0, 20.0, 30.0)),
    ("I_act=0.98e-4,0.05/500", "actuator.inertia_kg_m2", (0.98e-4, 1e-4)),
    ("filter=none,lp400,300", "filter", ("none", "lp400", 300.0)),
    ("axis=x,theta", "axis", ("x", "theta")),
    ("sensor.filter=lp200", "sensor.filter", ("lp200",)),
])
def test_grid_syntax(text, name, values):
    got = parse_grid(text, "vibration")
    assert got[0] == name
    assert len(got[1]) == len(values)
    for g, v in zip(got[1], values, strict=True):
        if isinstance(v, float):
            assert_allclose(g, v, rtol=1e-15, err_msg=text)
        else:
            assert g == v, text


@pytest.mark.parametrize("parse, text, match", [
    (parse_grid, "freq", r"^grid = 'freq' .*NAME=VALUE"),
    (parse_grid, "nosuch=1,2", r"^grid = 'nosuch' .*configuration field \(hda\.mass_kg"),
    (parse_grid, "freq=40,abc", r"^grid = 'freq=40,abc' .*a number for freq"),
    (parse_grid, "freq=1:2", r"START:STOP:N"),
    (parse_grid, "freq=1:2:1", r"START:STOP:N"),
    (parse_grid, "freq=40,40", r"distinct values"),
    (parse_grid, "servo.detent_lead_num=1,2", r"scalar field"),
    (parse_grid, "gain=best", r"'opt', 'nominal', 'adaptive' or a number"),
    (parse_vary, "K_t=gauss:0:1", r"^vary = 'K_t=gauss:0:1' .*normal:MEAN:SD"),
    (parse_vary, "K_t=normal:0", r"normal:MEAN:SD"),
    (parse_vary, "K_t=normal:0:-1", r"SD > 0"),
    (parse_vary, "K_t=uniform:2:1", r"LO < HI"),
    (parse_vary, "K_t=tol:1.5", r"0 < T < 1"),
    (parse_vary, "K_t=tol:0.1:lognormal", r"tol:T or tol:T:uniform"),
    (parse_vary, "axis=uniform:0:1", r"choice:V1,V2"),
    (parse_vary, "freq=choice:", r"^vary"),
    (parse_set, "freq:80", r"^set .*NAME=VALUE"),
])
def test_bad_syntax_names_option_value_and_what_is_allowed(parse, text, match):
    with pytest.raises(ScenarioError, match=match):
        parse(text, "vibration")


@pytest.mark.parametrize("make, error, match", [
    (lambda: _spec(grid=(parse_grid("hda.mass_kg=2.5,-1", "vibration"),), vary=(), mc=1),
     ConfigError, r"hda\.mass_kg = -1\.0 .*> 0 \(row 1"),
    (lambda: _spec(grid=(parse_grid("gain=0,-1e-4", "vibration"),), vary=(), mc=1),
     ScenarioError, r"gain = -0\.0001"),
    (lambda: _spec(fixed={"axis": "z"}, grid=(), vary=(), mc=1), ScenarioError,
     r"^axis = 'z' .*fixed"),
    (lambda: _spec(vary=(parse_vary("sensor.gain_error=tol:0.05", "vibration"),)),
     ScenarioError, r"non-zero nominal"),
    (lambda: _spec(reference_timestep_s=3e-5), ConfigError, r"simulation\.timestep_s"),
])
def test_bad_values_fail_before_anything_runs(make, error, match):
    with pytest.raises(error, match=match):
        spec = make()
        validate_rows(spec, plan_rows(spec))


def test_spec_checks_its_own_fields():
    with pytest.raises(ScenarioError, match="^scenario = "):
        SweepSpec("windup", config_to_dict(CFG))
    with pytest.raises(ScenarioError, match="^mc = "):
        _spec(mc=0)
    with pytest.raises(ScenarioError, match="one --grid, --vary or --set"):
        _spec(fixed={"freq": 80.0})


# -- plans and distributions -----------------------------------------------------------
def test_plan_is_seeded_and_crosses_grid_with_the_same_drives():
    rows = plan_rows(_spec())
    assert len(rows) == 8 and [r.index for r in rows] == list(range(8))
    again = plan_rows(_spec())
    assert [r.to_json() for r in rows] == [r.to_json() for r in again]
    other = plan_rows(_spec(seed=12))
    assert rows[0].params["sensor.gain_error"] != other[0].params["sensor.gain_error"]
    # every grid point sees the same two drives (common random numbers)
    for g in range(4):
        for j in range(2):
            r = rows[2 * g + j]
            assert (r.grid_index, r.mc_index) == (g, j)
            assert r.params["sensor.gain_error"] == rows[j].params["sensor.gain_error"]
            assert r.seed == rows[j].seed
    assert rows[0].seed != rows[1].seed
    # sample j's draws are numpy's own, from SeedSequence(seed, spawn_key=(j, 0))
    rng = np.random.default_rng(np.random.SeedSequence(11, spawn_key=(1, 0)))
    while True:
        e = rng.normal(0.0, 0.05 / 3)
        if -0.05 <= e <= 0.05:
            break
    assert rows[1].params["sensor.gain_error"] == e


@pytest.mark.parametrize("dist, mean, sd, lo, hi", [
    # normal truncated at +-3 sigma: sd shrinks by sqrt(1 - 6 phi(3) / (2 Phi(3) - 1))
    ("tol:0.03", 1.0, 0.01 * 0.98659, 0.97, 1.03),
    ("tol:0.03:uniform", 1.0, 0.03 / math.sqrt(3), 0.97, 1.03),
    ("uniform:0.9:1.1", 1.0, 0.2 / math.sqrt(12), 0.9, 1.1),
    ("normal:1:0.02", 1.0, 0.02, -math.inf, math.inf),
])
def test_distributions_have_their_stated_moments(dist, mean, sd, lo, hi):
    # tol draws are relative to the nominal value: compare them as ratios
    spec = SweepSpec("vibration", config_to_dict(CFG),
                     vary=(parse_vary(f"servo.detent_gain={dist}", "vibration"),), mc=4000)
    scale = CFG.servo.detent_gain if dist.startswith("tol") else 1.0
    x = np.array([r.params["servo.detent_gain"] for r in plan_rows(spec)]) / scale
    assert lo <= x.min() and x.max() <= hi, (x.min(), x.max())
    n = len(x)
    assert abs(x.mean() - mean) < 4 * sd / math.sqrt(n), dist
    assert_allclose(x.std(), sd, rtol=0.05, err_msg=dist)


def test_choice_draws_every_value():
    spec = SweepSpec("vibration", config_to_dict(CFG),
                     vary=(parse_vary("filter=choice:none,lp400,lp200", "vibration"),), mc=300)
    got = [r.params["filter"] for r in plan_rows(spec)]
    counts = {v: got.count(v) for v in ("none", "lp400", "lp200")}
    assert all(70 <= c <= 130 for c in counts.values()), counts


# -- metrics ----------------------------------------------------------------------------
def test_post_arrival_rms_of_a_sine_over_whole_periods():
    t = np.arange(0, 0.1, 5e-5)
    pes = 0.3 * np.sin(2 * np.pi * 500.0 * t)  # 20 ms window = 10 whole periods
    assert_allclose(post_arrival_rms(t, pes, 10.0, 2.0, 20.0), 0.3 / math.sqrt(2), rtol=1e-12)
    assert math.isnan(post_arrival_rms(t, pes, None, 2.0, 20.0))
    assert math.isnan(post_arrival_rms(t, pes, 99.0, 2.0, 20.0))  # window after the run


# -- the sweep's table ------------------------------------------------------------------
def test_table_rows_are_single_world_simulator_runs(reference):
    out, summary, table = reference
    assert summary["rows"] == 8 and summary["ok"] == 8 and not summary["failed_chunks"]
    rows = plan_rows(_spec())
    for i in (3, 6):  # a gain-0 row and a nominal-gain row with varied K_t, gain error
        p = rows[i].params
        cfg = with_overrides(CFG, {"sensor.gain_error": p["sensor.gain_error"],
                                   "actuator.torque_constant_n_m_per_a":
                                       p["actuator.torque_constant_n_m_per_a"]})
        scn = scenarios.vibration("x", p["freq"], 0.5, duration_s=DUR)
        gain = 0.0 if p["gain"] == 0.0 else CFG.l_opt  # nominal: the base drive's
        with_ = Simulator(cfg, scn, gain=gain, seed=rows[i].seed).run().metrics
        without = Simulator(cfg, scn, gain=0.0, seed=rows[i].seed).run().metrics
        assert table["error"][i] == with_["pes_amplitude_tracks"]
        assert table["error_without"][i] == without["pes_amplitude_tracks"]
        assert table["improvement"][i] == without["pes_amplitude_tracks"] / \
            with_["pes_amplitude_tracks"]
        assert table["gain_L"][i] == gain
    assert_array_equal(table["improvement"][:4], 1.0)  # gain 0: with = without
    assert np.all(table["improvement"][4:] > 10)
    assert table["gain"].tolist() == ["0.0"] * 4 + ["nominal"] * 4
    assert summary["yield"]["5x"] == 0.5


def test_outputs_record_configuration_seed_and_versions(reference):
    out, summary, table = reference
    cols, record = read_table(out / "table.npz")
    assert record["seed"] == 11 and record["spec"]["config"] == config_to_dict(CFG)
    assert record["versions"]["mujoco"] and record["distributions"]["sensor.gain_error"]
    lines = (out / "table.csv").read_text().splitlines()
    assert json.loads(lines[0][2:])["fingerprint"] == record["fingerprint"]
    assert lines[1].split(",")[:4] == ["row", "grid_index", "mc_index", "seed"]
    assert len(lines) == 2 + 8
    rec = json.loads((out / "sweep.json").read_text())
    assert rec["status"] == "complete" and rec["summary"]["rows"] == 8
    for p in summary["files"]["plots"]:
        assert open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n", p
    names = {p.split("/")[-1] for p in summary["files"]["plots"]}
    assert names == {"improvement.png", "error_vs_gain.png", "error_vs_freq.png",
                     "error_vs_sensor_gain_error.png",
                     "error_vs_actuator_torque_constant_n_m_per_a.png"}


def test_same_table_with_local_processes_and_other_chunking(reference, tmp_path):
    ex = ProcessExecutor(2)
    try:
        Sweep(_spec(), tmp_path, executor=ex, chunk_size=3, plots=False, quiet=True).run()
    finally:
        ex.close()
    _assert_same_table(_table(tmp_path), reference[2])


def test_same_table_through_a_dask_local_cluster(reference, tmp_path):
    from adcs_mj.scale.executors import DaskExecutor

    ex = DaskExecutor("local", workers=1, processes=False)
    try:
        summary = Sweep(_spec(), tmp_path, executor=ex, chunk_size=4, plots=False,
                        quiet=True).run()
    finally:
        ex.close()
    assert summary["ok"] == 8
    _assert_same_table(_table(tmp_path), reference[2])


def test_cli_joins_a_running_dask_scheduler(reference, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    spec = _spec()
    argv = ["sweep", "--scenario", "vibration", "--set", f"duration={DUR}",
            "--grid", "gain=0,nominal", "--grid", "freq=40,80", "--mc", "2", "--seed", "11",
            "--vary", "sensor.gain_error=normal:0:0.05/3:-0.05:0.05", "--vary", "K_t=tol:0.03",
            "--chunk-size", "5", "--no-plots", "--json", "--quiet", "--out", str(tmp_path)]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        code = main([*argv, "--dask", cluster.scheduler_address])
    rec = json.loads(capsys.readouterr().out)
    assert code == 0 and rec["ok"] == 8
    assert json.loads((tmp_path / "sweep.json").read_text())["fingerprint"] == spec.fingerprint()
    _assert_same_table(_table(tmp_path), reference[2])


def test_resume_after_an_interruption_reproduces_the_full_table(reference, tmp_path,
                                                                 monkeypatch):
    real = sweep_mod.run_chunk
    calls = []

    def interrupted(spec_json, rows_json, threads=1):
        calls.append(rows_json[0]["index"])
        if len(calls) == 3:
            raise KeyboardInterrupt  # the user pressed Ctrl-C during the third chunk
        return real(spec_json, rows_json, threads)

    monkeypatch.setattr(sweep_mod, "run_chunk", interrupted)
    ex = InProcessExecutor(1)
    with pytest.raises(KeyboardInterrupt):
        Sweep(_spec(), tmp_path, executor=ex, chunk_size=2, quiet=True).run()
    kept = sorted(p.name for p in (tmp_path / "chunks").glob("*.npz"))
    assert kept == ["chunk-000000-000001.npz", "chunk-000002-000003.npz"]
    monkeypatch.setattr(sweep_mod, "run_chunk", real)
    ex = InProcessExecutor(2)
    summary = Sweep(_spec(), tmp_path, executor=ex, chunk_size=2, resume=True,
                    quiet=True).run()
    ex.close()
    assert summary["chunks_reused"] == 2 and summary["chunks_run"] == 2
    _assert_same_table(_table(tmp_path), reference[2])
    # deleting finished chunks and rerunning (no --resume) recomputes just those
    (tmp_path / "chunks" / "chunk-000004-000005.npz").unlink()
    ex = InProcessExecutor(2)
    summary = Sweep(_spec(), tmp_path, executor=ex, chunk_size=2, quiet=True).run()
    ex.close()
    assert summary["chunks_reused"] == 3 and summary["chunks_run"] == 1
    _assert_same_table(_table(tmp_path), reference[2])


def test_a_failing_chunk_is_retried_then_reported_with_its_parameters(tmp_path, monkeypatch):
    real = sweep_mod.run_chunk
    attempts = {}

    def flaky(spec_json, rows_json, threads=1):
        first = rows_json[0]["index"]
        attempts[first] = attempts.get(first, 0) + 1
        if first == 2 or (first == 4 and attempts[first] == 1):
            raise RuntimeError(f"injected failure in the chunk of row {first}")
        return real(spec_json, rows_json, threads)

    monkeypatch.setattr(sweep_mod, "run_chunk", flaky)
    ex = InProcessExecutor(2)
    summary = Sweep(_spec(), tmp_path, executor=ex, chunk_size=2, retries=2,
                    quiet=True).run()
    ex.close()
    assert attempts == {0: 1, 2: 3, 4: 2, 6: 1}  # row 4's chunk recovered on retry
    (failed,) = summary["failed_chunks"]
    assert failed["rows"] == [2, 3] and failed["attempts"] == 3
    assert "RuntimeError: injected failure in the chunk of row 2" in failed["error"]
    rows = plan_rows(_spec())
    assert failed["params"] == [rows[2].params, rows[3].params]
    table = _table(tmp_path)
    assert table["status"].tolist() == ["ok"] * 2 + ["failed"] * 2 + ["ok"] * 4
    assert "injected failure" in table["cause"][2] and np.isnan(table["error"][2])
    assert summary["ok"] == 6 and summary["failed"] == 2
    rec = json.loads((tmp_path / "sweep.json").read_text())
    assert rec["status"] == "incomplete"
    assert sorted(p.name for p in (tmp_path / "chunks").glob("*.npz")) == [
        "chunk-000000-000001.npz", "chunk-000004-000005.npz", "chunk-000006-000007.npz"]


def test_a_drive_that_cannot_be_built_fails_its_chunk_only(tmp_path, capsys):
    # 1.5e-4 kg m^2 passes the configuration's own check but leaves the HDA body
    # without the arm a negative inertia: the model builder refuses it in the worker
    code = main(["sweep", "--scenario", "vibration", "--set", f"duration={DUR}",
                 "--grid", "hda.inertia_kg_m2=9.34e-4,1.5e-4", "--chunk-size", "1",
                 "--retries", "1", "--executor", "threads", "--no-plots", "--json",
                 "--quiet", "--out", str(tmp_path)])
    assert code == 1
    rec = json.loads(capsys.readouterr().out)
    (failed,) = rec["failed_chunks"]
    assert failed["params"] == [{"hda.inertia_kg_m2": 1.5e-4}] and failed["attempts"] == 2
    assert "ConfigError: hda.inertia_kg_m2" in failed["error"]
    assert rec["ok"] == 1 and rec["failed"] == 1


def test_another_sweep_in_the_same_directory_needs_restart(reference, tmp_path):
    ex = InProcessExecutor(1)
    Sweep(_spec(mc=1, grid=(), fixed={"duration": DUR}), tmp_path, executor=ex,
          plots=False, quiet=True).run()
    with pytest.raises(ScenarioError, match="out_dir .*another sweep.*--restart"):
        Sweep(_spec(mc=1, grid=(), fixed={"duration": DUR}, seed=3), tmp_path,
              executor=ex).run()
    summary = Sweep(_spec(mc=1, grid=(), fixed={"duration": DUR}, seed=3), tmp_path,
                    executor=ex, restart=True, plots=False, quiet=True).run()
    ex.close()
    assert summary["chunks_reused"] == 0 and summary["ok"] == 1
    with pytest.raises(ScenarioError, match="resume"):
        Sweep(_spec(), tmp_path / "empty", resume=True).run()


@pytest.mark.parametrize("args, message", [
    ("--scenario vibration --mc 0 --vary hda.mass_kg=tol:5%",
     "--mc = 0 is not allowed: expected an integer >= 1"),
    ("--scenario vibration --seed -1 --grid gain=0",
     "--seed = -1 is not allowed: expected an integer >= 0"),
    ("--scenario vibration --grid gain", "--grid = 'gain' is not allowed: expected "
     "NAME=VALUE..., e.g. freq=40,80 or gain=0,opt"),
    ("--scenario vibration --grid hda.mass_kg=1,1",
     "--grid = 'hda.mass_kg=1,1' is not allowed: expected distinct values"),
    ("--scenario vibration --set hda.mass_kg=abc", "--set = 'hda.mass_kg=abc' is not "
     "allowed: expected a number for hda.mass_kg (fractions such as 0.05/3 allowed)"),
    ("--scenario vibration --mc 2 --vary hda.mass_kg=uniform:2:1",
     "--vary = 'hda.mass_kg=uniform:2:1' is not allowed: expected LO < HI"),
    ("--scenario vibration --mc 2 --vary hda.mass_kg=normal:1:1:5:6",
     "--vary = 'normal:1:1:5:6' is not allowed: expected a truncation interval holding "
     "some probability"),
])
def test_the_command_line_names_the_spec_flags(args, message, tmp_path, monkeypatch, capsys):
    """The spec and its factors name ``mc``, ``seed``, ``grid``, ``set``, ``vary``; the
    command line the flags, word for word as when the library wrote them."""
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--quiet", *args.split(), "--out", "sw"]) == 2
    assert capsys.readouterr().err.strip() == f"adcs-mj sweep: error: {message}"
    assert list(tmp_path.iterdir()) == []


def test_the_command_line_names_the_sweeps_flags(tmp_path, monkeypatch, capsys):
    """The library names ``out_dir`` / ``resume`` (above); ``sweep`` its flags."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sweep.json").write_text('{"fingerprint": "another"}')
    base = ["sweep", "--quiet", "--scenario", "vibration", "--set", f"duration={DUR}"]
    assert main([*base, "--out", "."]) == 2
    assert capsys.readouterr().err.strip() == (
        "adcs-mj sweep: error: --out = '.' is not allowed: expected an empty directory or "
        "one holding this same sweep (it holds another sweep's results; add --restart to "
        "discard them, or choose another --out)")
    assert main([*base, "--resume", "--out", "empty"]) == 2
    assert capsys.readouterr().err.strip() == (
        "adcs-mj sweep: error: --resume = 'empty' is not allowed: expected a directory "
        "holding an interrupted run of this sweep (no sweep.json found)")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.json"]


# -- the command line --------------------------------------------------------------------
@pytest.mark.parametrize("argv, match", [
    (["--grid", "nosuch=1"], "--grid = 'nosuch'"),
    (["--grid", "freq=a"], "--grid = 'freq=a'"),
    (["--mc", "3", "--vary", "K_t=gauss:1:2"], "--vary = 'K_t=gauss:1:2'"),
    (["--vary", "K_t=tol:0.03"], "--vary .*add --mc N"),
    (["--grid", "hda.mass_kg=-1"], r"hda\.mass_kg = -1\.0"),
    (["--metric", "nope"], "--metric = 'nope'"),
    (["--threshold", "3"], "--threshold"),
    (["--dask", "udp://x:1"], "--dask = 'udp://x:1'"),
])
def test_cli_bad_input_exits_2_with_one_line(argv, match, tmp_path, capsys):
    code = main(["sweep", "--scenario", "vibration", *argv, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert re.search(match, err), err


def test_cli_study_refuses_its_own_settings(tmp_path, capsys):
    code = main(["sweep", "--study", "tolerances", "--grid", "freq=40",
                 "--out", str(tmp_path)])
    assert code == 2 and "--grid" in capsys.readouterr().err


def test_cli_grid_sweep_json_and_progress(tmp_path, capsys):
    code = main(["sweep", "--scenario", "seek", "--grid", "gain=0,opt", "--set", "tracks=100",
                 "--set", "duration=0.03", "--executor", "threads", "--json",
                 "--out", str(tmp_path)])
    cap = capsys.readouterr()
    assert code == 0
    rec = json.loads(cap.out)
    assert rec["rows"] == 2 and rec["ok"] == 2 and rec["metric"] == "pes_rms_post_arrival_tracks"
    assert rec["improvement"]["max"] > 5 and rec["improvement"]["min"] == 1.0
    assert "[sweep seek]" in cap.err  # progress on stderr, not stdout
    main(["sweep", "--scenario", "seek", "--grid", "gain=0,opt", "--set", "tracks=100",
          "--set", "duration=0.03", "--executor", "threads", "--quiet", "--restart",
          "--out", str(tmp_path)])
    assert capsys.readouterr().err == ""


def test_tolerance_study_small(tmp_path):
    ex = InProcessExecutor(2)
    res = study_tolerances(mc=3, seed=5, out_dir=tmp_path, executor=ex, check_drives=2,
                           quiet=True)
    ex.close()
    assert res["drives"] == 3 and res["drives_judged"] == 3
    for case in ("vibration", "seek"):
        assert 0.0 <= res["yield"][case] <= 1.0
        assert res["cases"][case]["ok"] == 3
        assert res["reference_timestep_check"][case]["max_rel_change"] < 1e-3
    assert res["yield"]["both"] <= min(res["yield"]["vibration"], res["yield"]["seek"])
    vib, seek = _table(tmp_path / "vibration"), _table(tmp_path / "seek")
    for f in ("sensor.gain_error", "actuator.inertia_kg_m2",
              "actuator.torque_constant_n_m_per_a"):
        assert_array_equal(vib[f], seek[f], err_msg=f"{f}: the same drives in both cases")
    assert np.all(np.abs(vib["sensor.gain_error"]) <= 0.05)
    assert_array_equal(vib["gain_L"], CFG.l_opt)  # the nominal gain in every unit
    lines = (tmp_path / "study.csv").read_text().splitlines()
    assert len(lines) == 2 + 3 and lines[1].endswith("pass_both")
    assert json.loads((tmp_path / "study.json").read_text())["threshold"] == 5.0


def test_errors_cross_a_process_boundary():
    # a worker's error is pickled back to the sweep; unpicklable, it became a bare
    # BrokenProcessPool (the message lost, the pool restarted for each retry)
    import pickle

    from adcs_mj.errors import ConfigError, OptionError, ScenarioError, SimulationDiverged

    for exc in (ConfigError("hda.mass_kg", -1.0, "> 0"), ScenarioError("gain", "x", "a"),
                OptionError("--width", 3, "even"), SimulationDiverged(0.5, "gain")):
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc) and str(back) == str(exc)
        assert vars(back) == vars(exc)
