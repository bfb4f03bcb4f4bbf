"""DrivePlant: sensors against MuJoCo's own accelerations, reaction torque, impulses, timing.

References: ``data.qacc`` (the true generalized accelerations), the analytic mass matrix
(the HDA's equation of motion in absolute coordinates), and the arm's pure inertia.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from adcs_mj.analytic.hda import mass_matrix
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ScenarioError, SimulationDiverged
from adcs_mj.physics.plant import DrivePlant, hammer_direction, linearize

DEFAULT = DriveConfig()
MODIFIED = with_overrides(DEFAULT, {
    "hda.mass_kg": 3.1, "hda.inertia_kg_m2": 1.6e-3, "hda.com_x_m": 4e-3, "hda.com_y_m": -7e-3,
    "actuator.inertia_kg_m2": 1.3e-4, "actuator.torque_constant_n_m_per_a": 0.31,
    "actuator.pivot_x_m": 0.04, "sensor.separation_m": 0.04, "frame.mass_kg": 5.0e4,
})
FRAMES = ("rigid", "mounted")
CASES = [(c, f) for c in ("default", "modified") for f in FRAMES]
CFG = {"default": DEFAULT, "modified": MODIFIED}


@pytest.fixture(scope="module")
def plants():
    return {(c, f): DrivePlant(CFG[c], frame=f, scene=False) for c, f in CASES}


def _frame_dof(plant, i):
    return plant.data.qacc[plant.frame_dof_adr[i]] if plant.frame_dof_adr else 0.0


def _random_state(plant, rng, *, spin_rad_s=40.0):
    m, d = plant.model, plant.data
    plant.reset()
    d.qpos[:] = rng.normal(scale=0.05, size=m.nq)
    d.qvel[:] = rng.normal(scale=spin_rad_s, size=m.nv)
    plant.set_coil_current(rng.uniform(-0.3, 0.3))
    if plant.frame_ctrl_adr:
        # About 2 g and 1e3 rad/s^2 on the frame.
        mf, jf = plant.cfg.frame.mass_kg, plant.cfg.frame.inertia_kg_m2
        plant.set_frame_force(*(rng.normal(size=3) * [20 * mf, 20 * mf, 1e3 * jf]))
    mujoco.mj_forward(m, d)


# ---------------------------------------------------------------- accelerometers
@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(c))
def test_sensed_angular_acceleration_is_the_true_one_even_while_rotating(plants, case):
    plant = plants[case]
    rng = np.random.default_rng(3)
    for _ in range(5):
        _random_state(plant, rng)
        true = plant.data.qacc[plant.hda_dof_adr[2]] + _frame_dof(plant, 2)
        omega = plant.data.qvel[plant.hda_dof_adr[2]]
        assert abs(omega) > 1.0, "the state must rotate, so centripetal terms are present"
        sensed = plant.hda_angular_accel_sensed()
        assert sensed == pytest.approx(true, rel=1e-10, abs=1e-9), "(a_A - a_B)/s != theta_dd"
        a_a, a_b = plant.accel_tangential()
        # Each reading alone carries the centripetal term omega^2 r; the difference does not.
        assert abs(a_a - a_b) > 0


@pytest.mark.parametrize("frame", FRAMES)
def test_positive_hda_angular_acceleration_reads_positive(plants, frame):
    plant = plants[("default", frame)]
    plant.reset()
    plant.data.xfrc_applied[plant.hda_body_id, 5] = 0.5  # +z torque on the HDA, N m
    mujoco.mj_forward(plant.model, plant.data)
    plant.data.xfrc_applied[:] = 0.0
    theta_dd = plant.data.qacc[plant.hda_dof_adr[2]] + _frame_dof(plant, 2)
    assert theta_dd > 0 and plant.hda_angular_accel_sensed() > 0
    assert plant.hda_angular_accel_sensed() == pytest.approx(theta_dd, rel=1e-12)


def test_accelerometer_sites_measure_along_one_axis_perpendicular_to_their_line(plants):
    plant = plants[("modified", "rigid")]
    m, d = plant.model, plant.data
    plant.reset()
    a, b = (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n) for n in ("accel_a", "accel_b"))
    axis_a, axis_b = d.site_xmat[a].reshape(3, 3)[:, 0], d.site_xmat[b].reshape(3, 3)[:, 0]
    u = (d.site_xpos[a] - d.site_xpos[b]) / plant.separation_m
    np.testing.assert_allclose(axis_a, axis_b, atol=1e-15, err_msg="same measuring direction")
    np.testing.assert_allclose(axis_a, np.cross([0.0, 0.0, 1.0], u), atol=1e-15,
                               err_msg="measuring axis = z x (A - B)/|A - B|")
    assert plant.separation_m == pytest.approx(MODIFIED.sensor.separation_m, rel=1e-12)


@pytest.mark.parametrize("frame", FRAMES)
def test_frame_sensors_read_the_frame_acceleration(plants, frame):
    plant = plants[("default", frame)]
    rng = np.random.default_rng(11)
    _random_state(plant, rng)
    expected = [_frame_dof(plant, i) for i in range(3)]
    np.testing.assert_allclose(plant.frame_accel_sensed(), expected, rtol=1e-10, atol=1e-9,
                               err_msg="frame_acc / frame_angacc vs qacc of the frame joints")
    if frame == "mounted":
        assert np.all(np.abs(expected) > 1.0)


# ---------------------------------------------------------------- actuator reaction
@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(c))
def test_vcm_torque_reacts_on_the_hda(plants, case):
    plant = plants[case]
    cfg = plant.cfg
    current = 0.25
    plant.reset()
    plant.set_coil_current(current)
    mujoco.mj_forward(plant.model, plant.data)
    qacc = plant.data.qacc
    tau = cfg.actuator.torque_constant_n_m_per_a * current
    hda_abs = np.array([qacc[plant.hda_dof_adr[i]] + _frame_dof(plant, i) for i in range(3)])
    psi_dd = hda_abs[2] + qacc[plant.arm_dof_adr]
    assert cfg.actuator.inertia_kg_m2 * psi_dd == pytest.approx(tau, rel=1e-12), \
        "I_act psi_dd = K_t i"
    # At rest the mounts carry no force: M X_dd = [0, 0, -tau] in absolute coordinates.
    np.testing.assert_allclose(hda_abs, np.linalg.solve(mass_matrix(cfg), [0.0, 0.0, -tau]),
                               rtol=1e-10, err_msg="HDA response to the reaction torque")
    # The actuator's own "force" is the coil current; the gear K_t turns it into torque.
    assert plant.data.actuator_force[plant.vcm_ctrl_adr] == current
    assert plant.data.qfrc_actuator[plant.arm_dof_adr] == pytest.approx(tau, rel=1e-15)


def test_coil_current_saturates_at_the_current_limit(plants):
    plant = plants[("default", "rigid")]
    plant.reset()
    plant.set_coil_current(10.0)
    mujoco.mj_forward(plant.model, plant.data)
    limit = DEFAULT.servo.current_limit_a
    assert plant.data.actuator_force[plant.vcm_ctrl_adr] == limit
    assert plant.data.qfrc_actuator[plant.arm_dof_adr] == pytest.approx(
        DEFAULT.actuator.torque_constant_n_m_per_a * limit, rel=1e-15)


# ---------------------------------------------------------------- impulses
@pytest.mark.parametrize("axis, at", [("x", (0.0, 0.0)), ("x", (0.02, 0.06)), ("y", (-0.07, 0.01)),
                                      ("theta", (0.0, 0.0))])
@pytest.mark.parametrize("frame", FRAMES)
def test_hammer_impulse_is_exact(plants, frame, axis, at):
    plant = plants[("modified", frame)]
    plant.reset()
    before = plant.data.sensordata.copy()
    p = 0.02
    dv = plant.apply_hda_impulse(p, axis, at=at)
    # Generalized impulse on the HDA's absolute (x, y, theta) at rest.
    gen = {"x": [p, 0.0, -at[1] * p], "y": [0.0, p, at[0] * p], "theta": [0.0, 0.0, p]}[axis]
    frame_dv = [dv[plant.frame_dof_adr[i]] if plant.frame_dof_adr else 0.0 for i in range(3)]
    hda_abs = np.array([dv[plant.hda_dof_adr[i]] + frame_dv[i] for i in range(3)])
    # The frame touches the HDA only through the compliant mounts: no velocity jump.
    np.testing.assert_allclose(frame_dv, 0.0, rtol=0, atol=1e-15, err_msg="frame velocity")
    np.testing.assert_allclose(hda_abs, np.linalg.solve(mass_matrix(MODIFIED), gen), rtol=1e-9,
                               err_msg="delta X_dot = M^-1 J^T p")
    assert hda_abs[2] + dv[plant.arm_dof_adr] == pytest.approx(0.0, abs=1e-12), \
        "a balanced arm stays still in inertial space"
    np.testing.assert_allclose(plant.hda_velocity(), dv[list(plant.hda_dof_adr)], rtol=0, atol=0)
    np.testing.assert_array_equal(plant.data.sensordata, before, err_msg="sensors untouched")


@pytest.mark.parametrize("axis, at", [("x", (0.0, 0.0)), ("x", (0.02, 0.06)), ("y", (-0.07, 0.01)),
                                      ("theta", (0.03, -0.02))])
@pytest.mark.parametrize("frame", FRAMES)
def test_hammer_motors_push_the_hda_like_a_force_at_the_point(plants, frame, axis, at):
    """The hammer_* controls give the generalised force of a force (or torque) at ``at``.

    Reference: MuJoCo's own mj_applyFT of the same force at the same point of the HDA body.
    """
    plant = plants[("modified", frame)]
    m, d = plant.model, plant.data
    _random_state(plant, np.random.default_rng(11), spin_rad_s=0.5)
    plant.set_coil_current(0.0)
    if plant.frame_ctrl_adr:
        plant.set_frame_force(0.0, 0.0, 0.0)
    f = 3.5
    plant.set_hammer_force(*(f * np.array(hammer_direction(axis, at))))
    mujoco.mj_forward(m, d)
    body = plant.hda_body_id
    rot = d.xmat[body].reshape(3, 3)  # the force follows the HDA's axes
    point = d.xpos[body] + rot @ np.array([at[0], at[1], 0.0])
    force, torque = np.zeros(3), np.zeros(3)
    if axis == "theta":
        torque = rot @ np.array([0.0, 0.0, f])
    else:
        force = rot @ (f * np.eye(3)[["x", "y"].index(axis)])
    ref = np.zeros(m.nv)
    mujoco.mj_applyFT(m, d, force, torque, point, body, ref)
    np.testing.assert_allclose(d.qfrc_actuator, ref, rtol=1e-12, atol=1e-12 * f,
                               err_msg=f"{axis} at {at}")
    plant.set_hammer_force(0.0, 0.0, 0.0)


def test_hammer_force_must_be_finite(plants):
    with pytest.raises(ValueError, match=r"hammer force \(fx, fy, tz\) must be finite"):
        plants[("default", "rigid")].set_hammer_force(1.0, math.inf, 0.0)
    lean = DrivePlant(DEFAULT, scene=False, hammer=False)
    assert lean.hammer_ctrl_adr == () and lean.model.nu == 1
    with pytest.raises(ScenarioError, match=r"hammer = False .*hammer=True"):
        lean.set_hammer_force(1.0, 0.0, 0.0)
    with pytest.raises(ScenarioError, match=r"axis = 'z'"):
        hammer_direction("z")
    with pytest.raises(ScenarioError, match=r"at = \(0\.1, nan\)"):
        hammer_direction("x", (0.1, math.nan))


@pytest.mark.parametrize("kwargs, error, match", [
    ({"impulse": 0.1, "axis": "z"}, ScenarioError, r"axis = 'z' .* \['x', 'y', 'theta'\]"),
    ({"impulse": math.nan, "axis": "x"}, ScenarioError, r"impulse = nan"),
    ({"impulse": 0.1, "axis": "x", "at": (0.0,)}, ScenarioError, r"at = \(0\.0,\)"),
])
def test_bad_impulse_arguments(plants, kwargs, error, match):
    with pytest.raises(error, match=match):
        plants[("default", "rigid")].apply_hda_impulse(**kwargs)


def test_frame_force_needs_a_mounted_frame(plants):
    with pytest.raises(ScenarioError, match=r"frame = 'rigid' .*'mounted' to drive the frame"):
        plants[("default", "rigid")].set_frame_force(1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"coil current must be a finite number .*, got nan"):
        plants[("default", "rigid")].set_coil_current(math.nan)


# ---------------------------------------------------------------- read-outs and timing
def test_read_outs_and_public_addresses_agree(plants):
    plant = plants[("default", "mounted")]
    rng = np.random.default_rng(5)
    _random_state(plant, rng)
    d = plant.data
    assert plant.arm_angle_rad == d.qpos[plant.arm_qpos_adr]
    assert plant.arm_angle_rad == d.sensordata[plant.arm_angle_sensor_adr]
    assert plant.arm_velocity_rad_s == d.qvel[plant.arm_dof_adr]
    assert plant.arm_velocity_rad_s == d.sensordata[plant.arm_velocity_sensor_adr]
    # Absolute pose from qpos against MuJoCo's own kinematics of the HDA body.
    pose = plant.hda_position(absolute=True)
    np.testing.assert_allclose(pose[:2], d.xpos[plant.hda_body_id][:2], rtol=1e-13, atol=1e-15)
    xmat = d.xmat[plant.hda_body_id].reshape(3, 3)
    assert math.atan2(xmat[1, 0], xmat[0, 0]) == pytest.approx(pose[2], rel=1e-13)
    np.testing.assert_array_equal(plant.hda_position(), d.qpos[list(plant.hda_qpos_adr)])
    np.testing.assert_array_equal(plant.frame_position(), d.qpos[list(plant.frame_qpos_adr)])
    rigid = plants[("default", "rigid")]
    np.testing.assert_array_equal(rigid.frame_position(), np.zeros(3))
    assert rigid.frame_qpos_adr == () and rigid.frame_ctrl_adr == ()


def test_reset_gives_valid_sensors_at_time_zero(plants):
    plant = plants[("default", "mounted")]
    _random_state(plant, np.random.default_rng(1))
    plant.step(7)
    plant.reset()
    assert plant.time_s == 0.0 and np.all(plant.data.qpos == 0) and np.all(plant.data.ctrl == 0)
    assert plant.accel_tangential() == (0.0, 0.0) and plant.hda_angular_accel_sensed() == 0.0
    np.testing.assert_array_equal(plant.frame_accel_sensed(), np.zeros(3))


@pytest.mark.parametrize("frame", FRAMES)
def test_acceleration_sensors_after_a_step_belong_to_the_step_start(plants, frame):
    """timing.md: after stepping to t, the accelerometers hold the acceleration at t - h."""
    plant = plants[("default", frame)]
    _random_state(plant, np.random.default_rng(2), spin_rad_s=5.0)
    qpos = plant.data.qpos.copy()
    expected = plant.data.sensordata.copy()  # mj_forward at the state before the step
    assert abs(expected[plant.accel_a_adr]) > 1.0
    plant.step(1)
    assert not np.array_equal(plant.data.qpos, qpos)
    np.testing.assert_array_equal(plant.data.sensordata, expected,
                                  err_msg="every sensor is evaluated before integrating")


def _run(plant, frame):
    plant.reset()
    plant.apply_hda_impulse(0.01, "theta")
    for k in range(200):
        plant.set_coil_current(0.3 * math.sin(0.05 * k))
        if frame == "mounted":
            plant.set_frame_force(1e5 * math.cos(0.03 * k), 0.0, 10.0)
        plant.step(5)
    return plant.data.qpos.copy(), plant.data.qvel.copy(), plant.data.sensordata.copy()


@pytest.mark.parametrize("frame", FRAMES)
def test_determinism(frame):
    one = _run(DrivePlant(DEFAULT, frame=frame), frame)
    two = _run(DrivePlant(DEFAULT, frame=frame), frame)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a, b, err_msg="same inputs -> same outputs, bit for bit")


# ---------------------------------------------------------------- health and linearisation
def test_warnings_are_reported_and_raised(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends the warning to ./MUJOCO_LOG.TXT
    plant = DrivePlant(DEFAULT, scene=False)
    plant.step(10)
    assert plant.warnings() == []
    plant.check_warnings()
    plant.data.ctrl[plant.vcm_ctrl_adr] = math.nan  # bypasses set_coil_current's check
    plant.step(1)
    (name, count), = plant.warnings()  # RK4 meets the bad control once per stage
    assert name == "mjWARN_BADCTRL" and count >= 1
    with pytest.raises(SimulationDiverged, match=rf"mjWARN_BADCTRL x{count}"):
        plant.check_warnings()


def test_linearize_leaves_the_plant_alone(plants):
    plant = plants[("default", "mounted")]
    _random_state(plant, np.random.default_rng(4))
    snapshot = [plant.data.qpos.copy(), plant.data.qvel.copy(), plant.data.sensordata.copy()]
    lin = linearize(plant)
    nv = plant.model.nv
    assert lin.A.shape == (2 * nv, 2 * nv) and lin.B.shape == (2 * nv, plant.model.nu)
    assert lin.C.shape == (plant.model.nsensordata, 2 * nv)
    assert lin.dof_names[-4:] == ("hda_x", "hda_y", "hda_theta", "arm_hinge")
    for before, now in zip(snapshot, (plant.data.qpos, plant.data.qvel, plant.data.sensordata),
                           strict=True):
        np.testing.assert_array_equal(before, now)
    # D maps the coil current to the sensed angular acceleration at the step start:
    # at rest that is the reaction alone, (M^-1 [0, 0, -K_t])_3 per ampere.
    i_sens = (lin.D[plant.accel_a_adr] - lin.D[plant.accel_b_adr]) / plant.separation_m
    tau_per_a = DEFAULT.actuator.torque_constant_n_m_per_a
    expected = np.linalg.solve(mass_matrix(DEFAULT), [0.0, 0.0, -tau_per_a])[2]
    assert i_sens[plant.vcm_ctrl_adr] == pytest.approx(expected, rel=1e-4)
