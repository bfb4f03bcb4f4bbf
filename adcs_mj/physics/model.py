"""The MuJoCo model of the drive, built from the shipped MJCF and a :class:`DriveConfig`.

``models/drive/drive.xml`` holds the mechanism (frame -> HDA -> arm) with the thesis
drive's numbers; :func:`build_spec` loads it with :class:`mujoco.MjSpec` and overwrites
every physics number from the configuration, so a changed TOML changes the simulated
drive and no number is kept twice by hand:

- inertials of the HDA body and the arm, split so that the assembly has exactly the
  analytic mass matrix :func:`adcs_mj.analytic.hda.mass_matrix` (see
  :func:`hda_body_inertial`);
- mount stiffness and damping on the joints ``hda_x``, ``hda_y``, ``hda_theta`` and the
  x-y coupling on the fixed tendon ``mount_xy`` (see :func:`mount_split`);
- VCM gear (K_t: the control is coil current in A) and ctrlrange (+-current limit);
  the hammer motors ``hammer_fx``, ``hammer_fy``, ``hammer_tz`` (force and torque on the
  HDA at its mount centre, for finite-contact taps) are kept as shipped;
- the accelerometer sites' separation; the frame's mass and inertia; timestep and
  integrator.

``frame="rigid"`` deletes the frame's three joints and motors (the frame is welded to the
world); ``frame="mounted"`` keeps them, and the frame moves under the motor forces.
"""

from __future__ import annotations

import math
from importlib import resources
from typing import NamedTuple

import mujoco
import numpy as np

from adcs_mj import config_sections
from adcs_mj.config import DriveConfig
from adcs_mj.constants import FRAME_MODES
from adcs_mj.errors import ConfigError, ScenarioError

__all__ = [
    "physics_model",
    "FRAME_MODES",
    "FRAME_JOINTS",
    "FLEX_JOINTS",
    "FRAME_ACTUATORS",
    "HAMMER_ACTUATORS",
    "MIN_MUJOCO_VERSION",
    "HDABodyInertial",
    "MountSplit",
    "hda_body_inertial",
    "mount_split",
    "build_spec",
    "build_model",
    "SNUBBER_JOINTS",
    "SNUBBER_SENSORS",
    "SNUBBER_IMPEDANCE",
    "apply_shock_mounts",
    "snubber_sensor_adr",
]

#: Joints of the supporting frame (present in "mounted" mode only).
FRAME_JOINTS = ("frame_x", "frame_y", "frame_theta")
#: Motors on the frame joints (present in "mounted" mode only).
FRAME_ACTUATORS = ("frame_fx", "frame_fy", "frame_tz")
#: Motors on the site ``hammer`` of the HDA (both frame modes): force along the HDA's x
#: and y (N) and torque about z (N m) at the mount centre -- a finite-contact hammer tap.
HAMMER_ACTUATORS = ("hammer_fx", "hammer_fy", "hammer_tz")
#: Oldest MuJoCo whose MJCF and bindings this module is written for: polynomial joint
#: stiffness/damping vectors (``stiffness="k 0 0"``), ``light type=``, ``mj_fullM(m, d, dst)``.
MIN_MUJOCO_VERSION = "4.0.0"

_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}


class HDABodyInertial(NamedTuple):
    """Inertial of the HDA body *without* the arm, about its own centre of mass.

    Attributes
    ----------
    mass_kg : float
        ``m_h = m - m_arm``, kg.
    com_m : ndarray, shape (2,)
        In-plane CoM ``c_h`` relative to the mount centre, m.
    izz_kg_m2 : float
        Moment of inertia about the z axis through ``c_h``, kg m^2.
    """

    mass_kg: float
    com_m: np.ndarray
    izz_kg_m2: float


class MountSplit(NamedTuple):
    """How the mount matrices K and B are divided between joints and tendons.

    Attributes
    ----------
    joint_stiffness : tuple of float
        Stiffness of ``hda_x``, ``hda_y`` (N/m) and ``hda_theta`` (N m/rad).
    joint_damping : tuple of float
        Damping of ``hda_x``, ``hda_y`` (N s/m) and ``hda_theta`` (N m s/rad).
    tendons : tuple of (name, coef_y, stiffness, damping)
        Fixed tendons ``l = x + coef_y * y`` with their stiffness (N/m) and damping
        (N s/m); the first is always ``mount_xy``.
    """

    joint_stiffness: tuple[float, float, float]
    joint_damping: tuple[float, float, float]
    tendons: tuple[tuple[str, float, float, float], ...]


def hda_body_inertial(cfg: DriveConfig) -> HDABodyInertial:
    """Split the HDA assembly into the HDA body and the balanced arm.

    With the arm's CoM on its bearing axis at ``p`` and the arm angle taken as
    absolute, the assembly's kinetic energy is that of the HDA body plus a point mass
    ``m_arm`` at ``p`` (in x, y, theta) plus ``I_act / 2 psi_dot^2``. Matching the analytic
    mass matrix (total mass ``m``, CoM ``c``, inertia ``I`` about the mount centre) gives

    .. math::

        m_h = m - m_a, \\quad c_h = (m c - m_a p) / m_h, \\quad
        I_h = I - m_a |p|^2 - m_h |c_h|^2 .

    Raises
    ------
    ConfigError
        If ``I_h <= 0``: the configured inertia is too small for the configured CoM,
        arm mass and bearing position.
    """
    h, a = cfg.hda, cfg.actuator
    p = np.array([a.pivot_x_m, a.pivot_y_m])
    c = np.array([h.com_x_m, h.com_y_m])
    m_h = h.mass_kg - a.mass_kg
    c_h = (h.mass_kg * c - a.mass_kg * p) / m_h
    i_h = h.inertia_kg_m2 - a.mass_kg * float(p @ p) - m_h * float(c_h @ c_h)
    if not i_h > 0.0:
        floor = h.inertia_kg_m2 - i_h
        raise ConfigError(
            "hda.inertia_kg_m2", h.inertia_kg_m2,
            f"> actuator.mass_kg * |pivot|^2 + (m - m_arm) * |c_h|^2 = {floor:.6g} kg m^2 "
            f"(the HDA body without the arm, CoM c_h = ({c_h[0]:.6g}, {c_h[1]:.6g}) m, "
            "needs a positive inertia about its own CoM; lower actuator.mass_kg, move "
            "actuator.pivot_x_m/pivot_y_m closer to the mount centre, or raise the inertia)",
        )
    return HDABodyInertial(m_h, c_h, i_h)


def _sign(x: float) -> float:
    return math.copysign(1.0, x) if x != 0.0 else 0.0


def mount_split(cfg: DriveConfig) -> MountSplit:
    """Divide K and B between the mount joints and fixed tendons over ``hda_x``, ``hda_y``.

    A fixed tendon ``l = x - s y`` (``s = +-1``) with stiffness ``k_t`` stores
    ``k_t / 2 (x - s y)^2``: ``+k_t`` on both diagonal entries and ``-s k_t`` off the
    diagonal. With ``k_t = |c| k``, ``s = sign(c)`` and the joints at ``k (1 - |c|)`` the
    realised block is ``[[k, -c k], [-c k, k]]``; the same holds for damping. One tendon
    ``mount_xy`` carries both when ``c_k`` and ``c_b`` share a sign (or one is zero);
    otherwise the damping coupling goes on a second tendon ``mount_xy_damping``.

    Returns
    -------
    MountSplit
    """
    h = cfg.hda
    k, b = h.translation_stiffness_n_per_m, h.translation_damping_n_s_per_m
    ck, cb = h.stiffness_coupling, h.damping_coupling
    s = _sign(ck) or _sign(cb) or 1.0
    joint_k = (k * (1.0 - abs(ck)),) * 2 + (h.rotation_stiffness_n_m_per_rad,)
    joint_b = (b * (1.0 - abs(cb)),) * 2 + (h.rotation_damping_n_m_s_per_rad,)
    if _sign(cb) * s >= 0.0:
        tendons = (("mount_xy", -s, abs(ck) * k, abs(cb) * b),)
    else:
        tendons = (("mount_xy", -s, abs(ck) * k, 0.0),
                   ("mount_xy_damping", s, 0.0, abs(cb) * b))
    return MountSplit(joint_k, joint_b, tendons)


def _check_mujoco_version() -> None:
    major = int(mujoco.__version__.split(".")[0])
    if major < int(MIN_MUJOCO_VERSION.split(".")[0]):
        raise RuntimeError(
            f"the drive model needs MuJoCo >= {MIN_MUJOCO_VERSION} (polynomial joint "
            f"stiffness/damping, 4.x bindings), found mujoco {mujoco.__version__}; "
            "run `pip install -U 'mujoco>=4'`"
        )


#: Joints of the HDA's flexible core (``hda.flexible`` enabled): slides x, y and a hinge
#: about z at the core's CoM, relative to the base body ``hda``.
FLEX_JOINTS = ("hda_flex_x", "hda_flex_y", "hda_flex_theta")

_CORE_OPEN = """<body name="hda_core" pos="0 0 0">
          <inertial mass="1" pos="0 0 0.012" fullinertia="0.6 0.6 1 0 0 0"/>
          <joint name="hda_flex_x" type="slide" axis="1 0 0"/>
          <joint name="hda_flex_y" type="slide" axis="0 1 0"/>
          <joint name="hda_flex_theta" type="hinge" axis="0 0 1"/>
          <site name="hda_core_centre" pos="0 0 0"/>
"""


def _split_drive_xml(drive: str, carries: str) -> str:
    """The drive's XML with the body ``hda_core`` (joints ``hda_flex_*``) inside ``hda``.

    The core takes the arm body (``carries = "arm"``) or the accelerometer sites
    (``"sensors"``) from ``hda``; numbers and positions are set by :func:`build_spec`.
    Done on the text because an ``MjSpec`` body cannot be re-parented without losing
    the actuator and sensors that refer to it.
    """
    start = drive.index('<body name="arm"')
    end = drive.index("</body>", start) + len("</body>")
    if carries == "arm":
        inner = drive[start:end]
        return drive[:start] + _CORE_OPEN + "          " + inner + "\n        </body>" \
            + drive[end:]
    lines = [ln for ln in drive[:start].splitlines(keepends=True)
             if '<site name="accel_' in ln]
    head = drive[:start]
    for ln in lines:
        head = head.replace(ln, "")
    moved = "".join("  " + ln for ln in lines)
    return head + _CORE_OPEN + moved + "        </body>\n        " + drive[start:]


def _shipped_xml(scene: bool, carries: str | None = None) -> mujoco.MjSpec:
    _check_mujoco_version()
    drive_dir = resources.files("adcs_mj.models") / "drive"
    drive = (drive_dir / "drive.xml").read_text(encoding="utf-8")
    if carries is not None:
        drive = _split_drive_xml(drive, carries)
    if not scene:
        return mujoco.MjSpec.from_string(drive)
    top = (drive_dir / "scene.xml").read_text(encoding="utf-8")
    # Pass the included file by content: works from a wheel or zip as well as a checkout.
    return mujoco.MjSpec.from_string(top, include={"drive.xml": drive.encode("utf-8")})


def _scaled_inertia(body: mujoco.MjsBody, izz: float) -> list[float]:
    """fullinertia with izz replaced and the out-of-plane terms scaled alike.

    Scaling all six terms by one factor keeps the triangle inequality of the shipped
    values; the out-of-plane terms are never exercised (no out-of-plane DOFs).
    """
    full = np.asarray(body.fullinertia, dtype=float)
    return list(full * (izz / full[2]))


def _set_polynomial(current, linear: float) -> list[float]:
    """Joint/tendon stiffness and damping are polynomials in MuJoCo 4; keep only the linear term."""
    out = [0.0] * len(current)
    out[0] = float(linear)
    return out


def build_spec(cfg: DriveConfig, *, frame: str = "rigid", scene: bool = True,
               hammer: bool = True) -> mujoco.MjSpec:
    """The drive as an editable :class:`mujoco.MjSpec`, every physics number from ``cfg``.

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    frame : {"rigid", "mounted"}
        ``"rigid"``: the frame is welded to the world (its joints and motors are
        deleted). ``"mounted"``: the frame slides and turns in the plane under the
        motors ``frame_fx``, ``frame_fy``, ``frame_tz`` (N, N, N m).
    scene : bool
        ``True`` loads ``scene.xml`` (plate, lights, cameras); ``False`` the mechanism
        ``drive.xml`` alone.
    hammer : bool
        Keep the hammer motors :data:`HAMMER_ACTUATORS` (finite-contact taps). ``False``
        deletes them: their site transmissions cost ~5-10 % of every physics step even
        at zero control (measured, RK4), so a run without a finite-contact tap leaves
        them out; zero controls change no number, so both give the same results.

    Returns
    -------
    mujoco.MjSpec

    Raises
    ------
    ScenarioError
        If ``frame`` is not one of :data:`FRAME_MODES`.
    ConfigError
        If the configuration cannot be realised (see :func:`hda_body_inertial`).
    """
    config_sections.refuse_sections(cfg, "the MuJoCo model")  # issue 18's: not modelled
    if frame not in FRAME_MODES:
        raise ScenarioError("frame", frame, f"one of {list(FRAME_MODES)}")
    fx = cfg.hda.flexible
    spec = _shipped_xml(scene, fx.carries if fx.enabled else None)
    a = cfg.actuator

    # HDA body and arm: together exactly the analytic M (absolute arm angle).
    hb = hda_body_inertial(cfg)
    hda = spec.body("hda")
    origin = np.zeros(2)  # where the arm's parent body is, from the mount centre
    if fx.enabled:
        hb, origin = _flexible_bodies(cfg, spec)
    hda.explicitinertial = True
    hda.mass = hb.mass_kg
    hda.ipos = [hb.com_m[0], hb.com_m[1], hda.ipos[2]]
    hda.fullinertia = _scaled_inertia(hda, hb.izz_kg_m2)

    arm = spec.body("arm")
    arm.pos = [a.pivot_x_m - origin[0], a.pivot_y_m - origin[1], arm.pos[2]]
    arm.explicitinertial = True
    arm.mass = a.mass_kg
    arm.ipos = [0.0, 0.0, arm.ipos[2]]  # balanced: CoM on the bearing axis
    arm.fullinertia = _scaled_inertia(arm, a.inertia_kg_m2)

    fr = spec.body("frame")
    fr.explicitinertial = True
    fr.mass = cfg.frame.mass_kg
    fr.ipos = [0.0, 0.0, fr.ipos[2]]
    fr.fullinertia = _scaled_inertia(fr, cfg.frame.inertia_kg_m2)

    # Mounts: joints carry the diagonal minus the tendon part; tendons the x-y coupling.
    split = mount_split(cfg)
    for name, kj, bj in zip(("hda_x", "hda_y", "hda_theta"),
                            split.joint_stiffness, split.joint_damping, strict=True):
        j = spec.joint(name)
        j.stiffness = _set_polynomial(j.stiffness, kj)
        j.damping = _set_polynomial(j.damping, bj)
        j.springref = 0.0
    # MjsWrap.coef is read-only: replace the shipped tendon by one with the signs needed.
    spec.delete(spec.tendon("mount_xy"))
    for name, coef_y, kt, bt in split.tendons:
        t = spec.add_tendon(name=name)
        t.wrap_joint("hda_x", 1.0)
        t.wrap_joint("hda_y", coef_y)
        t.springlength = [0.0, 0.0]  # rest length: mounts undeflected
        t.stiffness = _set_polynomial(t.stiffness, kt)
        t.damping = _set_polynomial(t.damping, bt)

    # VCM: control = coil current (A), torque = K_t * current.
    vcm = spec.actuator("vcm")
    gear = [0.0] * len(vcm.gear)
    gear[0] = a.torque_constant_n_m_per_a
    vcm.gear = gear
    vcm.ctrlrange = [-cfg.servo.current_limit_a, cfg.servo.current_limit_a]

    # Accelerometers: keep the shipped midpoint and direction, set the separation.
    sa, sb = spec.site("accel_a"), spec.site("accel_b")
    pa, pb = np.asarray(sa.pos, dtype=float), np.asarray(sb.pos, dtype=float)
    mid, u = 0.5 * (pa + pb), (pa - pb) / np.linalg.norm(pa - pb)
    half = 0.5 * cfg.sensor.separation_m
    sa.pos, sb.pos = list(mid + half * u), list(mid - half * u)
    if fx.enabled and fx.carries == "sensors":
        # the text split kept the sites' positions in HDA coordinates; the core sits at c_c
        off = np.array([fx.com_x_m, fx.com_y_m, 0.0])
        sa.pos, sb.pos = list(np.asarray(sa.pos) - off), list(np.asarray(sb.pos) - off)

    spec.option.timestep = cfg.simulation.timestep_s
    spec.option.integrator = _INTEGRATORS[cfg.simulation.integrator]

    if frame == "rigid":
        _delete(spec, FRAME_ACTUATORS, FRAME_JOINTS)  # welds the frame to the world
    if not hammer:
        _delete(spec, HAMMER_ACTUATORS, ())
    apply_shock_mounts(spec, cfg)  # snubbers and hardening: no-op when both are off
    return spec


def _minus_point_mass(mass, com, izz, m_p, p):
    """A planar body with a point mass ``m_p`` at ``p`` taken out: mass, CoM, izz about it."""
    com, p = np.asarray(com, dtype=float), np.asarray(p, dtype=float)
    m = mass - m_p
    c = (mass * com - m_p * p) / m
    i_origin = izz + mass * float(com @ com) - m_p * float(p @ p)
    return m, c, i_origin - m * float(c @ c)


def _flexible_bodies(cfg: DriveConfig, spec: mujoco.MjSpec):
    """Inertials and springs of the base ``hda`` and the core ``hda_core`` (flexible HDA).

    The analytic split (:func:`adcs_mj.analytic.hda.flexible_split`) has the arm as a
    point mass on its bearing in the body that carries it; the MuJoCo body of that part
    is the part minus the point mass (the arm body carries it). The core body sits at
    the core's CoM ``c_c`` so that its hinge turns about it, and the joints
    ``hda_flex_*`` get the solved springs ``k_t, k_t, k_r`` and dampers ``b_t, b_t, b_r``
    (:func:`adcs_mj.analytic.hda.solve_flexible_joints`).

    Returns
    -------
    base : HDABodyInertial
        The body ``hda`` (about its own CoM, positions from the mount centre).
    origin : ndarray, shape (2,)
        Position of the arm's parent body from the mount centre, m.

    Raises
    ------
    ConfigError
        If a MuJoCo body would get a non-positive inertia.
    """
    from adcs_mj.analytic.hda import flexible_split

    fx, a = cfg.hda.flexible, cfg.actuator
    split = flexible_split(cfg.hda)
    p = np.array([a.pivot_x_m, a.pivot_y_m])
    base = (split.base.mass_kg, split.base.com_m, split.base.izz_kg_m2)
    core = (split.core.mass_kg, split.core.com_m, split.core.izz_kg_m2)
    if fx.carries == "arm":
        core = _minus_point_mass(*core, a.mass_kg, p)
    else:
        base = _minus_point_mass(*base, a.mass_kg, p)
    for name, part in (("hda.flexible (base)", base), ("hda.flexible (core)", core)):
        if not part[2] > 0.0:
            raise ConfigError("hda.flexible.inertia_kg_m2", fx.inertia_kg_m2,
                              f"a split whose {name} body keeps a positive inertia without "
                              f"the arm (got {part[2]:.6g} kg m^2)")
    cc = np.array([fx.com_x_m, fx.com_y_m])
    body = spec.body("hda_core")
    body.pos = [cc[0], cc[1], 0.0]
    body.explicitinertial = True
    body.mass = core[0]
    body.ipos = [core[1][0] - cc[0], core[1][1] - cc[1], body.ipos[2]]
    body.fullinertia = _scaled_inertia(body, core[2])
    kt, kr, bt, br = cfg.hda.flexible_joints
    for name, k, b in zip(FLEX_JOINTS, (kt, kt, kr), (bt, bt, br), strict=True):
        j = spec.joint(name)
        j.stiffness = _set_polynomial(j.stiffness, k)
        j.damping = _set_polynomial(j.damping, b)
        j.springref = 0.0
    nq = len(spec.joints)  # every joint is a slide or hinge: one qpos and one dof each
    for key in spec.keys:
        key.qpos, key.qvel = [0.0] * nq, [0.0] * nq  # rest: everything undeflected
    return HDABodyInertial(*base), (cc if fx.carries == "arm" else np.zeros(2))


def _delete(spec: mujoco.MjSpec, actuator_names, joint_names) -> None:
    """Delete actuators and joints; cut the keyframes down to what remains."""
    joints = [j.name for j in spec.joints]
    actuators = [u.name for u in spec.actuators]
    keys = []
    for key in spec.keys:
        qpos, qvel, ctrl = (np.asarray(v, dtype=float) for v in (key.qpos, key.qvel, key.ctrl))
        keys.append((key, dict(zip(joints, qpos, strict=True)) if qpos.size else None,
                     dict(zip(joints, qvel, strict=True)) if qvel.size else None,
                     dict(zip(actuators, ctrl, strict=True)) if ctrl.size else None))
    for name in actuator_names:
        spec.delete(spec.actuator(name))
    for name in joint_names:
        spec.delete(spec.joint(name))
    kept_j = [n for n in joints if n not in joint_names]
    kept_u = [n for n in actuators if n not in actuator_names]
    for key, qpos, qvel, ctrl in keys:
        if qpos is not None:
            key.qpos = [qpos[n] for n in kept_j]
        if qvel is not None:
            key.qvel = [qvel[n] for n in kept_j]
        if ctrl is not None:
            key.ctrl = [ctrl[n] for n in kept_u]


def build_model(cfg: DriveConfig, *, frame: str = "rigid", scene: bool = True,
                hammer: bool = True) -> mujoco.MjModel:
    """Compile the drive for ``cfg`` (see :func:`build_spec` for the options).

    Returns
    -------
    mujoco.MjModel

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> m = build_model(DriveConfig(), frame="rigid")
    >>> m.nv, m.nu
    (4, 4)
    >>> build_model(DriveConfig(), frame="mounted").nv
    7
    >>> build_model(DriveConfig(), frame="rigid", hammer=False).nu
    1
    """
    return build_spec(cfg, frame=frame, scene=scene, hammer=hammer).compile()


def physics_model(cfg: DriveConfig, frame: str = "rigid", *,
                  hammer: bool = False) -> mujoco.MjModel:
    """The drive's model for physics alone: what every simulation steps.

    The mechanism file without the scene (no lights, textures, cameras: it compiles ten
    times faster) and without its visual geoms, whose poses MuJoCo would otherwise
    recompute in every RK4 stage; with no geoms, joint limits or equality constraints
    left, the constraint stage is switched off too. The bodies, inertials, joints,
    tendons, actuators and sensors are those of :func:`build_model`, and so are the
    numbers (bit for bit, tested); a physics step costs ~20-30 % less. Rendering uses
    :func:`build_model` and replays the recorded positions.

    Parameters
    ----------
    cfg : DriveConfig
    frame : {"rigid", "mounted"}
    hammer : bool
        Keep the hammer motors (only runs with a finite-contact tap need them).

    Returns
    -------
    mujoco.MjModel
        No geoms; ``mjDSBL_CONSTRAINT`` set when nothing could make a constraint.
    """
    spec = build_spec(cfg, frame=frame, scene=False, hammer=hammer)
    for geom in list(spec.geoms):
        spec.delete(geom)
    model = spec.compile()
    if (model.ngeom == 0 and model.neq == 0 and not np.any(model.jnt_limited)
            and not np.any(model.tendon_limited)):
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    return model


# ============================================================================ shock mounts
# Snubbers (travel stops) and hardening mounts, [snubber] and [hardening] of the
# configuration; docs/snubbers.md. Kept apart from build_spec (one call at its end) so
# that changes to the HDA's bodies merge cleanly. Both off: the spec is not touched.

#: Mount joints that get a stop, in (x, y, theta) order.
SNUBBER_JOINTS = ("hda_x", "hda_y", "hda_theta")
#: ``jointlimitfrc`` sensors on them: the stop's force (N, N, N m), >= 0 (a stop pushes).
SNUBBER_SENSORS = ("snubber_x", "snubber_y", "snubber_theta")
#: MuJoCo impedance of the stops, the smallest allowed (mjMINIMP): the constraint force
#: is then the reference spring-damper alone, up to this share of the force it resists.
SNUBBER_IMPEDANCE = 1.0e-4


def _stop_parameters(cfg: DriveConfig, invweight0: np.ndarray, dofs) -> list:
    """(range half-width, solref) of each stop, from the physical contact parameters.

    A joint limit with ``solref = (-kk, -bb)`` and constant impedance d pushes with
    ``f = (kk p + bb dp/dt - d a0) / (d A + (1 - d) A0)`` (``A0 = dof_invweight0``, A
    the actual inverse inertia, a0 the unconstrained acceleration into the stop), so
    ``kk = k_c A0``, ``bb = c_c A0`` give ``f = k_c p + c_c dp/dt`` up to ``d``.
    """
    sn = cfg.snubber
    lever = sn.lever_arm_m
    out = []
    for axis, dof in zip(("x", "y", "theta"), dofs, strict=True):
        gap = sn.gap_m if axis != "theta" else sn.gap_m / lever
        k_c = sn.stiffness_n_per_m if axis != "theta" else sn.stiffness_n_per_m * lever**2
        a0 = float(invweight0[dof])
        c_c = 2.0 * sn.damping_ratio * math.sqrt(k_c / a0)  # 2 zeta sqrt(k_c m_c)
        out.append((gap, [-k_c * a0, -c_c * a0]))
    return out


def apply_shock_mounts(spec: mujoco.MjSpec, cfg: DriveConfig) -> None:
    """Add the snubbers and the hardening of ``cfg`` to a drive spec (in place).

    - **Hardening** (``cfg.hardening``): the cubic coefficient ``k_j / q_h^2`` of each
      mount joint's polynomial stiffness, so ``F = -k_j q (1 + (q/q_h)^2)``.
    - **Snubbers** (``cfg.snubber.mode == "on"``): limits ``+-gap`` on ``hda_x``,
      ``hda_y`` and ``+-gap/lever`` on ``hda_theta``, with ``solref`` in MuJoCo's direct
      (stiffness, damping) form and impedance :data:`SNUBBER_IMPEDANCE`, and the
      ``jointlimitfrc`` sensors :data:`SNUBBER_SENSORS`. The spec is compiled once to
      read the effective inverse masses at the stops (``dof_invweight0``), so call
      this after every body, joint and frame edit. The solver's warm start is
      switched off, so that a batched run equals its single run bit for bit.

    Parameters
    ----------
    spec : mujoco.MjSpec
        A drive spec from :func:`build_spec` (before it applies this).
    cfg : DriveConfig
    """
    hd = cfg.hardening
    for name, q_h in (("hda_x", hd.translation_length_m), ("hda_y", hd.translation_length_m),
                      ("hda_theta", hd.rotation_angle_rad)):
        if q_h > 0.0:
            j = spec.joint(name)
            poly = list(j.stiffness)
            poly[2] = poly[0] / q_h**2  # F = -(k q + k3 q^3); the q^2 term would be one-sided
            j.stiffness = poly
    if cfg.snubber.mode != "on":
        return
    # No solver warm start: the batched engine restarts each period from the state
    # (qpos, qvel, ...), which does not carry qacc_warmstart, so a warm-started solver
    # would make world i of a batch differ from its single run in the last bits.
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_WARMSTART
    model = spec.compile()
    dofs = [int(model.jnt_dofadr[model.joint(n).id]) for n in SNUBBER_JOINTS]
    for name, sensor, (gap, solref) in zip(
            SNUBBER_JOINTS, SNUBBER_SENSORS, _stop_parameters(cfg, model.dof_invweight0, dofs),
            strict=True):
        j = spec.joint(name)
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        j.range = [-gap, gap]
        j.solref_limit = solref
        d = SNUBBER_IMPEDANCE
        j.solimp_limit = [d, d, 1.0e-3, 0.5, 2.0]  # constant impedance: d0 = dwidth
        j.margin = 0.0
        spec.add_sensor(name=sensor, type=mujoco.mjtSensor.mjSENS_JOINTLIMITFRC,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=name)


def snubber_sensor_adr(model: mujoco.MjModel) -> list[int] | None:
    """Addresses in ``sensordata`` of the stops' forces (x, y, theta), or None without
    snubbers."""
    # mj_name2id answers -1 for a missing name (model.sensor(name) raises, which costs
    # a third of a short run's set-up)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, n) for n in SNUBBER_SENSORS]
    if min(ids) < 0:
        return None
    return [int(model.sensor_adr[i]) for i in ids]
