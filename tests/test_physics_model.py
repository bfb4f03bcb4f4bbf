"""The MuJoCo drive model against the analytic mount model and the MJCF conventions.

References: :mod:`adcs_mj.analytic.hda` (M, B, K), the config's derived numbers, and the
closed-form eigenvalues of ``[[0, I], [-M^-1 K, -M^-1 B]]``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from importlib import resources

import mujoco
import numpy as np
import pytest

from adcs_mj.analytic.hda import damping_matrix, mass_matrix, stiffness_matrix
from adcs_mj.config import DriveConfig, default_config, load_config, with_overrides
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.physics.model import (
    FRAME_ACTUATORS,
    FRAME_JOINTS,
    HAMMER_ACTUATORS,
    build_model,
    build_spec,
    hda_body_inertial,
    mount_split,
)

DEFAULT = DriveConfig()
#: Every physics number moved away from the thesis drive (mixed coupling signs included).
MODIFIED = with_overrides(DEFAULT, {
    "hda.mass_kg": 3.1, "hda.inertia_kg_m2": 1.6e-3, "hda.com_x_m": 4e-3, "hda.com_y_m": -7e-3,
    "hda.translation_freq_hz": 41.0, "hda.rotation_freq_hz": 88.0,
    "hda.translation_damping_ratio": 0.12, "hda.rotation_damping_ratio": 0.3,
    "hda.stiffness_coupling": -0.08, "hda.damping_coupling": 0.06,
    "hda.frequency_convention": "natural",
    "actuator.inertia_kg_m2": 1.3e-4, "actuator.torque_constant_n_m_per_a": 0.31,
    "actuator.mass_kg": 0.05, "actuator.pivot_x_m": 0.04, "actuator.pivot_y_m": -0.03,
    "servo.current_limit_a": 0.7, "sensor.separation_m": 0.04,
    "frame.mass_kg": 5.0e4, "frame.inertia_kg_m2": 400.0,
    "simulation.timestep_s": 2.5e-5, "simulation.integrator": "Euler",
})
CONFIGS = {"default": DEFAULT, "modified": MODIFIED}
FRAMES = ("rigid", "mounted")
DRIVE_DIR = resources.files("adcs_mj.models") / "drive"


def _hda_block(model: mujoco.MjModel) -> slice:
    """DOFs hda_x, hda_y, hda_theta, arm_hinge: the last four in both frame modes."""
    return slice(model.nv - 4, model.nv)


def _rest(model):
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "rest")
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_forward(model, data)
    return data


def _analytic_modes(cfg):
    M, B, K = mass_matrix(cfg), damping_matrix(cfg), stiffness_matrix(cfg)
    Minv = np.linalg.inv(M)
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ K, -Minv @ B]])
    s = np.linalg.eigvals(a)
    s = s[s.imag > 0]
    return s[np.argsort(np.abs(s))]


# ---------------------------------------------------------------- loading and stepping
@pytest.mark.parametrize("scene", [True, False], ids=["scene", "drive"])
@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("cfg_name", list(CONFIGS))
def test_every_scene_loads_and_steps_without_warnings(cfg_name, frame, scene):
    cfg = CONFIGS[cfg_name]
    m = build_model(cfg, frame=frame, scene=scene)
    d = _rest(m)
    rng = np.random.default_rng(7)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    limited = m.actuator_ctrllimited.astype(bool)
    # Unlimited motors: forces giving a few g on the frame, and on the HDA for the hammer.
    acts = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)]
    hammer = np.array([a in HAMMER_ACTUATORS for a in acts])
    scale = np.where(limited, 1.0, np.where(hammer, 30.0 * cfg.hda.mass_kg,
                                             30.0 * cfg.frame.mass_kg))
    steps = int(round(0.05 / m.opt.timestep))
    for _ in range(10):
        u = rng.uniform(-1.0, 1.0, m.nu) * scale
        d.ctrl[:] = np.where(limited, np.clip(u, lo, hi), u)
        mujoco.mj_step(m, d, nstep=steps // 10)
    assert d.time == pytest.approx(0.05, abs=m.opt.timestep)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.sensordata))
    assert [w.number for w in d.warning] == [0] * len(d.warning), "MuJoCo warned"
    assert d.ncon == 0


@pytest.mark.parametrize("frame", FRAMES)
def test_structure_of_each_frame_mode(frame):
    m = build_model(DEFAULT, frame=frame)
    joints = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(m.njnt)]
    acts = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)]
    tail = ["hda_x", "hda_y", "hda_theta", "arm_hinge"]
    if frame == "rigid":
        assert joints == tail and acts == ["vcm", *HAMMER_ACTUATORS]
    else:
        assert joints == list(FRAME_JOINTS) + tail
        assert acts == ["vcm", *FRAME_ACTUATORS, *HAMMER_ACTUATORS]
    assert m.nq == m.nv == len(joints), "only slides and hinges: no unnecessary DOFs"
    assert m.key_qpos.shape == (1, m.nq) and np.all(m.key_qpos == 0.0)
    assert m.key_ctrl.shape == (1, m.nu) and np.all(m.key_ctrl == 0.0)
    # without the hammer motors (runs with no finite-contact tap): the rest is unchanged
    lean = build_model(DEFAULT, frame=frame, hammer=False)
    lean_acts = [mujoco.mj_id2name(lean, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
                 for i in range(lean.nu)]
    assert lean_acts == [a for a in acts if a not in HAMMER_ACTUATORS]
    assert lean.key_ctrl.shape == (1, lean.nu) and lean.nv == m.nv


@pytest.mark.parametrize("frame", FRAMES)
def test_everything_is_named_and_there_are_cameras(frame):
    m = build_model(DEFAULT, frame=frame)
    counts = {
        mujoco.mjtObj.mjOBJ_BODY: m.nbody, mujoco.mjtObj.mjOBJ_JOINT: m.njnt,
        mujoco.mjtObj.mjOBJ_SITE: m.nsite, mujoco.mjtObj.mjOBJ_ACTUATOR: m.nu,
        mujoco.mjtObj.mjOBJ_SENSOR: m.nsensor, mujoco.mjtObj.mjOBJ_TENDON: m.ntendon,
        mujoco.mjtObj.mjOBJ_CAMERA: m.ncam, mujoco.mjtObj.mjOBJ_KEY: m.nkey,
    }
    for obj, n in counts.items():
        first = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0  # body 0 is the world
        names = [mujoco.mj_id2name(m, obj, i) for i in range(first, n)]
        assert all(names), f"unnamed {obj.name}: {names}"
    cams = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(m.ncam)}
    assert m.ncam >= 2 and {"top", "perspective"} <= cams


def test_no_contacts_and_massless_geoms():
    m = build_model(MODIFIED, frame="mounted")
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    hb = hda_body_inertial(MODIFIED)
    body = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in ("frame", "hda", "arm")}
    np.testing.assert_array_equal(
        m.body_mass[[body["frame"], body["hda"], body["arm"]]],
        [MODIFIED.frame.mass_kg, hb.mass_kg, MODIFIED.actuator.mass_kg],
        err_msg="geoms must add no mass to the explicit inertials")


# ---------------------------------------------------------------- the MJCF as written
def test_mjcf_follows_the_menagerie_layout():
    order = ["compiler", "option", "default", "asset", "worldbody", "tendon", "actuator",
             "sensor", "keyframe"]
    drive_text = (DRIVE_DIR / "drive.xml").read_text(encoding="utf-8")
    root = ET.fromstring(drive_text)
    assert [c.tag for c in root] == order
    compiler = root.find("compiler").attrib
    assert compiler["angle"] == "radian" and compiler["autolimits"] == "true"
    option = root.find("option").attrib
    assert {"timestep", "integrator"} <= set(option)
    for line in drive_text.splitlines():
        indent = len(line) - len(line.lstrip(" "))
        assert "\t" not in line, repr(line)
        if line.lstrip().startswith("<"):  # elements; comment continuations align freely
            assert indent % 2 == 0, f"two-space indent: {line!r}"
    for body in root.iter("body"):
        inertial = body.find("inertial")
        assert inertial is not None, body.get("name")
        assert {"mass", "pos", "fullinertia"} <= set(inertial.attrib), body.get("name")
    classes = {d.get("class") for d in root.iter("default")}
    assert {"mount", "visual"} <= classes
    visual = next(d for d in root.iter("default") if d.get("class") == "visual").find("geom").attrib
    assert (visual["group"], visual["contype"], visual["conaffinity"]) == ("2", "0", "0")
    scene = ET.fromstring((DRIVE_DIR / "scene.xml").read_text(encoding="utf-8"))
    assert scene.find("include").get("file") == "drive.xml"


def test_shipped_xml_numbers_are_the_thesis_defaults():
    """The XML as shipped, loaded raw, already is the default drive (so a viewer shows it)."""
    raw = mujoco.MjModel.from_xml_path(str(DRIVE_DIR / "scene.xml"))
    built = build_model(default_config(), frame="mounted")
    for field in ("body_mass", "body_ipos", "body_inertia", "jnt_stiffness", "dof_damping",
                  "tendon_stiffness", "tendon_damping", "actuator_gear", "actuator_ctrlrange",
                  "site_pos"):
        np.testing.assert_allclose(
            getattr(raw, field), getattr(built, field), rtol=1e-9, atol=1e-12,
            err_msg=f"{field}: drive.xml no longer shows the default drive; update its numbers")
    assert raw.opt.timestep == built.opt.timestep and raw.opt.integrator == built.opt.integrator


# ---------------------------------------------------------------- mass, stiffness, damping
@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("cfg_name", list(CONFIGS))
def test_assembly_mass_matrix_is_the_analytic_one(cfg_name, frame):
    cfg = CONFIGS[cfg_name]
    m = build_model(cfg, frame=frame)
    d = _rest(m)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    blk = full[_hda_block(m), _hda_block(m)]
    schur = blk[:3, :3] - np.outer(blk[:3, 3], blk[3, :3]) / blk[3, 3]
    np.testing.assert_allclose(schur, mass_matrix(cfg), rtol=1e-10, atol=1e-14,
                               err_msg="Schur complement over the arm DOF != analytic M")
    assert blk[3, 3] == pytest.approx(cfg.actuator.inertia_kg_m2, rel=1e-12)
    np.testing.assert_allclose(blk[:3, 3], [0.0, 0.0, cfg.actuator.inertia_kg_m2], rtol=1e-12,
                               atol=1e-15, err_msg="balanced arm: couples to theta only")


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("cfg_name", list(CONFIGS))
def test_passive_forces_realise_analytic_k_and_b(cfg_name, frame):
    cfg = CONFIGS[cfg_name]
    m = build_model(cfg, frame=frame)
    d = mujoco.MjData(m)
    blk = _hda_block(m)
    k_mj, b_mj = np.zeros((3, 3)), np.zeros((3, 3))
    delta = 1e-4
    for i in range(3):
        for field, out in (("qpos", k_mj), ("qvel", b_mj)):
            mujoco.mj_resetData(m, d)
            getattr(d, field)[blk.start + i] = delta
            mujoco.mj_forward(m, d)
            out[:, i] = -d.qfrc_passive[blk][:3] / delta
            assert d.qfrc_passive[blk][3] == 0.0, "the arm bearing is frictionless"
            assert np.all(d.qfrc_passive[:blk.start] == 0.0), "mounts are internal forces"
    k_ref, b_ref = stiffness_matrix(cfg), damping_matrix(cfg)
    for name, got, ref in (("K", k_mj, k_ref), ("B", b_mj, b_ref)):
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max(),
                                   err_msg=name)


@pytest.mark.parametrize("ck, cb, ntendon", [
    (0.05, 0.035, 1), (-0.05, -0.035, 1), (0.05, -0.035, 2), (-0.1, 0.2, 2), (0.0, 0.035, 1),
    (0.0, 0.0, 1),
])
def test_coupling_of_either_sign(ck, cb, ntendon):
    cfg = with_overrides(DEFAULT, {"hda.stiffness_coupling": ck, "hda.damping_coupling": cb})
    split = mount_split(cfg)
    assert len(split.tendons) == ntendon and split.tendons[0][0] == "mount_xy"
    m = build_model(cfg, frame="rigid")
    assert m.ntendon == ntendon
    # Quadratic forms: energy of a displacement/velocity (x, y) from joints plus tendons.
    for stiff, ref in ((True, stiffness_matrix(cfg)), (False, damping_matrix(cfg))):
        mat = np.diag(split.joint_stiffness if stiff else split.joint_damping)
        for _, coef_y, kt, bt in split.tendons:
            j = np.array([1.0, coef_y, 0.0])
            mat = mat + (kt if stiff else bt) * np.outer(j, j)
        np.testing.assert_allclose(mat, ref, rtol=1e-13, atol=1e-9, err_msg=f"ck={ck}, cb={cb}")
        assert np.all(np.diag(mat) > 0)


# ---------------------------------------------------------------- modes and configuration
def test_linearised_modes_match_analytic_eigenvalues():
    from adcs_mj.physics.plant import DrivePlant, linearize, modes_from_linearization

    for cfg in CONFIGS.values():
        s_ref = _analytic_modes(cfg)
        for frame in FRAMES:
            modes = modes_from_linearization(linearize(DrivePlant(cfg, frame=frame, scene=False)))
            assert len(modes) == 3, modes
            fn = np.array([md.natural_hz for md in modes])
            zeta = np.array([md.damping_ratio for md in modes])
            fd = np.array([md.damped_hz for md in modes])
            s_ref_fn = np.abs(s_ref) / (2 * np.pi)
            s_ref_zeta = -s_ref.real / np.abs(s_ref)
            for name, got, ref in (("natural frequency", fn, s_ref_fn),
                                   ("damped frequency", fd, s_ref.imag / (2 * np.pi)),
                                   ("damping ratio", zeta, s_ref_zeta)):
                rel = np.abs(got / ref - 1.0)
                # The brief's bounds: 0.5 % on frequencies, 2 % on damping ratios.
                assert np.all(rel < (0.02 if name == "damping ratio" else 0.005)), (name, rel)
                # Tighter: the integrators' first-order error, about zeta w h / 2 per mode
                # (measured 6.6e-4 on the 82 Hz mode at h = 10 us); allow zeta w h.
                bound = s_ref_zeta * np.abs(s_ref) * cfg.simulation.timestep_s
                assert np.all(rel < bound), f"{name}, {frame}: {rel} vs {bound}"
            assert modes[2].dominant_joint == "hda_theta"


def test_a_changed_toml_changes_the_simulated_drive(tmp_path):
    from adcs_mj.physics.plant import DrivePlant, linearize, modes_from_linearization

    toml = tmp_path / "stiff_mounts.toml"
    toml.write_text("[hda]\nrotation_freq_hz = 110.0\n\n"
                    "[actuator]\ntorque_constant_n_m_per_a = 0.4\n")
    cfg = load_config(toml)
    base = modes_from_linearization(linearize(DrivePlant(DEFAULT, scene=False)))
    new = modes_from_linearization(linearize(DrivePlant(cfg, scene=False)))
    s_ref = _analytic_modes(cfg)
    assert new[2].natural_hz == pytest.approx(abs(s_ref[2]) / (2 * np.pi), rel=1e-3)
    assert new[2].natural_hz > 1.3 * base[2].natural_hz
    m = build_model(cfg)
    assert m.actuator_gear[0, 0] == 0.4
    assert m.jnt_stiffness[2] == pytest.approx(cfg.hda.rotation_stiffness_n_m_per_rad, rel=1e-14)


def test_builder_settings_follow_the_config():
    m = build_model(MODIFIED, frame="mounted")
    assert m.opt.timestep == 2.5e-5 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    vcm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "vcm")
    np.testing.assert_array_equal(m.actuator_ctrlrange[vcm], [-0.7, 0.7])
    assert m.actuator_ctrllimited[vcm] == 1
    for name in FRAME_ACTUATORS:
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        assert m.actuator_ctrllimited[i] == 0 and m.actuator_gear[i, 0] == 1.0
    a, b = (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n) for n in ("accel_a", "accel_b"))
    assert np.linalg.norm(m.site_pos[a] - m.site_pos[b]) == pytest.approx(0.04, rel=1e-12)
    # Hammer: unlimited site motors at the HDA's mount centre, in the HDA's axes.
    hammer = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "hammer")
    assert m.site_bodyid[hammer] == mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hda")
    np.testing.assert_array_equal(m.site_pos[hammer], 0.0)
    np.testing.assert_array_equal(m.site_quat[hammer], [1.0, 0.0, 0.0, 0.0])
    for name, gear in zip(HAMMER_ACTUATORS, np.eye(6)[[0, 1, 5]], strict=True):
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        assert m.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_SITE
        assert m.actuator_trnid[i, 0] == hammer
        assert m.actuator_ctrllimited[i] == 0
        np.testing.assert_array_equal(m.actuator_gear[i], gear, err_msg=name)
    arm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "arm")
    np.testing.assert_allclose(m.body_pos[arm][:2], [0.04, -0.03], rtol=1e-15)


@pytest.mark.parametrize("overrides, match", [
    ({"actuator.mass_kg": 0.5, "actuator.pivot_x_m": 0.08, "actuator.pivot_y_m": -0.08},
     r"hda\.inertia_kg_m2 = 0\.000934 .*positive inertia about its own CoM"),
    ({"hda.inertia_kg_m2": 9.0e-5, "hda.com_x_m": 0.0, "hda.com_y_m": 0.0},
     r"hda\.inertia_kg_m2 = 9e-05 .*> actuator\.mass_kg .* = 9\.86\d*e-05 kg m\^2"),
])
def test_unrealisable_inertia_is_a_config_error(overrides, match):
    cfg = with_overrides(DEFAULT, overrides)
    with pytest.raises(ConfigError, match=match):
        build_model(cfg)


@pytest.mark.parametrize("frame", ["welded", "", None, "Rigid"])
def test_bad_frame_mode(frame):
    with pytest.raises(ScenarioError, match=r"frame = .* expected one of \['rigid', 'mounted'\]"):
        build_spec(DEFAULT, frame=frame)
