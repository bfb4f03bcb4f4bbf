"""Fault tables a run cannot act on are refused in one line naming the field (issue 20's
silent accepts): a fault starting after the run, magnitudes beyond any real part, a
fault on the open-loop windup, a dropout rate beyond the servo rate, faults in the IEEJ
score's sensor file; a railed sensor's divergence names the fault."""

from __future__ import annotations

import pytest

from adcs_mj.cli import main
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ConfigError, OptionError, ScenarioError, SimulationDiverged
from adcs_mj.fault_table import PARAMETER_BOUNDS
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
T = CFG.servo.sample_period_s


def _with(kind="dropout", sensor="a", start=0.002, **params):
    return with_overrides(CFG, {"sensor.faults": [{"sensor": sensor, "kind": kind,
                                                   "start_s": start, **params}]})


def _cli(argv, capsys, tmp_path):
    out = tmp_path / "run.npz"
    code = main(["simulate", *argv[:1], "--out", str(out), "--quiet", *argv[1:]])
    err = capsys.readouterr().err.strip().splitlines()
    return code, err, out


@pytest.mark.parametrize("start", [0.01, 0.0105])
def test_a_fault_from_the_end_of_the_run_on_is_refused(start):
    """0.01 s of 0.01 s: no sample at or after its start (the last is at 0.00995 s)."""
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.01)
    with pytest.raises(ScenarioError) as exc:
        Simulator(_with(start=start), scn).run()
    assert exc.value.option == "sensor.faults[0].start_s" and exc.value.value == start


def test_a_fault_at_the_last_sample_acts_on_it():
    """The boundary: a dropout at the last sample reads 0 there (and only there)."""
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.01)
    a = Simulator(_with(start=0.01 - T), scn).run().signals["accel_a_m_s2"]
    healthy = Simulator(CFG, scn).run().signals["accel_a_m_s2"]
    assert a[-1] == 0.0 != healthy[-1]
    assert (a[:-1] == healthy[:-1]).all()


def test_the_cli_refuses_it_at_exit_2_and_writes_nothing(capsys, tmp_path):
    code, err, out = _cli(["vibration", "--duration", "0.02", "--fault", "stuck:a@0.03"],
                          capsys, tmp_path)
    assert code == 2 and len(err) == 1 and "sensor.faults[0].start_s = 0.03" in err[0], err
    assert not out.exists()


@pytest.mark.parametrize("kind,param,value", [
    ("gain_step", "factor", 101.0), ("drift", "rate_per_s", -2e3),
    ("bias_step", "bias_g", 2e5), ("noise_burst", "rms_g", 2e5),
    ("rail", "level_g", 2e5), ("intermittent", "length_s", 2.0)])
def test_magnitudes_beyond_any_real_part_are_refused(kind, param, value):
    with pytest.raises(ConfigError) as exc:
        _with(kind, **{param: value})
    assert exc.value.field == f"sensor.faults[0].{param}"
    # the bound itself is allowed: the range is closed
    bound = PARAMETER_BOUNDS[param][0]
    f = _with(kind, **{param: bound if value > 0 else -bound}).sensor.faults[0]
    assert abs(f.param(param)) == bound


def test_the_flag_names_the_parameter(capsys, tmp_path):
    code, err, out = _cli(["vibration", "--duration", "0.02", "--fault",
                           "gain_step:a@0.01,factor=1000"], capsys, tmp_path)
    assert code == 2 and len(err) == 1 and "--fault" in err[0] and "factor" in err[0], err
    assert not out.exists()


def test_a_dropout_rate_beyond_the_servo_rate_is_refused():
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.01)
    with pytest.raises(ScenarioError) as exc:
        Simulator(_with("intermittent", rate_hz=2.0 / T), scn).run()
    assert exc.value.option == "sensor.faults[0].rate_hz"


def test_windup_is_open_loop_and_takes_no_fault(capsys, tmp_path):
    from adcs_mj.simulation import registry

    scn = registry.get("windup").make({o.name: o.default for o in
                                       registry.get("windup").options}, CFG)
    assert scn.open_loop is not None
    with pytest.raises(ScenarioError) as exc:
        Simulator(_with(), scn).run()
    assert exc.value.option == "sensor.faults"
    code, err, out = _cli(["windup", "--fault", "stuck:a@0.01"], capsys, tmp_path)
    assert code == 2 and len(err) == 1 and "open-loop" in err[0], err
    assert not out.exists()


def test_the_ieej_score_refuses_a_sensor_file_with_faults(tmp_path):
    from adcs_mj.benchmarks.ieej_2022.adcs import sensor_from_file
    from adcs_mj.benchmarks.ieej_2022.drive import default_drive_path, load_benchmark_drive

    path = tmp_path / "sheet.toml"
    path.write_text('[sensor]\nnoise_rms_g = 0.001\n\n[[sensor.faults]]\nsensor = "a"\n'
                    'kind = "stuck"\nstart_s = 0.01\n')
    drive = load_benchmark_drive(default_drive_path())
    with pytest.raises(OptionError) as exc:
        sensor_from_file(drive, path)
    assert exc.value.option == "sensor_file" and "[[sensor.faults]]" in str(exc.value)
    path.write_text('[sensor]\nnoise_rms_g = 0.001\n')  # the same file without: scored
    assert sensor_from_file(drive, path).sensor.noise_rms_g == 0.001


def test_a_railed_sensor_without_the_supervisor_is_named_as_the_cause():
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.06)
    with pytest.raises(SimulationDiverged) as exc:
        Simulator(_with("rail", start=0.02), scn).run()
    assert "railed accelerometer of sensor.faults[0] (rail:a@0.02)" in str(exc.value)
    assert "actuator" not in str(exc.value)
    # with the supervisor the feed fades out and the run holds its track
    res = Simulator(with_overrides(_with("rail", start=0.02), {"adcs.supervisor": "on"}),
                    scn).run()
    assert res.metrics["supervisor_events"][0]["reason"] == "jump_a"


def test_seek_stats_takes_faults_and_the_supervisor(capsys):
    """A 2x gain step on B 2 ms into a 400-track seek: the supervisor fades ADCS out
    within 1.25 ms (rule 7), so the 'with' seek settles as the one without ADCS."""
    import json

    assert main(["seek-stats", "--lengths", "400", "--fault", "gain_step:b@0.002",
                 "--supervisor", "on", "--json", "--quiet"]) == 0
    rec = json.loads(capsys.readouterr().out)
    settle = rec["settle_ms"]
    assert abs(settle["with"][0] - settle["without"][0]) <= 0.5
