"""Snubbers (HDA travel stops) and hardening mounts (docs/snubbers.md), against closed
forms: the stop's force law, the rebound and peak penetration of a Kelvin-Voigt contact,
the static deflection beyond the gap, the cubic mount law, and the energy bookkeeping of
a 300 g shock with and without contacts; plus: everything off changes nothing, a shock
that never reaches the gap is the linear model's bit for bit, the command line, and the
batched engine."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_array_equal

from adcs_mj.analytic.hda import mass_matrix, stiffness_matrix
from adcs_mj.cli import main
from adcs_mj.config import DriveConfig, default_config, with_overrides
from adcs_mj.constants import STANDARD_GRAVITY_M_S2
from adcs_mj.physics.model import (
    SNUBBER_IMPEDANCE,
    SNUBBER_JOINTS,
    mount_split,
    physics_model,
    snubber_sensor_adr,
)
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios as S
from adcs_mj.simulation.simulator import Simulator

CFG = default_config()
ON = {"snubber.mode": "on"}
SNUB = with_overrides(CFG, ON)


def _dofs(m: mujoco.MjModel) -> list[int]:
    return [int(m.jnt_dofadr[m.joint(n).id]) for n in SNUBBER_JOINTS]


def _qadr(m: mujoco.MjModel, names) -> list[int]:
    return [int(m.jnt_qposadr[m.joint(n).id]) for n in names]


# -- off by default: the ideal drive, bit for bit -------------------------------------------
def test_everything_is_off_by_default():
    assert DriveConfig().snubber.mode == "off"
    assert DriveConfig().hardening.translation_length_m == 0.0
    assert DriveConfig().hardening.rotation_angle_rad == 0.0
    for frame in ("rigid", "mounted"):
        m = physics_model(CFG, frame)
        assert not m.jnt_limited.any() and snubber_sensor_adr(m) is None
        assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        assert not np.any(m.jnt_stiffness[_qadr(m, SNUBBER_JOINTS)] == 0)


def test_snubbers_on_make_limited_joints_and_force_sensors():
    m = physics_model(SNUB, "mounted")
    dofs = _dofs(m)
    ids = [m.joint(n).id for n in SNUBBER_JOINTS]
    assert m.jnt_limited[ids].all()
    gap = SNUB.snubber.gap_m
    assert_array_equal(m.jnt_range[ids], [[-gap, gap], [-gap, gap],
                                          [-gap / 0.1, gap / 0.1]])
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    assert len(snubber_sensor_adr(m)) == 3 and len(dofs) == 3


def test_small_shock_never_reaching_the_gap_is_the_linear_model_bit_for_bit():
    scn = S.shock("x", 5.0, 2.0, duration_s=0.04)
    off = Simulator(CFG, scn).run()
    on = Simulator(CFG, S.shock("x", 5.0, 2.0, duration_s=0.04, snubbers="on")).run()
    assert on.config.snubber.mode == "on" and off.config.snubber.mode == "off"
    assert off.metrics["hda_travel_peak_m"] < 0.8 * CFG.snubber.gap_m  # never in contact
    assert on.metrics["contact_impulse_n_s"] == 0.0
    for key in ("qpos", "pes_tracks", "current_a", "accel_a_m_s2", "accel_b_m_s2"):
        assert_array_equal(on.signals[key], off.signals[key], err_msg=key)
    assert {k: on.metrics[k] for k in off.metrics} == off.metrics


# -- the stop's force law and a contact against closed forms --------------------------------
def _contact_cfg(**extra):
    # mounts of 0.01 Hz: the HDA is a free body hitting its stop (mount forces ~1e-8 of it)
    over = {"hda.translation_freq_hz": 0.01, "hda.rotation_freq_hz": 0.01,
            "simulation.timestep_s": 1e-6, **ON}
    over.update(extra)
    return with_overrides(CFG, over)


def test_stop_force_is_the_configured_spring_damper():
    cfg = _contact_cfg()
    m = physics_model(cfg, "rigid")
    d = mujoco.MjData(m)
    ix = _dofs(m)[0]
    m_c = 1.0 / m.dof_invweight0[ix]  # the effective mass at the x stop
    k_c = cfg.snubber.stiffness_n_per_m
    c_c = 2 * cfg.snubber.damping_ratio * math.sqrt(k_c * m_c)
    sens = snubber_sensor_adr(m)
    for p, v in ((1e-4, 0.0), (2e-4, 0.3), (5e-5, -0.05)):
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qpos[_qadr(m, ["hda_x"])[0]] = cfg.snubber.gap_m + p
        d.qvel[ix] = v
        mujoco.mj_forward(m, d)
        want = k_c * p + c_c * v
        # the impedance d = 1e-4 lets the stop resist that share of the other forces too
        assert d.sensordata[sens[0]] == pytest.approx(want, rel=2 * SNUBBER_IMPEDANCE)
        assert d.qfrc_constraint[ix] == pytest.approx(-want, rel=2 * SNUBBER_IMPEDANCE)
    d.qvel[ix] = -1.0  # leaving fast: a stop never pulls
    mujoco.mj_forward(m, d)
    assert d.sensordata[sens[0]] == 0.0


def _kelvin_voigt(v0, k, c, m):
    """Peak penetration and rebound velocity of a mass m hitting a stop k, c at v0.

    p'' + 2 z w p' + w^2 p = 0 from p = 0, p' = v0; the contact ends when the force
    k p + c p' reaches 0 (it cannot pull), at w_d t_s = pi - atan2(2 z sqrt(1-z^2), 1-2z^2);
    the mass then leaves with p'(t_s).
    """
    w = math.sqrt(k / m)
    z = c / (2 * math.sqrt(k * m))
    wd = w * math.sqrt(1 - z * z)
    t_p = math.atan2(wd, z * w) / wd
    p_max = v0 / wd * math.exp(-z * w * t_p) * math.sin(wd * t_p)
    t_s = (math.pi - math.atan2(2 * z * math.sqrt(1 - z * z), 1 - 2 * z * z)) / wd
    v_out = v0 / wd * math.exp(-z * w * t_s) * (wd * math.cos(wd * t_s)
                                                - z * w * math.sin(wd * t_s))
    return p_max, v_out, t_s


@pytest.mark.parametrize("zeta", [0.0, 0.2, 0.5])
def test_rebound_and_peak_penetration_match_the_kelvin_voigt_closed_form(zeta):
    cfg = _contact_cfg(**{"snubber.damping_ratio": zeta})
    m = physics_model(cfg, "rigid")
    d = mujoco.MjData(m)
    ix = _dofs(m)[0]
    qx = _qadr(m, ["hda_x"])[0]
    # slow enough that the rotation it causes (CoM offset) stays off the rotational stop
    gap, v0 = cfg.snubber.gap_m, 0.1
    qth = _qadr(m, ["hda_theta"])[0]
    m_c = 1.0 / m.dof_invweight0[ix]
    k_c = cfg.snubber.stiffness_n_per_m
    c_c = 2 * zeta * math.sqrt(k_c * m_c)
    d.qpos[qx] = gap
    d.qvel[ix] = v0
    peak, t, theta = 0.0, 0.0, 0.0
    while True:
        mujoco.mj_step(m, d)
        t += m.opt.timestep
        peak = max(peak, d.qpos[qx] - gap)
        theta = max(theta, abs(d.qpos[qth]))
        if d.qpos[qx] < gap and d.qvel[ix] < 0:
            break
        assert t < 0.01
    p_max, v_out, _ = _kelvin_voigt(v0, k_c, c_c, m_c)
    assert theta < 0.8 * gap / cfg.snubber.lever_arm_m  # the x stop alone
    assert peak == pytest.approx(p_max, rel=2e-3)
    # free flight after t_s: the velocity on leaving the gap is that at the end of contact
    assert d.qvel[ix] == pytest.approx(v_out, rel=2e-3)
    if zeta == 0.0:
        assert -v_out / v0 == pytest.approx(1.0)  # an undamped stop returns all it took


def test_static_deflection_beyond_the_gap_under_a_constant_frame_acceleration():
    """20 g along x pushes the HDA onto its x stop and, through the CoM offset, onto its
    rotational stop: K q + diag(k_c, 0, k_c r^2)(q - stop) = -a M e_x, solved in closed form.

    In the frame's reference (rigid frame) the acceleration is the inertial force -m_b a
    at each body's CoM; a mounted frame would also turn slowly under the HDA's reaction
    torque (its inertia is finite), which tilts the load by a few 1e-4 rad in 0.4 s.
    """
    cfg = with_overrides(CFG, ON)
    m = physics_model(cfg, "rigid")
    d = mujoco.MjData(m)
    a = 20.0 * STANDARD_GRAVITY_M_S2
    for body in ("hda", "arm"):
        d.xfrc_applied[m.body(body).id, 0] = -m.body(body).mass[0] * a
    mujoco.mj_step(m, d, 40000)  # 0.4 s: every transient gone
    q = d.qpos[_qadr(m, SNUBBER_JOINTS)]
    # closed form (frame reference, HDA with arm: -a m at the CoM)
    sn = cfg.snubber
    mass, stiff = mass_matrix(cfg), stiffness_matrix(cfg)
    rhs = -a * mass[:, 0]
    kc = np.array([sn.stiffness_n_per_m, 0.0, sn.stiffness_n_per_m * sn.lever_arm_m**2])
    stops = np.array([sn.gap_m, 0.0, sn.gap_m / sn.lever_arm_m]) * np.sign(np.linalg.solve(
        stiff, rhs))
    want = np.linalg.solve(stiff + np.diag(kc), rhs + kc * stops)
    assert abs(want[0]) > sn.gap_m and abs(want[2]) > sn.gap_m / sn.lever_arm_m  # both stops
    assert q == pytest.approx(want, rel=1e-3, abs=1e-9)


# -- hardening mounts --------------------------------------------------------------------
def test_hardening_mount_follows_its_cubic_law():
    x_h, th_h = 1e-3, 4e-3
    cfg = with_overrides(CFG, {"hardening.translation_length_m": x_h,
                               "hardening.rotation_angle_rad": th_h})
    m = physics_model(cfg, "rigid")
    d = mujoco.MjData(m)
    split = mount_split(cfg)
    stiff = stiffness_matrix(cfg)
    kj = np.array(split.joint_stiffness)
    qh = np.array([x_h, x_h, th_h])
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-1, 1, 3) * np.array([3e-3, 3e-3, 1e-2])
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qpos[_qadr(m, SNUBBER_JOINTS)] = q
        mujoco.mj_forward(m, d)
        want = -(stiff @ q) - kj * q**3 / qh**2  # F = -K q - k_j q (q/q_h)^2
        got = d.qfrc_passive[_dofs(m)]
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12 * np.abs(want).max())


# -- energy bookkeeping ------------------------------------------------------------------
def _energy_balance(cfg, amp_g=300.0, pulse_s=2e-3, duration_s=0.03):
    """Work done by the frame on the HDA and arm vs their kinetic + spring energy + what
    dampers and stops absorbed, over a half-sine frame shock (servo off, arm free).

    The frame force is held over each physics step, so its work is the exact sum
    F_n (x_{n+1} - x_n); the frame body's own kinetic energy is taken out of it. The
    damper and stop powers are integrated by the trapezoid rule at h = 1 us, from
    quantities of one ``mj_forward`` at each step's state.
    """
    m = physics_model(cfg, "mounted")
    d = mujoco.MjData(m)
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    h = m.opt.timestep
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_forward(m, d)
    mujoco.mj_fullM(m, d, full)
    fx = m.actuator("frame_fx").id
    jf = m.joint("frame_x")
    fdof, fq = int(jf.dofadr[0]), int(jf.qposadr[0])
    fdofs = [int(m.joint(n).dofadr[0]) for n in ("frame_x", "frame_y", "frame_theta")]
    ms, is_ = cfg.frame.mass_kg, cfg.frame.inertia_kg_m2

    def ke_frame():
        v = d.qvel[fdofs]
        return 0.5 * ms * (v[0] ** 2 + v[1] ** 2) + 0.5 * is_ * v[2] ** 2

    def absorbed_power():
        return -(d.qfrc_damper @ d.qvel), -(d.qfrc_constraint @ d.qvel)

    e0 = d.energy.copy()
    kf0 = ke_frame()
    work = 0.0
    p_prev = absorbed_power()
    damp = stop = 0.0
    n = int(round(duration_s / h))
    amp = amp_g * STANDARD_GRAVITY_M_S2
    for k in range(n):
        t_mid = (k + 0.5) * h
        acc = amp * math.sin(math.pi * t_mid / pulse_s) if t_mid < pulse_s else 0.0
        d.ctrl[fx] = full[fdof, fdof] * acc
        x0 = d.qpos[fq]
        mujoco.mj_step(m, d)
        work += d.ctrl[fx] * (d.qpos[fq] - x0)
        mujoco.mj_forward(m, d)
        p = absorbed_power()
        damp += 0.5 * h * (p[0] + p_prev[0])
        stop += 0.5 * h * (p[1] + p_prev[1])
        p_prev = p
    kf = ke_frame()
    w_hda = work - (kf - kf0)
    kinetic = (d.energy[1] - kf) - (e0[1] - kf0)
    spring = d.energy[0] - e0[0]
    sens = snubber_sensor_adr(m)
    in_contact = sens is not None and bool(np.any(d.sensordata[sens] > 0))
    return {"work": w_hda, "kinetic": kinetic, "spring": spring, "damper": damp,
            "stop": stop, "in_contact_at_end": in_contact}


@pytest.mark.parametrize("label, over", [
    ("no contact (snubbers off)", {}),
    ("with contacts", ON),
    ("contacts and hardening mounts", {**ON, "hardening.translation_length_m": 1e-3,
                                       "hardening.rotation_angle_rad": 5e-3}),
])
def test_frame_work_equals_kinetic_plus_spring_plus_dissipated(label, over):
    cfg = with_overrides(CFG, {"simulation.timestep_s": 1e-6, **over})
    e = _energy_balance(cfg)
    total = e["kinetic"] + e["spring"] + e["damper"] + e["stop"]
    print(label, {k: round(v, 6) if isinstance(v, float) else v for k, v in e.items()},
          "relative error", (total - e["work"]) / e["work"])
    assert not e["in_contact_at_end"]  # what the stops absorbed is dissipated, not stored
    # the issue asks for 1 %; measured: 1e-8 without contacts, 6e-5 with (h = 1 us)
    assert total == pytest.approx(e["work"], rel=1e-3)
    if "snubber.mode" in over:
        assert e["stop"] > 0.1 * e["work"]  # the stops took a real share
    else:
        assert e["stop"] == 0.0


# -- the command line and the batched engine ----------------------------------------------
def test_cli_300g_shock_with_snubbers_reports_the_new_metrics(capsys):
    code = main(["simulate", "shock", "--axis", "x", "--amp", "300", "--duration-ms", "2",
                 "--snubbers", "on", "--json"])
    out = capsys.readouterr().out
    assert code in (0, None)
    rec = json.loads(out)
    for key in ("hda_travel_peak_m", "contact_impulse_n_s", "contact_angular_impulse_n_m_s",
                "pes_peak_tracks", "heads_within_write_fault", "write_fault_threshold_tracks",
                "recovery_ms"):
        assert key in rec, key
    assert rec["config"]["snubber"]["mode"] == "on"
    # the stops hold the travel to the gap plus the contact's give (~1-2 mm, not ~17 mm)
    gap = CFG.snubber.gap_m
    assert gap < rec["hda_travel_peak_m"] < 5 * gap
    # at least the HDA's momentum m dv is taken by the stops (dv = 2/pi a T)
    dv = 2 / math.pi * 300 * STANDARD_GRAVITY_M_S2 * 2e-3
    assert rec["contact_impulse_n_s"] > CFG.hda.mass_kg * dv
    assert rec["heads_within_write_fault"] is False


def test_batch_equals_single_runs_for_snubber_shocks():
    dur = 0.02
    worlds = [World(CFG, S.shock("x", 300.0, 2.0, duration_s=dur, snubbers="on"), "opt"),
              World(CFG, S.shock("x", 300.0, 2.0, duration_s=dur, snubbers="on"), 0.0),
              World(CFG, S.shock("y", 150.0, 1.0, duration_s=dur, snubbers="on"), "opt")]
    batch = BatchSimulator(worlds, threads=2).run()
    for i, w in enumerate(worlds):
        ref = Simulator(w.cfg, w.scenario, gain=w.gain).run()
        got = batch.results[i]
        assert batch.errors[i] is None
        assert sorted(got.signals) == sorted(ref.signals)
        for key, val in ref.signals.items():
            assert_array_equal(got.signals[key], val, err_msg=f"world {i}: {key}")
        assert got.metrics == ref.metrics
        assert got.metrics["contact_impulse_n_s"] > 0


def test_an_explicit_snubber_choice_makes_a_large_shock_a_result_not_a_divergence():
    res = Simulator(CFG, S.shock("x", 300.0, 2.0, duration_s=0.02, snubbers="off")).run()
    assert res.metrics["pes_peak_tracks"] > 1000  # far past the usual 100-track limit
    assert res.metrics["hda_travel_peak_m"] > 0.01  # no stops: the mounts swing ~13 mm
    assert res.metrics["contact_impulse_n_s"] == 0.0
    assert res.metrics["heads_within_write_fault"] is False
    assert S.shock("x", 300.0, 2.0).pes_limit_tracks is None  # not asked: as before
