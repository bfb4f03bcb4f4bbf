"""HDA flexible modes (``[hda.flexible]``): configuration, MJCF, analytic model, validation.

Off, the drive must be the rigid one bit for bit (golden values recorded from main at
ae79e08, before the flexible modes existed); on, MuJoCo and the analytic model must agree
on the modes, the FRFs and the closed-loop track error, and the modes must be the
configured ones.
"""

from __future__ import annotations

import hashlib

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_allclose

from adcs_mj.analytic import (
    hda_modes,
    plant_matrices,
    sampled_track_error_response,
)
from adcs_mj.analytic.hda import flexible_matrices, flexible_split
from adcs_mj.config import (
    DriveConfig,
    config_from_dict,
    config_to_dict,
    flexible_fields,
    load_config,
    with_overrides,
)
from adcs_mj.errors import ConfigError
from adcs_mj.physics.model import FLEX_JOINTS, build_model, build_spec, physics_model
from adcs_mj.validation.closed_loop import ClosedLoopCase, closed_loop_case
from adcs_mj.validation.frf import frame_frf
from adcs_mj.validation.modes import compare_modes

RIGID = DriveConfig()
FLEX = with_overrides(RIGID, {"hda.flexible.enabled": True})
SENSORS = with_overrides(FLEX, {"hda.flexible.carries": "sensors"})

#: sha256 of build_spec(DriveConfig(), frame=...).to_xml() and a 500-step run
#: (coil 0.1 A; mounted: frame pushed with 1e5 N) on main before this feature.
GOLDEN_XML = {
    "rigid": "a841053b91d12c9fc1f30ad3f94adf8f5594a2345a60eab907e77478a602c0d1",
    "mounted": "b001d8dcd22c03881bddd90f1d42bcb768788dbed537d73de2ae7520def5e443",
}
GOLDEN_QPOS = {
    "rigid": [-5.730747287511538e-07, -5.729699400191259e-07, -0.00016237428810674299,
              0.003454067282542226],
    "mounted": [1.2499926694653307e-05, -3.182135093744476e-12, -1.7265603152686803e-10,
                -1.0308403687572196e-05, -5.691337188101148e-07, -0.00013889303512569715,
                0.0034305862022172085],
}


# -- off: the rigid drive, bit for bit ------------------------------------------------
@pytest.mark.parametrize("frame", ["rigid", "mounted"])
def test_off_is_bit_for_bit_the_rigid_drive(frame):
    # disabled, the other fields of the table change nothing either
    off = with_overrides(RIGID, {"hda.flexible.rotation_freq_hz": 600.0,
                                 "hda.flexible.carries": "sensors"})
    for cfg in (RIGID, off):
        xml = build_spec(cfg, frame=frame).to_xml()
        assert hashlib.sha256(xml.encode()).hexdigest() == GOLDEN_XML[frame]
        m = physics_model(cfg, frame)
        d = mujoco.MjData(m)
        d.ctrl[0] = 0.1
        if frame == "mounted":
            d.ctrl[1] = 1e5
        mujoco.mj_step(m, d, 500)
        assert d.qpos.tolist() == GOLDEN_QPOS[frame]


def test_off_keeps_the_config_dict_and_twelve_states():
    assert "flexible" not in config_to_dict(RIGID)["hda"]
    assert plant_matrices(RIGID).A.shape == (14, 14)
    assert len(hda_modes(RIGID)) == 3


# -- configuration --------------------------------------------------------------------
def test_toml_table_and_dotted_overrides(tmp_path):
    cfg = load_config("models/flexible_hda.toml")
    assert cfg.hda.flexible == FLEX.hda.flexible
    assert config_from_dict(config_to_dict(FLEX)) == FLEX
    assert config_to_dict(FLEX)["hda"]["flexible"]["enabled"] is True
    assert set(flexible_fields()) == {f"hda.flexible.{k}"
                                      for k in config_to_dict(FLEX)["hda"]["flexible"]}
    p = tmp_path / "f.toml"
    p.write_text("[hda.flexible]\nenabled = true\nrotation_freq_hz = 600.0\n")
    assert load_config(p).hda.flexible.rotation_freq_hz == 600.0


@pytest.mark.parametrize("over,field", [
    ({"hda.flexible.enabled": 1}, "hda.flexible.enabled"),
    ({"hda.flexible.bogus": 1.0}, "hda.flexible.bogus"),
    ({"hda.flexible.carries": "disks"}, "hda.flexible.carries"),
    ({"hda.flexible.rotation_damping_ratio": 1.5}, "hda.flexible.rotation_damping_ratio"),
    ({"hda.flexible.enabled": True, "hda.flexible.inertia_kg_m2": 8e-4},
     "hda.flexible.inertia_kg_m2"),
    ({"hda.flexible.enabled": True, "hda.flexible.translation_freq_hz": 400.0},
     "hda.flexible.translation_freq_hz"),
])
def test_bad_values_name_the_field(over, field):
    with pytest.raises(ConfigError) as info:
        with_overrides(RIGID, over)
    assert info.value.field == field


# -- the MJCF realises the analytic matrices --------------------------------------------
@pytest.mark.parametrize("cfg", [FLEX, SENSORS], ids=["arm", "sensors"])
def test_mujoco_mass_and_springs_are_the_analytic_ones(cfg):
    m = build_model(cfg, frame="rigid", scene=False)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.dof_jntid[i]))
             for i in range(m.nv)]
    q = [names.index(n) for n in ("hda_x", "hda_y", "hda_theta") + FLEX_JOINTS]
    a = names.index("arm_hinge")
    # Schur complement over the arm: the arm's own inertia leaves with its DOF
    schur = full[np.ix_(q, q)] - np.outer(full[q, a], full[a, q]) / full[a, a]
    M, _, K = flexible_matrices(cfg.hda, cfg.hda.flexible_joints)
    assert_allclose(schur, M, rtol=1e-10, atol=1e-14)
    assert_allclose(full[a, a], cfg.actuator.inertia_kg_m2, rtol=1e-12)
    # springs: the flexible joints' stiffness is the solved k_t, k_t, k_r
    kt, kr, _, _ = cfg.hda.flexible_joints
    for name, k in zip(FLEX_JOINTS, (kt, kt, kr), strict=True):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert np.atleast_1d(m.jnt_stiffness[j])[0] == k
    assert_allclose(np.diag(K)[3:], [kt, kt, kr], rtol=0)
    body = {"arm": "hda_core" if cfg.hda.flexible.carries == "arm" else "hda",
            "accel_a": "hda" if cfg.hda.flexible.carries == "arm" else "hda_core"}
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.body_parentid[
        mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "arm")])) == body["arm"]
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "accel_a")
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.site_bodyid[sid])) \
        == body["accel_a"]
    # the split keeps the HDA's mass and CoM
    s = flexible_split(cfg.hda)
    assert_allclose(s.base.mass_kg + s.core.mass_kg, cfg.hda.mass_kg, rtol=1e-14)
    com = (s.base.mass_kg * s.base.com_m + s.core.mass_kg * s.core.com_m) / cfg.hda.mass_kg
    assert_allclose(com, [cfg.hda.com_x_m, cfg.hda.com_y_m], rtol=1e-12)


# -- modes -----------------------------------------------------------------------------
@pytest.mark.parametrize("cfg", [FLEX, SENSORS], ids=["arm", "sensors"])
def test_modes_mujoco_vs_analytic_and_at_the_configured_frequencies(cfg):
    res = compare_modes(cfg)
    assert res.n_analytic == res.n_mujoco == 6
    # RK4 at h = 10 us: (w h)^4-sized errors, ~1e-6 at 1700 Hz
    assert res.passed(5e-6, 5e-6)
    flex = [md for md in hda_modes(cfg) if md.group == "flexible"]
    rot = [md for md in flex if md.kind == "rotation"]
    trans = [md for md in flex if md.kind == "translation"]
    assert len(rot) == 1 and len(trans) == 2
    assert_allclose([rot[0].damped_freq_hz, rot[0].damping_ratio], [540.0, 0.02], rtol=1e-9)
    assert_allclose(np.mean([md.damped_freq_hz for md in trans]), 1700.0, rtol=1e-9)
    assert_allclose(np.mean([md.damping_ratio for md in trans]), 0.02, rtol=1e-9)
    assert all(1600.0 < md.damped_freq_hz < 1800.0 for md in trans)
    # the mount modes hardly move (same total mass and inertia)
    mounts = [md.natural_freq_hz for md in hda_modes(cfg) if md.group == "mount"]
    assert_allclose(mounts, [md.natural_freq_hz for md in hda_modes(RIGID)], rtol=5e-3)


# -- FRFs and closed loop --------------------------------------------------------------
def test_frf_frame_x_to_accelerometers_and_track_error():
    res = frame_frf(FLEX, [100.0, 540.0, 1000.0, 1700.0], axis="x")
    assert res.outputs == ("x_dd", "y_dd", "theta_dd", "core_theta_dd", "Xe")
    assert np.all(res.max_error_db <= 0.5) and np.all(res.max_error_deg <= 3.0)
    # the rotational mode shows in both the sensed acceleration and the track error:
    # at 540 Hz each is over 10 times the rigid drive's (analytic, independent of MuJoCo)
    from adcs_mj.analytic import PLANT_OUTPUTS, freqresp, hda_transfer_matrix

    f = res.freqs_hz[1:2]
    rigid_th = abs(hda_transfer_matrix(RIGID, f, outputs=("theta_dd",))[0, 0, 0])
    p = plant_matrices(RIGID)
    i = PLANT_OUTPUTS.index("Xe")
    rigid_xe = abs(freqresp(p.A, p.Bd[:, :1], p.C[i:i + 1], p.Dd[i:i + 1, :1],
                            2j * np.pi * f)[0, 0, 0])
    assert abs(res.mujoco[1, 2]) > 10 * rigid_th
    assert abs(res.mujoco[1, 4]) > 10 * rigid_xe


def test_closed_loop_near_the_flexible_mode():
    c = closed_loop_case(FLEX, ClosedLoopCase("x", 540.0, 0.5, "opt"))
    assert not c.saturated and c.rel_error < 0.02
    # independent of the validation code: the sampled loop itself
    ref = abs(sampled_track_error_response(FLEX, FLEX.l_opt, "none", [540.0])[0])
    assert_allclose(c.analytic_tracks, ref * c.amp_si, rtol=1e-12)
    assert_allclose(c.mujoco_tracks, ref * c.amp_si, rtol=0.02)


@pytest.mark.parametrize("field,value,allowed", [
    ("mass_kg", 0.0, "a finite number > 0"),
    ("translation_freq_hz", -1.0, "a finite number > 0"),
    ("rotation_damping_ratio", 1.0, "a number in the open interval (0, 1)"),
])
def test_flexible_ranges(field, value, allowed):
    with pytest.raises(ConfigError) as info:
        config_from_dict({"hda": {"flexible": {field: value}}})
    assert (info.value.field, info.value.allowed) == (f"hda.flexible.{field}", allowed)
