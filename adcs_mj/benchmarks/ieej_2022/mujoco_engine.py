"""The MuJoCo engine: the benchmark's rotational vibration as the base turning in MuJoCo.

The drive's base is a body on a hinge (the chassis' axis z) driven with the angular
acceleration alpha that is equivalent to the benchmark's RV for a balanced arm,
alpha = -Kp d_f / R (:mod:`.adcs`); its torque is ``I_base alpha``, and the base is
``BASE_INERTIA`` kg m^2 so that the coil's reaction (< 1e-8 of it) leaves alpha as
prescribed. The arm is a balanced body on its pivot hinge on the base, of inertia
``ARM_INERTIA`` with the torque constant ``Kp J / R`` per unit input, so that its
rigid-body response is the benchmark's: R theta'' = Kp (u + d_f) with theta the arm's
angle relative to the base. An accelerometer pair sits on the base at +-s/2 from its
axis (MuJoCo ``accelerometer`` sensors, tangential axis).

The arm's resonances are a linear modal filter driven by the arm's motion relative to
the base (its relative angular acceleration, R theta'' / Kp, the equivalent input
u + d_f): so the RV passes through the same resonances as the coil's torque, as in
the benchmark. Fifteen modes up to 45 kHz as MuJoCo degrees of freedom would need a
physics step well below 1/(45 kHz) and residues of both signs that no set of positive
masses realises; the filter is exact (ZOH of the modal table over each Tsc step, the
linear engine's). The PZT stage, the fan vibration and the run-out stay linear.

Per servo period the controllers run on the sampled position; then MuJoCo steps
through the period, ``mj_step(m, d, nstep=substeps)`` per Tsc with ``d.ctrl`` written
between the calls: the coil's held input (changed at each multirate output) and the
base's torque for that Tsc.
"""

from __future__ import annotations

import numpy as np

from adcs_mj.errors import OptionError, SimulationDiverged

from .adcs import ARM_LENGTH_M, adcs_gain, base_acceleration, sensor_config
from .engine import LinearRun
from .plants import FastPlant
from .score import CaseResult, case_plants, disturbances, score_window

__all__ = ["BASE_INERTIA", "ARM_INERTIA", "build_model", "run_case_mujoco",
           "INTEGRATORS"]

#: The base's moment of inertia about its hinge, kg m^2 (large: alpha is prescribed).
BASE_INERTIA = 1.0e3
#: The arm's moment of inertia about its pivot, kg m^2 (a 3.5-inch drive's arm).
ARM_INERTIA = 1.0e-5
#: Pivot's distance from the base's axis, m.
PIVOT_OFFSET_M = 0.03
#: Integrators offered (MuJoCo's names).
INTEGRATORS = ("RK4", "Euler")


def _xml(drive, timestep: float, separation: float, integrator: str) -> str:
    kp = drive.actuator_modes[0].residue
    gear = kp * ARM_INERTIA / ARM_LENGTH_M  # N m per unit input: R theta'' = Kp u
    s2 = 0.5 * separation
    ib, ja = repr(BASE_INERTIA), repr(ARM_INERTIA)
    return f"""
<mujoco model="ieej_2022_rv">
  <option timestep="{timestep!r}" gravity="0 0 0" integrator="{integrator}">
    <flag contact="disable" constraint="disable"/>
  </option>
  <worldbody>
    <body name="base">
      <joint name="base_hinge" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="10" diaginertia="{ib} {ib} {ib}"/>
      <site name="accel_a" pos="{s2!r} 0 0"/>
      <site name="accel_b" pos="{-s2!r} 0 0"/>
      <body name="arm" pos="{PIVOT_OFFSET_M!r} 0 0">
        <joint name="pivot" type="hinge" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="1e-3" diaginertia="{ja} {ja} {ja}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="base_torque" joint="base_hinge" gear="1" ctrllimited="false"/>
    <motor name="coil" joint="pivot" gear="{gear!r}" ctrllimited="false"/>
  </actuator>
  <sensor>
    <accelerometer name="acc_a" site="accel_a"/>
    <accelerometer name="acc_b" site="accel_b"/>
  </sensor>
</mujoco>
"""


def build_model(drive, timestep: float, *, separation_m: float = 0.05,
                integrator: str = "RK4"):
    """The base-and-arm model (``mujoco.MjModel``) at physics step ``timestep`` s."""
    import mujoco

    if integrator not in INTEGRATORS:
        raise OptionError("integrator", integrator, f"one of {list(INTEGRATORS)}")
    spec = mujoco.MjSpec.from_string(_xml(drive, timestep, separation_m, integrator))
    return spec.compile()


def run_case_mujoco(drive, case_number: int, servo, *, adcs: str = "off",
                    substeps: int = 1, integrator: str = "RK4", sensor=None) -> CaseResult:
    """Score one case with the RV as the base's rotation in MuJoCo.

    Parameters
    ----------
    drive : BenchmarkDrive
    case_number : int
    servo : StateSpaceServo
    adcs : {"off", "ideal", "accelerometer"}
        ``ideal``: L alpha with the base's true angular acceleration at the sample;
        ``accelerometer``: the MuJoCo pair through the sensor chain (:mod:`.adcs`).
    substeps : int
        Physics steps per Tsc (the physics step is Tsc / substeps).
    integrator : {"RK4", "Euler"}
    sensor : DriveConfig, optional
        The accelerometer sheet (default: :func:`.adcs.sensor_config`).

    Returns
    -------
    CaseResult
        Same summary keys as :func:`.score.run_case`; ``rv_only`` is the linear
        engine's RV component replaced by this engine's (the fan and run-out are linear
        and add by superposition).
    """
    import mujoco

    from .engine import ClosedLoop, Excitation, simulate_linear

    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise OptionError("substeps", substeps, "an integer >= 1")
    case = drive.case(case_number)
    dist = disturbances(drive)
    tables = case_plants(drive, case)
    M = drive.plant_substeps
    hold = M // drive.multirate_factor
    dt = drive.fast_period_s
    kp = tables["vcm"][0].residue
    res_modes = tuple(m for m in tables["vcm"][1:])
    res = FastPlant.from_modes(res_modes, dt, M, hold)
    Phi_r, _, W_r = res.lifted()
    plants = {"vcm": FastPlant.from_modes(tables["vcm"], dt, M, hold),
              "pzt": FastPlant.from_modes(tables["pzt"], dt, M, hold)}
    loop = ClosedLoop(servo, plants, drive.servo_period_s)  # controller maps, PZT's map
    radius = loop.spectral_radius()
    if radius >= 1.0:
        from .score import unstable_result

        return unstable_result(drive, case.case, radius)
    n_fast = dist.n_fast
    K = -(-n_fast // M)
    alpha = np.zeros(K * M)
    alpha[:n_fast] = base_acceleration(drive, dist.rv[:n_fast])
    cfg = sensor_config(drive) if sensor is None else sensor
    model = build_model(drive, dt / substeps, separation_m=cfg.sensor.separation_m,
                        integrator=integrator)
    data = mujoco.MjData(model)
    qpos, qvel, dctrl = data.qpos, data.qvel, data.ctrl  # live views of MuJoCo's data
    chan = None
    if adcs == "accelerometer":
        from adcs_mj.physics.sensors import AccelerometerChannel, angular_acceleration

        chan = AccelerometerChannel(cfg, 0)
    elif adcs not in ("off", "ideal"):
        raise OptionError("adcs", adcs, "one of ['off', 'ideal', 'accelerometer']")
    gain = adcs_gain(drive)
    sep = cfg.sensor.separation_m

    # controller blocks of the loop's state: everything but the plants
    ctrl_rows = np.concatenate([np.arange(loop.n)[sl] for key, sl in loop.slices.items()
                                if not key.startswith("P_")])
    Phi_c = loop.Phi[np.ix_(ctrl_rows, ctrl_rows)]
    g_c = loop.g[ctrl_rows]
    # the controllers' response to the sampled error: e enters through g (r = e + y)
    held_v = loop.held["vcm"][:, np.r_[ctrl_rows, loop.n]]
    held_p = loop.held["pzt"][:, np.r_[ctrl_rows, loop.n]]
    Phi_p, G_p, _ = plants["pzt"].lifted()
    c_res, c_pzt = res.C[0], plants["pzt"].C[0]

    nr, npz, mr = res.order, plants["pzt"].order, drive.multirate_factor
    E = np.empty(K)
    Uv = np.empty((K, mr))
    Up = np.empty((K, mr))
    theta = np.empty((K, M))  # the arm's relative angle at every Tsc, from MuJoCo
    dp_s = np.zeros(K * M)
    dp_s[:n_fast] = dist.fan_m[:n_fast]
    dp_s = dp_s.reshape(K, M)[:, 0]
    rro = np.resize(dist.rro_m, K)
    base_torque = BASE_INERTIA * alpha
    base_ctrl = base_torque.reshape(K, M)
    nc = len(ctrl_rows)
    # one matrix per period for the controllers: [u_vcm, u_pzt, next states] from
    # z = [controller states, e]
    S = np.vstack([held_v, held_p, np.hstack([Phi_c, g_c[:, None]])])
    z = np.zeros(nc + 1)
    # the resonances' input over a period from the arm's velocities at its Tsc instants
    # (the equivalent input u + d_f = R dtheta/dt / (Kp Tsc) per step, exact under RK4)
    diff = np.zeros((M, M + 1))
    diff[np.arange(M), np.arange(M)] = -1.0
    diff[np.arange(M), np.arange(1, M + 1)] = 1.0
    scale = ARM_LENGTH_M / (kp * dt)
    # the linear filters together, x_f = [resonances, PZT], driven by [velocities, u_pzt]
    A_f = np.zeros((nr + npz, nr + npz))
    A_f[:nr, :nr], A_f[nr:, nr:] = Phi_r, Phi_p
    B_f = np.zeros((nr + npz, M + 1 + mr))
    B_f[:nr, :M + 1], B_f[nr:, M + 1:] = scale * (W_r @ diff), G_p
    c_f = np.concatenate([c_res, c_pzt])
    xf = np.zeros(nr + npz)
    Xf = np.empty((K, nr + npz))
    drive_in = np.zeros(M + 1 + mr)  # [velocities at the period's Tsc instants, u_pzt]
    V = np.empty((K, M + 1))
    step = mujoco.mj_step
    th, vel0 = 0.0, 0.0
    for k in range(K):
        Xf[k] = xf
        e = rro[k] - (ARM_LENGTH_M * th + c_f @ xf + dp_s[k])
        z[nc] = e
        out = S @ z
        uv, up = out[:mr], out[mr:2 * mr]
        z[:nc] = out[2 * mr:]
        bt = base_ctrl[k]
        ff = 0.0
        if adcs == "ideal":
            ff = gain * alpha[k * M]
        elif chan is not None:
            dctrl[0] = bt[0]
            mujoco.mj_forward(model, data)  # the sensors at the sample, after the controls
            sd = data.sensordata  # site y: the tangential (sensing) axis; x: radial
            if k == 0:
                chan.reset(sd[1], sd[4], sd[0], sd[3])
            else:
                chan.push(sd[1], sd[4], sd[0], sd[3])
            ma, mb = chan.measure()
            ff = gain * angular_acceleration(ma, mb, sep)
        Uv[k], Up[k] = uv, up
        E[k] = e
        coil = (uv + ff).tolist()
        v = V[k]
        v[0] = vel0
        row = theta[k]
        row[0] = th
        for j in range(M):  # one Tsc per call: the base's torque changes every Tsc
            if j % hold == 0:
                dctrl[1] = coil[j // hold]
            dctrl[0] = bt[j]
            step(model, data, substeps)
            v[j + 1] = qvel[1]
            if j + 1 < M:
                row[j + 1] = qpos[1]
        th, vel0 = qpos[1], v[M]
        drive_in[:M + 1] = v
        drive_in[M + 1:] = up
        xf = A_f @ xf + B_f @ drive_in
        if not np.isfinite(th):
            raise SimulationDiverged(k * drive.servo_period_s,
                                     "the arm's angle is not finite (an unstable loop)")
    Wv = scale * (V @ diff.T)  # the equivalent input per Tsc, (K, M)
    Xr, Xp = Xf[:, :nr], Xf[:, nr:]
    # fast-rate head position: the arm's rigid motion is MuJoCo's; the resonances and
    # the PZT are the linear filters of their inputs
    y_vcm = ARM_LENGTH_M * theta.ravel() + res.outputs(Xr, Wv)
    y_pzt = plants["pzt"].outputs(Xp, np.repeat(Up, hold, axis=1))
    total_y = (y_vcm + y_pzt)[:n_fast] + dist.fan_m[:n_fast]
    # the RV alone: MuJoCo's RV response minus nothing (superposition with the linear
    # engine's fan and run-out components, whose loop is the same)
    lin = simulate_linear(loop, n_fast, {"fan": Excitation(head_m=dist.fan_m),
                                         "rro": Excitation(rro_m=dist.rro_m)})
    rv_y = total_y - lin["fan"].y_m - lin["rro"].y_m
    total = LinearRun(total_y, {"vcm": y_vcm[:n_fast], "pzt": y_pzt[:n_fast]},
                      {"vcm": np.repeat(Uv, hold, axis=1).ravel()[:n_fast],
                       "pzt": np.repeat(Up, hold, axis=1).ravel()[:n_fast]}, E)
    rv = LinearRun(rv_y, {k: v - lin["fan"].y_actuator_m[k] - lin["rro"].y_actuator_m[k]
                          for k, v in total.y_actuator_m.items()},
                   {k: v - lin["fan"].u_held[k] - lin["rro"].u_held[k]
                    for k, v in total.u_held.items()},
                   E - lin["fan"].error_m - lin["rro"].error_m)
    runs = {"total": total, "rv": rv, "fan": lin["fan"], "rro": lin["rro"]}
    w_ = score_window(drive, n_fast)

    def three_sigma(y):
        return float(3.0 * np.std(y[w_]) / drive.track_pitch_m * 100.0)

    stroke = float(np.max(np.abs(total.y_actuator_m["pzt"][w_])) * 1e9)
    summary = {
        "case": case.case,
        "three_sigma_percent_track": three_sigma(total.y_m),
        "rv_only_three_sigma_percent_track": three_sigma(rv.y_m),
        "fan_only_three_sigma_percent_track": three_sigma(lin["fan"].y_m),
        "rro_only_three_sigma_percent_track": three_sigma(lin["rro"].y_m),
        "pzt_stroke_max_nm": stroke,
        "pzt_stroke_ok": bool(stroke < drive.stroke_limit_m * 1e9),
        "stable": bool(radius < 1.0),
        "spectral_radius": radius,
        "physics_timestep_s": dt / substeps,
        "integrator": integrator,
    }
    return CaseResult(summary, runs, w_)

