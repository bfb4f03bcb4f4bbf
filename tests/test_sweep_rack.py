"""Sweeps of the rack (each row one rack run), the adaptive gain and the shock's snubber
columns, each against the direct run it stands for."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from adcs_mj.config import config_to_dict, default_config
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.physics.rack import RackConfig
from adcs_mj.scale.executors import InProcessExecutor, ProcessExecutor
from adcs_mj.scale.spec import SweepSpec, parse_grid, parse_set, plan_rows, validate_rows
from adcs_mj.scale.sweep import Sweep, read_table
from adcs_mj.simulation import registry
from adcs_mj.simulation.rack import rack_metrics, run_rack, workload_targets
from adcs_mj.simulation.simulator import Simulator

CFG = default_config()
DUR = 0.04


def _rack_spec(**kw) -> SweepSpec:
    """2 and 3 drives x gain 0, opt; 0.04 s of 200 Hz requests up to 300 tracks."""
    fixed = dict(parse_set(t, "rack") for t in (f"duration={DUR}", "seek_rate=200",
                                                 "max_tracks=300"))
    args = dict(fixed=fixed, grid=(parse_grid("drives=2,3", "rack"),
                                   parse_grid("gain=0,opt", "rack")), seed=5)
    args.update(kw)
    return SweepSpec("rack", config_to_dict(CFG), **args)


@pytest.fixture(scope="module")
def rack_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("rack")
    ex = InProcessExecutor(1)
    try:
        summary = Sweep(_rack_spec(), out, executor=ex, chunk_size=1, plots=False,
                        quiet=True).run()
    finally:
        ex.close()
    return out, summary, read_table(out / "table.npz")[0]


def test_rack_rows_are_direct_rack_runs(rack_sweep):
    _, summary, table = rack_sweep
    assert summary["rows"] == 4 and summary["ok"] == 4
    rows = plan_rows(_rack_spec())
    for i in (1, 3):  # 2 and 3 drives at L_opt
        n = int(rows[i].params["rack.drives"])
        sched = workload_targets("idle-victim", n, seek_rate_hz=200.0, max_tracks=300,
                                 duration_s=DUR, sample_rate_hz=CFG.servo.sample_rate_hz,
                                 seed=rows[i].seed, victim=0)
        res = run_rack(CFG, RackConfig(drives=n), duration_s=DUR, targets=sched,
                       gain="opt", seed=rows[i].seed)
        ms = [rack_metrics(r, s) for r, s in zip(res, sched, strict=True)]
        assert table["pes_sigma_tracks"][i] == ms[0]["pes_sigma_tracks"]
        assert table["error"][i] == ms[0]["pes_sigma_tracks"]
        assert table["seeks_completed"][i] == sum(m["seeks_completed"] for m in ms)
        assert table["seeks_commanded"][i] == sum(len(s) for s in sched)
        assert table["cage_angacc_peak_rad_s2"][i] == max(m["cage_angacc_peak_rad_s2"]
                                                          for m in ms)
        assert table["gain_L"][i] == CFG.l_opt
        # the reference: the same rack and requests at gain 0 (row i - 1's run)
        assert table["error_without"][i] == table["error"][i - 1]
        assert table["improvement"][i] > 10
    assert_array_equal(table["improvement"][[0, 2]], 1.0)
    assert table["rack.drives"].tolist() == [2.0, 2.0, 3.0, 3.0]


def test_rack_sweep_same_table_on_processes_and_dask(rack_sweep, tmp_path):
    from adcs_mj.scale.executors import DaskExecutor

    ref = rack_sweep[2]
    for name, ex in (("proc", ProcessExecutor(2)),
                     ("dask", DaskExecutor("local", workers=2, processes=False))):
        try:
            Sweep(_rack_spec(), tmp_path / name, executor=ex, chunk_size=2, plots=False,
                  quiet=True).run()
        finally:
            ex.close()
        table = read_table(tmp_path / name / "table.npz")[0]
        assert sorted(table) == sorted(ref)
        for k in ref:
            assert_array_equal(table[k], ref[k], err_msg=f"{name}: column {k}")


def test_rack_sweep_resumes_from_its_chunks(rack_sweep, tmp_path):
    import shutil

    src = rack_sweep[0]
    shutil.copytree(src, tmp_path / "r")
    (tmp_path / "r" / "table.npz").unlink()
    chunks = sorted((tmp_path / "r" / "chunks").iterdir())
    chunks[-1].unlink()  # an interrupted run: its last chunk missing
    ex = InProcessExecutor(1)
    try:
        s = Sweep(_rack_spec(), tmp_path / "r", executor=ex, chunk_size=1, plots=False,
                  quiet=True).run()
    finally:
        ex.close()
    assert s["chunks_reused"] == 3 and s["chunks_run"] == 1
    t = read_table(tmp_path / "r" / "table.npz")[0]
    for k, v in rack_sweep[2].items():
        assert_array_equal(t[k], v, err_msg=k)


@pytest.mark.parametrize("setting, error, match", [
    ("drives=17", ScenarioError, "rack.drives"),
    ("victim=3", ScenarioError, "victim"),
    ("workload=burst", ScenarioError, "--workload"),
    ("cage=soft", ConfigError, "rack.cage"),
    ("rack.rotation_freq_hz=-5", ConfigError, "rack.rotation_freq_hz"),
    ("gain=adaptive", ScenarioError, "gain"),
])
def test_rack_bad_values_fail_before_any_run(setting, error, match):
    spec = _rack_spec(fixed={**_rack_spec().fixed, **dict([parse_set(setting, "rack")])},
                      grid=(parse_grid("drives=2,3", "rack"),) if "drives" not in setting
                      else ())
    with pytest.raises(error, match=match):
        validate_rows(spec, plan_rows(spec))


def test_adaptive_gain_sweeps_like_the_simulator(tmp_path):
    fixed = dict(parse_set(t, "vibration") for t in ("duration=0.15", "freq=80"))
    spec = SweepSpec("vibration", config_to_dict(CFG), fixed=fixed,
                     grid=(parse_grid("gain=opt,adaptive", "vibration"),))
    ex = InProcessExecutor(1)
    try:
        s = Sweep(spec, tmp_path, executor=ex, plots=False, quiet=True).run()
    finally:
        ex.close()
    assert s["ok"] == 2
    table = read_table(tmp_path / "table.npz")[0]
    row = plan_rows(spec)[1]
    scn = registry.get("vibration").make(registry.sweep_values(
        "vibration", {"duration": 0.15, "freq": 80.0}), CFG)
    ref = Simulator(CFG, scn, gain="adaptive", seed=row.seed).run().metrics
    assert table["gain_L"][1] == CFG.l_opt  # where the adaptation starts
    assert table["adcs_gain_final"][1] == ref["adcs_gain_final"]
    assert table["error"][1] == ref["pes_amplitude_tracks"]
    assert np.isnan(table["adcs_gain_final"][0])  # a static gain does not adapt


def test_shock_sweep_has_the_snubber_columns(tmp_path):
    fixed = dict(parse_set(t, "shock") for t in ("amp=300", "snubbers=on", "duration=0.03"))
    spec = SweepSpec("shock", config_to_dict(CFG), fixed=fixed,
                     grid=(parse_grid("gain=opt", "shock"),))
    ex = InProcessExecutor(1)
    try:
        Sweep(spec, tmp_path, executor=ex, plots=False, quiet=True).run()
    finally:
        ex.close()
    table = read_table(tmp_path / "table.npz")[0]
    row = plan_rows(spec)[0]
    scn = registry.get("shock").make(registry.sweep_values(
        "shock", {"amp": 300.0, "snubbers": "on", "duration": 0.03}), CFG)
    ref = Simulator(CFG, scn, gain="opt", seed=row.seed).run().metrics
    assert ref["contact_impulse_n_s"] > 0  # a 300 g shock reaches the stops
    for k in ("hda_travel_peak_m", "contact_impulse_n_s", "contact_angular_impulse_n_m_s",
              "heads_within_write_fault"):
        assert table[k][0] == ref[k], k
    ref0 = Simulator(CFG, scn, gain=0.0, seed=row.seed).run().metrics
    assert table["without_contact_impulse_n_s"][0] == ref0["contact_impulse_n_s"]


def test_cli_rack_sweep_with_a_rack_file(tmp_path, capsys):
    import json

    from adcs_mj.cli import main

    rack_file = tmp_path / "rack.toml"
    rack_file.write_text("[rack]\ndrives = 2\nrotation_freq_hz = 80.0\n")
    argv = ["sweep", "--scenario", "rack", "--config", str(rack_file), "--grid",
            "gain=0,opt", "--set", "duration=0.02", "--set", "seek_rate=300", "--set",
            "workload=sync-seeks", "--no-reference", "--out", tmp_path / "o",
            "--executor", "threads", "--workers", "1", "--no-plots", "--json", "--quiet"]
    assert main([str(a) for a in argv]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["rows"] == 2 and rec["ok"] == 2 and rec["metric"] == "pes_sigma_tracks"
    saved = json.loads((tmp_path / "o" / "sweep.json").read_text())
    assert saved["spec"]["rack"]["rotation_freq_hz"] == 80.0
    assert saved["spec"]["rack"]["drives"] == 2
    table = read_table(tmp_path / "o" / "table.npz")[0]
    # the file's cage (80 Hz rotation) is the one simulated: a direct run agrees
    sched = workload_targets("sync-seeks", 2, seek_rate_hz=300.0, max_tracks=1000,
                             duration_s=0.02, sample_rate_hz=CFG.servo.sample_rate_hz,
                             seed=plan_rows(SweepSpec.from_json(saved["spec"]))[1].seed)
    res = run_rack(CFG, RackConfig(drives=2, rotation_freq_hz=80.0), duration_s=0.02,
                   targets=sched, gain="opt",
                   seed=plan_rows(SweepSpec.from_json(saved["spec"]))[1].seed)
    assert table["pes_sigma_tracks"][1] == rack_metrics(res[0], sched[0])["pes_sigma_tracks"]
    capsys.readouterr()
    bad = [tmp_path / "bad" if a == tmp_path / "o" else a for a in argv]
    bad = [str(a) for a in bad] + ["--grid", "drives=0"]
    assert main(bad) == 2
    err = capsys.readouterr().err
    assert "rack.drives" in err and "from 1 to 16" in err
    assert not (tmp_path / "bad" / "sweep.json").exists()



def test_rigid_cage_row_has_no_improvement_factor(tmp_path):
    # the idle victim of a rigid cage has PES 0 with and without ADCS: 0/0 was inf, and
    # such rows passed every yield threshold (the summary's quantiles inf - inf)
    fixed = dict(parse_set(t, "rack") for t in ("duration=0.01", "seek_rate=300",
                                                 "drives=2"))
    spec = SweepSpec("rack", config_to_dict(CFG), fixed=fixed,
                     grid=(parse_grid("cage=rigid", "rack"),), seed=1)
    ex = InProcessExecutor()
    try:
        s = Sweep(spec, tmp_path / "s", executor=ex, plots=False, quiet=True).run()
    finally:
        ex.close()
    t = read_table(tmp_path / "s" / "table.npz")[0]
    assert t["error"][0] == 0.0 and t["error_without"][0] == 0.0
    assert np.isnan(t["improvement"][0])
    assert s["yield"]["2x"] == 0.0 and s["improvement"] == {}
