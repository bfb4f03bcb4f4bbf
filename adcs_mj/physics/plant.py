"""A thin physics wrapper around the drive model: named read-outs, commands, linearisation.

:class:`DrivePlant` resolves every name to an address once (dm_control style), so that
a servo loop can read ``plant.data.qpos[plant.arm_qpos_adr]`` or
``plant.data.sensordata[plant.accel_a_adr]`` directly, and offers readable accessors
for everything else. It knows nothing about controllers.

Signs and frames: ``phi`` (``arm_hinge``) is the arm angle relative to the HDA;
``theta`` (``hda_theta``) the HDA angle relative to the frame; the frame angle is
``frame_theta``. The HDA's inertial angle is ``theta_s + theta`` and the arm's
``psi = theta_s + theta + phi``. The accelerometers measure along the site x axis, which
is perpendicular to the line from ``accel_b`` to ``accel_a`` and turned +90 degrees from
it, so that ``(a_A - a_B) / s`` is the HDA's inertial angular acceleration (positive
counter-clockwise about +z) with every centripetal term cancelled.

Timing (see ``docs/timing.md``): MuJoCo evaluates acceleration sensors inside
``mj_step`` before integrating, so after :meth:`DrivePlant.step` they hold the
acceleration one physics step before :attr:`DrivePlant.time_s`; the run kernel
therefore ends every servo period on an ``mj_forward``, which gives the readings at
the sample instant itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import mujoco
import numpy as np

from adcs_mj.accel_pair import angular_acceleration
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError, SimulationDiverged
from adcs_mj.physics.model import (
    FRAME_ACTUATORS,
    FRAME_JOINTS,
    FRAME_MODES,
    HAMMER_ACTUATORS,
    build_model,
)

__all__ = [
    "DrivePlant",
    "Linearization",
    "Mode",
    "IMPULSE_AXES",
    "hammer_direction",
    "linearize",
    "modes_from_linearization",
    "warning_counts",
]

#: Axes accepted by :meth:`DrivePlant.apply_hda_impulse`.
IMPULSE_AXES = ("x", "y", "theta")

_HDA_JOINTS = ("hda_x", "hda_y", "hda_theta")


def hammer_direction(axis: str, at: Sequence[float] = (0.0, 0.0)) -> tuple[float, float, float]:
    """The hammer motors' controls ``(fx, fy, tz)`` per unit force of a tap.

    A force along the HDA's ``x`` (or ``y``) at the point ``at = (X, Y)`` is the same force
    at the mount centre plus the torque ``tz = X fy - Y fx``; ``theta`` is a pure torque.

    Parameters
    ----------
    axis : {"x", "y", "theta"}
    at : (float, float)
        Point of application in HDA coordinates relative to the mount centre, m
        (ignored for ``theta``).

    Returns
    -------
    tuple of float
        ``(fx, fy, tz)`` per N (x, y: N, N, N m) or per N m (theta).

    Raises
    ------
    ScenarioError
        If the axis is unknown or ``at`` is not a finite point.
    """
    if axis not in IMPULSE_AXES:
        raise ScenarioError("axis", axis, f"one of {list(IMPULSE_AXES)}")
    if len(at) != 2 or not all(math.isfinite(v) for v in at):
        raise ScenarioError("at", tuple(at), "a finite point (x, y) in metres")
    x, y = float(at[0]), float(at[1])
    if axis == "x":
        return (1.0, 0.0, -y)
    if axis == "y":
        return (0.0, 1.0, x)
    return (0.0, 0.0, 1.0)


def warning_counts(d: mujoco.MjData) -> list[tuple[str, int]]:
    """MuJoCo's warnings ``d`` has counted: ``[(name, count), ...]`` (empty when healthy)."""
    return [(mujoco.mjtWarning(i).name, int(w.number))
            for i, w in enumerate(d.warning) if w.number > 0]


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        raise ValueError(f"the drive model has no {obj.name[5:].lower()} named {name!r}")
    return i


class DrivePlant:
    """The simulated drive: an ``MjModel``, its ``MjData`` and named read-outs.

    Parameters
    ----------
    cfg : DriveConfig
        The drive to build (see :func:`adcs_mj.physics.model.build_model`).
    frame : {"rigid", "mounted"}
        Supporting frame welded to the world, or free in the plane and driven by forces.
    scene : bool
        Build from ``scene.xml`` (cameras, lights; for rendering) or ``drive.xml``.
    hammer : bool
        Keep the hammer motors (finite-contact taps; see
        :func:`adcs_mj.physics.model.build_spec`).

    Attributes
    ----------
    model : mujoco.MjModel
    data : mujoco.MjData
    cfg : DriveConfig or None
        The configuration the model was built from (``None`` from :meth:`from_model`).
    frame_mode : str
        ``"rigid"`` or ``"mounted"``.
    arm_qpos_adr, arm_dof_adr : int
        Addresses of ``arm_hinge`` in ``qpos`` and in ``qvel``/``qacc``.
    hda_qpos_adr, hda_dof_adr : tuple of int
        Addresses of ``hda_x``, ``hda_y``, ``hda_theta``.
    frame_qpos_adr, frame_dof_adr : tuple of int
        Addresses of ``frame_x``, ``frame_y``, ``frame_theta`` (empty when rigid).
    vcm_ctrl_adr : int
        Index of the VCM actuator in ``ctrl`` (coil current, A).
    frame_ctrl_adr : tuple of int
        Indices of ``frame_fx``, ``frame_fy``, ``frame_tz`` in ``ctrl`` (empty when rigid).
    hammer_ctrl_adr : tuple of int
        Indices of ``hammer_fx``, ``hammer_fy``, ``hammer_tz`` in ``ctrl`` (empty when the
        model was built without them).
    accel_a_adr, accel_b_adr : int
        ``sensordata`` index of each accelerometer's measuring (site x) component, m/s^2.
    frame_acc_adr, frame_angacc_adr : int
        First ``sensordata`` index of the frame's world linear and angular acceleration
        (3 components each: m/s^2, rad/s^2).
    arm_angle_sensor_adr, arm_velocity_sensor_adr : int
        ``sensordata`` indices of the arm angle (rad) and velocity (rad/s) sensors.
    separation_m : float
        Distance between the two accelerometer sites, m: ``cfg.sensor.separation_m``
        (the model's sites are checked to be that far apart; the sites' distance for a
        plant :meth:`from_model` without a configuration).
    hda_body_id, rest_key_id : int
        Id of the body ``hda`` and of the keyframe ``rest``.
    """

    def __init__(self, cfg: DriveConfig, *, frame: str = "rigid", scene: bool = True,
                 hammer: bool = True):
        self._bind(build_model(cfg, frame=frame, scene=scene, hammer=hammer), cfg)

    @classmethod
    def from_model(cls, model: mujoco.MjModel, cfg: DriveConfig | None = None) -> DrivePlant:
        """Wrap an already built drive model; the frame mode is read from its joints.

        ``cfg``, the configuration the model was built from, gives the accelerometers'
        separation (without it, the sites' distance in the model)."""
        plant = cls.__new__(cls)
        plant._bind(model, cfg)
        return plant

    def _bind(self, model: mujoco.MjModel, cfg: DriveConfig | None) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.cfg = cfg
        J, A, S, B = (mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR,
                      mujoco.mjtObj.mjOBJ_SENSOR, mujoco.mjtObj.mjOBJ_BODY)
        mounted = mujoco.mj_name2id(model, J, FRAME_JOINTS[0]) >= 0
        self.frame_mode = FRAME_MODES[1] if mounted else FRAME_MODES[0]

        def joint_adr(names):
            ids = [_id(model, J, n) for n in names]
            return (tuple(int(model.jnt_qposadr[i]) for i in ids),
                    tuple(int(model.jnt_dofadr[i]) for i in ids))

        (self.arm_qpos_adr,), (self.arm_dof_adr,) = joint_adr(("arm_hinge",))
        self.hda_qpos_adr, self.hda_dof_adr = joint_adr(_HDA_JOINTS)
        self.frame_qpos_adr, self.frame_dof_adr = joint_adr(FRAME_JOINTS if mounted else ())
        self.vcm_ctrl_adr = _id(model, A, "vcm")
        self.frame_ctrl_adr = tuple(_id(model, A, n) for n in FRAME_ACTUATORS) if mounted else ()
        hammer = mujoco.mj_name2id(model, A, HAMMER_ACTUATORS[0]) >= 0
        self.hammer_ctrl_adr = tuple(_id(model, A, n) for n in HAMMER_ACTUATORS) if hammer \
            else ()

        def sensor_adr(name):
            return int(model.sensor_adr[_id(model, S, name)])

        self.accel_a_adr = sensor_adr("accel_a")  # component 0 = site x = measuring axis
        self.accel_b_adr = sensor_adr("accel_b")
        self.frame_acc_adr = sensor_adr("frame_acc")
        self.frame_angacc_adr = sensor_adr("frame_angacc")
        self.arm_angle_sensor_adr = sensor_adr("arm_angle")
        self.arm_velocity_sensor_adr = sensor_adr("arm_velocity")

        site_a = _id(model, mujoco.mjtObj.mjOBJ_SITE, "accel_a")
        site_b = _id(model, mujoco.mjtObj.mjOBJ_SITE, "accel_b")
        # one source, the configuration's; the model must place the sites that far apart
        geometric = float(np.linalg.norm(model.site_pos[site_a] - model.site_pos[site_b]))
        self.separation_m = geometric if cfg is None else float(cfg.sensor.separation_m)
        if not math.isclose(geometric, self.separation_m, rel_tol=1e-9):
            raise ScenarioError("sensor.separation_m", self.separation_m,
                                f"the model's accelerometer sites' distance ({geometric:g} m)")
        self.hda_body_id = _id(model, B, "hda")
        self.rest_key_id = _id(model, mujoco.mjtObj.mjOBJ_KEY, "rest")
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self.reset()

    # ------------------------------------------------------------------ stepping
    def reset(self) -> None:
        """Reset to the keyframe ``rest`` and run ``mj_forward`` so sensors are valid at t = 0."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.rest_key_id)
        mujoco.mj_forward(self.model, self.data)

    def step(self, nstep: int = 1) -> None:
        """Advance ``nstep`` physics steps with the current controls held."""
        mujoco.mj_step(self.model, self.data, nstep=nstep)

    # ------------------------------------------------------------------ read-outs
    @property
    def time_s(self) -> float:
        """Simulated time, s."""
        return float(self.data.time)

    @property
    def timestep_s(self) -> float:
        """Physics timestep, s."""
        return float(self.model.opt.timestep)

    @property
    def arm_angle_rad(self) -> float:
        """Arm angle phi relative to the HDA, rad."""
        return float(self.data.qpos[self.arm_qpos_adr])

    @property
    def arm_velocity_rad_s(self) -> float:
        """Arm angular velocity relative to the HDA, rad/s."""
        return float(self.data.qvel[self.arm_dof_adr])

    def frame_position(self) -> np.ndarray:
        """Frame pose ``(xs, ys, thetas)`` in the world (m, m, rad); zeros when rigid."""
        if not self.frame_qpos_adr:
            return np.zeros(3)
        return self.data.qpos[list(self.frame_qpos_adr)].copy()

    def frame_velocity(self) -> np.ndarray:
        """Frame velocity ``(xs_d, ys_d, thetas_d)`` (m/s, m/s, rad/s); zeros when rigid."""
        if not self.frame_dof_adr:
            return np.zeros(3)
        return self.data.qvel[list(self.frame_dof_adr)].copy()

    def hda_position(self, *, absolute: bool = False) -> np.ndarray:
        """HDA pose ``(x, y, theta)`` of its mount-centre point (m, m, rad).

        Parameters
        ----------
        absolute : bool
            ``False``: relative to the frame (the mount deflection, in frame axes).
            ``True``: in the world, ``(xs, ys) + R(thetas) (x, y)`` and ``thetas + theta``.
            Computed from ``qpos``, so it belongs to :attr:`time_s` (``data.xpos`` after
            ``mj_step`` still holds the previous step's kinematics).
        """
        rel = self.data.qpos[list(self.hda_qpos_adr)].copy()
        if not absolute or not self.frame_qpos_adr:
            return rel
        xs, ys, ts = self.frame_position()
        c, s = math.cos(ts), math.sin(ts)
        return np.array([xs + c * rel[0] - s * rel[1], ys + s * rel[0] + c * rel[1], ts + rel[2]])

    def hda_velocity(self) -> np.ndarray:
        """HDA velocity ``(x_d, y_d, theta_d)`` relative to the frame (m/s, m/s, rad/s)."""
        return self.data.qvel[list(self.hda_dof_adr)].copy()

    def accel_tangential(self) -> tuple[float, float]:
        """Readings ``(a_A, a_B)`` of the two accelerometers along their measuring axis, m/s^2."""
        sd = self.data.sensordata
        return float(sd[self.accel_a_adr]), float(sd[self.accel_b_adr])

    def hda_angular_accel_sensed(self) -> float:
        """HDA inertial angular acceleration from the accelerometer pair, rad/s^2.

        ``(a_A - a_B) / separation``; positive for counter-clockwise acceleration about +z.
        """
        sd = self.data.sensordata
        return float(angular_acceleration(sd[self.accel_a_adr], sd[self.accel_b_adr],
                                          self.separation_m))

    def frame_accel_sensed(self) -> np.ndarray:
        """Frame acceleration ``(xs_dd, ys_dd, thetas_dd)`` from the frame sensors.

        World axes at the mount centre, m/s^2 and rad/s^2 (zeros when rigid).
        """
        sd = self.data.sensordata
        a, w = self.frame_acc_adr, self.frame_angacc_adr
        return np.array([sd[a], sd[a + 1], sd[w + 2]])

    # ------------------------------------------------------------------ commands
    def set_coil_current(self, i_a: float) -> None:
        """Command the VCM coil current, A (MuJoCo clamps it to the actuator's ctrlrange)."""
        if not math.isfinite(i_a):
            raise ValueError(f"coil current must be a finite number of amperes, got {i_a!r}")
        self.data.ctrl[self.vcm_ctrl_adr] = i_a

    def set_frame_force(self, fx: float, fy: float, tz: float) -> None:
        """Push the mounted frame at the mount centre: forces in N (world x, y), torque in N m.

        Raises
        ------
        ScenarioError
            If the frame is rigid (welded to the world, it has no motors).
        """
        if not self.frame_ctrl_adr:
            raise ScenarioError(
                "frame", self.frame_mode,
                "'mounted' to drive the frame with forces (a rigid frame is welded to the world)",
            )
        values = (fx, fy, tz)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"frame force (fx, fy, tz) must be finite, got {values!r}")
        self.data.ctrl[list(self.frame_ctrl_adr)] = values

    def set_hammer_force(self, fx: float, fy: float, tz: float) -> None:
        """Push the HDA at its mount centre: forces in N along the HDA's x and y, torque in N m.

        Held like every control until changed (a finite-contact tap sets it per sample;
        see :func:`hammer_direction` for a force at another point).

        Raises
        ------
        ScenarioError
            If the model was built without the hammer motors.
        """
        if not self.hammer_ctrl_adr:
            raise ScenarioError("hammer", False, "a plant built with hammer=True to push "
                                "the HDA with the hammer motors")
        values = (fx, fy, tz)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"hammer force (fx, fy, tz) must be finite, got {values!r}")
        self.data.ctrl[list(self.hammer_ctrl_adr)] = values

    def apply_hda_impulse(self, impulse: float, axis: str,
                          at: Sequence[float] = (0.0, 0.0)) -> np.ndarray:
        """Hammer tap on the HDA: an exact impulse, ``qvel += M^-1 J^T p``.

        Parameters
        ----------
        impulse : float
            N s along world ``x`` or ``y``, or N m s about z for ``theta``.
        axis : {"x", "y", "theta"}
        at : (float, float)
            Point of application in HDA coordinates relative to the mount centre, m
            (ignored for ``theta``).

        Returns
        -------
        ndarray, shape (nv,)
            The velocity change added to ``qvel``.
        """
        if axis not in IMPULSE_AXES:
            raise ScenarioError("axis", axis, f"one of {list(IMPULSE_AXES)}")
        if not math.isfinite(impulse):
            raise ScenarioError("impulse", impulse, "a finite number (N s, or N m s for theta)")
        if len(at) != 2:
            raise ScenarioError("at", tuple(at), "a point (x, y) in metres")
        m, d = self.model, self.data
        # Position-dependent quantities only: sensors and qacc stay as the last step left them.
        mujoco.mj_fwdPosition(m, d)
        body = self.hda_body_id
        point = d.xpos[body] + d.xmat[body].reshape(3, 3) @ np.array([at[0], at[1], 0.0])
        mujoco.mj_jac(m, d, self._jacp, self._jacr, point, body)
        row = self._jacr[2] if axis == "theta" else self._jacp[IMPULSE_AXES.index(axis)]
        dv = np.zeros((1, m.nv))
        mujoco.mj_solveM(m, d, dv, (row * impulse).reshape(1, -1))
        d.qvel += dv[0]
        return dv[0].copy()

    # ------------------------------------------------------------------ health
    def warnings(self) -> list[tuple[str, int]]:
        """MuJoCo warnings raised so far: ``[(name, count), ...]`` (empty when healthy)."""
        return warning_counts(self.data)

    def check_warnings(self) -> None:
        """Raise if MuJoCo raised any warning.

        Raises
        ------
        SimulationDiverged
            Naming every warning; MuJoCo resets the state on a bad acceleration, so the
            run is no longer valid.
        """
        found = self.warnings()
        if found:
            listed = ", ".join(f"{n} x{c}" for n, c in found)
            raise SimulationDiverged(
                self.time_s,
                f"MuJoCo warnings {listed} (non-finite or huge state: an unstable gain, "
                "too large a timestep, or a non-finite command)",
            )


class Linearization(NamedTuple):
    """Discrete-time linearisation of one physics step at the rest keyframe.

    ``dx_next = A dx + B du``, ``dy = C dx + D du`` with ``x = [dq (nv), qvel (nv)]``,
    ``u = ctrl`` and ``y = sensordata`` (evaluated at the start of the step).

    Attributes
    ----------
    A, B, C, D : ndarray
        Shapes (2 nv, 2 nv), (2 nv, nu), (nsensordata, 2 nv), (nsensordata, nu).
    timestep_s : float
        The physics step h the matrices advance by, s.
    dof_names : tuple of str
        Joint name of each DOF (the order of ``dq`` and ``qvel``).
    mass_matrix : ndarray, shape (nv, nv)
        ``M(q_rest)``, to weigh mode shapes by kinetic energy.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    timestep_s: float
    dof_names: tuple[str, ...]
    mass_matrix: np.ndarray


class Mode(NamedTuple):
    """One oscillatory mode of the linearised drive.

    Attributes
    ----------
    natural_hz : float
        ``|s| / (2 pi)``, Hz.
    damped_hz : float
        ``Im(s) / (2 pi)``, Hz.
    damping_ratio : float
        ``-Re(s) / |s|``.
    eigenvalue : complex
        Continuous-time eigenvalue ``s = log(z) / h``, rad/s.
    dominant_joint : str
        HDA joint holding the largest share of the mode's kinetic energy.
    """

    natural_hz: float
    damped_hz: float
    damping_ratio: float
    eigenvalue: complex
    dominant_joint: str


def linearize(plant: DrivePlant, *, eps: float = 1e-6, centered: bool = True) -> Linearization:
    """Finite-difference linearisation (``mjd_transitionFD``) at the keyframe ``rest``.

    Works on a private ``MjData``: the plant's state is left untouched.

    Parameters
    ----------
    plant : DrivePlant
    eps : float
        Perturbation of states and controls.
    centered : bool
        Centred differences (second-order accurate; default).

    Returns
    -------
    Linearization
    """
    m = plant.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, plant.rest_key_id)
    mujoco.mj_forward(m, d)
    nx, nu, ns = 2 * m.nv + m.na, m.nu, m.nsensordata
    A, B = np.zeros((nx, nx)), np.zeros((nx, nu))
    C, D = np.zeros((ns, nx)), np.zeros((ns, nu))
    if m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4:
        _transition_fd_rk4(m, d, eps, centered, A, B, C, D)
    else:
        mujoco.mjd_transitionFD(m, d, eps, centered, A, B, C, D)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    names = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.dof_jntid[i]))
                  for i in range(m.nv))
    return Linearization(A, B, C, D, float(m.opt.timestep), names, M)


def _transition_fd_rk4(m, d, eps, centered, A, B, C, D) -> None:
    """``mjd_transitionFD`` for RK4, which MuJoCo does not support: differences of ``mj_step``.

    Every joint of the drive is a slide or a hinge, so ``qpos`` is its own tangent space.
    """
    nv = m.nv
    x0 = np.concatenate([d.qpos, d.qvel])
    u0 = d.ctrl.copy()
    scratch = mujoco.MjData(m)

    def run(x, u):
        mujoco.mj_resetData(m, scratch)
        scratch.qpos[:], scratch.qvel[:], scratch.ctrl[:] = x[:nv], x[nv:], u
        mujoco.mj_step(m, scratch)
        # RK4 evaluates the sensors at the state the step starts from.
        return np.concatenate([scratch.qpos, scratch.qvel]), scratch.sensordata.copy()

    f0, y0 = run(x0, u0)

    def column(dx, du):
        fp, yp = run(x0 + dx, u0 + du)
        if not centered:
            return (fp - f0) / eps, (yp - y0) / eps
        fm, ym = run(x0 - dx, u0 - du)
        return (fp - fm) / (2 * eps), (yp - ym) / (2 * eps)

    for i in range(2 * nv):
        dx = np.zeros(2 * nv)
        dx[i] = eps
        A[:, i], C[:, i] = column(dx, np.zeros(m.nu))
    for j in range(m.nu):
        du = np.zeros(m.nu)
        du[j] = eps
        B[:, j], D[:, j] = column(np.zeros(2 * nv), du)


def modes_from_linearization(lin: Linearization, *, min_freq_hz: float = 1.0) -> list[Mode]:
    """Oscillatory HDA modes from the discrete-time eigenvalues ``z`` of ``lin.A``.

    Each pair of complex eigenvalues becomes ``s = log(z) / h``. Free motions (the arm
    on its frictionless bearing, a mounted frame without springs) sit at ``z = 1``; finite
    differencing splits those repeated eigenvalues by roughly ``sqrt(eps_machine / eps)``,
    so eigenvalues with ``|s| < 2 pi min_freq_hz`` are dropped.

    Returns
    -------
    list of Mode
        Sorted by natural frequency.
    """
    z, vec = np.linalg.eig(lin.A)
    s = np.log(z.astype(complex)) / lin.timestep_s
    nv = len(lin.dof_names)
    # the flexible core's joints (hda.flexible) are candidates too: they hold most of a
    # flexible mode's energy
    hda = [i for i, n in enumerate(lin.dof_names) if n in _HDA_JOINTS or n.startswith("hda_flex_")]
    diag = np.diag(lin.mass_matrix)
    modes = []
    for k in np.flatnonzero((s.imag > 0) & (np.abs(s) >= 2 * np.pi * min_freq_hz)):
        sk = complex(s[k])
        shape = vec[:nv, k]
        energy = [diag[i] * abs(shape[i]) ** 2 for i in hda]
        modes.append(Mode(abs(sk) / (2 * np.pi), sk.imag / (2 * np.pi), -sk.real / abs(sk), sk,
                          lin.dof_names[hda[int(np.argmax(energy))]]))
    return sorted(modes, key=lambda md: md.natural_hz)
