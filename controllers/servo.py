"""The drive's digital servo: seek (velocity loop), detent (lead compensator), ADCS.

Per servo sample (``T = 1 / cfg.servo.sample_rate_hz``), with ``v_A`` the ADCS voltage
of :class:`~adcs_mj.controllers.adcs.AdcsPath` (active in both modes):

**Seek** (velocity loop, ``C_seek = 1``), distance to go ``d = -pes_tracks``:

.. math::

    u = K_{p,seek} (v_{ref}(d) - v), \\qquad
    i = \\mathrm{clip}(K_{amp} (u + v_A), \\pm I_{lim})

**Detent** (track following), the lead ``C_det`` Tustin-discretised at T and run as a
direct-form-II-transposed difference equation:

.. math::

    u = -K_{p,det}\\, C_{det}(z)\\, pes, \\qquad
    i = \\mathrm{clip}(K_{amp} (u + v_A), \\pm I_{lim})

The servo switches from seek to detent at the first sample with
``|pes| < cfg.servo.detent_switch_tracks`` and stays there. The switch is bumpless: at
that sample the current is what the seek law commands, and the lead's state is set as
if its output had produced it (``lead(pes) = -u_seek / K_p,det``), so the detent loop
continues from the seek's current instead of jumping. A servo reset on track
(``|pes| < detent_switch_tracks`` at sample 0, e.g. target 0 for shock and vibration)
is in detent from sample 0 with a zero lead output.

Velocity profile
----------------
``profile="ptos"`` (default), after Workman's proximate time-optimal servo: with the
profile's deceleration ``a_d = seek_decel_fraction * K_t I_lim / I_act`` (rad/s^2) and
the velocity-loop bandwidth ``w_v = K_p,seek K_amp K_t / I_act`` (rad/s),

.. math::

    |v_{ref}| = \\min\\left(\\sqrt{2 a_d |d| / K_{tpd}} - \\frac{a_d}{w_v},\\;
    v_{coast}\\right) \\text{ for } \\frac{|d|}{K_{tpd}} > \\frac{2 a_d}{w_v^2},
    \\qquad |v_{ref}| = \\frac{w_v}{2} \\frac{|d|}{K_{tpd}} \\text{ below}

The offset ``a_d / w_v`` is the steady lag of a proportional velocity loop that
decelerates at ``a_d``: with it the arm itself, not its reference, follows
``sqrt(2 a_d x)``. The linear zone near the track joins it with matching value and
slope and makes the final approach a well-damped (zeta = 0.707) second-order loop.
``profile="sqrt"`` is the bare ``v_ref = sign(d) min(sqrt(2 a_d |d| / K_tpd), v_coast)``;
with the thesis gains its lag brings the arm in at ~0.4 rad/s and it overshoots
by ~2.5 tracks (see ``controllers/README.md``).

Scalar and batched use
----------------------
``reset(target_tracks=..., n_worlds=None)`` selects the float code path;
``n_worlds=N`` the numpy path (``(N,)`` arrays, per-world gain, filter and target).
Both evaluate the same operations in the same order, so world i of
a batch equals, bit for bit, a scalar run with world i's parameters.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

from adcs_mj.adcs_paths import path_strategy
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ConfigError, ScenarioError

from .adcs import AdcsPath
from .discretize import tustin
from .protocol import MODE_DETENT, MODE_SEEK

__all__ = ["DriveServo", "PROFILES", "STARTS", "SeekProfile", "detent_lead_coefficients"]

#: Velocity profiles of the seek loop.
PROFILES = ("ptos", "sqrt")
#: Initial modes: ``"seek"`` (switch to detent near the track), ``"detent"`` (from sample 0).
STARTS = ("seek", "detent")

_sqrt = math.sqrt


def detent_lead_coefficients(cfg: DriveConfig) -> tuple[np.ndarray, np.ndarray]:
    """The detent lead ``C_det`` Tustin-discretised at the servo period.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (``servo.detent_lead_num``, ``servo.detent_lead_den``, sample rate).

    Returns
    -------
    b, a : ndarray
        Length-2 coefficients in descending powers of z, ``a[0] == 1``
        (``y_k = b0 x_k + b1 x_{k-1} - a1 y_{k-1}``).

    Raises
    ------
    ConfigError
        If the lead is of order higher than one.
    """
    s = cfg.servo
    if len(s.detent_lead_den) > 2:
        raise ConfigError("servo.detent_lead_den", list(s.detent_lead_den),
                          "at most 2 coefficients: DriveServo runs a first-order lead "
                          "(write your own controller for more, see controllers/README.md)")
    b, a = tustin(s.detent_lead_num, s.detent_lead_den, s.sample_period_s)
    if len(a) == 1:  # a pure gain
        b, a = np.array([b[0], 0.0]), np.array([1.0, 0.0])
    return b, a


class SeekProfile:
    """The seek loop's velocity reference as a function of the distance to go.

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    profile : {"ptos", "sqrt"}
        See the module docstring.

    Attributes
    ----------
    accel_max_rad_s2 : float
        ``K_t I_lim / I_act``, the arm's acceleration at the current limit.
    decel_rad_s2 : float
        ``a_d``, the profile's deceleration.
    loop_bandwidth_rad_s : float
        ``w_v = K_p,seek K_amp K_t / I_act``.
    lag_rad_s : float
        Offset subtracted from the square root (0 for ``"sqrt"``).
    linear_zone_tracks : float
        Distance below which the reference is linear (0 for ``"sqrt"``).
    linear_slope_rad_s_per_track : float
        Slope of the linear zone.
    coast_rad_s : float
        Cap.
    """

    __slots__ = ("profile", "accel_max_rad_s2", "decel_rad_s2", "loop_bandwidth_rad_s",
                 "lag_rad_s", "linear_zone_tracks", "linear_slope_rad_s_per_track",
                 "coast_rad_s", "sqrt_coef")

    def __init__(self, cfg: DriveConfig, profile: str = "ptos"):
        if profile not in PROFILES:
            raise ScenarioError("profile", profile, f"one of {list(PROFILES)}")
        a, s = cfg.actuator, cfg.servo
        self.profile = profile
        self.accel_max_rad_s2 = a.torque_constant_n_m_per_a * s.current_limit_a / a.inertia_kg_m2
        self.decel_rad_s2 = s.seek_decel_fraction * self.accel_max_rad_s2
        self.loop_bandwidth_rad_s = (s.seek_gain_a_per_rad_s * a.amplifier_a_per_v
                                     * a.torque_constant_n_m_per_a / a.inertia_kg_m2)
        ktpd = s.tracks_per_rad
        #: sqrt(sqrt_coef * |d|) is sqrt(2 a_d |d| / K_tpd), rad/s
        self.sqrt_coef = 2.0 * self.decel_rad_s2 / ktpd
        self.coast_rad_s = s.coast_velocity_rad_s
        if profile == "ptos":
            w = self.loop_bandwidth_rad_s
            self.lag_rad_s = self.decel_rad_s2 / w
            self.linear_zone_tracks = 2.0 * self.decel_rad_s2 / (w * w) * ktpd
            self.linear_slope_rad_s_per_track = 0.5 * w / ktpd
        else:
            self.lag_rad_s = 0.0
            self.linear_zone_tracks = 0.0
            self.linear_slope_rad_s_per_track = 0.0

    def __call__(self, distance_tracks):
        """Velocity reference, rad/s (same sign as the distance to go).

        Parameters
        ----------
        distance_tracks : float or ndarray
            Distance to go ``-pes_tracks``, tracks.

        Returns
        -------
        float or ndarray
            Bit-identical to what :meth:`DriveServo.update` uses.
        """
        pes = -np.asarray(distance_tracks, dtype=float)
        out = _vref_array(pes, self.linear_zone_tracks, self.linear_slope_rad_s_per_track,
                          self.sqrt_coef, self.lag_rad_s, self.coast_rad_s)
        return float(out) if out.ndim == 0 else out


def _vref_array(pes, x0, klin, k2a, vlag, vc):
    """Velocity reference from the track error, numpy version (the scalar one is inlined)."""
    ad = np.abs(pes)
    m = np.where(ad <= x0, klin * ad, np.sqrt(k2a * ad) - vlag)
    m = np.minimum(m, vc)
    return np.where(pes > 0.0, -m, m)


def _target(value, n_worlds):
    allowed = ("a finite number of tracks" if n_worlds is None
               else f"a finite number of tracks or an array of shape ({n_worlds},)")
    if isinstance(value, Real) and not isinstance(value, bool):
        t = float(value)
        if math.isfinite(t):
            return t if n_worlds is None else np.full(n_worlds, t)
        raise ScenarioError("target_tracks", value, allowed)
    if n_worlds is not None and isinstance(value, (list, tuple, np.ndarray)):
        arr = np.asarray(value, dtype=float)
        if arr.shape == (n_worlds,) and np.all(np.isfinite(arr)):
            return arr
        raise ScenarioError("target_tracks", value, f"{allowed}; got shape {arr.shape}")
    raise ScenarioError("target_tracks", value, allowed)


class DriveServo:
    """The thesis drive's servo (seek, detent, bumpless switch) with ADCS.

    Follows :class:`~adcs_mj.controllers.servo_interface.Servo` (kind ``"source"``).

    Parameters
    ----------
    cfg : DriveConfig
        The drive: actuator, servo and sensor sections.
    gain : "opt", float or sequence
        ADCS gain L: ``"opt"`` (``cfg.l_opt``), ``0`` (no ADCS), a number >= 0, or one
        per world.
    filter : str, float, sequence or None
        Sensor low-pass: ``"none"``, ``"lp200"``, ``"lp400"``, a corner in Hz, or one
        per world; default ``cfg.sensor.filter``.
    profile : {"ptos", "sqrt"}
        Seek velocity profile (module docstring).
    start : {"seek", "detent"}
        ``"seek"``: seek, then detent once within ``detent_switch_tracks`` (a servo
        reset on track is in detent from sample 0). ``"detent"``: detent from sample 0
        with the lead at rest, whatever the error (for detent step responses).

    Attributes
    ----------
    mode : float or ndarray
        0.0 seek, 1.0 detent, after the latest ``update`` (the switching sample already
        counts as detent; its current is the seek law's).
    adcs_v : float or ndarray
        Latest ADCS voltage term, V.
    velocity_ref_rad_s : float or ndarray
        Latest seek velocity reference, rad/s (0 in detent, from the switching sample
        on, like ``mode``).
    telemetry : tuple of str
        ``("adcs_v", "velocity_ref_rad_s")``.
    adcs : AdcsPath
        The ADCS path (its parameters and coefficients).
    seek_profile : SeekProfile
        The velocity profile and its derived constants.
    lead_coefficients : tuple of ndarray
        ``(b, a)`` of the discrete detent lead.

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> servo = DriveServo(DriveConfig(), gain="opt")
    >>> servo.reset(target_tracks=0.0)
    >>> servo.update(0.0, 0.0, 0.0, 0.0), servo.mode
    (0.0, 1.0)
    """

    telemetry = ("adcs_v", "velocity_ref_rad_s")
    #: The servo interface's members (controllers/servo_interface.py): the source's servo,
    #: which seeks.
    kind = "source"
    can_seek = True

    __slots__ = (
        "cfg", "adcs", "seek_profile", "lead_coefficients", "start", "target_tracks",
        "n_worlds", "mode", "adcs_v", "velocity_ref_rad_s",
        "_adcs", "_batched", "_detent", "_dec", "_inv", "_s", "_b0", "_b1", "_a1", "_nkpd", "_amp",
        "_sample_update",
        "_lim", "_nlim", "_kps", "_thr", "_x0", "_klin", "_k2a", "_vlag", "_vc",
    )

    def __init__(self, cfg: DriveConfig, *, gain="opt", filter=None,
                 profile: str = "ptos", start: str = "seek"):
        if start not in STARTS:
            raise ScenarioError("start", start, f"one of {list(STARTS)}")
        self.cfg = cfg
        self.start = start
        self.seek_profile = SeekProfile(cfg, profile)
        # the registered path of cfg.adcs.path (the analog one adds none in the servo)
        self.adcs = path_strategy(cfg.adcs.path)(cfg, gain=gain, filter=filter)
        self.lead_coefficients = detent_lead_coefficients(cfg)
        s = cfg.servo
        b, a = self.lead_coefficients
        self._b0, self._b1, self._a1 = float(b[0]), float(b[1]), float(a[1])
        self._nkpd = -s.detent_gain
        self._amp = cfg.actuator.amplifier_a_per_v
        self._lim = s.current_limit_a
        self._nlim = -s.current_limit_a
        self._kps = s.seek_gain_a_per_rad_s
        self._thr = s.detent_switch_tracks
        p = self.seek_profile
        self._x0, self._klin = p.linear_zone_tracks, p.linear_slope_rad_s_per_track
        self._k2a, self._vlag, self._vc = p.sqrt_coef, p.lag_rad_s, p.coast_rad_s
        self.reset(target_tracks=0.0, n_worlds=self.adcs._per_world)

    #: Scalar constants of the servo law that :meth:`for_worlds` makes per-world arrays.
    _PER_WORLD_CONSTANTS = ("_b0", "_b1", "_a1", "_nkpd", "_amp", "_lim", "_nlim", "_kps",
                            "_thr", "_x0", "_klin", "_k2a", "_vlag", "_vc")
    #: Sensor fields a batch must share (the ADCS path holds them once).
    _SHARED_SENSOR_FIELDS = ("gain_v_per_rad_s2", "separation_m", "filter_damping_ratio")

    @classmethod
    def for_worlds(cls, cfgs, *, gain, filter=None, profile: str = "ptos",
                   start: str = "seek") -> DriveServo:
        """One batched servo for N drives that differ in their actuator and servo settings.

        World i computes, bit for bit, what ``DriveServo(cfgs[i], gain=gain[i], ...)``
        computes alone: every constant of the servo law (lead coefficients, gains,
        current limit, seek profile) becomes an ``(N,)`` array, and the ADCS path
        takes each world's gain, filter and compensator ``C(z)``.

        Parameters
        ----------
        cfgs : sequence of DriveConfig
            One per world. They must share ``servo.sample_rate_hz`` and the sensor's
            gain, separation, filter damping and noise (fields the ADCS path holds once).
        gain : sequence of float
            ADCS gain L per world (resolve ``"opt"`` per drive first: ``cfgs[i].l_opt``).
        filter
            As for the constructor, one per world or one for all.
        profile, start
            As for the constructor.

        Returns
        -------
        DriveServo
            To be used with ``reset(..., n_worlds=len(cfgs))``; its ``seek_profile``
            and ``lead_coefficients`` are tuples, one per world.

        Raises
        ------
        ScenarioError
            If ``cfgs`` is empty, ``gain`` has another length, or the drives disagree
            in a shared field.
        """
        cfgs = list(cfgs)
        if not cfgs:
            raise ScenarioError("cfgs", cfgs, "at least one drive configuration")
        gains = np.asarray(gain, dtype=float)
        if gains.shape != (len(cfgs),):
            raise ScenarioError("gain", gain, f"{len(cfgs)} per-world gains; got shape "
                                f"{gains.shape}")
        first = cfgs[0]
        shared = [("servo.sample_rate_hz", lambda c: c.servo.sample_rate_hz),
                  ("adcs.path", lambda c: c.adcs.path)] + [
            (f"sensor.{f}", lambda c, f=f: getattr(c.sensor, f))
            for f in cls._SHARED_SENSOR_FIELDS]
        for name, get in shared:
            for i, c in enumerate(cfgs):
                if get(c) != get(first):
                    raise ScenarioError(name, get(c), f"{get(first)!r} as in world 0 (world {i} "
                                        "differs; simulate it in another batch)")
        servo = cls(first, gain=gains, filter=filter, profile=profile, start=start)
        # the per-world constants of the plain servo law (a subclass's extras are its own)
        parts = [DriveServo(c, gain=0.0, filter="none", profile=profile, start=start)
                 for c in cfgs]
        for name in cls._PER_WORLD_CONSTANTS:
            setattr(servo, name, np.array([getattr(p, name) for p in parts]))
        if servo.adcs.decoupled:  # each drive's own coil coupling
            servo.adcs.coupling = np.array([p.adcs.coupling for p in parts])
        if any(p.adcs.comp_b is not None for p in parts):  # each drive's own C(z)
            servo.adcs.set_compensators(
                [None if p.adcs.comp_b is None else (p.adcs.comp_b, p.adcs.comp_a)
                 for p in parts])
        servo.seek_profile = tuple(p.seek_profile for p in parts)
        servo.lead_coefficients = tuple(p.lead_coefficients for p in parts)
        return servo

    # -- protocol ---------------------------------------------------------------
    def reset(self, *, target_tracks, n_worlds=None) -> None:
        """Start a run: seek (or detent, per ``start``), lead at rest, ADCS cleared.

        Parameters
        ----------
        target_tracks : float or ndarray
            Target track (the measurements already carry it; kept for the record).
        n_worlds : int, optional
            ``None``: floats; ``N``: ``(N,)`` arrays.

        Raises
        ------
        ScenarioError
            If ``n_worlds`` disagrees with a per-world parameter or ``target_tracks``
            has the wrong shape.
        """
        self.adcs.reset(n_worlds=n_worlds)  # validates n_worlds
        n = self.adcs.n_worlds
        self.n_worlds = n
        self.target_tracks = _target(target_tracks, n)
        self._adcs = self.adcs.sample
        self._batched = n is not None
        # decoupled ADCS: the sample's algebraic loop, i = amp (u + v_free) * inv
        ad = self.adcs
        self._dec = ad.decoupled
        # the total direct feedthrough: filter's times the compensator's
        self._inv = 1.0 / (1.0 + self._amp * ad.direct_feedthrough * ad.scaled_gain
                           * ad.coupling)
        detent = self.start == "detent"
        if n is None:
            self._detent = detent
            self.mode = MODE_DETENT if detent else MODE_SEEK
            self._s = 0.0
            self.adcs_v = 0.0
            self.velocity_ref_rad_s = 0.0
        else:
            self._detent = np.full(n, detent)
            self.mode = np.full(n, MODE_DETENT if detent else MODE_SEEK)
            self._s = np.zeros(n)
            self.adcs_v = np.zeros(n)
            self.velocity_ref_rad_s = np.zeros(n)
        # one drive on the plain digital path: the per-sample variant with the ADCS and
        # the detent lead inlined (the same lines, so the same numbers), chosen once here
        # rather than dispatched in every call; a subclass that overrides what it
        # inlines keeps its own methods
        self._sample_update = self.update
        own = (type(self).update is DriveServo.update
               and type(self)._servo_voltage is DriveServo._servo_voltage
               and type(ad)._plain is AdcsPath._plain
               and type(ad)._filtered is AdcsPath._filtered)
        if n is None and not self._dec and own and self._adcs in (ad._plain, ad._filtered):
            self._sample_update = self._update_one

    def per_sample_update(self):
        """The bound method that computes this run's :meth:`update` (after :meth:`reset`):
        ``update`` itself, or for one drive on the plain digital path a variant with the
        ADCS and the detent lead inlined, the same numbers bit for bit. The engine calls
        it every sample; ``update`` remains the reference."""
        return self._sample_update

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        """Coil current for the coming servo period, A (see the module docstring).

        Parameters
        ----------
        pes_tracks : float or ndarray
            Track error, tracks.
        arm_velocity_rad_s : float or ndarray
            Arm velocity relative to the HDA, rad/s.
        accel_a_m_s2, accel_b_m_s2 : float or ndarray
            Accelerometer readings, m/s^2.

        Returns
        -------
        float or ndarray
            Coil current, A, within ``+-cfg.servo.current_limit_a``.
        """
        if self._batched:
            return self._update_batched(pes_tracks, arm_velocity_rad_s, accel_a_m_s2,
                                        accel_b_m_s2)
        if self._dec:
            return self._update_decoupled(pes_tracks, arm_velocity_rad_s, accel_a_m_s2,
                                          accel_b_m_s2)
        adcs = self._adcs(accel_a_m_s2, accel_b_m_s2)
        self.adcs_v = adcs
        i = self._amp * (self._servo_voltage(pes_tracks, arm_velocity_rad_s) + adcs)
        if i > self._lim:
            return self._lim
        if i < self._nlim:
            return self._nlim
        return i

    def _update_one(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        """:meth:`update` for one drive on the digital path without C(z) (see
        :meth:`per_sample_update`): ``adcs._plain`` or ``adcs._filtered`` and the detent
        lead of :meth:`_servo_voltage` inlined."""
        ad = self.adcs
        adcs = ad.scaled_gain * ((accel_a_m_s2 - accel_b_m_s2) / ad.separation_m)
        if ad.filter_b is not None:
            # direct form II transposed, in scipy.signal.lfilter's order of operations
            x = adcs
            adcs = ad._s1 + ad._b0 * x
            ad._s1 = (ad._s2 + x * ad._b1) - adcs * ad._a1
            ad._s2 = x * ad._b2 - adcs * ad._a2
        self.adcs_v = adcs
        if self._detent:
            y = self._s + self._b0 * pes_tracks
            self._s = pes_tracks * self._b1 - y * self._a1
            i = self._amp * (self._nkpd * y + adcs)
        else:
            i = self._amp * (self._servo_voltage(pes_tracks, arm_velocity_rad_s) + adcs)
        if i > self._lim:
            return self._lim
        if i < self._nlim:
            return self._nlim
        return i

    def _servo_voltage(self, pes, vel):
        """The position loop's amplifier input (seek or detent), V, with its state update."""
        if self._detent:
            # lead, direct form II transposed (scipy.signal.lfilter's order of operations)
            y = self._s + self._b0 * pes
            self._s = pes * self._b1 - y * self._a1
            return self._nkpd * y
        dist = -pes if pes < 0.0 else pes
        if dist <= self._x0:
            m = self._klin * dist
        else:
            m = _sqrt(self._k2a * dist) - self._vlag
        if m > self._vc:
            m = self._vc
        vref = -m if pes > 0.0 else m
        u = self._kps * (vref - vel)
        self.velocity_ref_rad_s = vref
        if dist < self._thr:
            # bumpless: the lead's state as if its output had commanded u
            y = u / self._nkpd
            self._s = pes * self._b1 - y * self._a1
            self._detent = True
            self.mode = MODE_DETENT
            self.velocity_ref_rad_s = 0.0
        return u

    def _update_decoupled(self, pes, vel, acc_a, acc_b):
        """:meth:`update` with the decoupled ADCS path (see :mod:`.adcs`)."""
        v_free = self.adcs.free(acc_a, acc_b)
        u = self._servo_voltage(pes, vel)
        i = self._amp * (u + v_free) * self._inv
        if i > self._lim:
            i = self._lim
        elif i < self._nlim:
            i = self._nlim
        self.adcs_v = self.adcs.commit(i)
        return i

    def _update_batched(self, pes, vel, acc_a, acc_b):
        """Numpy version of :meth:`update`: the same operations, masked by mode."""
        if self._dec:
            adcs = self.adcs.free(acc_a, acc_b)
        else:
            adcs = self._adcs(acc_a, acc_b)
        self.adcs_v = adcs
        u = self._servo_voltage_batched(pes, vel)
        if self._dec:
            i = np.minimum(np.maximum(self._amp * (u + adcs) * self._inv, self._nlim),
                           self._lim)
            self.adcs_v = self.adcs.commit(i)
            return i
        return np.minimum(np.maximum(self._amp * (u + adcs), self._nlim), self._lim)

    def _servo_voltage_batched(self, pes, vel):
        """Numpy version of :meth:`_servo_voltage`: both laws evaluated, masked by mode."""
        det = self._detent
        y_det = self._s + self._b0 * pes
        vref = _vref_array(pes, self._x0, self._klin, self._k2a, self._vlag, self._vc)
        u_seek = self._kps * (vref - vel)
        y = np.where(det, y_det, u_seek / self._nkpd)
        self._s = pes * self._b1 - y * self._a1
        u = np.where(det, self._nkpd * y, u_seek)
        det = det | (np.abs(pes) < self._thr)
        self._detent = det
        self.velocity_ref_rad_s = np.where(det, 0.0, vref)
        self.mode = np.where(det, MODE_DETENT, MODE_SEEK)
        return u

    def retarget(self, worlds=None) -> None:
        """Re-enter seek mode: a new target was commanded mid-run.

        The measurements already carry the new target (the track error jumps by the
        seek length); the seek law takes over at the next :meth:`update` and switches
        back to detent, bumplessly, near the new track. The lead's state needs no reset:
        the seek law overwrites it at every sample.

        Parameters
        ----------
        worlds : int, array of int or bool mask, optional
            Batched servo: the worlds that seek again (all when ``None``). Ignored by
            the scalar servo.
        """
        if not self._batched:
            self._detent = False
            self.mode = MODE_SEEK
            return
        sel = slice(None) if worlds is None else worlds
        det, mode = self._detent.copy(), np.array(self.mode, dtype=float)
        det[sel] = False
        mode[sel] = MODE_SEEK
        self._detent, self.mode = det, mode

    # -- for analysis -------------------------------------------------------------
    def velocity_reference(self, distance_tracks):
        """The seek loop's velocity reference, rad/s (see :class:`SeekProfile`)."""
        return self.seek_profile(distance_tracks)
