"""The rack: N drives in one MuJoCo world, against independent references."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adcs_mj.config import load_config
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.physics.rack import RackConfig, build_rack_model, rack_from_dict
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.rack import rack_metrics, run_rack, workload_targets
from adcs_mj.simulation.simulator import Simulator
from adcs_mj.validation.rack import rack_frf_check, rack_modes_check

CFG = load_config()
# an asymmetric layout (offsets in x and y, turned drives) exercises every cross term
LAYOUT = RackConfig(drives=3, positions_m=((-0.16, 0.02, 0.0), (0.0, 0.0, 0.09),
                                           (0.16, -0.01, 0.0)), angles_deg=(0.0, 30.0, -90.0))


@pytest.fixture(scope="module")
def idle_victim():
    """N = 4, idle-victim, 0.1 s, seed 0: the schedules and the runs per cage and gain."""
    sched = workload_targets("idle-victim", 4, seek_rate_hz=100.0, max_tracks=1000,
                             duration_s=0.1, sample_rate_hz=CFG.servo.sample_rate_hz,
                             seed=0, victim=0)
    runs = {}
    for cage in ("rigid", "compliant"):
        for gain in (0.0, "opt"):
            res = run_rack(CFG, RackConfig(drives=4, cage=cage), duration_s=0.1,
                           targets=sched, gain=gain, signals="all")
            runs[cage, gain] = [rack_metrics(r, s) | {"res": r}
                                for r, s in zip(res, sched, strict=True)]
    return sched, runs


def test_rigid_cage_victim_is_undisturbed(idle_victim):
    sched, runs = idle_victim
    assert sched[0] == () and all(len(s) > 3 for s in sched[1:])
    for gain in (0.0, "opt"):
        victim = runs["rigid", gain][0]
        # a drive with no disturbance: exactly on track (no noise is configured)
        assert np.max(np.abs(victim["res"].signals["pes_tracks"])) < 1e-12
        assert victim["cage_angacc_peak_rad_s2"] == 0.0
    # the neighbours did seek
    assert all(m["seeks_completed"] >= 1 for m in runs["rigid", "opt"][1:])


def test_compliant_cage_victim_and_adcs(idle_victim):
    _, runs = idle_victim
    off, on = runs["compliant", 0.0][0], runs["compliant", "opt"][0]
    assert off["pes_sigma_tracks"] > 1e-3  # the neighbours' seeks reach the victim
    assert off["cage_angacc_peak_rad_s2"] > 0.5
    ratio = off["pes_sigma_tracks"] / on["pes_sigma_tracks"]
    print(f"victim PES sigma L=0 {off['pes_sigma_tracks']:.4g}, L_opt "
          f"{on['pes_sigma_tracks']:.4g} tracks: {ratio:.1f}x")
    assert ratio > 20


def test_one_drive_rack_on_rigid_cage_is_the_single_drive():
    res, = run_rack(CFG, RackConfig(drives=1, cage="rigid", positions_m=((0.0, 0.0, 0.0),)),
                    duration_s=0.03, targets=[((0, 200.0),)])
    ref = Simulator(CFG, scenarios.seek(200, duration_s=0.03)).run()
    np.testing.assert_allclose(res.signals["pes_tracks"], ref.signals["pes_tracks"],
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.signals["current_a"], ref.signals["current_a"],
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(res.signals["mode"], ref.signals["mode"])


def test_retarget_mid_run_seeks_again():
    # one drive: on track, then 300 tracks at 5 ms, back 120 at 20 ms
    sched = ((100, 300.0), (400, 180.0))
    res, = run_rack(CFG, RackConfig(drives=1, cage="rigid"), duration_s=0.04,
                    targets=[sched])
    sig = res.signals
    mode, pes = sig["mode"], sig["pes_tracks"]
    assert np.all(mode[:100] == 1.0) and mode[100] == 0.0 and mode[400] == 0.0
    assert sig["target_tracks"][99] == 0.0 and sig["target_tracks"][100] == 300.0
    assert pes[100] == pytest.approx(-300.0, abs=1e-6)
    assert pes[400] == pytest.approx(120.0, abs=0.1)
    m = rack_metrics(res, sched)
    assert m["seeks_completed"] == 2 and 2.0 < m["settle_ms_mean"] < 15.0
    assert abs(pes[-1]) < 0.01


@pytest.mark.parametrize("rack", [LAYOUT, RackConfig(drives=2, hda_mounting="rigid"),
                                  RackConfig(drives=2, cage="rigid")],
                         ids=["compliant", "rigid-hda", "rigid-cage"])
def test_linear_modes_against_analytic(rack):
    rows = rack_modes_check(rack, CFG)
    # one mode per DOF: the cage's 3 (compliant), each HDA's 3 (on mounts); arms are free
    assert len(rows) == (3 * (rack.cage == "compliant")
                         + 3 * rack.drives * (rack.hda_mounting == "compliant"))
    worst = max(r["freq_error"] for r in rows)
    assert worst < 0.005
    assert max(r["zeta_error"] for r in rows) < 0.005


def test_frf_coil_to_neighbour_pes():
    out = rack_frf_check(LAYOUT, CFG, source=1, victim=0)
    assert out["max_db_error"] < 0.5 and out["max_deg_error"] < 3.0
    assert out["peak_tracks_per_a"] > 0


def test_rack_config_errors():
    with pytest.raises(ConfigError, match="rack.drives"):
        RackConfig(drives=17)
    with pytest.raises(ConfigError, match="rack.cage"):
        RackConfig(cage="soft")
    with pytest.raises(ConfigError, match="rack.positions_m"):
        RackConfig(drives=2, positions_m=((0, 0, 0),))
    with pytest.raises(ConfigError, match="rack.colour"):
        rack_from_dict({"colour": 1})
    with pytest.raises(ScenarioError, match="^victim = "):
        workload_targets("idle-victim", 2, seek_rate_hz=10, max_tracks=5, duration_s=0.1,
                         sample_rate_hz=2e4, seed=0, victim=2)
    assert build_rack_model(RackConfig(drives=2), CFG).model.nu == 2


def test_workloads_are_seeded_per_drive():
    kw = dict(seek_rate_hz=200.0, max_tracks=50, duration_s=0.2, sample_rate_hz=2e4, seed=3)
    a = workload_targets("random-seeks", 3, **kw)
    assert a == workload_targets("random-seeks", 3, **kw)
    assert a[0] != a[1] and all(a)
    lengths = np.abs(np.diff([0.0] + [t for _, t in a[0]]))
    assert lengths.min() >= 1 and lengths.max() <= 50
    s = workload_targets("sync-seeks", 3, victim=1, **kw)
    assert s[1] == () and s[0] == s[2]


def test_cli_rack_json(capsys):
    from adcs_mj.cli import main

    assert main(["rack", "--drives", "2", "--duration", "0.02", "--no-alone", "--json",
                 "--seek-rate", "200"]) == 0
    import json

    rec = json.loads(capsys.readouterr().out)
    assert len(rec["drives"]) == 2 and rec["victim"]["index"] == 0
    assert rec["victim"]["seeks_commanded"] == 0 and rec["cage"]["angacc_peak_rad_s2"] >= 0
    assert main(["rack", "--drives", "17", "--duration", "0.02"]) == 2


def test_validate_rack_record_and_flexible_drive_checked_rigid():
    from adcs_mj.validation.rack import VALIDATION_RACK, validate_rack

    rec = validate_rack(VALIDATION_RACK, CFG)
    assert rec["pass"] and not rec["hda_flexible_ignored"]
    assert all(r["pass"] for r in rec["modes"]) and rec["frf"]["n_freqs"] == 40
    # the analytic rack has mount modes only: a flexible HDA is checked as rigid, said so
    flex = load_config("models/flexible_hda.toml")
    frec = validate_rack(VALIDATION_RACK, flex)
    assert frec["hda_flexible_ignored"] and frec["pass"]
    assert [r["analytic_hz"] for r in frec["modes"]] == [r["analytic_hz"] for r in rec["modes"]]


def test_cli_validate_rack_drives_is_checked(capsys):
    from adcs_mj.cli import main

    assert main(["validate", "--quick", "--rack-drives", "1"]) == 2
    assert "--rack-drives" in capsys.readouterr().err


def test_cli_validate_checks_the_rack_of_its_config_file(tmp_path, capsys):
    """``validate --config`` with a ``[rack]`` table checks that rack (as ``rack
    --validate`` does), ``--rack-drives`` re-lays it out, and a bad table is named."""
    from adcs_mj.cli import main
    from adcs_mj.physics.rack import load_rack, rack_to_dict
    from adcs_mj.validation.rack import validate_rack

    f = tmp_path / "r.toml"
    f.write_text("[rack]\ndrives = 2\ncage_mass_kg = 7.5\n")
    assert main(["validate", "--quick", "--json", "--quiet", "--config", str(f)]) == 0
    rec = json.loads(capsys.readouterr().out)["rack"]
    cfg, rack = load_rack(f)
    assert rec["rack"] == rack_to_dict(rack) and rec["rack"]["cage_mass_kg"] == 7.5
    direct = validate_rack(rack, cfg)
    assert [m["mujoco_hz"] for m in rec["modes"]] == [m["mujoco_hz"] for m in direct["modes"]]
    assert main(["validate", "--quick", "--json", "--quiet", "--config", str(f),
                 "--rack-drives", "4"]) == 0
    rec4 = json.loads(capsys.readouterr().out)["rack"]["rack"]
    assert rec4["drives"] == 4 and rec4["cage_mass_kg"] == 7.5
    f.write_text("[rack]\ndrives = 2\ncage_mass_kg = -1.0\n")
    assert main(["validate", "--quick", "--quiet", "--config", str(f)]) == 2
    assert "rack.cage_mass_kg = -1.0" in capsys.readouterr().err
    # nothing couples to check: said, not passed with an empty FRF
    for table, field in (("drives = 1", "rack.drives = 1"), ('cage = "rigid"', "rack.cage")):
        f.write_text(f"[rack]\n{table}\n")
        assert main(["validate", "--quick", "--quiet", "--config", str(f)]) == 2
        assert field in capsys.readouterr().err


def test_requests_queue_behind_a_seek_under_way():
    """Two requests, the second arriving mid-seek: it waits for the first's completion,
    timed independently by the single-drive simulator's seek of the same length."""
    from adcs_mj.simulation.rack import SETTLE_HOLD_S, SETTLE_TRACKS, _settle_index

    period = CFG.servo.sample_period_s
    hold = int(round(SETTLE_HOLD_S / period))
    sched = ((0, 300.0), (40, 100.0))  # 300 tracks out, then 200 back, requested at 2 ms
    res, = run_rack(CFG, RackConfig(drives=1, cage="rigid"), duration_s=0.05,
                    targets=[sched])
    ref = Simulator(CFG, scenarios.seek(300, duration_s=0.05)).run().signals["pes_tracks"]
    settle = _settle_index(ref, 0, len(ref), SETTLE_TRACKS, hold)
    tgt = res.signals["target_tracks"]
    start2 = int(np.flatnonzero(tgt == 100.0)[0])
    assert start2 == settle + hold  # the queue moved on the sample after the hold
    assert np.all(tgt[:start2] == 300.0)
    m = rack_metrics(res, sched)
    assert m["seeks_commanded"] == m["seeks_started"] == m["seeks_completed"] == 2
    assert m["queue_length_end"] == 0
    assert m["mean_wait_s"] == pytest.approx((start2 - 40) * period / 2, abs=1e-12)
    # latency: the first request completes at settle + hold, the second after its seek
    settle2 = _settle_index(res.signals["pes_tracks"], start2, len(tgt), SETTLE_TRACKS, hold)
    lat = [(settle + hold) * period, (settle2 + hold - 40) * period]
    assert m["mean_latency_s"] == pytest.approx(np.mean(lat), abs=1e-12)
    assert m["settle_ms_mean"] == pytest.approx(
        ((settle - 0) + (settle2 - start2)) * period * 1e3 / 2, abs=1e-9)


def test_queue_accounting_under_load(idle_victim):
    """Overloaded neighbours (100 Hz of up to 1000-track seeks): FIFO bookkeeping holds."""
    sched, runs = idle_victim
    for gain in (0.0, "opt"):
        for m, s in zip(runs["compliant", gain][1:], sched[1:], strict=True):
            assert m["seeks_commanded"] == len(s)
            assert m["seeks_started"] + m["queue_length_end"] == m["seeks_commanded"]
            assert m["seeks_completed"] in (m["seeks_started"], m["seeks_started"] - 1)
            tgt = m["res"].signals["target_tracks"]
            starts = np.flatnonzero(np.diff(tgt, prepend=0.0) != 0)
            # every start is at or after its request's arrival, in order
            arrivals = np.array([k for k, _ in s[:len(starts)]])
            assert np.all(starts >= arrivals) and np.all(np.diff(starts) > 0)
            assert m["mean_latency_s"] >= m["mean_wait_s"] >= 0
    # ADCS shortens the neighbours' seeks (no wind-up), so they finish more requests
    done = [sum(m["seeks_completed"] for m in runs["compliant", g][1:]) for g in (0.0, "opt")]
    assert done[1] > done[0]


def test_queued_seek_longer_than_any_target_is_not_a_lost_track():
    """500 tracks out, then 939 back to -439: the second seek starts 939 tracks from its
    target, more than any target's distance from track 0 (the lost-track limit)."""
    sched = ((0, 500.0), (1, -439.0))
    res, = run_rack(CFG, RackConfig(drives=1, cage="rigid"), duration_s=0.05,
                    targets=[sched])
    m = rack_metrics(res, sched)
    assert m["seeks_completed"] == 2 and abs(res.signals["pes_tracks"][-1]) < 0.1
    assert np.max(np.abs(res.signals["pes_tracks"])) == pytest.approx(939.0, abs=1.0)
