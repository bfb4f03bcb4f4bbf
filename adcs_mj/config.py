"""Drive configuration: frozen dataclasses in SI units, loaded from TOML and validated once.

The defaults are the 5.25-inch drive of D. B. Davies (MIT, 1991) as restated in
``docs/model.md``; the same numbers are shipped as ``models/thesis_drive.toml``
for users to copy and edit. Everything downstream (analytic model, MuJoCo model,
controllers) trusts a :class:`DriveConfig`: validation happens here, at the edge.

Field names carry their units (``mass_kg``, ``freq_hz``); dimensionless fields say
what they are (``damping_ratio``, ``coupling``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

from adcs_mj.constants import FILTER_CORNERS_HZ  # re-exported: the named sensor filters
from adcs_mj.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib  # noqa: F401 - kept importable from here; files go through adcs_mj.infile
else:  # pragma: no cover
    import tomli as tomllib  # noqa: F401

__all__ = [
    "HDAFlexibleConfig",
    "HDAConfig",
    "ActuatorConfig",
    "ServoConfig",
    "SensorConfig",
    "FrameConfig",
    "SimulationConfig",
    "SnubberConfig",
    "HardeningConfig",
    "AdcsConfig",
    "DriveConfig",
    "default_config",
    "load_config",
    "config_from_dict",
    "config_to_dict",
    "with_overrides",
    "config_fields",
    "flexible_fields",
    "FILTER_CORNERS_HZ",
]


@dataclass(frozen=True)
class HDAFlexibleConfig:
    """The HDA's own in-plane flexible modes (TOML table ``[hda.flexible]``), off by default.

    The source's modal tests of the HDA found no substantial mode below 500 Hz, an
    in-plane rotational mode near 540 Hz and in-plane translational modes near 1700 Hz
    (see ``docs/flexible_modes.md``). When ``enabled``, the HDA is split into two rigid
    bodies: the **base** (on the shock mounts) and the **core**, joined to the base by
    stiff springs -- two slides and a hinge at the core's centre of mass -- whose
    stiffness and damping are solved so that the coupled model has exactly the
    configured modes. The split keeps the HDA's total mass, CoM and inertia
    (``hda.*``), so below the flexible modes the drive is the rigid one.

    Attributes
    ----------
    enabled : bool
        Model the flexible modes. ``False`` (default): the rigid HDA, bit for bit.
    carries : str
        What rides on the core, i.e. where the modes act:

        - ``"arm"`` (default): the actuator bearing with the arm, and with it the track
          reference (the track error is the arm's angle relative to the core); the
          accelerometer pair stays on the base casting. The ADCS then senses a body
          that is not the one the heads are positioned on.
        - ``"sensors"``: the accelerometer pair; the arm stays on the base.
    mass_kg : float
        Core mass, kg (the arm's ``actuator.mass_kg`` included when it carries the
        arm); the base gets ``hda.mass_kg - mass_kg``.
    inertia_kg_m2 : float
        Core moment of inertia about its own CoM (z axis), kg m^2 (the arm as a point
        mass on its bearing included when carried; its own ``actuator.inertia_kg_m2``
        belongs to the arm's DOF, as in the rigid model).
    com_x_m, com_y_m : float
        Core CoM relative to the mount centre, m: also the flexible joints' centre.
    rotation_freq_hz : float
        Damped frequency of the in-plane rotational mode, Hz.
    rotation_damping_ratio : float
        Its damping ratio (0.02 unless measured otherwise).
    translation_freq_hz : float
        Mean damped frequency of the two in-plane translational modes, Hz (one
        isotropic slide stiffness: the two modes are split only by the coupling).
    translation_damping_ratio : float
        Their mean damping ratio.
    """

    enabled: bool = False
    carries: str = "arm"
    mass_kg: float = 1.27
    inertia_kg_m2: float = 2.5e-4
    com_x_m: float = -5.0e-3
    com_y_m: float = 10.0e-3
    rotation_freq_hz: float = 540.0
    rotation_damping_ratio: float = 0.02
    translation_freq_hz: float = 1700.0
    translation_damping_ratio: float = 0.02


@dataclass(frozen=True)
class HDAConfig:
    """Head/disk assembly on its shock mounts (planar, 3 DOF about the mount centre).

    Attributes
    ----------
    mass_kg : float
        Mass of the whole HDA, circuit board and actuator included, kg.
    inertia_kg_m2 : float
        Moment of inertia about the mount centre (z axis), kg m^2.
    com_x_m, com_y_m : float
        Centre-of-mass position relative to the mount centre, m. The source's mass
        matrix ``[[m,0,-m r],[0,m,-m r],[-m r,-m r,I]]`` corresponds to the CoM at
        ``(-r, +r)`` with r = 5 mm, since ``M13 = -m y_c`` and ``M23 = +m x_c``.
    translation_freq_hz, rotation_freq_hz : float
        Measured (damped) natural frequencies of the translational (x and y) and
        rotational (about z) mount modes, Hz.
    translation_damping_ratio, rotation_damping_ratio : float
        Modal damping ratios, dimensionless, in (0, 1).
    stiffness_coupling, damping_coupling : float
        x-y coupling factors ``c_k`` and ``c_b`` of K and B (off-diagonal ``-c k``).
    frequency_convention : str
        How the frequencies and damping ratios become K and B:

        - ``"damped"`` (default, the source's matrices): ``w = 2 pi f`` per axis;
        - ``"natural"``: ``w_n = 2 pi f / sqrt(1 - zeta^2)`` per axis, so that f is the
          damped frequency of each axis taken alone;
        - ``"modal"``: k, k_r, b and b_r solved so that the *coupled* model (the CoM
          offset couples rotation with translation through M) has exactly the measured
          modes -- the mean damped frequency and damping ratio of the two translational
          modes, and those of the rotational mode. Per axis, the source's drive rings
          at 79.3 Hz / zeta 0.255 instead of the measured 75 Hz / 0.225.
    flexible : HDAFlexibleConfig
        The HDA's own flexible modes (``[hda.flexible]``), off by default.
    """

    mass_kg: float = 2.54
    inertia_kg_m2: float = 9.34e-4
    com_x_m: float = -5.0e-3
    com_y_m: float = 5.0e-3
    translation_freq_hz: float = 35.0
    rotation_freq_hz: float = 75.0
    translation_damping_ratio: float = 0.20
    rotation_damping_ratio: float = 0.225
    stiffness_coupling: float = 0.05
    damping_coupling: float = 0.035
    frequency_convention: str = "damped"
    flexible: HDAFlexibleConfig = field(default_factory=HDAFlexibleConfig)

    def _omega(self, freq_hz: float, zeta: float) -> float:
        w = 2.0 * math.pi * freq_hz
        if self.frequency_convention == "natural":
            w /= math.sqrt(1.0 - zeta * zeta)
        return w

    @functools.cached_property
    def _modal_mounts(self) -> tuple[float, float, float, float]:
        # cached on the frozen instance (cached_property writes __dict__ directly)
        return _solve_modal_mounts(self)

    @functools.cached_property
    def flexible_joints(self) -> tuple[float, float, float, float]:
        """Core-to-base springs ``(k_t, k_r, b_t, b_r)`` (N/m, N m/rad, N s/m, N m s/rad).

        Solved so that the coupled model (mounts, base, core) has the configured
        flexible modes (:func:`adcs_mj.analytic.hda.solve_flexible_joints`).

        Raises
        ------
        ConfigError
            If the flexible modes are off or cannot be realised.
        """
        from adcs_mj.analytic.hda import solve_flexible_joints

        return solve_flexible_joints(self)

    @property
    def translation_omega_rad_s(self) -> float:
        """Angular frequency used in the translational K and B, rad/s."""
        return self._omega(self.translation_freq_hz, self.translation_damping_ratio)

    @property
    def rotation_omega_rad_s(self) -> float:
        """Angular frequency used in the rotational K and B, rad/s."""
        return self._omega(self.rotation_freq_hz, self.rotation_damping_ratio)

    @property
    def translation_stiffness_n_per_m(self) -> float:
        """k = w_t^2 m, N/m (solved for the coupled modes with ``"modal"``)."""
        if self.frequency_convention == "modal":
            return self._modal_mounts[0]
        return self.translation_omega_rad_s**2 * self.mass_kg

    @property
    def rotation_stiffness_n_m_per_rad(self) -> float:
        """k_r = w_r^2 I, N m/rad (solved with ``"modal"``)."""
        if self.frequency_convention == "modal":
            return self._modal_mounts[1]
        return self.rotation_omega_rad_s**2 * self.inertia_kg_m2

    @property
    def translation_damping_n_s_per_m(self) -> float:
        """b = 2 zeta_t w_t m, N s/m (solved with ``"modal"``)."""
        if self.frequency_convention == "modal":
            return self._modal_mounts[2]
        return 2.0 * self.translation_damping_ratio * self.translation_omega_rad_s * self.mass_kg

    @property
    def rotation_damping_n_m_s_per_rad(self) -> float:
        """b_r = 2 zeta_r w_r I, N m s/rad (solved with ``"modal"``)."""
        if self.frequency_convention == "modal":
            return self._modal_mounts[3]
        return 2.0 * self.rotation_damping_ratio * self.rotation_omega_rad_s * self.inertia_kg_m2


def _coupled_modes(h: HDAConfig, k: float, kr: float, b: float, br: float):
    """(damped Hz, zeta) of the mean translational and the rotational mode of M, B, K."""
    import numpy as np

    # imported here: the analytic package imports this module
    from adcs_mj.analytic.hda import mount_matrices

    m, inertia = h.mass_kg, h.inertia_kg_m2
    mass, damp, stiff = mount_matrices(h, (k, kr), (b, br))
    minv = np.linalg.inv(mass)
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ stiff, -minv @ damp]])
    lam, vec = np.linalg.eig(a)
    upper = np.flatnonzero(lam.imag > 0)
    if len(upper) != 3:
        return None
    # the rotational mode is the one whose kinetic energy is most in theta
    diag = np.array([m, m, inertia])
    share = [diag[2] * abs(vec[2, i]) ** 2 / float(diag @ np.abs(vec[:3, i]) ** 2)
             for i in upper]
    rot = upper[int(np.argmax(share))]
    trans = [i for i in upper if i != rot]
    fd = lambda i: lam[i].imag / (2 * math.pi)  # noqa: E731
    zeta = lambda i: -lam[i].real / abs(lam[i])  # noqa: E731
    return (np.mean([fd(i) for i in trans]), np.mean([zeta(i) for i in trans]),
            fd(rot), zeta(rot))


def _solve_modal_mounts(h: HDAConfig) -> tuple[float, float, float, float]:
    """k, k_r, b, b_r that give the coupled model the configured modes (``"modal"``).

    Raises
    ------
    ConfigError
        If no positive mount stiffness and damping reproduces them.
    """
    import numpy as np
    from scipy.optimize import least_squares

    target = np.array([h.translation_freq_hz, h.translation_damping_ratio,
                       h.rotation_freq_hz, h.rotation_damping_ratio])
    wt, wr = 2 * math.pi * h.translation_freq_hz, 2 * math.pi * h.rotation_freq_hz
    x0 = np.log([wt**2 * h.mass_kg, wr**2 * h.inertia_kg_m2,
                 2 * h.translation_damping_ratio * wt * h.mass_kg,
                 2 * h.rotation_damping_ratio * wr * h.inertia_kg_m2])

    def residual(logx):
        with np.errstate(all="ignore"):
            got = _coupled_modes(h, *np.exp(logx))
        if got is None or not np.all(np.isfinite(got)):
            return np.full(4, 1e3)  # overdamped or degenerate: far from any target
        return (np.array(got) - target) / target

    # log-parameters within 6 decades of the per-axis guess keep every matrix finite
    fit = least_squares(residual, x0, bounds=(x0 - 14.0, x0 + 14.0), xtol=1e-15,
                        ftol=1e-15, gtol=1e-15)
    sol = fit.x
    if np.max(np.abs(residual(sol))) > 1e-9:
        raise ConfigError("hda.frequency_convention", "modal",
                          "mount frequencies and damping ratios that some positive "
                          "stiffness and damping can give the coupled HDA; these cannot "
                          "(use 'damped' or 'natural')",
                          related=tuple(f"hda.{k}" for k in (
                              "translation_freq_hz", "rotation_freq_hz",
                              "translation_damping_ratio", "rotation_damping_ratio",
                              "mass_kg", "inertia_kg_m2", "com_x_m", "com_y_m")))
    return tuple(float(v) for v in np.exp(sol))


@dataclass(frozen=True)
class ActuatorConfig:
    """Balanced rotary actuator and its voice-coil motor.

    Attributes
    ----------
    inertia_kg_m2 : float
        Arm inertia about its bearing, kg m^2.
    torque_constant_n_m_per_a : float
        VCM torque constant K_t, N m/A.
    amplifier_a_per_v : float
        Power-amplifier transconductance, A/V.
    mass_kg : float
        Arm mass, kg. Part of ``hda.mass_kg``; only splits the MuJoCo bodies (the arm
        is balanced, so its mass sits on the bearing axis).
    pivot_x_m, pivot_y_m : float
        Bearing position relative to the mount centre, m (geometry of the MuJoCo
        model; the analytic model does not depend on it).
    current_loop_bandwidth_hz : float
        Bandwidth of the amplifier's current loop, Hz: the coil current follows the
        commanded one through ``w_b / (s + w_b)``, ``w_b = 2 pi f``. ``inf`` (default)
        is an ideal current source (the source's and every path's but ``"analog"``;
        a finite bandwidth is modelled with ``adcs.path = "analog"`` only, see
        ``docs/compensators.md``). In TOML ``inf``; in JSON ``null`` means ``inf``.
    """

    inertia_kg_m2: float = 9.8122e-5
    torque_constant_n_m_per_a: float = 0.25839
    amplifier_a_per_v: float = 1.0
    mass_kg: float = 0.03
    pivot_x_m: float = 0.045
    pivot_y_m: float = -0.035
    current_loop_bandwidth_hz: float = math.inf


@dataclass(frozen=True)
class ServoConfig:
    """Digital head-positioning servo: detent (track following) and seek (velocity loop).

    Attributes
    ----------
    sample_rate_hz : float
        Servo sample rate, Hz (zero-order hold on the amplifier input).
    tracks_per_rad : float
        Position-error gain K_tpd: tracks per radian of arm-to-HDA angle.
    detent_gain : float
        K_p,det, amplifier volts per (lead-filtered) track of error.
    detent_lead_num, detent_lead_den : tuple of float
        Lead compensator C_det(s) = num(s)/den(s), descending powers of s (s in rad/s).
    seek_gain_a_per_rad_s : float
        K_p,seek, amplifier input per rad/s of velocity error (C_seek = 1).
    current_limit_a : float
        Coil-current limit during seeks (and the actuator's ctrlrange), A.
    seek_decel_fraction : float
        The velocity profile decelerates at this fraction of the arm's maximum
        acceleration ``K_t I_lim / I_act``; the margin keeps the loop out of saturation.
    coast_velocity_rad_s : float
        Cap of the velocity profile (coast), rad/s of arm-to-HDA angle.
    detent_switch_tracks : float
        Distance to go below which the servo switches from seek to detent, tracks.
    """

    sample_rate_hz: float = 20000.0
    tracks_per_rad: float = 3.4277e4
    detent_gain: float = 0.210
    detent_lead_num: tuple[float, ...] = (0.61693, 841.86)
    detent_lead_den: tuple[float, ...] = (1.0, 4628.9)
    seek_gain_a_per_rad_s: float = 1.667
    current_limit_a: float = 0.35
    seek_decel_fraction: float = 0.7
    coast_velocity_rad_s: float = 6.0
    detent_switch_tracks: float = 0.5

    @property
    def sample_period_s(self) -> float:
        """Servo sample period, s."""
        return 1.0 / self.sample_rate_hz


@dataclass(frozen=True)
class SensorConfig:
    """Angular-acceleration sensor Q: two linear accelerometers on the HDA.

    Attributes
    ----------
    gain_v_per_rad_s2 : float
        Nominal sensor gain Q, V per rad/s^2 (after the difference amplifier).
    gain_error : float
        Relative error of the real sensor gain: the sensor outputs ``(1 + e) Q``
        while ``L_opt`` is computed from the nominal Q. Dimensionless, > -1.
    separation_m : float
        Distance between the two accelerometers, m.
    filter : str
        Default anti-noise filter: ``"none"``, ``"lp200"`` or ``"lp400"``.
    filter_damping_ratio : float
        Damping ratio of the two-pole low-pass filters (0.7 in the source).
    noise_rms_g : float
        White measurement noise of each accelerometer at the servo rate, g rms
        (0 = ideal; the source's quartz units resolve 0.002 g).
    delay_s : float
        Conversion delay of the accelerometer channel, s: the servo's sample k uses the
        readings taken at ``t_k - delay_s`` (an ADC's conversion and transfer time).
        0 (default) is a reading at the sample instant. A whole number of physics steps
        (``simulation.timestep_s``), so that the reading falls on a physics step; see
        ``docs/timing.md``.
    gain_error_a, gain_error_b : float
        Each accelerometer's own sensitivity error (on top of ``gain_error``); unequal
        values mismatch the pair, which leaks linear acceleration into the angular
        estimate. Dimensionless, > -1.
    transverse_sensitivity : float
        Share of the in-plane acceleration perpendicular to the sensing axis that each
        accelerometer reads (piezo sheets: up to 0.05). Dimensionless, |t| < 1.
    discharge_time_s : float
        AC coupling of the charge amplifier: a first-order high-pass with this time
        constant, s (the source's units: about 0.1 s); 0 = DC-coupled.
    resonance_hz : float
        Mechanical resonance of the accelerometers (the source's: 120 kHz), Hz; 0 = none.
    resonance_damping_ratio : float
        Its damping ratio (piezo units: 0.01-0.05).
    noise_density_g_rthz : float
        White noise density of each accelerometer, g/sqrt(Hz) (adds, in power, to
        ``noise_rms_g``: sigma^2 = noise_rms_g^2 + density^2 * sample_rate / 2).
    range_g : float
        Measuring range: readings clip at +-range, g; 0 = unlimited.
    adc_bits : float
        Converter resolution, bits (a whole number); 0 = an ideal converter.
    adc_range_g : float
        The converter's full scale, +-g (needed when ``adc_bits > 0``).
    faults : tuple of SensorFault
        Scheduled accelerometer faults (``[[sensor.faults]]``, see ``docs/faults.md``
        and :mod:`adcs_mj.physics.faults`); none by default.
    """

    gain_v_per_rad_s2: float = 1.0
    gain_error: float = 0.0
    separation_m: float = 0.05
    filter: str = "none"
    filter_damping_ratio: float = 0.7
    noise_rms_g: float = 0.0
    delay_s: float = 0.0
    gain_error_a: float = 0.0
    gain_error_b: float = 0.0
    transverse_sensitivity: float = 0.0
    discharge_time_s: float = 0.0
    resonance_hz: float = 0.0
    resonance_damping_ratio: float = 0.025
    noise_density_g_rthz: float = 0.0
    range_g: float = 0.0
    adc_bits: float = 0.0
    adc_range_g: float = 0.0
    faults: tuple = ()


@dataclass(frozen=True)
class FrameConfig:
    """Supporting frame when it is free to move (shaker table or ``--frame mounted``).

    Attributes
    ----------
    mass_kg : float
        Moving mass of frame plus table, kg. Driven scenarios push it with
        ``mass * a_cmd``; a large mass makes it an acceleration source.
    inertia_kg_m2 : float
        Its moment of inertia about the mount centre, kg m^2.
    """

    mass_kg: float = 1.0e5
    inertia_kg_m2: float = 1.0e3


@dataclass(frozen=True)
class AdcsConfig:
    """How the ADCS signal reaches the coil current (``docs/compensators.md``).

    Attributes
    ----------
    path : str
        ``"digital"`` (the source's: the sampled accelerometers, scaled and filtered,
        summed into the amplifier input; the measurement at t_k still holds the
        reaction of the current held before it, a parasitic loop that limits L to
        ~8.3 L_opt at 20 kHz) or ``"decoupled"`` (the controller removes its own
        previous current's predicted share from each sample and solves the algebraic
        loop within the sample, so the sampled loop behaves like the continuous one)
        or ``"analog"`` (the accelerometer signal, through ``sensor.filter`` realised
        as an analog filter, summed into the current amplifier continuously while the
        position loop stays digital; with ``actuator.current_loop_bandwidth_hz``).
    coupling_error : float
        Relative error of the coil-current-to-measured-HDA-acceleration coefficient the
        ``"decoupled"`` path assumes (0: the model's exact value). Dimensionless, > -1.
    compensator_num, compensator_den : tuple of float
        A discrete-time filter ``C(z) = num(z) / den(z)`` (descending powers of z, at
        the servo period) in the ADCS path after the sensor filter, dimensionless
        (``L_opt`` with ``C = 1`` is the static compensation). Proper
        (``len(num) <= len(den)``), ``den[0] != 0``, poles inside the unit circle.
        Default ``(1.0,) / (1.0,)``: none. In TOML also as ``[adcs.compensator]`` with
        ``num`` and ``den``; ``adcs-mj design`` writes one (``docs/design.md``).
    supervisor : str
        ``"off"`` (default) or ``"on"``: a supervisor that watches what the servo sees
        and fades the ADCS feed out when a sensor fails (``docs/faults.md``).
    supervisor_* : float
        Its detection thresholds, windows and fade times; their meaning and defaults
        are in ``docs/faults.md`` (:mod:`adcs_mj.controllers.supervisor`).
    """

    path: str = "digital"
    coupling_error: float = 0.0
    compensator_num: tuple[float, ...] = (1.0,)
    compensator_den: tuple[float, ...] = (1.0,)
    supervisor: str = "off"
    supervisor_rail_fraction: float = 0.98
    supervisor_common_bound_g: float = 2000.0
    supervisor_angular_bound_rad_s2: float = 5e5
    supervisor_frozen_s: float = 5e-4
    supervisor_motion_g: float = 0.002
    supervisor_jump_g: float = 0.5
    supervisor_correlation: float = 0.7
    supervisor_feed_error: float = 0.3
    supervisor_window_s: float = 2e-3
    supervisor_settle_s: float = 0.02
    supervisor_worse_ratio: float = 1.25
    supervisor_better_ratio: float = 1.0
    supervisor_pes_floor_tracks: float = 0.03
    supervisor_hold_s: float = 5e-3
    supervisor_fade_out_s: float = 5e-4
    supervisor_fade_in_s: float = 2e-3
    supervisor_reaction_error: float = 0.25
    supervisor_reaction_floor_rad_s2: float = 30.0
    supervisor_fade_out_slow_s: float = 3e-3

    @property
    def has_compensator(self) -> bool:
        """Whether ``C(z)`` is anything but the identity."""
        return not (len(self.compensator_num) == 1 and len(self.compensator_den) == 1
                    and self.compensator_num[0] == self.compensator_den[0])


@dataclass(frozen=True)
class SimulationConfig:
    """Physics settings of the MuJoCo model (the servo rate is ``servo.sample_rate_hz``).

    Attributes
    ----------
    timestep_s : float
        Physics timestep, s. Must divide the servo sample period into a whole number.
    integrator : str
        MuJoCo integrator: ``"Euler"``, ``"implicitfast"``, ``"implicit"`` or ``"RK4"``.
        RK4 by default: a first-order integrator shifts the phase of the HDA's
        response by about ``w h / 2``, which at ``L_opt`` is comparable to the ADCS
        residual itself (measured: 8-20 % error in the 40-150 Hz residual with
        ``implicitfast``, 3e-5 with RK4, both at h = 1e-5 s).
    """

    timestep_s: float = 1.0e-5
    integrator: str = "RK4"

    def steps_per_sample(self, sample_rate_hz: float) -> int:
        """Physics steps per servo sample (exact by validation)."""
        return int(round(1.0 / (sample_rate_hz * self.timestep_s)))


@dataclass(frozen=True)
class SnubberConfig:
    """Snubbers: stops that limit the HDA's travel on its mounts (off by default).

    Realised as one-sided joint limits on the mount joints ``hda_x``, ``hda_y`` (at
    +-``gap_m``) and ``hda_theta`` (at +-``gap_m / lever_arm_m``), whose MuJoCo
    soft-constraint parameters are set so that the stop pushes back with the force of a
    Kelvin-Voigt contact, ``f = k_c p + c_c dp/dt`` for a penetration ``p > 0`` and
    never pulls (``docs/snubbers.md``).

    Attributes
    ----------
    mode : str
        ``"off"`` (default: the ideal drive, no stops) or ``"on"``.
    gap_m : float
        Clearance between the HDA and each stop at rest, m.
    stiffness_n_per_m : float
        Contact stiffness ``k_c`` of a translational stop, N/m.
    damping_ratio : float
        Contact damping ratio ``zeta_c``: ``c_c = 2 zeta_c sqrt(k_c m_c)`` with ``m_c``
        the effective mass at the stop (``1 / (M^-1)_jj`` of the stop's joint), in [0, 1).
    lever_arm_m : float
        Distance of the stops from the mount centre, m: the rotational stop sits at
        ``gap_m / lever_arm_m`` rad with stiffness ``k_c lever^2`` N m/rad.
    """

    mode: str = "off"
    gap_m: float = 5.0e-4
    stiffness_n_per_m: float = 1.0e7
    damping_ratio: float = 0.2
    lever_arm_m: float = 0.1


@dataclass(frozen=True)
class HardeningConfig:
    """Hardening (cubic) mounts: rubber stiffens as it is compressed (off by default).

    Each mount joint's spring becomes ``F = -k_j q (1 + (q / q_h)^2)`` (``k_j`` its
    linear stiffness), realised as the cubic coefficient ``k_j / q_h^2`` of MuJoCo's
    polynomial joint stiffness, whose potential ``k_j q^2 / 2 + k_j q^4 / (4 q_h^2)``
    MuJoCo's energy includes. The x-y coupling tendon stays linear.

    Attributes
    ----------
    translation_length_m : float
        ``q_h`` of ``hda_x`` and ``hda_y``: the deflection at which the cubic force
        equals the linear one, m; 0 (default) = linear.
    rotation_angle_rad : float
        ``q_h`` of ``hda_theta``, rad; 0 (default) = linear.
    """

    translation_length_m: float = 0.0
    rotation_angle_rad: float = 0.0


@dataclass(frozen=True)
class DriveConfig:
    """Complete configuration of one simulated drive.

    The derived optimal ADCS gain is :attr:`l_opt`.
    """

    hda: HDAConfig = field(default_factory=HDAConfig)
    actuator: ActuatorConfig = field(default_factory=ActuatorConfig)
    servo: ServoConfig = field(default_factory=ServoConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    frame: FrameConfig = field(default_factory=FrameConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    adcs: AdcsConfig = field(default_factory=AdcsConfig)
    snubber: SnubberConfig = field(default_factory=SnubberConfig)
    hardening: HardeningConfig = field(default_factory=HardeningConfig)

    def __post_init__(self):
        _validate(self)

    @property
    def l_opt(self) -> float:
        """Optimal ADCS gain ``L_opt = I_act / (K_t K_amp Q)``, V per V of sensor output.

        Computed from the *nominal* sensor gain: a sensor gain error is exactly what
        a production drive cannot see.
        """
        a = self.actuator
        return a.inertia_kg_m2 / (
            a.torque_constant_n_m_per_a * a.amplifier_a_per_v * self.sensor.gain_v_per_rad_s2
        )

    @property
    def steps_per_sample(self) -> int:
        """Physics steps per servo sample."""
        return self.simulation.steps_per_sample(self.servo.sample_rate_hz)

    @property
    def sensor_delay_split(self) -> tuple[int, int]:
        """``sensor.delay_s`` as ``(whole servo periods, remaining physics steps)``.

        ``delay_s = periods * T + steps * h`` with ``0 <= steps < steps_per_sample``.
        """
        total = int(round(self.sensor.delay_s / self.simulation.timestep_s))
        return divmod(total, self.steps_per_sample)


#: Most physics steps per servo sample (1e5: h >= 5e-10 s at 20 kHz). The sampled
#: analytic model composes them one by one and MuJoCo takes each: 1e-12 s hung at load.
MAX_STEPS_PER_SAMPLE = 100_000
#: Longest ``sensor.delay_s``, servo periods (10 ms at 20 kHz; an ADC's conversion and
#: transfer take a fraction of one). A delay line of ``delay_s / T`` states is built.
MAX_DELAY_PERIODS = 200

#: The nested table ``[hda.flexible]``: dotted names ``hda.flexible.<field>``.
_FLEX = "hda.flexible"

_SECTIONS = {
    "hda": HDAConfig,
    "actuator": ActuatorConfig,
    "servo": ServoConfig,
    "sensor": SensorConfig,
    "frame": FrameConfig,
    "simulation": SimulationConfig,
    "adcs": AdcsConfig,
    "snubber": SnubberConfig,
    "hardening": HardeningConfig,
}

_CHOICES = {
    "hda.frequency_convention": ("damped", "natural", "modal"),
    "hda.flexible.carries": ("arm", "sensors"),
    "sensor.filter": tuple(FILTER_CORNERS_HZ),
    "simulation.integrator": ("Euler", "implicitfast", "implicit", "RK4"),
    "adcs.path": ("digital", "decoupled", "analog"),
    "adcs.supervisor": ("off", "on"),
    "snubber.mode": ("off", "on"),
}

#: Fields that must be strictly positive.
_POSITIVE = {
    "hda.mass_kg", "hda.inertia_kg_m2", "hda.translation_freq_hz", "hda.rotation_freq_hz",
    "actuator.inertia_kg_m2", "actuator.torque_constant_n_m_per_a",
    "actuator.amplifier_a_per_v", "actuator.mass_kg",
    "servo.sample_rate_hz", "servo.tracks_per_rad", "servo.detent_gain",
    "servo.seek_gain_a_per_rad_s", "servo.current_limit_a", "servo.coast_velocity_rad_s",
    "servo.detent_switch_tracks",
    "sensor.gain_v_per_rad_s2", "sensor.separation_m",
    "frame.mass_kg", "frame.inertia_kg_m2", "simulation.timestep_s",
    "snubber.gap_m", "snubber.stiffness_n_per_m", "snubber.lever_arm_m",
    "adcs.supervisor_common_bound_g",
    "adcs.supervisor_angular_bound_rad_s2", "adcs.supervisor_frozen_s",
    "adcs.supervisor_motion_g", "adcs.supervisor_window_s", "adcs.supervisor_worse_ratio",
    "adcs.supervisor_jump_g", "adcs.supervisor_feed_error",
    "adcs.supervisor_settle_s",
    "adcs.supervisor_better_ratio", "adcs.supervisor_pes_floor_tracks",
    "adcs.supervisor_hold_s", "adcs.supervisor_fade_out_s", "adcs.supervisor_fade_in_s",
    "adcs.supervisor_reaction_error", "adcs.supervisor_reaction_floor_rad_s2",
    "adcs.supervisor_fade_out_slow_s",
}

#: Fields that are ratios in the open interval (0, 1).
_UNIT_INTERVAL = {
    "hda.translation_damping_ratio", "hda.rotation_damping_ratio",
    "servo.seek_decel_fraction", "sensor.filter_damping_ratio",
    # a share of the sensor's range, a correlation coefficient: above 1 they never fire
    "adcs.supervisor_rail_fraction", "adcs.supervisor_correlation",
}

#: The same two kinds of field in the nested table ``[hda.flexible]`` (kept apart: the
#: flat sets above hold ``section.field`` names only).
_FLEX_POSITIVE = {"hda.flexible.mass_kg", "hda.flexible.inertia_kg_m2",
                  "hda.flexible.rotation_freq_hz", "hda.flexible.translation_freq_hz"}
_FLEX_UNIT_INTERVAL = {"hda.flexible.rotation_damping_ratio",
                       "hda.flexible.translation_damping_ratio"}

#: Lowest servo rate accepted: ten times the ~400 Hz position-loop bandwidth.
MIN_SAMPLE_RATE_HZ = 4000.0


def config_fields() -> dict[str, type]:
    """Every configuration field by dotted TOML name, with its Python type.

    Returns
    -------
    dict
        ``{"hda.mass_kg": float, ..., "sensor.filter": str, ...}``.
    """
    out = {}
    for sec, cls in _SECTIONS.items():
        for f in fields(cls):
            if f"{sec}.{f.name}" == _FLEX:
                continue  # the nested table: see flexible_fields()
            out[f"{sec}.{f.name}"] = type(getattr(cls(), f.name))
    return out


def flexible_fields() -> dict[str, type]:
    """The fields of the nested table ``[hda.flexible]`` by dotted name, with their types.

    Kept out of :func:`config_fields` (the flat fields of each section); they are set
    in TOML under ``[hda.flexible]`` or by :func:`with_overrides` as
    ``"hda.flexible.rotation_freq_hz"`` etc.

    Returns
    -------
    dict
        ``{"hda.flexible.enabled": bool, ...}``.
    """
    return {f"{_FLEX}.{f.name}": type(getattr(HDAFlexibleConfig(), f.name))
            for f in fields(HDAFlexibleConfig)}


def _check_number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(name, value, "a number")
    if not math.isfinite(value):
        raise ConfigError(name, value, "a finite number")
    return float(value)


#: The one field that may be infinite (an ideal current source); JSON writes it as null.
_MAY_BE_INF = "actuator.current_loop_bandwidth_hz"
_BANDWIDTH_ALLOWED = "a bandwidth in Hz > 0, or inf (an ideal current source)"


#: The list of tables ``[[sensor.faults]]`` (adcs_mj.fault_table checks its rows).
_FAULTS = "sensor.faults"


def _coerce(name: str, default: Any, value: Any) -> Any:
    """Convert a TOML value to the type of the field's default, or raise ConfigError."""
    if name == _FAULTS:
        from adcs_mj.fault_table import faults_from_value

        return faults_from_value(value)
    if name == _MAY_BE_INF:
        if value is None:  # strict JSON's form of inf (adcs_mj.jsonio)
            return math.inf
        if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "infinity"):
            return math.inf
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or math.isnan(value) or not value > 0:
            raise ConfigError(name, value, _BANDWIDTH_ALLOWED)
        return float(value)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(name, value, "true or false")
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(name, value, f"one of {list(_CHOICES.get(name, ()))}")
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) == 0:
            raise ConfigError(name, value, "a non-empty list of finite numbers")
        return tuple(_check_number(f"{name}[{i}]", v) for i, v in enumerate(value))
    return _check_number(name, value)


def _validate(cfg: DriveConfig) -> None:
    """Check every range and cross-field constraint; raise ConfigError on the first failure."""
    parts = [(sec, getattr(cfg, sec)) for sec in _SECTIONS] + [(_FLEX, cfg.hda.flexible)]
    for sec, part in parts:
        if not dataclasses.is_dataclass(part):
            raise ConfigError(sec, part, "a table of fields")
        for f in fields(part):
            name = f"{sec}.{f.name}"
            v = getattr(part, f.name)
            if name == _FLEX:
                continue  # checked as its own table
            if name == _FAULTS:
                if v != ():
                    _coerce(name, (), v)  # each row, naming sensor.faults[i].field
                continue
            if isinstance(f.default, bool):
                if not isinstance(v, bool):
                    raise ConfigError(name, v, "true or false")
                continue
            if name in _CHOICES:
                if v not in _CHOICES[name]:
                    raise ConfigError(name, v, f"one of {list(_CHOICES[name])}")
                continue
            if isinstance(v, tuple):
                if len(v) == 0:  # direct construction bypasses _coerce's check
                    raise ConfigError(name, list(v), "a non-empty list of finite numbers")
                for i, x in enumerate(v):
                    _check_number(f"{name}[{i}]", x)
                continue
            if name == _MAY_BE_INF:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                    raise ConfigError(name, v, _BANDWIDTH_ALLOWED)
                continue
            _check_number(name, v)
            if name in _POSITIVE | _FLEX_POSITIVE and not v > 0:
                raise ConfigError(name, v, "a finite number > 0")
            if name in _UNIT_INTERVAL | _FLEX_UNIT_INTERVAL and not 0 < v < 1:
                raise ConfigError(name, v, "a number in the open interval (0, 1)")

    h = cfg.hda
    # K and B have x-y blocks [[k, -c k], [-c k, k]]: positive definite iff |c| < 1.
    for name, c, what in (
        ("hda.stiffness_coupling", h.stiffness_coupling, "K"),
        ("hda.damping_coupling", h.damping_coupling, "B"),
    ):
        if not -1 < c < 1:
            raise ConfigError(name, c,
                              f"|c| < 1 so that the mount matrix {what} is positive definite")
    r2 = h.com_x_m**2 + h.com_y_m**2
    if not h.inertia_kg_m2 > h.mass_kg * r2:
        raise ConfigError(
            "hda.inertia_kg_m2", h.inertia_kg_m2,
            f"> mass_kg * |com|^2 = {h.mass_kg * r2:.6g} kg m^2 "
            "(the inertia about the mount centre includes the CoM's parallel-axis term)",
            related=("hda.mass_kg", "hda.com_x_m", "hda.com_y_m"),
        )
    if h.frequency_convention == "modal":
        h.translation_stiffness_n_per_m  # noqa: B018 - solve now: fail at load, not later
    if h.flexible.enabled:
        _validate_flexible(cfg)
    a = cfg.actuator
    if not a.mass_kg < h.mass_kg:
        raise ConfigError("actuator.mass_kg", a.mass_kg,
                          f"< hda.mass_kg = {h.mass_kg} (the arm is part of the HDA)",
                          related=("hda.mass_kg",))
    s = cfg.servo
    if len(s.detent_lead_den) < len(s.detent_lead_num):
        raise ConfigError("servo.detent_lead_num", list(s.detent_lead_num),
                          "a proper lead compensator: no more numerator than denominator "
                          "coefficients", related=("servo.detent_lead_den",))
    if s.detent_lead_den[0] == 0:
        raise ConfigError("servo.detent_lead_den", list(s.detent_lead_den),
                          "a non-zero leading coefficient")
    if s.sample_rate_hz < MIN_SAMPLE_RATE_HZ:
        raise ConfigError(
            "servo.sample_rate_hz", s.sample_rate_hz,
            f">= {MIN_SAMPLE_RATE_HZ:g} Hz (ten times the ~400 Hz position-loop bandwidth)",
        )
    n = 1.0 / (s.sample_rate_hz * cfg.simulation.timestep_s)
    if round(n) < 1 or abs(n - round(n)) > 1e-6 * n:
        raise ConfigError(
            "simulation.timestep_s", cfg.simulation.timestep_s,
            f"a whole fraction of the servo sample period {1.0 / s.sample_rate_hz:.6g} s "
            f"(got {n:.6g} physics steps per sample)",
            related=("servo.sample_rate_hz",),
        )
    if round(n) > MAX_STEPS_PER_SAMPLE:  # every model (MuJoCo's, the sampled one) steps them
        raise ConfigError(
            "simulation.timestep_s", cfg.simulation.timestep_s,
            f"at most {MAX_STEPS_PER_SAMPLE} physics steps per servo sample (a timestep >= "
            f"{1.0 / (s.sample_rate_hz * MAX_STEPS_PER_SAMPLE):.3g} s at "
            f"{s.sample_rate_hz:g} Hz; got {n:.3g} steps)", related=("servo.sample_rate_hz",))
    if cfg.sensor.gain_error <= -1:
        raise ConfigError("sensor.gain_error", cfg.sensor.gain_error, "a relative error > -1")
    if cfg.sensor.noise_rms_g < 0:
        raise ConfigError("sensor.noise_rms_g", cfg.sensor.noise_rms_g, "a number >= 0")
    if cfg.adcs.coupling_error <= -1:
        raise ConfigError("adcs.coupling_error", cfg.adcs.coupling_error, "a relative error > -1")
    _validate_compensator(cfg.adcs)
    _validate_analog(cfg)
    from adcs_mj import physical_ranges

    physical_ranges.check(cfg)  # beyond any real part, or beyond what h integrates
    se = cfg.sensor
    for name in ("gain_error_a", "gain_error_b"):
        if getattr(se, name) <= -1:
            raise ConfigError(f"sensor.{name}", getattr(se, name), "a relative error > -1")
    if not abs(se.transverse_sensitivity) < 1:
        raise ConfigError("sensor.transverse_sensitivity", se.transverse_sensitivity,
                          "a share of the perpendicular acceleration with |t| < 1")
    for name in ("discharge_time_s", "noise_density_g_rthz", "range_g", "adc_range_g"):
        if getattr(se, name) < 0:
            raise ConfigError(f"sensor.{name}", getattr(se, name), "a number >= 0 (0: off)")
    if se.resonance_hz < 0:
        raise ConfigError("sensor.resonance_hz", se.resonance_hz, "a frequency >= 0 Hz (0: none)")
    if not 0 < se.resonance_damping_ratio < 1:
        raise ConfigError("sensor.resonance_damping_ratio", se.resonance_damping_ratio,
                          "a number in the open interval (0, 1)")
    if se.adc_bits < 0 or se.adc_bits != int(se.adc_bits) or se.adc_bits > 32:
        raise ConfigError("sensor.adc_bits", se.adc_bits, "a whole number of bits, 0 (ideal) to 32")
    if se.adc_bits > 0 and se.adc_range_g <= 0:
        raise ConfigError("sensor.adc_range_g", se.adc_range_g,
                          "a full scale > 0 g when sensor.adc_bits > 0",
                          related=("sensor.adc_bits",))
    if not 0 <= cfg.snubber.damping_ratio < 1:
        raise ConfigError("snubber.damping_ratio", cfg.snubber.damping_ratio,
                          "a contact damping ratio in [0, 1)")
    for name in ("translation_length_m", "rotation_angle_rad"):
        if getattr(cfg.hardening, name) < 0:
            raise ConfigError(f"hardening.{name}", getattr(cfg.hardening, name),
                              "a hardening deflection > 0, or 0 for a linear mount")
    if cfg.adcs.supervisor == "on" and cfg.adcs.path != "digital":
        raise ConfigError("adcs.supervisor", "on", f"'off' with adcs.path = "
                          f"{cfg.adcs.path!r} (the supervisor scales the digital path's feed)",
                          related=("adcs.path",))
    if not cfg.adcs.supervisor_better_ratio <= cfg.adcs.supervisor_worse_ratio:
        raise ConfigError("adcs.supervisor_better_ratio", cfg.adcs.supervisor_better_ratio,
                          f"<= adcs.supervisor_worse_ratio = {cfg.adcs.supervisor_worse_ratio}"
                          " (the hysteresis between fading out and back in)",
                          related=("adcs.supervisor_worse_ratio",))
    if se.faults and cfg.adcs.path == "analog":
        raise ConfigError("sensor.faults", [f.to_dict() for f in se.faults],
                          "none with adcs.path = 'analog' (faults act on the sampled "
                          "channel; the analog path reads the sensors continuously)",
                          related=("adcs.path",))
    delay, h = cfg.sensor.delay_s, cfg.simulation.timestep_s
    steps = delay / h
    if delay < 0 or abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise ConfigError(
            "sensor.delay_s", delay,
            f"0 or a whole number of physics steps >= 0 (a multiple of "
            f"simulation.timestep_s = {h:g} s)", related=("simulation.timestep_s",))
    if delay > MAX_DELAY_PERIODS / cfg.servo.sample_rate_hz:  # one state per period held
        raise ConfigError(
            "sensor.delay_s", delay,
            f"a conversion delay of at most {MAX_DELAY_PERIODS} servo periods "
            f"({MAX_DELAY_PERIODS / cfg.servo.sample_rate_hz:g} s at "
            f"{cfg.servo.sample_rate_hz:g} Hz): the sampled model and the sensor channel "
            "hold one state per period of delay", related=("servo.sample_rate_hz",))


def _validate_flexible(cfg: DriveConfig) -> None:
    """Cross-field checks of ``[hda.flexible]`` (only when it is enabled)."""
    h, fx = cfg.hda, cfg.hda.flexible
    if not fx.mass_kg < h.mass_kg:
        raise ConfigError("hda.flexible.mass_kg", fx.mass_kg,
                          f"< hda.mass_kg = {h.mass_kg} (the core is part of the HDA)",
                          related=("hda.mass_kg",))
    if fx.carries == "arm" and not fx.mass_kg > cfg.actuator.mass_kg:
        raise ConfigError("hda.flexible.mass_kg", fx.mass_kg,
                          f"> actuator.mass_kg = {cfg.actuator.mass_kg} (the core carries the arm)",
                          related=("actuator.mass_kg", "hda.flexible.carries"))
    if not fx.translation_freq_hz > fx.rotation_freq_hz:
        raise ConfigError("hda.flexible.translation_freq_hz", fx.translation_freq_hz,
                          f"> hda.flexible.rotation_freq_hz = {fx.rotation_freq_hz} Hz "
                          "(the modes are told apart by frequency order)",
                          related=("hda.flexible.rotation_freq_hz",))
    if not min(fx.rotation_freq_hz, fx.translation_freq_hz) > 3 * max(
            h.translation_freq_hz, h.rotation_freq_hz):
        raise ConfigError("hda.flexible.rotation_freq_hz", fx.rotation_freq_hz,
                          "well above the mount modes (> 3 times hda.*_freq_hz)",
                          related=("hda.flexible.translation_freq_hz", "hda.translation_freq_hz",
                                   "hda.rotation_freq_hz"))
    step_hz = 1.0 / cfg.simulation.timestep_s
    if not fx.translation_freq_hz < 0.05 * step_hz:
        raise ConfigError("hda.flexible.translation_freq_hz", fx.translation_freq_hz,
                          f"< {0.05 * step_hz:g} Hz (5 % of the physics step rate, so that "
                          "RK4 resolves the mode)", related=("simulation.timestep_s",))
    h.flexible_joints  # noqa: B018 - solve now: fail at load, not later


def _validate_analog(cfg: DriveConfig) -> None:
    """What the analog ADCS path can model, and the current loop only with it.

    The analog path reads the accelerometer pair continuously (through the analog
    sensor filter): a conversion delay, a converter, noise streams, a range clip, the
    accelerometers' resonance and AC coupling, their mismatch and transverse
    sensitivity, and a digital ``C(z)`` belong to a sampled channel. A finite current
    loop is modelled in the analog path's hybrid loop only.
    """
    se, bw = cfg.sensor, cfg.actuator.current_loop_bandwidth_hz
    if cfg.adcs.path != "analog":
        if bw != math.inf:
            raise ConfigError("actuator.current_loop_bandwidth_hz", bw,
                              f"inf with adcs.path = {cfg.adcs.path!r} (a finite current "
                              "loop is modelled with adcs.path = 'analog' only)",
                              related=("adcs.path",))
        return
    why = "0 with adcs.path = 'analog' (it reads the accelerometers continuously, not "
    for name, what in (("delay_s", "through a sampled channel)"),
                       ("adc_bits", "through a converter)"),
                       ("noise_rms_g", "with the sampled channel's noise streams)"),
                       ("noise_density_g_rthz", "with the sampled channel's noise streams)"),
                       ("range_g", "through a clipping range)"),
                       ("resonance_hz", "through the sampled resonance model)"),
                       ("discharge_time_s", "through the sampled AC coupling)"),
                       ("gain_error_a", "with a mismatched pair)"),
                       ("gain_error_b", "with a mismatched pair)"),
                       ("transverse_sensitivity", "with a transverse sensitivity)")):
        if getattr(se, name) != 0:
            raise ConfigError(f"sensor.{name}", getattr(se, name), why + what,
                              related=("adcs.path",))
    if cfg.adcs.has_compensator:
        raise ConfigError("adcs.compensator_num", list(cfg.adcs.compensator_num),
                          "[1.0] / [1.0] (no C(z)) with adcs.path = 'analog': C(z) is a "
                          "digital filter, the analog path has none",
                          related=("adcs.path", "adcs.compensator_den"))


def _validate_compensator(adcs: AdcsConfig) -> None:
    """A causal, stable ``C(z)``: the servo runs it as a difference equation."""
    num, den = adcs.compensator_num, adcs.compensator_den
    if den[0] == 0:
        raise ConfigError("adcs.compensator_den", list(den),
                          "a non-zero leading coefficient (descending powers of z)")
    if len(num) > len(den):
        raise ConfigError("adcs.compensator_num", list(num),
                          f"at most {len(den)} coefficients (as many as compensator_den): "
                          "a causal filter", related=("adcs.compensator_den",))
    if len(den) > 1:
        import numpy as np

        radius = float(np.abs(np.roots(den)).max())
        if not radius < 1.0:
            raise ConfigError("adcs.compensator_den", list(den),
                              f"poles strictly inside the unit circle (a stable filter; "
                              f"the largest |z| is {radius:.6g})")


def _flatten_adcs(table: Mapping[str, Any]) -> dict[str, Any]:
    """``[adcs.compensator] num/den`` as the flat fields ``compensator_num/_den``."""
    sub = table.get("compensator")
    if sub is None:
        return dict(table)
    if not isinstance(sub, Mapping):
        raise ConfigError("adcs.compensator", sub, "a table with 'num' and 'den'")
    out = {k: v for k, v in table.items() if k != "compensator"}
    for key, value in sub.items():
        if key not in ("num", "den"):
            raise ConfigError(f"adcs.compensator.{key}", value,
                              "a known field of [adcs.compensator], one of ['den', 'num']")
        flat = f"compensator_{key}"
        if flat in out:
            raise ConfigError(f"adcs.{flat}", value,
                              f"one of [adcs.compensator] {key} or adcs.{flat}, not both")
        out[flat] = value
    return out


def config_from_dict(data: Mapping[str, Any], *, base: DriveConfig | None = None) -> DriveConfig:
    """Build a validated configuration from a nested mapping (as parsed from TOML).

    Parameters
    ----------
    data : mapping
        ``{"hda": {"mass_kg": 2.6}, ...}``; missing sections and fields keep the
        values of ``base``.
    base : DriveConfig, optional
        Starting point; default the thesis drive.

    Returns
    -------
    DriveConfig

    Raises
    ------
    ConfigError
        On an unknown section or key, a wrong type, or a value out of range.
    """
    base = base or DriveConfig()
    if not isinstance(data, Mapping):
        raise ConfigError("<config>", data, "a table of sections")
    parts = {}
    changed: dict[str, Any] = {}  # what the data changes from base: what the user set
    for sec, table in data.items():
        if sec not in _SECTIONS:
            raise ConfigError(sec, table, f"a known section, one of {list(_SECTIONS)}")
        if not isinstance(table, Mapping):
            raise ConfigError(sec, table, "a table of fields")
        cls = _SECTIONS[sec]
        if sec == "adcs":
            table = _flatten_adcs(table)
        known = {f.name for f in fields(cls)}
        current = getattr(base, sec)
        updates = {}
        for key, value in table.items():
            name = f"{sec}.{key}"
            if name == _FLEX:
                updates[key] = _flexible_from_dict(value, current.flexible)
                changed.update({f"{_FLEX}.{f.name}": getattr(updates[key], f.name)
                                for f in fields(HDAFlexibleConfig)
                                if getattr(updates[key], f.name) != getattr(current.flexible,
                                                                            f.name)})
                continue
            if key not in known:
                raise ConfigError(name, value, f"a known field of [{sec}], one of {sorted(known)}")
            updates[key] = _coerce(name, getattr(current, key), value)
            if updates[key] != getattr(current, key):
                changed[name] = updates[key]
        parts[sec] = replace(current, **updates)
    try:
        return replace(base, **parts)
    except ConfigError as err:
        raise _blame_what_was_set(err, changed) from None


def _blame_what_was_set(err: ConfigError, changed: Mapping[str, Any]) -> ConfigError:
    """A cross-check's refusal, naming first the field the user changed.

    A check that ties fields together raises naming one of them (``field``) and lists
    the others it reads (``related``). When the user changed one of those others but
    not ``field`` itself (``[hda] mass_kg = 1e-30`` trips the check that the arm's
    ``actuator.mass_kg`` is part of it), the refusal names the changed field first
    (:class:`ConfigError`'s ``set_by``), then the check; otherwise ``err`` as it is.
    """
    if not err.related or err.field in changed or err.set_by is not None:
        return err
    named = [f for f in err.related if f in changed]
    if not named:
        return err
    value = changed[named[0]]
    shown = list(value) if isinstance(value, tuple) else value
    return ConfigError(err.field, err.value, err.allowed, err.related,
                       set_by=(named[0], shown))


def _flexible_from_dict(table: Any, current: HDAFlexibleConfig) -> HDAFlexibleConfig:
    if not isinstance(table, Mapping):
        raise ConfigError(_FLEX, table, "a table of fields")
    known = {f.name for f in fields(HDAFlexibleConfig)}
    updates = {}
    for key, value in table.items():
        name = f"{_FLEX}.{key}"
        if key not in known:
            raise ConfigError(name, value, f"a known field of [{_FLEX}], one of {sorted(known)}")
        updates[key] = _coerce(name, getattr(current, key), value)
    return replace(current, **updates)


def with_overrides(cfg: DriveConfig, overrides: Mapping[str, Any]) -> DriveConfig:
    """Return a copy of ``cfg`` with fields changed by dotted name.

    Parameters
    ----------
    cfg : DriveConfig
    overrides : mapping
        ``{"hda.mass_kg": 2.6, "sensor.filter": "lp400"}``.

    Raises
    ------
    ConfigError
        If a name is not a configuration field or a value is invalid.
    """
    from adcs_mj._types import require_mapping

    require_config("cfg", cfg)
    require_mapping("overrides", overrides, "{'hda.mass_kg': 2.6}")
    nested: dict[str, dict[str, Any]] = {}
    for name, value in overrides.items():
        sec, _, key = name.partition(".")
        if not key:
            raise ConfigError(name, value, "a dotted field name such as 'hda.mass_kg'; "
                              f"known: {sorted(config_fields())}")
        if name.startswith(_FLEX + "."):
            nested.setdefault("hda", {}).setdefault("flexible", {})[key.partition(".")[2]] = value
            continue
        nested.setdefault(sec, {})[key] = value
    return config_from_dict(nested, base=cfg)


def config_to_dict(cfg: DriveConfig) -> dict[str, dict[str, Any]]:
    """The configuration as a nested dict of plain Python values (TOML/JSON ready).

    ``hda.flexible`` appears (as a nested dict) only when it differs from its default,
    so that a drive without flexible modes gives the same dict as before they existed;
    likewise ``actuator.current_loop_bandwidth_hz`` only when finite (``inf``, the ideal
    current source, has no strict-JSON form and is the default).
    """
    out = {}
    for sec in _SECTIONS:
        d = dataclasses.asdict(getattr(cfg, sec))
        out[sec] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}
    out["sensor"]["faults"] = [f.to_dict() for f in cfg.sensor.faults]
    if cfg.hda.flexible == HDAFlexibleConfig():
        del out["hda"]["flexible"]
    if cfg.actuator.current_loop_bandwidth_hz == math.inf:
        del out["actuator"]["current_loop_bandwidth_hz"]
    return out


def default_config() -> DriveConfig:
    """The shipped thesis drive, read from ``models/thesis_drive.toml``."""
    return load_config(None)


def _shipped_toml() -> Path:
    return Path(str(resources.files("adcs_mj.models").joinpath("thesis_drive.toml")))


def load_config(path: str | Path | None = None,
                overrides: Mapping[str, Any] | None = None) -> DriveConfig:
    """Load and validate a drive configuration from TOML.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file with any subset of the sections of ``models/thesis_drive.toml``.
        Fields it omits keep the thesis drive's values. ``None`` loads the shipped file.
    overrides : mapping, optional
        Fields set on top of the file by dotted name (``{"adcs.path": "analog"}``), as
        if the file had them: the checks that tie fields together see the result (a
        file with a finite current loop and an ``adcs.path = "analog"`` given here is
        valid), not the file alone.

    Returns
    -------
    DriveConfig

    Raises
    ------
    ConfigError
        If the file is missing, is not valid TOML, or any field is invalid.
    """
    import os

    from adcs_mj._types import require
    from adcs_mj.infile import load_toml

    if path is not None:
        require("path", path, (str, os.PathLike), "a path to a TOML file (str or Path)")
    if overrides is not None:
        require("overrides", overrides, Mapping, "a mapping such as {'adcs.path': 'analog'}")
    # checked as a file first: a FIFO, /dev/zero, a huge or 2000-deep file is refused
    data = load_toml(_shipped_toml() if path is None else path, "--config")
    for name, value in (overrides or {}).items():
        *sections, key = name.split(".")
        node = data
        for sec in sections:
            if not isinstance(node.get(sec, {}), dict):
                break  # the file's own bad value: config_from_dict names it
            node = node.setdefault(sec, {})
        else:
            if key in node:  # the file's own value is checked too, on the shipped drive
                with_overrides(default_config(), {name: node[key]})
            node[key] = value
    return config_from_dict(data)


def require_config(name: str, value: Any) -> DriveConfig:
    """``value`` if it is a :class:`~adcs_mj.config.DriveConfig`."""
    hint = ("adcs_mj.load_config(PATH) reads a file" if isinstance(value, (str, bytes))
            or hasattr(value, "__fspath__") else
            "adcs_mj.config.config_from_dict(TABLE) builds one from a mapping"
            if isinstance(value, Mapping) else "adcs_mj.default_config() is the thesis drive")
    from adcs_mj._types import require

    return require(name, value, DriveConfig, f"a DriveConfig ({hint})")
