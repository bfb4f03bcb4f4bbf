"""The drive's configuration sections: frozen dataclasses in SI units.

One class per TOML table (``[hda]``, ``[actuator]``, ...) and :class:`DriveConfig`, which
holds them all and is validated once when it is made
(:func:`adcs_mj.config.checks._validate`). The defaults are the 5.25-inch drive of
D. B. Davies (MIT, 1991) as restated in ``docs/model.md``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, fields

from adcs_mj import config_sections, config_servo, sensor_terms  # issue 18; servo.kind; terms
from adcs_mj.config.checks import _FLEX, _validate

__all__ = [
    "HDAFlexibleConfig", "HDAConfig", "ActuatorConfig", "ServoConfig", "SensorConfig",
    "FrameConfig", "SimulationConfig", "SnubberConfig", "HardeningConfig", "AdcsConfig",
    "DriveConfig", "config_fields", "flexible_fields",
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
        from adcs_mj.analytic.mounts import solve_modal_mounts

        return solve_modal_mounts(self)

    @functools.cached_property
    def flexible_joints(self) -> tuple[float, float, float, float]:
        """Core-to-base springs ``(k_t, k_r, b_t, b_r)`` (N/m, N m/rad, N s/m, N m s/rad).

        Solved so that the coupled model (mounts, base, core) has the configured
        flexible modes (:func:`adcs_mj.analytic.mounts.solve_flexible_joints`).

        Raises
        ------
        ConfigError
            If the flexible modes are off or cannot be realised.
        """
        from adcs_mj.analytic.mounts import solve_flexible_joints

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
    kind : {"source", "state_space"}
        The servo: the source's seek/detent servo, or a state-space track follower
        read from ``controller_file`` (``docs/servo_kinds.md``, :mod:`adcs_mj.config_servo`).
    controller_file : str
        The state-space controller's ``.npz`` (``""`` with ``kind = "source"``).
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
    kind: str = "source"
    controller_file: str = ""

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
    #: Issue 18's sections of the file ([[actuator.modes]], [microactuator], the
    #: multirate servo fields, [benchmark]), or None (adcs_mj.config_sections)
    sections: config_sections.DriveSections | None = field(default=None, hash=False)
    #: The registered sensor-chain terms this drive sets (``[sensor.<term>]``), as
    #: ``((term, ((field, value), ...)), ...)``; () for none (adcs_mj.sensor_terms)
    sensor_terms: tuple = ()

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


sensor_terms.RESERVED.update(f.name for f in fields(SensorConfig))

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
            if f"{sec}.{f.name}" == _FLEX or f"{sec}.{f.name}" in config_servo.FIELDS:
                continue  # the nested table: see flexible_fields(); config_servo's own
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
