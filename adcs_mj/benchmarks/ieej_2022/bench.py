"""The benchmark's costs for ``adcs-mj bench``: a linear case, and the MuJoCo engine
against the bare ``mj_step`` loop on its own model."""

from __future__ import annotations

import dataclasses
import time

__all__ = ["SCORE_KEYS", "score_bench"]

#: Keys :func:`score_bench` adds to the bench report (``None`` when not measured).
SCORE_KEYS = ("score_linear_case_s", "score_disturbances_s", "score_mujoco_ratio",
              "score_mujoco_run_s", "score_bare_mujoco_s", "score_mujoco_duration_s",
              "score_mujoco_ratio_servo_rate", "score_bare_mujoco_servo_rate_s")

#: Simulated time of the MuJoCo engine's timed run, s (the benchmark's 0.1 s lead-in
#: and two revolutions scored).
MUJOCO_DURATION_S = 0.12


def score_bench(enabled: bool = True, *, quiet: bool = True) -> dict:
    """Time one linear case (case 2, 1.1 s simulated) and the MuJoCo engine's ratio.

    ``score_linear_case_s``: wall time of :func:`.score.run_case` on case 2 with the
    disturbances already computed (``score_disturbances_s``: computing them, once per
    process). ``score_mujoco_ratio``: wall time of :func:`.mujoco_engine.run_case_mujoco`
    over ``MUJOCO_DURATION_S`` (``score_mujoco_run_s``) against the bare loop this model
    needs for the same steps, on the same model: the base's torque written every Tsc
    between ``mj_step`` calls (``score_bare_mujoco_s``); ``score_mujoco_ratio_servo_rate``
    against ``mj_step(m, d, nstep=20)`` with the controls written once per servo
    period (``score_bare_mujoco_servo_rate_s``, a loop that cannot drive the RV).
    """
    out = dict.fromkeys(SCORE_KEYS)
    if not enabled:
        return out
    import mujoco
    import numpy as np

    from adcs_mj.progress import Progress

    from .drive import load_benchmark_drive
    from .mujoco_engine import build_model, run_case_mujoco
    from .score import disturbances, run_case

    Progress("bench", quiet=quiet).log("the IEEJ 2022 benchmark: a linear case, the MuJoCo "
                                       "engine against its bare loop")
    drive = load_benchmark_drive()
    servo = drive.servo()
    t0 = time.perf_counter()
    disturbances(drive)
    out["score_disturbances_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_case(drive, 2, servo)
    out["score_linear_case_s"] = time.perf_counter() - t0
    short = dataclasses.replace(drive, duration_s=MUJOCO_DURATION_S, score_revolutions=2)
    disturbances(short)
    t0 = time.perf_counter()
    run_case_mujoco(short, 2, servo)
    out["score_mujoco_run_s"] = time.perf_counter() - t0
    model = build_model(short, short.fast_period_s)
    m_steps = short.plant_substeps
    periods = -(-(round(short.duration_s / short.fast_period_s) + 1) // m_steps)
    torque = (1e-3 * np.arange(m_steps)).tolist()
    # the bare loop this model needs: the base's torque written every Tsc, one mj_step
    data = mujoco.MjData(model)
    ctrl = data.ctrl
    step = mujoco.mj_step
    t0 = time.perf_counter()
    for _ in range(periods):
        ctrl[1] = 1e-10
        for j in range(m_steps):
            ctrl[0] = torque[j]
            step(model, data, 1)
    out["score_bare_mujoco_s"] = time.perf_counter() - t0
    # and the servo-rate loop: controls written once per period, nstep = Mr_p
    data = mujoco.MjData(model)
    t0 = time.perf_counter()
    for k in range(periods):
        data.ctrl[0] = torque[k % m_steps]
        data.ctrl[1] = 1e-10
        mujoco.mj_step(model, data, nstep=m_steps)
    out["score_bare_mujoco_servo_rate_s"] = time.perf_counter() - t0
    out["score_mujoco_ratio"] = out["score_mujoco_run_s"] / out["score_bare_mujoco_s"]
    out["score_mujoco_ratio_servo_rate"] = (out["score_mujoco_run_s"]
                                            / out["score_bare_mujoco_servo_rate_s"])
    out["score_mujoco_duration_s"] = MUJOCO_DURATION_S
    return out
