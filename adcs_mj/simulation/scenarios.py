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
from adcs_mj.simulation.registry import Metric, Option, ScenarioDef, register, with_default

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
#: Default contact time of a hammer tap on the HDA (``contact_ms``; the command line's
#: ``--contact-ms``), ms, in the library and on the command line alike: a hard-tipped
#: impact hammer on the aluminium casting (~0.2-1 ms); 0 is the ideal impulse.
HAMMER_CONTACT_MS = 0.5
#: A finite contact must span at least this many servo periods (else it is no pulse the
#: zero-order hold can resolve: use the ideal impulse, contact 0).
MIN_CONTACT_SAMPLES = 2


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
        Naming ``contact_ms`` if the contact is shorter than two servo periods.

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
            "contact_ms", float(f"{tc * 1e3:.12g}"),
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
    snubbers : {"off", "on"} or None
        Overrides the drive's ``snubber.mode`` for this run; None keeps it.
    pes_limit_tracks : float or None
        |PES| beyond which the run counts as diverged; None: the engine's default
        (100 tracks beyond the seek). A non-operating shock sets
        :data:`SHOCK_PES_LIMIT_TRACKS`: losing the track is then a result, not a failure.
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
    snubbers: str | None = None
    pes_limit_tracks: float | None = None

    def __post_init__(self):
        DURATION.validate(self.duration_s)
        FRAME.validate(self.frame)
        if self.frame_motion and self.frame == "rigid":
            raise ScenarioError("frame", self.frame,
                                "'mounted' when the frame moves (vibration or shock)")
        SETTLE_TRACKS.validate(self.settle_tracks)

    def with_duration(self, duration_s: float) -> Scenario:
        """The same scenario over another simulated time."""
        return replace(self, duration_s=duration_s)


def frame_acceleration(scenario: Scenario, t_s: np.ndarray) -> np.ndarray:
    """Commanded frame acceleration of a scenario at times ``t_s``, shape (len, 3)."""
    out = np.zeros((len(t_s), 3))
    for motion in scenario.frame_motion:
        out += motion.accel(t_s)
    return out


def check_for_drive(scenario: Scenario, cfg) -> Scenario:
    """Check what a scenario asks of a particular drive, before any work.

    Parameters
    ----------
    scenario : Scenario
    cfg : DriveConfig
        The drive (its servo sample rate decides the limits).

    Returns
    -------
    Scenario
        ``scenario``, unchanged.

    Raises
    ------
    ScenarioError
        ``freq_hz`` for a frame sine at or above the servo's Nyquist frequency (it
        would alias, and the servo could not see it); ``contact_ms`` for a hammer
        contact shorter than :data:`MIN_CONTACT_SAMPLES` servo periods.
    """
    stroke = ARM_STROKE_RAD * cfg.servo.tracks_per_rad
    if abs(scenario.target_tracks) > stroke:
        raise ScenarioError("tracks", scenario.target_tracks,
                            f"a seek within the arm's stroke, |tracks| <= {stroke:.0f} "
                            f"({ARM_STROKE_RAD:g} rad at servo.tracks_per_rad = "
                            f"{cfg.servo.tracks_per_rad:g})")
    nyquist = 0.5 * cfg.servo.sample_rate_hz
    for m in scenario.frame_motion:
        if isinstance(m, FrameSine) and m.freq_hz >= nyquist:
            raise ScenarioError("freq_hz", m.freq_hz, f"a frequency below {nyquist:g} Hz "
                                "(the servo's Nyquist frequency)")
    for imp in scenario.impulses:
        if imp.contact_s:
            imp.force_samples(cfg.servo.sample_period_s)
    return scenario


# ---------------------------------------------------------------------- the option schema
# Shared by several scenarios; each factory checks its arguments with these, so the
# library, the command line and sweeps allow exactly the same values.
DURATION = Option("duration", float, None, param="duration_s", unit="s", low=0.0,
                  allowed="a simulated time > 0 s", metavar="S", leading=True,
                  help="simulated time, s")
FRAME = Option("frame", str, "rigid", choices=("rigid", "mounted"),
               help="frame bolted to a plate (rigid) or on the shaker table's joints")
SETTLE_TRACKS = Option("settle_tracks", float, 0.1, unit="tracks", low=0.0,
                       allowed="a finite number > 0", metavar="TRACKS", leading=True,
                       help="settle band for settle_ms, tracks")
AXIS = Option("axis", str, "x", choices=AXES,
              help="axis of the frame acceleration")
FRAME_AMP_HELP = "g for x/y, rad/s^2 for theta"
#: Largest frame acceleration amplitude, g (x, y) or rad/s^2 (theta): a drive's
#: non-operating shock rating is of the order of 1000 g; beyond it the model's linear
#: mounts mean nothing (docs/ranges.md).
MAX_FRAME_AMP = 1000.0
#: Largest hammer impulse, N s (x, y) or N m s (theta): 1e-2 N s moves the 2.5 kg HDA at
#: 4 mm/s, ten times a hard tap (docs/ranges.md).
MAX_IMPULSE = 1e-2
#: Farthest tap from the mount centre, m: the HDA casting is about 0.2 m across.
MAX_TAP_RADIUS_M = 0.1
#: Longest half-sine shock pulse, ms (shock standards use 0.5-11 ms).
MAX_PULSE_MS = 100.0
#: The arm's stroke, rad: a seek of more than this many radians of arm rotation
#: (``servo.tracks_per_rad`` tracks per rad) leaves the disk (docs/ranges.md).
ARM_STROKE_RAD = 0.5


# ---------------------------------------------------------------------------------- seek
TRACKS = Option("tracks", float, 1300.0, unit="tracks", nonzero=True,
                allowed="a non-zero number of tracks", metavar="N",
                help="seek length, tracks (the sign gives the direction)")


def parse_vibration(text: str) -> tuple[str, float, float]:
    """Parse ``"AXIS,HZ,AMP"`` (the command line's ``seek --vibration``)."""
    import argparse

    parts = text.split(",")
    try:
        if len(parts) != 3:
            raise ValueError
        axis, freq, amp = parts[0].strip(), float(parts[1]), float(parts[2])
    except (ValueError, IndexError):
        raise argparse.ArgumentTypeError(
            f"--vibration = {text!r} is not allowed: expected AXIS,HZ,AMP, e.g. x,80,0.5"
        ) from None
    return axis, freq, amp


SEEK_VIBRATION = Option(
    "vibration", parse_vibration, None, metavar="AXIS,HZ,AMP", sweep=False,
    default_text="none",
    help="seek during a sinusoidal frame vibration (amp in g, or rad/s^2 for theta), "
         "e.g. x,80,0.5; the frame is then mounted")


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
    tracks = TRACKS.validate(tracks)
    if duration_s is None:
        duration_s = _seek_time_estimate_s(tracks) + 0.030
    return Scenario("seek", duration_s, frame=frame, target_tracks=tracks,
                    settle_tracks=settle_tracks,
                    options={"tracks": tracks, "frame": frame})


def _seek_metrics(signals: dict, scenario: Scenario, window) -> dict:
    """``arrival_ms`` (first time within :data:`ARRIVAL_BAND_TRACKS` of the target),
    ``settle_ms`` (time after which ``|PES|`` stays inside the settle band until the
    end; ``None`` if it never settles) and the peak error after arrival."""
    if not scenario.target_tracks:
        return {}
    t_ms = signals["time_s"] * 1e3
    pes = signals["pes_tracks"]
    out = {}
    arrived = np.flatnonzero(np.abs(pes) <= ARRIVAL_BAND_TRACKS)
    out["arrival_ms"] = float(t_ms[arrived[0]]) if arrived.size else None
    outside = np.flatnonzero(np.abs(pes) >= scenario.settle_tracks)
    if outside.size == 0:
        out["settle_ms"] = 0.0
    elif outside[-1] + 1 < len(t_ms):
        out["settle_ms"] = float(t_ms[outside[-1] + 1])
    else:
        out["settle_ms"] = None  # still outside the band at the end of the run
    if out["arrival_ms"] is not None:
        after = t_ms >= out["arrival_ms"]
        out["pes_peak_after_arrival_tracks"] = float(np.max(np.abs(pes[after])))
    else:
        out["pes_peak_after_arrival_tracks"] = None
    return out


#: A seek has arrived once ``|PES|`` is within this many tracks of the target.
ARRIVAL_BAND_TRACKS = 0.5
SEEK_METRICS = Metric(("arrival_ms", "settle_ms", "pes_peak_after_arrival_tracks"),
                      _seek_metrics)


def _build_seek(o: dict, cfg) -> Scenario:
    scn = seek(o["tracks"], frame=o["frame"], duration_s=o["duration"],
               settle_tracks=o["settle_tracks"])
    if o["vibration"] is None:
        return scn
    axis, freq, amp = o["vibration"]
    try:
        vib = vibration(axis, freq, amp, duration_s=scn.duration_s,
                        max_freq_hz=None if cfg is None else 0.5 * cfg.servo.sample_rate_hz)
    except ScenarioError as exc:  # name the option the values came in
        raise ScenarioError("vibration", f"{axis},{freq:g},{amp:g}",
                            f"AXIS,HZ,AMP with {exc.option} {exc.allowed}") from None
    # the seek's metrics (arrival, settle) stay those of the whole run
    return replace(compose(scn, vib), steady_from_s=None)


# ----------------------------------------------------------------------------- vibration
FREQ = Option("freq", float, 80.0, param="freq_hz", unit="Hz", low=0.0,
              allowed="a frequency > 0 Hz", metavar="HZ", help="frequency, Hz")
VIB_AMP = Option("amp", float, 0.5, metavar="A", help=f"amplitude: {FRAME_AMP_HELP}",
                 low=-MAX_FRAME_AMP, high=MAX_FRAME_AMP, low_open=False,
                 allowed=f"an amplitude within +-{MAX_FRAME_AMP:g} ({FRAME_AMP_HELP})")


def vibration(axis: str, freq_hz: float, amp: float, *, duration_s: float | None = None,
              max_freq_hz: float | None = None) -> Scenario:
    """Sinusoidal frame acceleration while the servo follows track 0.

    Parameters
    ----------
    axis : {"x", "y", "theta"}
    freq_hz : float
        Frequency, Hz (below ``max_freq_hz``, normally the servo's Nyquist rate; a run
        also checks it against its drive's, :func:`check_for_drive`).
    amp : float
        Amplitude, g for x/y, rad/s^2 for theta.
    duration_s : float, optional
        Default 0.3 s: 0.15 s of start-up transient (the 35 Hz mount mode decays
        by e^-6.6) and at least 0.15 s of steady state for the metrics.
    """
    axis = AXIS.validate(axis)
    freq_hz = FREQ.validate(freq_hz)
    if max_freq_hz is not None and freq_hz >= max_freq_hz:
        raise ScenarioError("freq_hz", freq_hz, f"a frequency below {max_freq_hz:g} Hz "
                            "(the servo's Nyquist frequency)")
    amp = VIB_AMP.validate(amp)
    settle = 0.15
    if duration_s is None:
        duration_s = settle + max(0.15, 10.0 / freq_hz)
    steady = min(settle, 0.5 * duration_s)
    return Scenario("vibration", duration_s, frame="mounted",
                    frame_motion=(FrameSine(axis, freq_hz, _accel_si(axis, amp)),),
                    steady_from_s=steady,
                    options={"axis": axis, "freq_hz": freq_hz, "amp": amp})


def _steady_amplitude_metric(signals: dict, scenario: Scenario, window) -> dict:
    """``pes_amplitude_tracks``: the steady track error's component at the one drive
    frequency (least squares), for track following under one sine only."""
    from adcs_mj.simulation.results import steady_amplitude

    freqs = [m.freq_hz for m in scenario.frame_motion if isinstance(m, FrameSine)]
    if len(freqs) != 1 or scenario.steady_from_s is None or scenario.target_tracks:
        return {}
    t = signals["time_s"]
    return {"pes_amplitude_tracks": steady_amplitude(t[window], signals["pes_tracks"][window],
                                                     freqs[0])}


STEADY_AMPLITUDE = Metric(("pes_amplitude_tracks",), _steady_amplitude_metric)


# --------------------------------------------------------------------------------- shock
#: |PES| limit of a shock run, tracks (~2.9 rad of arm travel, past any crash stop): a
#: shock may throw the heads off by thousands of tracks and the servo bring them back;
#: only a loop that runs away this far (or a non-finite state, growth, chatter) diverges.
SHOCK_PES_LIMIT_TRACKS = 1.0e5
#: Default write-fault threshold, tracks: writing stops beyond 15 % of a track.
WRITE_FAULT_TRACKS = 0.15

SHOCK_AMP = Option("amp", float, 5.0, metavar="A",
                   help=f"peak: {FRAME_AMP_HELP} (non-operating shocks too, e.g. 300 g)",
                   low=-MAX_FRAME_AMP, high=MAX_FRAME_AMP, low_open=False,
                   allowed=f"a peak within +-{MAX_FRAME_AMP:g} ({FRAME_AMP_HELP})")
PULSE_MS = Option("duration_ms", float, 2.0, unit="ms", low=0.0, high=MAX_PULSE_MS,
                  allowed=f"a pulse length > 0 and <= {MAX_PULSE_MS:g} ms", metavar="T",
                  help="pulse length, ms")
SNUBBERS = Option("snubbers", str, None, choices=("off", "on"),
                  default_text="the configuration's snubber.mode (off)",
                  help="HDA travel stops (snubbers, docs/snubbers.md); either value makes "
                       "the run a large-shock study, in which heads thrown off track are "
                       "a result, not a divergence")
WRITE_FAULT = Option("write_fault_tracks", float, WRITE_FAULT_TRACKS, unit="tracks",
                     low=0.0, allowed="a threshold > 0 tracks", metavar="TRACKS",
                     help="write-fault threshold of |PES|, tracks")


def shock(axis: str, amp: float, duration_ms: float, *, duration_s: float | None = None,
          start_s: float = 0.002, snubbers: str | None = None,
          write_fault_tracks: float = WRITE_FAULT_TRACKS) -> Scenario:
    """Half-sine frame acceleration pulse while the servo follows track 0.

    Parameters
    ----------
    axis : {"x", "y", "theta"}
    amp : float
        Peak, g for x/y, rad/s^2 for theta; non-operating shocks (300 g) too, with
        ``snubbers`` given.
    duration_ms : float
        Pulse length, ms.
    duration_s : float, optional
        Default: the pulse plus 0.1 s of ring-down.
    snubbers : {"off", "on"}, optional
        The HDA's travel stops for this run; default the drive's ``snubber.mode``. Given
        (either value), the run is a large-shock study: it counts as diverged only past
        :data:`SHOCK_PES_LIMIT_TRACKS`, so the heads thrown off track and their recovery
        are its result; not given, a track error of 100 tracks ends it as before.
    write_fault_tracks : float
        |PES| threshold of the ``heads_within_write_fault`` metric, tracks.
    """
    axis = AXIS.validate(axis)
    amp = SHOCK_AMP.validate(amp)
    pulse_s = PULSE_MS.validate(duration_ms) * 1e-3
    if snubbers is not None:
        snubbers = SNUBBERS.validate(snubbers)
    write_fault_tracks = WRITE_FAULT.validate(write_fault_tracks)
    if duration_s is None:
        duration_s = start_s + pulse_s + 0.1
    options = {"axis": axis, "amp": amp, "duration_ms": duration_ms,
               "write_fault_tracks": write_fault_tracks}
    if snubbers is not None:
        options["snubbers"] = snubbers
    return Scenario("shock", duration_s, frame="mounted",
                    frame_motion=(FrameHalfSine(axis, _accel_si(axis, amp), pulse_s, start_s),),
                    options=options, snubbers=snubbers,
                    # an explicit snubber choice asks for a large-shock study: the heads
                    # thrown off track are its result; otherwise 100 tracks diverge, as ever
                    pes_limit_tracks=None if snubbers is None else SHOCK_PES_LIMIT_TRACKS)


def _shock_metrics(signals: dict, scenario: Scenario, window) -> dict:
    """The large-shock metrics (docs/snubbers.md): travel, contact impulse, write fault,
    recovery. Travel and impulse need the full signal set (``hda_x_m``)."""
    pulses = [m for m in scenario.frame_motion if isinstance(m, FrameHalfSine)]
    if not pulses or scenario.target_tracks:
        return {}
    t, pes = signals["time_s"], np.abs(signals["pes_tracks"])
    threshold = float(scenario.options.get("write_fault_tracks", WRITE_FAULT_TRACKS))
    end_s = max(p.start_s + p.duration_s for p in pulses)
    # recovery: from the pulse's end until |PES| stays within the settle band for good
    after = t >= end_s
    out_band = np.flatnonzero(after & (pes > scenario.settle_tracks))
    if pes[-1] > scenario.settle_tracks:
        recovery = None  # still outside the band at the end of the run
    elif out_band.size == 0:
        recovery = 0.0
    else:
        period = t[1] - t[0] if len(t) > 1 else 0.0
        recovery = float((t[out_band[-1]] + period - end_s) * 1e3)
    out = {}
    if "hda_x_m" in signals:
        out["hda_travel_peak_m"] = float(np.max(np.hypot(signals["hda_x_m"],
                                                         signals["hda_y_m"])))
        f = signals.get("snubber_force")
        if f is None:
            out["contact_impulse_n_s"] = 0.0
            out["contact_angular_impulse_n_m_s"] = 0.0
        else:
            # trapezoid over the servo samples (the stops' sensors, read at t_k)
            out["contact_impulse_n_s"] = float(np.trapezoid(np.hypot(f[:, 0], f[:, 1]), t))
            out["contact_angular_impulse_n_m_s"] = float(np.trapezoid(np.abs(f[:, 2]), t))
    out.update({"write_fault_threshold_tracks": threshold,
                "heads_within_write_fault": bool(pes.max() <= threshold),
                "recovery_ms": recovery})
    return out


SHOCK_METRICS = Metric(("hda_travel_peak_m", "contact_impulse_n_s",
                        "contact_angular_impulse_n_m_s", "write_fault_threshold_tracks",
                        "heads_within_write_fault", "recovery_ms"), _shock_metrics)


# ------------------------------------------------------------------------------- impulse
IMPULSE_AXIS = with_default(AXIS, "theta", help="axis of the hammer impulse")
IMPULSE_AMP = Option("amp", float, 1e-4, metavar="J", low=-MAX_IMPULSE, high=MAX_IMPULSE,
                     low_open=False, allowed=f"an impulse within +-{MAX_IMPULSE:g} "
                     "(N s for x/y, N m s for theta)",
                     help="impulse: N s for x/y, N m s for theta")
AT = Option("at", "point", (0.0, 0.0), param="at_m", unit="m", high=MAX_TAP_RADIUS_M,
            allowed=f"a point (x, y) on the HDA, within {MAX_TAP_RADIUS_M:g} m of the "
                    "mount centre",
            help="point of application on the HDA, m from the mount centre")
TAP_TIME = Option("time", float, 0.002, param="time_s", unit="s", low=0.0, low_open=False,
                  allowed="a time >= 0 s", metavar="S",
                  help="when the tap starts, s (rounded to the next servo sample)")
CONTACT_MS = Option(
    "contact_ms", float, HAMMER_CONTACT_MS, unit="ms", low=0.0, low_open=False,
    high=MAX_PULSE_MS,  # 1e9 ms built a pulse that exhausted memory
    allowed=f"0 (the ideal impulse) or a contact time > 0 and <= {MAX_PULSE_MS:g} ms",
    metavar="T",
    help="hammer contact time, ms: a half-sine force pulse of that length (a hard-tipped "
         "hammer on the aluminium casting; at least 2 servo periods); 0 = the ideal "
         "impulse, a velocity jump the accelerometers never see")


def impulse(axis: str, amp: float, *, at_m: tuple[float, float] = (0.0, 0.0),
            time_s: float = 0.002, duration_s: float = 0.1, frame: str = "rigid",
            contact_ms: float = HAMMER_CONTACT_MS) -> Scenario:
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
        Hammer contact time, ms: :data:`HAMMER_CONTACT_MS` by default, as on the
        command line; 0 is the ideal impulse. A finite contact must last at least
        :data:`MIN_CONTACT_SAMPLES` servo periods (checked against the drive by
        :func:`check_for_drive` and when the run is set up).
    """
    axis = IMPULSE_AXIS.validate(axis)
    amp = IMPULSE_AMP.validate(amp)
    at_m = AT.validate(at_m)
    time_s = TAP_TIME.validate(time_s)
    contact_ms = CONTACT_MS.validate(contact_ms)
    return Scenario("impulse", duration_s, frame=frame,
                    impulses=(HDAImpulse(axis, amp, at_m, time_s, contact_ms * 1e-3),),
                    options={"axis": axis, "amp": amp, "at_m": list(at_m),
                             "contact_ms": contact_ms})


# -------------------------------------------------------------------------------- windup
SEEK_MS = Option("seek_ms", float, 14.0, unit="ms", low=0.0, allowed="a seek time > 0 ms",
                 metavar="T", help="seek time, ms")
WINDUP_AMP = Option("amp", float, 1.0, param="amp_a", unit="A", low=0.0,
                    allowed="a current amplitude > 0 A", metavar="A",
                    help="current amplitude, A")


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
    seek_s = SEEK_MS.validate(seek_ms) * 1e-3
    amp_a = WINDUP_AMP.validate(amp_a)
    if duration_s is None:
        duration_s = start_s + seek_s + 0.06
    return Scenario("windup", duration_s, frame="rigid",
                    open_loop=BangBangCurrent(amp_a, seek_s, start_s),
                    options={"seek_ms": seek_ms, "amp_a": amp_a})


def _residual_metric(signals: dict, scenario: Scenario, window) -> dict:
    """``hda_theta_residual_peak_rad``: the HDA's ringing after the open-loop current."""
    if scenario.open_loop is None:
        return {}
    end = scenario.open_loop.start_s + scenario.open_loop.seek_s
    late = signals["time_s"] >= end
    theta = signals["hda_theta_rad"]
    return {"hda_theta_residual_peak_rad":
            float(np.max(np.abs(theta[late]))) if late.any() else None}


RESIDUAL = Metric(("hda_theta_residual_peak_rad",), _residual_metric)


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


# --------------------------------------------------------------------------- registration
# The order here is the order of --help and of the sweep's scenario list.
def _nyquist(cfg) -> float | None:
    return None if cfg is None else 0.5 * cfg.servo.sample_rate_hz


register(ScenarioDef(
    "vibration", "sinusoidal frame acceleration (steady-state metrics)",
    options=(AXIS, FREQ, VIB_AMP, replace(
        DURATION, default_text="0.15 s of transient + max(0.15 s, 10 periods)")),
    build=lambda o, cfg: vibration(o["axis"], o["freq"], o["amp"], duration_s=o["duration"],
                                   max_freq_hz=_nyquist(cfg)),
    metrics=(STEADY_AMPLITUDE,), sweep_metric="pes_amplitude_tracks"))

register(ScenarioDef(
    "seek", "servo seek from rest on track 0",
    options=(TRACKS, FRAME, replace(DURATION, default_text="the seek time + 30 ms"),
             SETTLE_TRACKS, SEEK_VIBRATION),
    build=_build_seek,
    # the post-arrival RMS is the sweep's own measure (adcs_mj.scale.sweep)
    metrics=(SEEK_METRICS,), sweep_metric="pes_rms_post_arrival_tracks"))

register(ScenarioDef(
    "shock", "half-sine frame acceleration pulse",
    options=(AXIS, SHOCK_AMP, PULSE_MS,
             replace(DURATION, default_text="the pulse + 0.1 s of ring-down"),
             SNUBBERS, WRITE_FAULT),
    build=lambda o, cfg: shock(o["axis"], o["amp"], o["duration_ms"], duration_s=o["duration"],
                               snubbers=o["snubbers"],
                               write_fault_tracks=o["write_fault_tracks"]),
    metrics=(SHOCK_METRICS,), sweep_metric="pes_peak_tracks"))

register(ScenarioDef(
    "impulse", "hammer impulse on the HDA",
    options=(IMPULSE_AXIS, IMPULSE_AMP, AT, TAP_TIME, with_default(DURATION, 0.1),
             FRAME, CONTACT_MS),
    build=lambda o, cfg: impulse(o["axis"], o["amp"], at_m=o["at"], time_s=o["time"],
                                 duration_s=o["duration"], frame=o["frame"],
                                 contact_ms=o["contact_ms"]),
    sweep_metric="pes_peak_tracks"))

register(ScenarioDef(
    "windup", "open-loop idealised bang-bang seek current",
    options=(SEEK_MS, WINDUP_AMP, replace(DURATION, default_text="the seek + 60 ms")),
    build=lambda o, cfg: windup(o["seek_ms"], amp_a=o["amp"], duration_s=o["duration"]),
    closed_loop=False, metrics=(RESIDUAL,)))

# random vibration registers itself (adcs_mj/simulation/random_vibration.py)
from adcs_mj.simulation import random_vibration as _random_vibration  # noqa: E402,F401
