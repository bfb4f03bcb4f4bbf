"""A rack: N complete drives bolted into one cage, in one MuJoCo model.

The cage is a rigid body on compliant planar mounts to the rack (slides ``cage_x``,
``cage_y`` and hinge ``cage_theta`` about the cage's mount centre, the world origin), or
welded to the world (``cage = "rigid"``). Each drive is the shipped drive
(:func:`adcs_mj.physics.model.build_spec`, every number from its own
:class:`~adcs_mj.config.DriveConfig`) with its supporting frame bolted to the cage at
its position and orientation; its HDA sits on its own mounts (``hda_mounting =
"compliant"``, the thesis drive) or is welded to the frame (``"rigid"``, a drive
without shock mounts). Every name of drive ``i`` carries the prefix ``d{i}_``.

The drives' frames are massless here: the cage's mass and inertia include them.

Configuration (TOML, the ``[rack]`` table next to the drive's sections)::

    [rack]
    drives = 4                      # 1-16
    positions_m = [[x, y, z], ...]  # frame origin (mount centre) of each drive in the cage
    angles_deg = [0.0, ...]         # orientation of each drive about z
    cage = "compliant"              # or "rigid": welded to the world
    hda_mounting = "compliant"      # or "rigid": HDA welded to its frame
    cage_mass_kg = 10.0             # empty cage, CoM on its mount centre
    cage_inertia_kg_m2 = 0.3        # about the mount centre (z)
    translation_freq_hz = 100.0     # cage mounts, x and y, drives as rigid masses
    rotation_freq_hz = 50.0         # cage mounts, about z, drives as rigid masses
    translation_damping_ratio = 0.05
    rotation_damping_ratio = 0.05

The mount frequencies are those of each axis alone of the cage loaded with its drives
held rigid: ``k_j = (2 pi f_j)^2 M_jj``, ``b_j = 2 zeta_j (2 pi f_j) M_jj`` with ``M`` the
loaded cage's 3 x 3 mass matrix (:func:`cage_mounts`). Default positions: rows of four
drives across x at ``DEFAULT_PITCH_X_M``, further rows stacked in z (z is out of the
plane: it only places the drives for the eye).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from adcs_mj.analytic.hda import damping_matrix, mass_matrix, stiffness_matrix
from adcs_mj.config import DriveConfig, config_from_dict, load_config
from adcs_mj.errors import ConfigError
from adcs_mj.physics.model import _INTEGRATORS, _set_polynomial, build_spec

__all__ = [
    "RackConfig",
    "RackModel",
    "CAGE_MODES",
    "HDA_MOUNTINGS",
    "MAX_DRIVES",
    "DEFAULT_PITCH_X_M",
    "DEFAULT_PITCH_Z_M",
    "CAGE_JOINTS",
    "DRIVE_DOF_NAMES",
    "load_rack",
    "rack_from_dict",
    "rack_to_dict",
    "cage_mounts",
    "build_rack_spec",
    "build_rack_model",
    "rack_matrices",
    "rack_modes_analytic",
]

CAGE_MODES = ("compliant", "rigid")
HDA_MOUNTINGS = ("compliant", "rigid")
MAX_DRIVES = 16
#: Default spacing of drives across x: a 146 mm wide 5.25-inch drive plus a 14 mm gap.
DEFAULT_PITCH_X_M = 0.16
#: Default spacing of rows in z: a full-height 5.25-inch bay (82.5 mm) plus a gap.
DEFAULT_PITCH_Z_M = 0.09
#: Drives per row in the default layout.
ROW = 4
CAGE_JOINTS = ("cage_x", "cage_y", "cage_theta")
#: The DOF names of a drive in the analytic model (relative to its frame).
DRIVE_DOF_NAMES = ("hda_x", "hda_y", "hda_theta")


def _default_positions(n: int) -> tuple[tuple[float, float, float], ...]:
    out = []
    for i in range(n):
        row, col = divmod(i, ROW)
        in_row = min(ROW, n - row * ROW)
        out.append(((col - 0.5 * (in_row - 1)) * DEFAULT_PITCH_X_M, 0.0,
                    row * DEFAULT_PITCH_Z_M))
    return tuple(out)


def _seq(v) -> tuple:
    """A list or tuple as a tuple; anything else (a string, a number) is a TypeError."""
    if not isinstance(v, (list, tuple)):
        raise TypeError(v)
    return tuple(v)


def _real(v) -> float:
    """A number (not a bool, not a string) as a float, else a TypeError."""
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(v)
    return float(v)


def _shown(v):
    return list(v) if isinstance(v, tuple) else v


#: Closest two drives' mount centres may be, m: below it one drive sits inside the other
#: (a half-height 5.25-inch drive is 41 mm tall, 146 mm wide).
MIN_DRIVE_SPACING_M = 0.04


@dataclass(frozen=True)
class RackConfig:
    """The enclosure: how many drives, where, and the cage on its mounts.

    Attributes
    ----------
    drives : int
        Number of drives, 1 to :data:`MAX_DRIVES`.
    positions_m : tuple of (x, y, z)
        Each drive's frame origin (its mount centre) in the cage, m; empty: the default
        layout (module docstring).
    angles_deg : tuple of float
        Each drive's orientation about z in the cage, degrees; empty: all 0.
    cage : {"compliant", "rigid"}
        Cage on its mounts, or welded to the world.
    hda_mounting : {"compliant", "rigid"}
        Each HDA on its shock mounts, or welded to its frame.
    cage_mass_kg : float
        Empty cage (drive frames included), kg; CoM on the cage's mount centre.
    cage_inertia_kg_m2 : float
        Empty cage about its mount centre (z), kg m^2.
    translation_freq_hz, rotation_freq_hz : float
        Cage mount frequencies per axis, drives held rigid, Hz.
    translation_damping_ratio, rotation_damping_ratio : float
        Cage mount damping ratios.
    """

    drives: int = 4
    positions_m: tuple = ()
    angles_deg: tuple = ()
    cage: str = "compliant"
    hda_mounting: str = "compliant"
    cage_mass_kg: float = 10.0
    cage_inertia_kg_m2: float = 0.3
    translation_freq_hz: float = 100.0
    rotation_freq_hz: float = 50.0
    translation_damping_ratio: float = 0.05
    rotation_damping_ratio: float = 0.05

    def __post_init__(self):
        n = self.drives
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_DRIVES:
            raise ConfigError("rack.drives", n, f"an integer from 1 to {MAX_DRIVES}")
        if self.cage not in CAGE_MODES:
            raise ConfigError("rack.cage", self.cage, f"one of {list(CAGE_MODES)}")
        if self.hda_mounting not in HDA_MOUNTINGS:
            raise ConfigError("rack.hda_mounting", self.hda_mounting,
                              f"one of {list(HDA_MOUNTINGS)}")
        try:  # a TOML string, a number or a word where numbers belong is refused below
            pos = tuple(tuple(_real(v) for v in p) for p in _seq(self.positions_m)) \
                or _default_positions(n)
        except (TypeError, ValueError):
            pos = None
        if pos is None or len(pos) != n or \
                any(len(p) != 3 or not all(map(math.isfinite, p)) for p in pos):
            raise ConfigError("rack.positions_m", _shown(self.positions_m),
                              f"{n} finite points [x, y, z] in metres (one per drive)")
        try:
            ang = tuple(_real(a) for a in _seq(self.angles_deg)) or (0.0,) * n
        except (TypeError, ValueError):
            ang = None
        if ang is None or len(ang) != n or not all(map(math.isfinite, ang)):
            raise ConfigError("rack.angles_deg", _shown(self.angles_deg),
                              f"{n} finite angles in degrees (one per drive)")
        for i in range(n):  # a drive inside another: the cage holds them side by side
            for j in range(i):
                gap = math.dist(pos[i], pos[j])
                if gap < MIN_DRIVE_SPACING_M:
                    raise ConfigError(
                        "rack.positions_m", _shown(self.positions_m),
                        f"drives at least {MIN_DRIVE_SPACING_M:g} m apart (drives {j} and {i} "
                        f"are {gap:.3g} m apart: they overlap in the cage; a 5.25-inch drive "
                        "is 0.146 x 0.203 x 0.041 m or more)")
        object.__setattr__(self, "positions_m", pos)
        object.__setattr__(self, "angles_deg", ang)
        for name in ("cage_mass_kg", "cage_inertia_kg_m2", "translation_freq_hz",
                     "rotation_freq_hz"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                           and v > 0):
                raise ConfigError(f"rack.{name}", v, "a finite number > 0")
        for name in ("translation_damping_ratio", "rotation_damping_ratio"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and 0 <= v < 1):
                raise ConfigError(f"rack.{name}", v, "a number in [0, 1)")

    def with_drives(self, n: int) -> RackConfig:
        """The same cage with ``n`` drives in the default layout (positions reset)."""
        return replace(self, drives=n, positions_m=(), angles_deg=())


def rack_to_dict(rack: RackConfig) -> dict[str, Any]:
    """Every field of the rack, JSON-able: :func:`rack_from_dict` gives the rack back."""
    out = {f.name: getattr(rack, f.name) for f in fields(RackConfig)}
    out["positions_m"] = [list(p) for p in rack.positions_m]
    out["angles_deg"] = list(rack.angles_deg)
    return out


def rack_from_dict(table: dict[str, Any]) -> RackConfig:
    """A :class:`RackConfig` from the ``[rack]`` table; unknown keys are errors.

    Raises
    ------
    ConfigError
        Naming the field, its value and what is allowed.
    """
    if not isinstance(table, dict):
        raise ConfigError("rack", table, "a table [rack] of the fields of a rack")
    known = {f.name for f in fields(RackConfig)}
    for key in table:
        if key not in known:
            raise ConfigError(f"rack.{key}", table[key], f"a field of [rack], one of "
                              f"{sorted(known)}")
    return RackConfig(**table)


def has_rack_table(path: str | Path | None) -> bool:
    """Whether the TOML file ``path`` has a ``[rack]`` table (``False`` for ``None`` and
    for a file that cannot be read or parsed: the drive's loader names that fault)."""
    if path is None:
        return False
    from adcs_mj.infile import load_toml

    try:
        return "rack" in load_toml(path, "--config")
    except ConfigError:
        return False


def load_rack(path: str | Path | None = None) -> tuple[DriveConfig, RackConfig]:
    """The drive and the rack from one TOML file (``None``: the shipped drive, default rack).

    The file holds the drive's sections (as for ``--config``) and a ``[rack]`` table;
    every drive of the rack is that drive.

    Returns
    -------
    (DriveConfig, RackConfig)

    Raises
    ------
    ConfigError
        A missing or unreadable file, invalid TOML, or a bad field (named).
    """
    if path is None:
        return load_config(), RackConfig()
    from adcs_mj.infile import load_toml

    data = load_toml(path, "--config")  # checked as load_config checks the same file
    rack = rack_from_dict(data.pop("rack", {}))
    return config_from_dict(data, base=load_config()), rack


# -- the analytic model --------------------------------------------------------------
def _rot(angle_deg: float) -> np.ndarray:
    a = math.radians(angle_deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _transforms(rack: RackConfig, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Velocity maps of drive i's HDA (mount-centre point, world axes; and rotation).

    ``w_i = Tc q_cage_dot + Th r_i_dot`` with ``Tc`` the rigid-body map of the cage at
    the drive's position and ``Th = diag(R(alpha_i), 1)`` (HDA coordinates are in the
    drive's frame axes).
    """
    px, py, _ = rack.positions_m[i]
    tc = np.array([[1.0, 0.0, -py], [0.0, 1.0, px], [0.0, 0.0, 1.0]])
    th = np.eye(3)
    th[:2, :2] = _rot(rack.angles_deg[i])
    return tc, th


def _loaded_cage_mass(rack: RackConfig, cfgs) -> np.ndarray:
    """3 x 3 mass matrix of the cage with every drive held rigid, about the mount centre."""
    mc = np.diag([rack.cage_mass_kg, rack.cage_mass_kg, rack.cage_inertia_kg_m2])
    for i, cfg in enumerate(cfgs):
        tc, th = _transforms(rack, i)
        mw = th @ mass_matrix(cfg) @ th.T
        mc = mc + tc.T @ mw @ tc
    return mc


def cage_mounts(rack: RackConfig, cfgs) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping of the cage mounts on ``cage_x``, ``cage_y``, ``cage_theta``.

    Returns
    -------
    k, b : ndarray, shape (3,)
        N/m, N/m, N m/rad and N s/m, N s/m, N m s/rad: ``k_j = w_j^2 M_jj``,
        ``b_j = 2 zeta_j w_j M_jj`` with ``M`` of the loaded cage (drives held rigid).
    """
    m = np.diag(_loaded_cage_mass(rack, cfgs))
    w = 2 * math.pi * np.array([rack.translation_freq_hz] * 2 + [rack.rotation_freq_hz])
    z = np.array([rack.translation_damping_ratio] * 2 + [rack.rotation_damping_ratio])
    return w * w * m, 2 * z * w * m


def rack_matrices(rack: RackConfig, cfgs) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                   tuple[str, ...]]:
    """Analytic M, B, K of N drives on a cage (arms balanced, taken in absolute angle).

    Coordinates: the cage's ``(x_c, y_c, theta_c)`` (when compliant), then for each drive
    with compliant mounts its HDA ``(x, y, theta)`` relative to its frame, in frame axes.
    A balanced arm in absolute angle decouples (``I_act psi_dd = tau``) and its point
    mass at the bearing is part of each HDA's ``M_i``
    (:func:`adcs_mj.analytic.hda.mass_matrix`). With drive i's HDA velocity
    ``w_i = Tc_i qc_dot + Th_i r_i_dot`` (:func:`_transforms`) the kinetic energy gives
    the blocks ``M_cc = M_cage + sum Tc^T Th M_i Th^T Tc``, ``M_ci = Tc^T Th M_i``,
    ``M_ii = M_i``; stiffness and damping are ``diag(k_cage)`` and each drive's ``K_i``,
    ``B_i`` on its own block.

    Returns
    -------
    M, B, K : ndarray, shape (n, n)
    names : tuple of str
        The coordinate names (``cage_x``..., ``d{i}_hda_x``...).
    """
    cfgs = list(cfgs)
    cage = rack.cage == "compliant"
    hda = rack.hda_mounting == "compliant"
    names = list(CAGE_JOINTS) if cage else []
    if hda:
        for i in range(len(cfgs)):
            names += [f"d{i}_{n}" for n in DRIVE_DOF_NAMES]
    n = len(names)
    M, B, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    c0 = 3 if cage else 0
    if cage:
        kc, bc = cage_mounts(rack, cfgs)
        M[:3, :3] = np.diag([rack.cage_mass_kg, rack.cage_mass_kg, rack.cage_inertia_kg_m2])
        K[:3, :3], B[:3, :3] = np.diag(kc), np.diag(bc)
    for i, cfg in enumerate(cfgs):
        tc, th = _transforms(rack, i)
        mi = mass_matrix(cfg)
        if cage:
            M[:3, :3] += tc.T @ th @ mi @ th.T @ tc
        if hda:
            s = slice(c0 + 3 * i, c0 + 3 * i + 3)
            M[s, s] = mi
            K[s, s], B[s, s] = stiffness_matrix(cfg), damping_matrix(cfg)
            if cage:
                M[:3, s] = tc.T @ th @ mi
                M[s, :3] = M[:3, s].T
    return M, B, K, tuple(names)


def rack_modes_analytic(rack: RackConfig, cfgs) -> np.ndarray:
    """Continuous eigenvalues of the analytic rack (upper half plane), rad/s, sorted by |s|."""
    M, B, K, _ = rack_matrices(rack, cfgs)
    n = len(M)
    if n == 0:
        return np.zeros(0, complex)
    minv = np.linalg.inv(M)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ B]])
    s = np.linalg.eigvals(a)
    s = s[s.imag > 0]
    return s[np.argsort(np.abs(s))]


# -- the MuJoCo model ---------------------------------------------------------------------
@dataclass(frozen=True)
class RackModel:
    """A compiled rack and the addresses of every drive.

    Attributes
    ----------
    model : mujoco.MjModel
    rack : RackConfig
    cfgs : tuple of DriveConfig
    vcm_ctrl_adr, arm_qpos_adr, arm_dof_adr : ndarray of int, shape (N,)
    accel_a_adr, accel_b_adr : ndarray of int, shape (N,)
        ``sensordata`` index of each drive's accelerometers' measuring component.
    frame_angacc_adr : ndarray of int, shape (N,)
        First ``sensordata`` index of each drive frame's angular acceleration (3).
    cage_qpos_adr : tuple of int
        ``cage_x``, ``cage_y``, ``cage_theta`` (empty when rigid).
    """

    model: mujoco.MjModel
    rack: RackConfig
    cfgs: tuple
    vcm_ctrl_adr: np.ndarray
    arm_qpos_adr: np.ndarray
    arm_dof_adr: np.ndarray
    accel_a_adr: np.ndarray
    accel_b_adr: np.ndarray
    frame_angacc_adr: np.ndarray
    cage_qpos_adr: tuple

    def qpos_names(self) -> list[str]:
        """Joint name of each qpos entry (every joint is a slide or a hinge)."""
        m = self.model
        return [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.dof_jntid[i]))
                for i in range(m.nv)]


def _check_shared(cfgs) -> None:
    first = cfgs[0]
    for i, c in enumerate(cfgs):
        for name, get in (("simulation.timestep_s", lambda c: c.simulation.timestep_s),
                          ("simulation.integrator", lambda c: c.simulation.integrator)):
            if get(c) != get(first):
                raise ConfigError(name, get(c), f"{get(first)!r} as drive 0 (one world, "
                                  f"one timestep and integrator; drive {i} differs)")


def build_rack_spec(rack: RackConfig, cfgs, *, visual: bool = False) -> mujoco.MjSpec:
    """The rack as an :class:`mujoco.MjSpec`: a cage and N attached drive specs.

    Parameters
    ----------
    rack : RackConfig
    cfgs : DriveConfig or sequence of DriveConfig
        One drive for all, or one per drive.
    visual : bool
        Keep the drives' visual geoms and add the cage's (for rendering); ``False``
        builds the physics-only model (no geoms, constraint stage off after compiling).

    Raises
    ------
    ConfigError
        If the drives disagree on the timestep or integrator, or their number is not
        ``rack.drives``.
    """
    cfgs = _drive_list(rack, cfgs)
    _check_shared(cfgs)
    spec = mujoco.MjSpec()
    spec.modelname = "rack"
    spec.compiler.degree = False
    spec.option.timestep = cfgs[0].simulation.timestep_s
    spec.option.integrator = _INTEGRATORS[cfgs[0].simulation.integrator]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    cage = spec.worldbody.add_body(name="cage")
    cage.explicitinertial = True
    cage.mass = rack.cage_mass_kg
    izz = rack.cage_inertia_kg_m2
    cage.inertia = [0.6 * izz, 0.6 * izz, izz]  # principal axes = cage axes (ipos, iquat 0)
    if rack.cage == "compliant":
        kc, bc = cage_mounts(rack, cfgs)
        for name, kind, axis, k, b in zip(
                CAGE_JOINTS, (mujoco.mjtJoint.mjJNT_SLIDE,) * 2 + (mujoco.mjtJoint.mjJNT_HINGE,),
                ([1, 0, 0], [0, 1, 0], [0, 0, 1]), kc, bc, strict=True):
            j = cage.add_joint(name=name, type=kind, axis=axis)
            j.stiffness = _set_polynomial(j.stiffness, k)
            j.damping = _set_polynomial(j.damping, b)
    cage.add_site(name="cage_site", pos=[0.0, 0.0, 0.0])
    if visual:
        xs = [p[0] for p in rack.positions_m]
        zs = [p[2] for p in rack.positions_m]
        cage.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, contype=0, conaffinity=0, group=2,
                      size=[0.5 * (max(xs) - min(xs)) + 0.085, 0.125, 0.004],
                      pos=[0.5 * (max(xs) + min(xs)), 0.0, min(zs) - 0.03],
                      rgba=[0.30, 0.33, 0.38, 1.0])
    for i, cfg in enumerate(cfgs):
        ds = build_spec(cfg, frame="rigid", scene=False, hammer=False)
        for key in list(ds.keys):
            ds.delete(key)
        if not visual:
            for geom in list(ds.geoms):
                ds.delete(geom)
        frame = ds.body("frame")
        frame.explicitinertial = False  # massless: the cage's inertial holds the frames
        frame.mass = 0.0
        frame.fullinertia = [math.nan] * 6  # unset (MuJoCo's default), so inertia applies
        frame.inertia = [0.0, 0.0, 0.0]
        if rack.hda_mounting == "rigid":
            for s in list(ds.sensors):
                if s.name in ("hda_x_pos", "hda_y_pos", "hda_theta_pos"):
                    ds.delete(s)
            for t in list(ds.tendons):
                ds.delete(t)
            for name in DRIVE_DOF_NAMES:
                ds.delete(ds.joint(name))
        a = math.radians(rack.angles_deg[i])
        site = cage.add_frame(pos=list(rack.positions_m[i]),
                              quat=[math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)])
        # the child's options equal the parent's: no attach conflict to warn about
        ds.option.timestep, ds.option.integrator = spec.option.timestep, spec.option.integrator
        ds.option.disableflags = spec.option.disableflags
        site.attach_body(frame, f"d{i}_", "")
    return spec


def _drive_list(rack: RackConfig, cfgs) -> list[DriveConfig]:
    if isinstance(cfgs, DriveConfig):
        return [cfgs] * rack.drives
    cfgs = list(cfgs)
    if len(cfgs) != rack.drives:
        raise ConfigError("rack.drives", rack.drives,
                          f"{len(cfgs)} drives, one per configuration given")
    return cfgs


def build_rack_model(rack: RackConfig, cfgs, *, visual: bool = False) -> RackModel:
    """Compile the rack and resolve every drive's addresses (see :func:`build_rack_spec`).

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> rm = build_rack_model(RackConfig(drives=2), DriveConfig())
    >>> rm.model.nv, rm.model.nu      # cage 3 + 2 x (HDA 3 + arm 1); one VCM a drive
    (11, 2)
    """
    cfgs = _drive_list(rack, cfgs)
    spec = build_rack_spec(rack, cfgs, visual=visual)
    model = spec.compile()
    if (model.ngeom == 0 and model.neq == 0 and not np.any(model.jnt_limited)
            and not np.any(model.tendon_limited)):
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    def jid(name):
        return model.joint(name).id

    n = rack.drives
    arm = [jid(f"d{i}_arm_hinge") for i in range(n)]
    cage = tuple(int(model.jnt_qposadr[jid(j)]) for j in CAGE_JOINTS) \
        if rack.cage == "compliant" else ()
    return RackModel(
        model, rack, tuple(cfgs),
        np.array([model.actuator(f"d{i}_vcm").id for i in range(n)]),
        np.array([model.jnt_qposadr[j] for j in arm]),
        np.array([model.jnt_dofadr[j] for j in arm]),
        np.array([model.sensor_adr[model.sensor(f"d{i}_accel_a").id] for i in range(n)]),
        np.array([model.sensor_adr[model.sensor(f"d{i}_accel_b").id] for i in range(n)]),
        np.array([model.sensor_adr[model.sensor(f"d{i}_frame_angacc").id]
                  for i in range(n)]),
        cage)
