"""The servo as a strategy: ``servo.kind = "source" | "state_space"`` (docs/servo_kinds.md).

The independent reference of the state-space servo is the source's own detent loop:
its lead ``-K_p,det C_det(z)`` written here, in the test, as a one-state
``(A, B, C, D)`` in an ``.npz``. On the thesis drive the state-space servo must then
give the source servo's track-following PES to rounding (the two evaluate
``K (x + b0 e)`` and ``K x + (K b0) e``: a few units in the last place, bounded here at
1e-12 of the peak), in the single-world and the batched engine, and the sampled
analytic closed loop of the source's servo (``adcs_mj.analytic.discrete``) for the
frame acceleration the run played.
"""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest

from adcs_mj.analytic.discrete import simulate_sampled_loop
from adcs_mj.cli import main
from adcs_mj.config import (
    config_fields,
    config_from_dict,
    config_to_dict,
    default_config,
    load_config,
    with_overrides,
)
from adcs_mj.config_servo import SERVO_CLASSES, SERVO_KINDS, servo_fields
from adcs_mj.controllers.servo import DriveServo, detent_lead_coefficients
from adcs_mj.controllers.servo_interface import Servo
from adcs_mj.controllers.servo_state_space import StateSpaceDriveServo
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.scale.batch import simulate_batch
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.engine import World
from adcs_mj.simulation.random_vibration import random_vibration
from adcs_mj.simulation.simulator import Simulator

CFG = default_config()
#: Rounding bound of the two forms of the same lead, relative to the PES peak.
ROUNDING = 1e-12


def _detent_as_state_space(cfg, path):
    """The source's detent law ``u = -K_p,det C_det(z) pes`` as ``x' = A x + B e``,
    ``u = C x + D e`` (the lead's direct form II transposed, state s)."""
    b, a = detent_lead_coefficients(cfg)
    k = -cfg.servo.detent_gain
    np.savez(path, Cd_vcm_A=[[-a[1]]], Cd_vcm_B=[[b[1] - a[1] * b[0]]], Cd_vcm_C=[[k]],
             Cd_vcm_D=[[k * b[0]]])
    return str(path)


@pytest.fixture(scope="module")
def ss_file(tmp_path_factory):
    return _detent_as_state_space(CFG, tmp_path_factory.mktemp("ss") / "detent.npz")


@pytest.fixture(scope="module")
def ss_cfg(ss_file):
    return with_overrides(CFG, {"servo.kind": "state_space", "servo.controller_file": ss_file})


def _pes(cfg, scn, gain):
    return Simulator(cfg, scn, gain=gain, quiet=True).run().signals


# -- the interface -----------------------------------------------------------------
def test_both_kinds_follow_the_servo_interface(ss_cfg):
    source, ss = DriveServo(CFG), StateSpaceDriveServo(ss_cfg)
    assert isinstance(source, Servo) and isinstance(ss, Servo)
    assert (source.kind, source.can_seek) == ("source", True)
    assert (ss.kind, ss.can_seek) == ("state_space", False)
    assert SERVO_KINDS == ("source", "state_space")
    for kind, where in SERVO_CLASSES.items():  # the one registry names the classes
        module, _, name = where.partition(":")
        assert getattr(importlib.import_module(module), name).kind == kind
    # one sample by hand: u = C x + D e, i = K_amp (u + v_A) clipped; x' = A x + B e
    ss.reset(target_tracks=0.0)
    step = ss.per_sample_update()
    b, a = detent_lead_coefficients(CFG)
    kp = CFG.servo.detent_gain
    i0 = step(1e-3, 0.0, 0.0, 0.0)
    assert i0 == pytest.approx(-kp * b[0] * 1e-3, rel=1e-15)
    i1 = step(0.0, 0.0, 0.0, 0.0)  # the lead's memory: -K (b1 - a1 b0) e0
    assert i1 == pytest.approx(-kp * (b[1] - a[1] * b[0]) * 1e-3, rel=1e-12)
    assert ss.mode == 1.0


# -- the independent reference: the source's detent loop --------------------------------
@pytest.mark.parametrize("name,scn,gain", [
    ("vibration", scenarios.vibration("x", 80.0, 0.5, duration_s=0.03), 0.0),
    ("vibration-adcs", scenarios.vibration("theta", 300.0, 50.0, duration_s=0.02), "opt"),
    ("shock", scenarios.shock("x", 10.0, 2.0, duration_s=0.01), "opt"),
    ("random", random_vibration("rv-enterprise", duration_s=0.03, discard_s=0.01, seed=3),
     "opt"),
])
def test_state_space_servo_reproduces_the_source_track_following(ss_cfg, name, scn, gain):
    ref, got = _pes(CFG, scn, gain), _pes(ss_cfg, scn, gain)
    peak = np.abs(ref["pes_tracks"]).max()
    assert peak > 1e-4, "the disturbance moves the head"
    np.testing.assert_allclose(got["pes_tracks"], ref["pes_tracks"], rtol=0,
                               atol=ROUNDING * peak)
    np.testing.assert_allclose(got["current_a"], ref["current_a"], rtol=0,
                               atol=ROUNDING * np.abs(ref["current_a"]).max())


def test_state_space_servo_on_mujoco_is_the_analytic_sampled_loop(ss_cfg):
    """MuJoCo with the file's controller against the sampled analytic closed loop of the
    source's servo (built from servo.detent_lead_*, not from the file), same input."""
    run = _pes(ss_cfg, scenarios.vibration("x", 80.0, 0.5, duration_s=0.05), 0.0)
    ana = simulate_sampled_loop(CFG, 0.0, "none", {"xs_dd": run["frame_accel_cmd"][:, 0]})
    scale = np.abs(ana.xe_tracks).max()
    assert np.abs(run["pes_tracks"] - ana.xe_tracks).max() < 1e-3 * scale


def test_batched_engine_runs_the_state_space_servo_world_by_world(ss_cfg):
    scn = scenarios.vibration("x", 120.0, 0.3, duration_s=0.02)
    gains = [0.0, 0.5 * CFG.l_opt, CFG.l_opt]
    batch = simulate_batch([World(ss_cfg, scn, g, None, 0) for g in gains], threads=1)
    for g, res in zip(gains, batch.results, strict=True):
        assert res.controller_name == "StateSpaceDriveServo"
        single = _pes(ss_cfg, scn, g)
        np.testing.assert_array_equal(res.signals["pes_tracks"], single["pes_tracks"])
        ref = _pes(CFG, scn, g)
        np.testing.assert_allclose(res.signals["pes_tracks"], ref["pes_tracks"], rtol=0,
                                   atol=ROUNDING * np.abs(ref["pes_tracks"]).max())


def test_a_batch_mixing_kinds_is_split_into_groups(ss_cfg):
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.01)
    batch = simulate_batch([World(CFG, scn, 0.0, None, 0), World(ss_cfg, scn, 0.0, None, 0)],
                           threads=1)
    names = [r.controller_name for r in batch.results]
    assert names == ["DriveServo", "StateSpaceDriveServo"]


# -- records: a drive without the new fields is recorded as before ------------------------
def test_the_source_kind_is_not_recorded_and_the_state_space_kind_round_trips(ss_cfg):
    assert "kind" not in config_to_dict(CFG)["servo"]
    assert "controller_file" not in config_to_dict(CFG)["servo"]
    assert not set(servo_fields()) & set(config_fields())
    rec = config_to_dict(ss_cfg)["servo"]
    assert rec["kind"] == "state_space" and rec["controller_file"] == ss_cfg.servo.controller_file
    assert config_from_dict(config_to_dict(ss_cfg)) == ss_cfg


def test_a_relative_controller_file_is_relative_to_its_toml(tmp_path, ss_file):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "c.npz").write_bytes(open(ss_file, "rb").read())
    (tmp_path / "sub" / "d.toml").write_text('[servo]\nkind = "state_space"\n'
                                             'controller_file = "c.npz"\n')
    cfg = load_config(tmp_path / "sub" / "d.toml")
    assert cfg.servo.controller_file == str((tmp_path / "sub" / "c.npz").resolve())


# -- refusals ----------------------------------------------------------------------------
def _bad(tmp_path, arrays):
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    return str(path)


ONE = {"Cd_vcm_A": [[0.5]], "Cd_vcm_B": [[1.0]], "Cd_vcm_C": [[1.0]], "Cd_vcm_D": [[0.0]]}


@pytest.mark.parametrize("overrides,field,words", [
    ({"servo.kind": "pid"}, "servo.kind", "one of ['source', 'state_space']"),
    ({"servo.kind": 3}, "servo.kind", "one of ['source', 'state_space']"),
    ({"servo.controller_file": "x.npz"}, "servo.controller_file", "servo.kind = 'state_space'"),
    ({"servo.kind": "state_space"}, "servo.controller_file", "a path to a controller .npz"),
    ({"servo.kind": "state_space", "servo.controller_file": "/no/such.npz"},
     "servo.controller_file", "an existing file"),
    ({"servo.kind": "state_space", "servo.controller_file": 7}, "servo.controller_file",
     "a path to a controller .npz"),
])
def test_bad_servo_fields_are_refused_in_one_line(overrides, field, words):
    with pytest.raises(ConfigError) as info:
        with_overrides(CFG, overrides)
    msg = str(info.value)
    assert info.value.field == field and words in msg and "\n" not in msg


def test_state_space_with_another_adcs_path_or_the_supervisor_is_refused(ss_file):
    for extra, field in (({"adcs.path": "analog"}, "adcs.path"),
                         ({"adcs.path": "decoupled"}, "adcs.path"),
                         ({"adcs.supervisor": "on"}, "adcs.supervisor")):
        with pytest.raises(ConfigError) as info:
            with_overrides(CFG, {"servo.kind": "state_space", "servo.controller_file": ss_file,
                                 **extra})
        assert info.value.field == field and "servo.kind = 'state_space'" in str(info.value)


@pytest.mark.parametrize("arrays,words", [
    ({**ONE, "Cd_vcm_B": [[1.0], [2.0]]}, "Cd_vcm_B = shape (2, 1)"),
    ({k: v for k, v in ONE.items() if k != "Cd_vcm_D"}, "lacks Cd_vcm_D"),
    ({**ONE, "Fm_vcm_A": [[0.0]], "Fm_vcm_B": [[1.0]], "Fm_vcm_C": [[1.0]],
      "Fm_vcm_D": [[0.0]]}, "without a multirate filter"),
    ({**ONE, "Cd_pzt_A": [[0.0]], "Cd_pzt_B": [[1.0]], "Cd_pzt_C": [[1.0]],
      "Cd_pzt_D": [[0.0]]}, "adcs-mj score ieej-2022"),
])
def test_bad_controller_files_are_refused_before_the_run(tmp_path, arrays, words):
    cfg = with_overrides(CFG, {"servo.kind": "state_space",
                               "servo.controller_file": _bad(tmp_path, arrays)})
    with pytest.raises(ConfigError) as info:
        Simulator(cfg, scenarios.vibration("x", 80.0, 0.5, duration_s=0.01))
    assert info.value.field == "servo.controller_file" and words in str(info.value)
    assert "\n" not in str(info.value)


def test_the_benchmark_baseline_is_refused_on_the_thesis_drive_naming_the_command():
    from adcs_mj.config import _shipped_toml

    base = _shipped_toml().parent / "ieej_2022" / "baseline_controller.npz"
    cfg = with_overrides(CFG, {"servo.kind": "state_space", "servo.controller_file": str(base)})
    with pytest.raises(ConfigError, match="adcs-mj score ieej-2022"):
        Simulator(cfg, scenarios.vibration("x", 80.0, 0.5, duration_s=0.01))


def test_a_seek_and_an_adaptive_gain_are_refused_with_a_track_follower(ss_cfg):
    with pytest.raises(ScenarioError, match="a track follower cannot seek"):
        Simulator(ss_cfg, scenarios.seek(50.0, duration_s=0.01))
    with pytest.raises(ScenarioError, match="adaptive gain wraps the source's servo"):
        Simulator(ss_cfg, scenarios.vibration("x", 80.0, 0.5, duration_s=0.01), gain="adaptive")


# -- end to end from the command line ------------------------------------------------
def _toml(tmp_path, ss_file):
    path = tmp_path / "ss.toml"
    path.write_text(f'[servo]\nkind = "state_space"\ncontroller_file = "{ss_file}"\n')
    return str(path)


@pytest.mark.parametrize("args", [
    ["vibration", "--axis", "x", "--freq", "80", "--amp", "0.5", "--duration", "0.02"],
    ["shock", "--axis", "x", "--amp", "10", "--duration-ms", "2", "--duration", "0.01"],
    ["random", "--duration", "0.03", "--discard", "0.01", "--seed", "1"],
])
def test_simulate_runs_a_state_space_drive(tmp_path, ss_file, capsys, args):
    cfg = _toml(tmp_path, ss_file)
    assert main(["simulate", "--config", cfg, "--json", "--quiet", "--gain", "opt", *args]) == 0
    got = json.loads(capsys.readouterr().out)
    assert main(["simulate", "--json", "--quiet", "--gain", "opt", *args]) == 0
    ref = json.loads(capsys.readouterr().out)
    assert got["controller"] == "StateSpaceDriveServo" and ref["controller"] == "DriveServo"
    assert got["pes_peak_tracks"] == pytest.approx(ref["pes_peak_tracks"], rel=1e-11)


def test_simulate_seek_with_a_state_space_drive_exits_2_in_one_line(tmp_path, ss_file, capsys):
    out = tmp_path / "run.npz"
    code = main(["simulate", "--config", _toml(tmp_path, ss_file), "--quiet", "--out", str(out),
                 "seek", "--tracks", "50", "--duration", "0.01"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "cannot seek" in err
    assert not out.exists()


def test_the_analytic_detent_loop_refuses_a_state_space_servo(tmp_path, ss_file, ss_cfg, capsys):
    """The analytic models close the source's lead: with another kind they refuse, naming
    servo.kind, rather than analyse a servo the drive does not run."""
    from adcs_mj.analytic import closed_loop
    from adcs_mj.analytic.discrete import sampled_closed_loop

    for build in (closed_loop, sampled_closed_loop):
        with pytest.raises(ConfigError) as info:
            build(ss_cfg, 0.0)
        assert info.value.field == "servo.kind" and "'source'" in str(info.value)
    assert main(["analyze", "--config", _toml(tmp_path, ss_file), "--json", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "servo.kind" in err
