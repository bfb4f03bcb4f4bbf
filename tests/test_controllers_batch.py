"""One DriveServo, N worlds: world i of a batched run is bit-identical to the scalar run
with world i's gain, filter and target (the sensor's noise and gain error: test_sensors.py)."""

from __future__ import annotations

import math

import numpy as np
from numpy.testing import assert_array_equal

from adcs_mj.config import DriveConfig
from adcs_mj.controllers import DriveServo, PureInertiaArm, run_reference

CFG = DriveConfig()
L = CFG.l_opt
N_SAMPLES = 2000
WORLDS = {  # five drives: seeks both ways, one on track, mixed ADCS settings
    "gain": [0.0, L, 0.5 * L, 1.2 * L, 2.0e-4],
    "filter": ["none", "lp400", "lp200", 300.0, "none"],
    "target": [0.0, 400.0, 1300.0, 2000.0, -700.0],
}
SIGNALS = ("current_a", "pes_tracks", "mode", "adcs_v", "velocity_ref_rad_s")


def _accels(n, nw):
    """Deterministic accelerometer readings (m/s^2), shape (n, nw): HDA rocking."""
    t = np.arange(n)[:, None] * CFG.servo.sample_period_s
    ph = np.arange(nw)[None, :]
    a_a = 0.3 * np.sin(2 * math.pi * 80.0 * t + ph) + 0.05 * np.cos(2 * math.pi * 510.0 * t)
    a_b = -0.2 * np.sin(2 * math.pi * 130.0 * t + 0.5 * ph)
    return a_a, a_b


def _run(servo, target, a_a, a_b, n_worlds=None):
    """Closed loop on the bare arm, fed HDA accelerations so that ADCS acts."""
    servo.reset(target_tracks=target, n_worlds=n_worlds)
    zero = 0.0 if n_worlds is None else np.zeros(n_worlds)
    arm = PureInertiaArm(CFG, phi_rad=zero, velocity_rad_s=zero)
    tgt = target if n_worlds is None else np.asarray(target, dtype=float)
    log = {k: [] for k in SIGNALS}
    for k in range(len(a_a)):
        pes = arm.pes_tracks(tgt)
        i = servo.update(pes, arm.velocity_rad_s, a_a[k], a_b[k])
        for name, val in (("current_a", i), ("pes_tracks", pes), ("mode", servo.mode),
                          ("adcs_v", servo.adcs_v),
                          ("velocity_ref_rad_s", servo.velocity_ref_rad_s)):
            log[name].append(np.copy(val))
        arm.step(i)
    return {k: np.array(v) for k, v in log.items()}


def test_batched_worlds_equal_their_scalar_runs_bit_for_bit():
    cfg = CFG
    w = WORLDS
    nw = len(w["gain"])
    a_a, a_b = _accels(N_SAMPLES, nw)
    batch = DriveServo(cfg, gain=w["gain"], filter=w["filter"])
    got = _run(batch, np.array(w["target"]), a_a, a_b, n_worlds=nw)
    assert got["current_a"].shape == (N_SAMPLES, nw)
    for i in range(nw):
        single = DriveServo(cfg, gain=w["gain"][i], filter=w["filter"][i])
        ref = _run(single, w["target"][i], a_a[:, i].tolist(), a_b[:, i].tolist())
        assert isinstance(ref["current_a"][0].item(), float)
        for name in SIGNALS:
            assert_array_equal(got[name][:, i], ref[name],
                               err_msg=f"world {i}: {name} differs from the scalar run")
    # the runs are not trivial: seeks switched to detent, ADCS acted, limits were hit
    assert np.all(got["mode"][-1] == 1.0) and np.any(got["mode"][0] == 0.0)
    assert np.all(np.abs(got["adcs_v"][:, 1:]).max(axis=0) > 0)
    assert np.abs(got["current_a"]).max() == CFG.servo.current_limit_a


def test_one_world_setting_broadcasts_over_the_batch():
    nw = 3
    servo = DriveServo(CFG, gain="opt", filter="lp400")
    run = run_reference(CFG, servo, target_tracks=np.array([100.0, 400.0, 1300.0]),
                        n_samples=600, n_worlds=nw)
    for i, tgt in enumerate((100.0, 400.0, 1300.0)):
        ref = run_reference(CFG, DriveServo(CFG, gain="opt", filter="lp400"),
                            target_tracks=tgt, n_samples=600)
        assert_array_equal(run.current_a[:, i], ref.current_a, err_msg=f"world {i}")
        assert_array_equal(run.mode[:, i], ref.mode, err_msg=f"world {i}")
