"""Scenarios: what happens to the drive during a simulation.

A :class:`Scenario` is plain data -- the seek target, the frame's commanded
acceleration, hammer impulses on the HDA, or an open-loop current -- that the
:class:`~adcs_mj.simulation.simulator.Simulator` plays. Scenarios compose:
``compose(seek(400), vibration("x", 80, 0.5))`` is a seek during vibration.

Frame accelerations are in m/s^2 (x, y) and rad/s^2 (theta) internally; the
factories take the user's units (g for x/y) and convert once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from adcs_mj.constants import STANDARD_GRAVITY_M_S2
from adcs_mj.errors import ScenarioError

__all__ = [
    "AXES",
    "STANDARD_GRAVITY_M_S2",
    "FrameSine",
    "FrameHalfSine",
    "HDAImpulse",
    "HAMMER_CONTACT_MS",
    "MIN_CONTACT_SAMPLES",
    "half_sine_pulse_samples",
    "BangBangCurrent",
    "Scenario",
    "seek",
    "vibration",
    "shock",
    "impulse",
    "windup",
    "compose",
    "frame_acceleration",
]

#: The three planar axes, in the order of every (x, y, theta) array.
AXES = ("x", "y", "theta")
#: Default contact time of a hammer tap on the HDA (``--contact-ms``), ms: a hard-tipped
#: impact hammer on the aluminium casting (~0.2-1 ms); 0 is the ideal impulse.
HAMMER_CONTACT_MS = 0.5
#: A finite contact must span at least this many servo periods (else it is no pulse the
#: zero-order hold can resolve: use the ideal impulse, contact 0).
MIN_CONTACT_SAMPLES = 2


def _axis_index(axis: str, option: str = "--axis") -> int:
    if axis not in AXES:
        raise ScenarioError(option, axis, f"one of {list(AXES)}")
    return AXES.index(axis)


def _positive(option: str, value: float, what: str = "a finite number > 0") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value <= 0:
        raise ScenarioError(option, value, what)
    return float(value)


def _finite(option: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(option, value, "a finite number")
    return float(value)


def _accel_si(axis: str, amp: float) -> float:
    """Convert an amplitude in the user's unit (g for x/y, rad/s^2 for theta) to SI."""
    return amp * STANDARD_GRAVITY_M_S2 if axis in ("x", "y") else amp


@dataclass(frozen=True)
class FrameSine:
    """Sinusoidal frame acceleration ``a(t) = A sin(2 pi f (t - t0))`` for ``t >= t0``.

    Attributes
    ----------
    axis : str
        ``"x"``, ``"y"`` or ``"theta"``.
    freq_hz : float
        Frequency, Hz.
    amp_si : float
        Amplitude, m/s^2 (x, y) or rad/s^2 (theta).
    start_s : float
        Start time t0, s.
    """

    axis: str
    freq_hz: float
    amp_si: float
    start_s: float = 0.0

    def accel(self, t_s: np.ndarray) -> np.ndarray:
        """Frame acceleration at times ``t_s``, shape (len(t_s), 3)."""
        out = np.zeros((len(t_s), 3))
        tau = t_s - self.start_s
        out[:, AXES.index(self.axis)] = np.where(
            tau >= 0, self.amp_si * np.sin(2 * np.pi * self.freq_hz * tau), 0.0)
        return out

    def initial_velocity(self) -> np.ndarray:
        """Frame velocity at t = 0 that makes the motion a pure sinusoid (no drift).

        ``v(t) = -A/w cos(w t)`` integrates ``A sin(w t)`` with no mean velocity; only
        meaningful when the sine starts at t = 0.
        """
        v = np.zeros(3)
        if self.start_s == 0.0:
            v[AXES.index(self.axis)] = -self.amp_si / (2 * np.pi * self.freq_hz)
        return v


@dataclass(frozen=True)
class FrameHalfSine:
    """Half-sine frame acceleration pulse (a shock): ``A sin(pi (t - t0)/T)`` on [t0, t0+T].

    Attributes
    ----------
    axis : str
    amp_si : float
        Peak acceleration, m/s^2 or rad/s^2.
    duration_s : float
        Pulse length T, s.
    start_s : float
        Start time t0, s.
    """

    axis: str
    amp_si: float
    duration_s: float
    start_s: float = 0.0

    def accel(self, t_s: np.ndarray) -> np.ndarray:
        """Frame acceleration at times ``t_s``, shape (len(t_s), 3)."""
        out = np.zeros((len(t_s), 3))
        tau = t_s - self.start_s
        inside = (tau >= 0) & (tau <= self.duration_s)
        out[:, AXES.index(self.axis)] = np.where(
            inside, self.amp_si * np.sin(np.pi * tau / self.duration_s), 0.0)
        return out

    def initial_velocity(self) -> np.ndarray:
        """The frame starts at rest."""
        return np.zeros(3)


@dataclass(frozen=True)
class HDAImpulse:
    """A hammer tap on the HDA: an ideal impulse, or a half-sine force pulse.

    Attributes
    ----------
    axis : str
        ``"x"`` or ``"y"``: a force impulse along that axis, N s, applied at point
        ``at_m`` of the HDA (so it also carries a torque impulse about the mount
        centre); ``"theta"``: a pure torque impulse, N m s.
    amp : float
        Impulse, N s or N m s.
    at_m : tuple of float
        Point of application in HDA coordinates relative to the mount centre, m.
    time_s : float
        When the tap happens, s (rounded to the next servo sample).
    contact_s : float
        Hammer contact time, s. ``0``: an ideal impulse, a velocity jump between two
        servo samples (``DrivePlant.apply_hda_impulse``) that no accelerometer sees.
        ``> 0``: a half-sine force (torque for theta) on the HDA lasting ``contact_s``
        from the tap's sample, held per servo period (:meth:`force_samples`) and played
        through the model's hammer motors, so the accelerometers see it.
    """

    axis: str
    amp: float
    at_m: tuple[float, float] = (0.0, 0.0)
    time_s: float = 0.0
    contact_s: float = 0.0

    def force_samples(self, period_s: float) -> np.ndarray:
        """The finite-contact pulse as held servo samples (see :func:`half_sine_pulse_samples`).

        Parameters
        ----------
        period_s : float
            Servo period T, s.

        Returns
        -------
        ndarray, shape (m,)
            Force (N) or torque (N m) for each of the m periods from the tap's sample on,
            with ``sum(F) * T == amp``.
        """
        return half_sine_pulse_samples(self.amp, self.contact_s, period_s)


def half_sine_pulse_samples(impulse: float, contact_s: float, period_s: float) -> np.ndarray:
    """A half-sine pulse of given impulse and length, zero-order held at the servo rate.

    The pulse ``f(t) = F sin(pi t / Tc)`` on ``[0, Tc]`` is held over each servo period
    at its mean over that period, ``F_k = (1/T) int_{kT}^{(k+1)T} f dt``: every period
    carries exactly the impulse the continuous pulse delivers in it (a point sample at
    ``t_k`` would drop the first period and shift the pulse by ``T/2``). The samples are
    then normalised so that ``sum(F_k) * T`` equals ``impulse`` to rounding: the impulse
    *as applied* is the one asked for.

    Parameters
    ----------
    impulse : float
        N s (or N m s).
    contact_s : float
        Contact time Tc, s; at least :data:`MIN_CONTACT_SAMPLES` servo periods.
    period_s : float
        Servo period T, s.

    Returns
    -------
    ndarray, shape (ceil(Tc / T),)
        N (or N m) per period.

    Raises
    ------
    ScenarioError
        Naming ``--contact-ms`` if the contact is shorter than two servo periods.

    Examples
    --------
    >>> f = half_sine_pulse_samples(1e-3, 5e-4, 5e-5)
    >>> len(f), float(f.sum() * 5e-5)
    (10, 0.001)
    """
    tc, T = float(contact_s), float(period_s)
    floor_s = MIN_CONTACT_SAMPLES * T
    if not math.isfinite(tc) or tc < floor_s * (1.0 - 1e-9):
        raise ScenarioError(
            "--contact-ms", float(f"{tc * 1e3:.12g}"),
            f"0 (the ideal impulse) or a contact of at least {MIN_CONTACT_SAMPLES} servo "
            f"periods: >= {floor_s * 1e3:g} ms at {1.0 / T:g} Hz")
    m = int(math.ceil(tc / T - 1e-9))
    edges = np.minimum(np.arange(m + 1) * T, tc)
    # integral of sin(pi t / Tc) over each period, up to the common factor Tc / pi
    w = -np.diff(np.cos(np.pi * edges / tc))
    return w * (impulse / (T * w.sum()))


@dataclass(frozen=True)
class BangBangCurrent:
    """The idealised open-loop seek current: +I for half the seek, -I for the other half.

    Attributes
    ----------
    amp_a : float
        Current amplitude, A.
    seek_s : float
        Seek time, s.
    start_s : float
        Start time, s.
    """

    amp_a: float
    seek_s: float
    start_s: float = 0.0

    def current(self, t_s: np.ndarray) -> np.ndarray:
        """Coil current at times ``t_s``, A."""
        tau = np.asarray(t_s) - self.start_s
        half = 0.5 * self.seek_s
        return np.where((tau >= 0) & (tau < half), self.amp_a,
                        np.where((tau >= half) & (tau < self.seek_s), -self.amp_a, 0.0))


@dataclass(frozen=True)
class Scenario:
    """Everything a simulation plays, as plain data.

    Attributes
    ----------
    name : str
        ``"seek"``, ``"vibration"``, ``"shock"``, ``"impulse"``, ``"windup"`` or a
        ``+``-joined composition.
    duration_s : float
        Simulated time, s.
    frame : str
        ``"rigid"`` (frame bolted to a plate) or ``"mounted"`` (frame on the shaker
        table's joints; required for frame motion).
    target_tracks : float
        Seek target; the heads start on track 0. 0 means track following throughout.
    frame_motion : tuple
        :class:`FrameSine` / :class:`FrameHalfSine` items, summed.
    impulses : tuple of HDAImpulse
    open_loop : BangBangCurrent or None
        If set, this current drives the VCM instead of the servo (wind-up alone).
    settle_tracks : float
        Settle band for ``settle_ms``, tracks.
    steady_from_s : float or None
        Metrics of periodic scenarios are taken from this time on (steady state).
    options : dict
        The user-facing options the scenario was made from (for records).
    """

    name: str
    duration_s: float
    frame: str = "rigid"
    target_tracks: float = 0.0
    frame_motion: tuple = ()
    impulses: tuple = ()
    open_loop: BangBangCurrent | None = None
    settle_tracks: float = 0.1
    steady_from_s: float | None = None
    options: dict = field(default_factory=dict)

    def __post_init__(self):
        _positive("--duration", self.duration_s, "a simulated time > 0 s")
        if self.frame not in ("rigid", "mounted"):
            raise ScenarioError("--frame", self.frame, "one of ['rigid', 'mounted']")
        if self.frame_motion and self.frame == "rigid":
            raise ScenarioError("--frame", self.frame,
                                "'mounted' when the frame moves (vibration or shock)")
        _positive("--settle-tracks", self.settle_tracks)

    def with_duration(self, duration_s: float) -> Scenario:
        """The same scenario over another simulated time."""
        return replace(self, duration_s=duration_s)


def frame_acceleration(scenario: Scenario, t_s: np.ndarray) -> np.ndarray:
    """Commanded frame acceleration of a scenario at times ``t_s``, shape (len, 3)."""
    out = np.zeros((len(t_s), 3))
    for motion in scenario.frame_motion:
        out += motion.accel(t_s)
    return out


def _seek_time_estimate_s(tracks: float) -> float:
    # ~14 ms for 1300 tracks, growing like sqrt(length) for short seeks
    return 0.014 * math.sqrt(max(abs(tracks), 1.0) / 1300.0) + 0.002


def seek(tracks: float, *, frame: str = "rigid", duration_s: float | None = None,
         settle_tracks: float = 0.1) -> Scenario:
    """A servo seek of ``tracks`` tracks from rest on track 0.

    Parameters
    ----------
    tracks : float
        Seek length, tracks (sign gives the direction; non-zero).
    frame : {"rigid", "mounted"}
    duration_s : float, optional
        Default: the estimated seek time plus 30 ms to watch the settling.
    settle_tracks : float
        Settle band, tracks.
    """
    tracks = _finite("--tracks", tracks)
    if tracks == 0:
        raise ScenarioError("--tracks", tracks, "a non-zero number of tracks")
    if duration_s is None:
        duration_s = _seek_time_estimate_s(tracks) + 0.030
    return Scenario("seek", duration_s, frame=frame, target_tracks=tracks,
                    settle_tracks=settle_tracks,
                    options={"tracks": tracks, "frame": frame})


def vibration(axis: str, freq_hz: float, amp: float, *, duration_s: float | None = None,
              max_freq_hz: float | None = None) -> Scenario:
    """Sinusoidal frame acceleration while the servo follows track 0.

    Parameters
    ----------
    axis : {"x", "y", "theta"}
    freq_hz : float
        Frequency, Hz (below ``max_freq_hz``, normally the servo's Nyquist rate).
    amp : float
        Amplitude, g for x/y, rad/s^2 for theta.
    duration_s : float, optional
        Default 0.3 s: 0.15 s of start-up transient (the 35 Hz mount mode decays
        by e^-6.6) and at least 0.15 s of steady state for the metrics.
    """
    _axis_index(axis)
    freq_hz = _positive("--freq", freq_hz, "a frequency > 0 Hz")
    if max_freq_hz is not None and freq_hz >= max_freq_hz:
        raise ScenarioError("--freq", freq_hz, f"a frequency below {max_freq_hz:g} Hz "
                            "(the servo's Nyquist frequency)")
    amp = _finite("--amp", amp)
    settle = 0.15
    if duration_s is None:
        duration_s = settle + max(0.15, 10.0 / freq_hz)
    steady = min(settle, 0.5 * duration_s)
    return Scenario("vibration", duration_s, frame="mounted",
                    frame_motion=(FrameSine(axis, freq_hz, _accel_si(axis, amp)),),
                    steady_from_s=steady,
                    options={"axis": axis, "freq_hz": freq_hz, "amp": amp})


def shock(axis: str, amp: float, duration_ms: float, *, duration_s: float | None = None,
          start_s: float = 0.002) -> Scenario:
    """Half-sine frame acceleration pulse while the servo follows track 0.

    Parameters
    ----------
    axis : {"x", "y", "theta"}
    amp : float
        Peak, g for x/y, rad/s^2 for theta.
    duration_ms : float
        Pulse length, ms.
    duration_s : float, optional
        Default: the pulse plus 0.1 s of ring-down.
    """
    _axis_index(axis)
    amp = _finite("--amp", amp)
    pulse_s = _positive("--duration-ms", duration_ms, "a pulse length > 0 ms") * 1e-3
    if duration_s is None:
        duration_s = start_s + pulse_s + 0.1
    return Scenario("shock", duration_s, frame="mounted",
                    frame_motion=(FrameHalfSine(axis, _accel_si(axis, amp), pulse_s, start_s),),
                    options={"axis": axis, "amp": amp, "duration_ms": duration_ms})


def impulse(axis: str, amp: float, *, at_m: tuple[float, float] = (0.0, 0.0),
            time_s: float = 0.002, duration_s: float = 0.1, frame: str = "rigid",
            contact_ms: float = 0.0) -> Scenario:
    """A hammer tap on the HDA while the servo follows track 0.

    Parameters
    ----------
    axis : {"x", "y", "theta"}
    amp : float
        Impulse, N s (x, y) or N m s (theta).
    at_m : (float, float)
        Point of application relative to the mount centre, m.
    time_s : float
        When the tap starts, s.
    duration_s : float
        Simulated time, s.
    frame : {"rigid", "mounted"}
    contact_ms : float
        Hammer contact time, ms: 0 (default here) is the ideal impulse; the command line
        defaults to :data:`HAMMER_CONTACT_MS`. A finite contact must last at least
        :data:`MIN_CONTACT_SAMPLES` servo periods (checked when the run is set up).
    """
    _axis_index(axis)
    amp = _finite("--amp", amp)
    at_m = (_finite("--at", at_m[0]), _finite("--at", at_m[1]))
    contact_ms = _finite("--contact-ms", contact_ms)
    if contact_ms < 0:
        raise ScenarioError("--contact-ms", contact_ms,
                            "0 (the ideal impulse) or a contact time > 0 ms")
    return Scenario("impulse", duration_s, frame=frame,
                    impulses=(HDAImpulse(axis, amp, at_m, time_s, contact_ms * 1e-3),),
                    options={"axis": axis, "amp": amp, "at_m": list(at_m),
                             "contact_ms": contact_ms})


def windup(seek_ms: float = 14.0, *, amp_a: float = 1.0, duration_s: float | None = None,
           start_s: float = 0.001) -> Scenario:
    """The idealised open-loop bang-bang seek current: wind-up alone.

    Parameters
    ----------
    seek_ms : float
        Seek time, ms (14 ms typical).
    amp_a : float
        Current amplitude, A ("unit amplitude" by default).
    duration_s : float, optional
        Default: the seek plus 60 ms to watch the HDA ring.
    """
    seek_s = _positive("--seek-ms", seek_ms, "a seek time > 0 ms") * 1e-3
    amp_a = _positive("--amp", amp_a, "a current amplitude > 0 A")
    if duration_s is None:
        duration_s = start_s + seek_s + 0.06
    return Scenario("windup", duration_s, frame="rigid",
                    open_loop=BangBangCurrent(amp_a, seek_s, start_s),
                    options={"seek_ms": seek_ms, "amp_a": amp_a})


def compose(*scenarios: Scenario, duration_s: float | None = None) -> Scenario:
    """Play several scenarios at once (e.g. a seek during vibration).

    The seek target and open-loop current may come from one scenario only; frame
    motions and impulses add up; the frame is mounted if any part moves it; the
    duration is the longest part's.
    """
    if not scenarios:
        raise ScenarioError("scenarios", (), "at least one scenario")
    targets = [s.target_tracks for s in scenarios if s.target_tracks]
    loops = [s.open_loop for s in scenarios if s.open_loop is not None]
    if len(targets) > 1 or len(loops) > 1 or (targets and loops):
        raise ScenarioError("scenarios", [s.name for s in scenarios],
                            "at most one seek or wind-up among the composed scenarios")
    motions = tuple(m for s in scenarios for m in s.frame_motion)
    steady = [s.steady_from_s for s in scenarios if s.steady_from_s is not None]
    options = {}
    for s in scenarios:
        options.update({f"{s.name}.{k}": v for k, v in s.options.items()})
    return Scenario(
        "+".join(s.name for s in scenarios),
        duration_s or max(s.duration_s for s in scenarios),
        frame="mounted" if motions or any(s.frame == "mounted" for s in scenarios) else "rigid",
        target_tracks=targets[0] if targets else 0.0,
        frame_motion=motions,
        impulses=tuple(i for s in scenarios for i in s.impulses),
        open_loop=loops[0] if loops else None,
        settle_tracks=min(s.settle_tracks for s in scenarios),
        steady_from_s=max(steady) if steady else None,
        options=options,
    )
