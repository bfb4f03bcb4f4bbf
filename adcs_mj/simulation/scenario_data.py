"""Scenario data: what happens to the drive during a simulation, as plain data, and
the definition of a scenario (:class:`ScenarioDef`).

A :class:`Scenario` is plain data -- the seek target, the frame's commanded
acceleration, hammer impulses on the HDA, or an open-loop current -- that the
:class:`~adcs_mj.simulation.simulator.Simulator` plays. Scenarios compose:
``compose(seek(400), vibration("x", 80, 0.5))`` is a seek during vibration.

Frame accelerations are in m/s^2 (x, y) and rad/s^2 (theta) internally; the
factories take the user's units (g for x/y) and convert once.

This module sits below the scenarios (:mod:`adcs_mj.simulation.scenarios`,
:mod:`adcs_mj.simulation.random_vibration`) and the registry that loads them
(:mod:`adcs_mj.simulation.registry`): it imports neither.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from adcs_mj.constants import STANDARD_GRAVITY_M_S2
from adcs_mj.errors import ScenarioError
from adcs_mj.simulation.schema import Option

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
    "ScenarioDef",
    "OwnStepper",
    "compose",
    "frame_acceleration",
    "check_for_drive",
]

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



class OwnStepper(Protocol):
    """What a scenario that runs on its own stepper (not as one drive of the batched
    engine) declares, so that a sweep runs it through its one chunk runner
    (:func:`adcs_mj.scale.sweep.run_chunk`). ``spec`` is the sweep's
    :class:`~adcs_mj.scale.spec.SweepSpec`, ``opts`` a row's scenario factors.

    Attributes
    ----------
    table : str or None
        The configuration-file table of the scenario's base (``"rack"``: the sweep's
        ``SweepSpec.rack``, recorded with the spec); ``None``: none.
    columns : tuple of str
        The metric columns of its rows (each also as ``without_NAME``).
    us_per_drive_sample : float
        What a sweep's budget charges per drive and servo sample of one run, us.
    """

    table: str | None
    columns: tuple
    us_per_drive_sample: float

    def read_table(self, path) -> dict:
        """Its :attr:`table` of a configuration file, as plain data (when it has one)."""

    def nominal(self, spec, name: str, fallback):
        """The un-varied value of factor ``name`` (``fallback``: the sweep's own)."""

    def drives(self, spec, opts: dict) -> int:
        """Drives simulated together in one run (what a row holds in memory)."""

    def setup(self, spec, opts: dict, cfg, seed: int):
        """The row's run, checked (raises ScenarioError / ConfigError)."""

    def check(self, spec, opts: dict, cfg, seed: int, gain) -> None:
        """Refuse a bad row before any work (``gain``: the row's, unresolved words)."""

    def run(self, cfg, setup, gain: float, filt, seed: int):
        """``(result, "")`` or ``(None, why)`` for a run that diverged."""

    def metrics(self, result, setup) -> dict:
        """The run's :attr:`columns` (NaN for ``result is None``)."""

    def improvement(self, e_with: float, e_without: float) -> float:
        """The improvement factor of one row."""


@dataclass(frozen=True)
class ScenarioDef:
    """Everything about one scenario.

    Attributes
    ----------
    name : str
        ``adcs-mj simulate NAME``, ``sweep --scenario NAME``, ``Scenario.name``.
    help : str
        One line for ``--help``.
    options : tuple of Option
        The schema, in the order ``--help`` and sweep option lists show it.
    build : callable
        ``build(values, cfg) -> Scenario`` with ``values`` the option values by
        :attr:`Option.name` (defaults filled in, not yet checked: the factory checks).
    closed_loop : bool
        Whether the servo (and so ``gain``, ``filter``, ``seed``) runs at all.
    metrics : tuple of Metric
        Scenario-specific metrics, beyond :data:`COMMON_METRICS`.
    sweep_metric : str or None
        The error measure of a sweep's improvement factor; ``None``: not sweepable.
    aliases : dict
        Short names of sweep factors (``drives`` -> ``rack.drives``).
    stepper : OwnStepper or None
        ``None``: one drive the engine plays (``adcs-mj simulate NAME``, one world of a
        sweep's batch). Else the scenario runs on its own stepper (the rack: N drives
        in one world) and this object says how a sweep makes, checks, runs and measures
        one of its rows; such a scenario is swept, not offered by ``simulate``.
    """

    name: str
    help: str
    options: tuple
    build: Callable
    closed_loop: bool = True
    metrics: tuple = ()
    sweep_metric: str | None = None
    aliases: Mapping = field(default_factory=dict)
    stepper: OwnStepper | None = None

    def option(self, name: str) -> Option:
        for o in self.options:
            if o.name == name:
                return o
        raise KeyError(name)

    def defaults(self) -> dict:
        """Default value of every option, by name."""
        return {o.name: o.default for o in self.options}

    def make(self, values: Mapping | None = None, cfg=None):
        """The scenario for these option values (defaults for the rest), checked
        against the drive ``cfg`` if given (:func:`check_for_drive`).

        Raises
        ------
        ScenarioError
            Naming the parameter; also for a name that is no option of this scenario.
        """
        o = self.defaults()
        for k, v in (values or {}).items():
            if k not in o:
                raise ScenarioError(k, v, f"an option of {self.name}: {list(o)}")
            o[k] = v
        scn = self.build(o, cfg)
        if cfg is not None:
            check_for_drive(scn, cfg)
        return scn

