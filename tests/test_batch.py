"""The batched engine against the single-world Simulator: world by world bit-identical,
for a mix of drives, gains, filters, seeds and scenarios; divergence handling; the
physics-only model; bad inputs."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_array_equal

from adcs_mj.analytic import stability_limit
from adcs_mj.config import default_config, with_overrides
from adcs_mj.controllers import DriveServo
from adcs_mj.errors import ScenarioError, SimulationDiverged
from adcs_mj.physics.model import build_model
from adcs_mj.scale.batch import METRIC_SIGNALS, BatchSimulator, World, physics_model
from adcs_mj.simulation import scenarios as S
from adcs_mj.simulation.simulator import Simulator

CFG = default_config()
DUR = 0.02
#: another drive: heavier HDA, different actuator, a sensor gain error
OTHER = with_overrides(CFG, {"hda.mass_kg": 2.6, "actuator.inertia_kg_m2": 1.01e-4,
                             "actuator.torque_constant_n_m_per_a": 0.25,
                             "sensor.gain_error": 0.04, "servo.current_limit_a": 0.3})
NOISY = with_overrides(CFG, {"sensor.noise_rms_g": 0.002})

WORLDS = {
    "vib x 80 Hz, L_opt": World(CFG, S.vibration("x", 80.0, 0.5, duration_s=DUR), "opt"),
    "vib y 40 Hz, other drive, lp400": World(OTHER, S.vibration("y", 40.0, 0.3, duration_s=DUR),
                                             2e-4, "lp400", 1),
    "vib theta 120 Hz, L = 0": World(CFG, S.vibration("theta", 120.0, 20.0, duration_s=DUR),
                                     0.0, "none", 2),
    "seek 400, other drive": World(OTHER, S.seek(400, duration_s=DUR), "opt"),
    "seek -300, 250 Hz filter": World(CFG, S.seek(-300, duration_s=DUR), "opt", 250.0),
    "impulse x off-centre, lp200": World(CFG, S.impulse("x", 1e-3, at_m=(0.05, 0.01),
                                                        duration_s=DUR), "opt", "lp200", 3),
    "impulse theta, noise, lp200": World(NOISY, S.impulse("theta", 1e-4, duration_s=DUR),
                                         "opt", "lp200", 4),
    "impulse theta, noise, other seed": World(NOISY, S.impulse("theta", 1e-4, duration_s=DUR),
                                              "opt", "none", 5),
    "impulse theta, 0.5 ms contact, lp400": World(
        CFG, S.impulse("theta", 1e-4, contact_ms=0.5, duration_s=DUR), "opt", "lp400", 6),
    "vibration + 0.3 ms tap off-centre (frame and hammer motors)": World(
        OTHER, S.compose(S.vibration("y", 60.0, 0.2, duration_s=DUR),
                         S.impulse("x", 1e-3, at_m=(0.03, -0.02), contact_ms=0.3,
                                   duration_s=DUR)), 1e-4, "none", 7),
    "windup (open loop)": World(CFG, S.windup(5.0, duration_s=DUR), 0.0),
    "shock x": World(CFG, S.shock("x", 5.0, 2.0, duration_s=DUR), "opt"),
    "seek during vibration": World(CFG, S.compose(S.seek(100, duration_s=DUR),
                                                  S.vibration("x", 100.0, 0.2, duration_s=DUR)),
                                   "opt", "none", 1),
}


def _single(w: World):
    return Simulator(w.cfg, w.scenario, gain=w.gain, filter=w.filter, seed=w.seed).run()


@pytest.fixture(scope="module")
def batch():
    return BatchSimulator(list(WORLDS.values()), threads=2).run()


@pytest.mark.parametrize("name", list(WORLDS))
def test_each_world_is_bit_identical_to_its_single_run(batch, name):
    i = list(WORLDS).index(name)
    ref, got = _single(WORLDS[name]), batch.results[i]
    assert batch.errors[i] is None
    assert sorted(got.signals) == sorted(ref.signals), name
    for key, val in ref.signals.items():
        assert_array_equal(got.signals[key], val, err_msg=f"{name}: signal {key}")
    assert got.metrics == ref.metrics, name
    assert (got.gain, got.filter, got.seed, got.config) == (ref.gain, ref.filter, ref.seed,
                                                            ref.config)
    assert got.controller_name == ref.controller_name


def test_the_mix_is_not_trivial(batch):
    m = {name: r.metrics for name, r in zip(WORLDS, batch.results, strict=True)}
    # the seeks arrived, the impulses moved the heads, the noise differs by seed
    assert m["seek 400, other drive"]["arrival_ms"] is not None
    assert m["impulse x off-centre, lp200"]["pes_peak_tracks"] > 1e-3
    assert m["impulse theta, 0.5 ms contact, lp400"]["pes_peak_tracks"] > 0.1  # the hammer hit
    noisy = [batch.results[list(WORLDS).index(k)].signals["pes_tracks"]
             for k in ("impulse theta, noise, lp200", "impulse theta, noise, other seed")]
    assert not np.array_equal(*noisy), "different seeds must give different noise"
    assert batch.physics_steps == sum(
        round(w.scenario.duration_s * w.cfg.servo.sample_rate_hz) * w.cfg.steps_per_sample
        for w in WORLDS.values())


def test_threads_and_signal_sets_do_not_change_the_numbers(batch):
    worlds = list(WORLDS.values())[:4]
    one = BatchSimulator(worlds, threads=1, signals="metrics").run()
    for i in range(len(worlds)):
        assert one.results[i].metrics == batch.results[i].metrics
        assert set(one.results[i].signals) == set(METRIC_SIGNALS)
        for key in METRIC_SIGNALS:
            assert_array_equal(one.results[i].signals[key], batch.results[i].signals[key],
                               err_msg=f"world {i}: {key}")


def test_physics_model_steps_exactly_like_the_shipped_model():
    full = build_model(CFG, frame="mounted")
    lean = physics_model(CFG, "mounted", hammer=True)
    assert physics_model(CFG, "mounted").nu == lean.nu - 3, "hammer motors only on request"
    assert lean.ngeom == 0 and full.ngeom > 0
    assert lean.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    for name in ("body_mass", "body_inertia", "body_ipos", "jnt_stiffness", "dof_damping",
                 "actuator_gear", "site_pos"):
        assert_array_equal(getattr(lean, name), getattr(full, name), err_msg=name)
    out = []
    for m in (full, lean):
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        d.ctrl[:] = [0.2, 3e5, -1e5, 50.0, 20.0, -15.0, 0.4]  # vcm, frame_*, hammer_*
        log = []
        for _ in range(300):
            mujoco.mj_step(m, d, 5)
            log.append(np.concatenate([d.qpos, d.qvel, d.sensordata]))
        out.append(np.array(log))
    assert_array_equal(out[1], out[0])


def test_divergence_is_recorded_per_world_like_the_simulator_raises_it():
    gain = 1.5 * stability_limit(CFG, "none")  # far above the digital loop's limit
    vib = S.vibration("x", 80.0, 0.5, duration_s=0.05)
    shock = S.shock("x", 200.0, 2.0, duration_s=0.05)  # more than the actuator can hold
    worlds = [World(CFG, vib, 0.0), World(CFG, vib, gain), World(CFG, vib, "opt"),
              World(CFG, shock, "opt")]
    out = BatchSimulator(worlds, on_diverge="record", signals="metrics").run()
    for i, match in ((1, "stability limit"), (3, "current limit")):
        w = worlds[i]
        with pytest.raises(SimulationDiverged) as ref:
            Simulator(w.cfg, w.scenario, gain=w.gain).run()
        err = out.errors[i]
        assert out.results[i] is None and err is not None
        assert err.time_s == ref.value.time_s and err.cause == ref.value.cause
        assert match in err.cause
    for i in (0, 2):  # the others finish, untouched
        assert out.errors[i] is None
        assert out.results[i].metrics == Simulator(CFG, vib, gain=worlds[i].gain).run().metrics
    with pytest.raises(SimulationDiverged, match="world 1: the coil current flipped"):
        BatchSimulator(worlds, signals="metrics").run()


@pytest.mark.parametrize("kwargs, match", [
    ({"worlds": []}, "worlds"),
    ({"worlds": ["not a world"]}, r"worlds\[0\]"),
    ({"worlds": [World(CFG, S.seek(10, duration_s=DUR), seed=-1)]}, r"worlds\[0\]\.seed"),
    ({"signals": "everything"}, "signals"),
    ({"on_diverge": "ignore"}, "on_diverge"),
    ({"threads": 0}, "threads"),
    ({"worlds": [World(CFG, S.seek(10, duration_s=DUR), gain="best")]}, "gain"),
])
def test_bad_batch_arguments_are_named(kwargs, match):
    args = {"worlds": [World(CFG, S.seek(10, duration_s=DUR))], **kwargs}
    with pytest.raises(ScenarioError, match=match):
        BatchSimulator(args.pop("worlds"), **args)


def test_per_world_servo_refuses_drives_that_must_not_share_a_batch():
    other_sensor = with_overrides(CFG, {"sensor.separation_m": 0.06})
    with pytest.raises(ScenarioError, match="sensor.separation_m"):
        DriveServo.for_worlds([CFG, other_sensor], gain=[0.0, 0.0])
    with pytest.raises(ScenarioError, match="gain"):
        DriveServo.for_worlds([CFG, CFG], gain=[0.0])
    # the batched engine splits such drives into groups instead
    seek = S.seek(50, duration_s=DUR)
    sim = BatchSimulator([World(CFG, seek), World(other_sensor, seek)])
    assert [len(g) for g in sim.groups] == [1, 1]
