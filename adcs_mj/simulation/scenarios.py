"""The built-in scenarios: seek, vibration, shock, hammer impulse and wind-up, each
as its factory, its options, its metrics and its :class:`ScenarioDef` in
:data:`SCENARIOS` (which the registry, :mod:`adcs_mj.simulation.registry`, loads).

The data they make (:class:`Scenario`, the frame motions, impulses and currents) and
:func:`compose` live in :mod:`adcs_mj.simulation.scenario_data` and are re-exported
here, where they have always been imported from. This module does not import the
registry: the registry imports it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from adcs_mj.errors import ScenarioError
from adcs_mj.simulation.scenario_data import (  # noqa: F401 (re-exported)
    ARM_STROKE_RAD,
    AXES,
    AXIS,
    DURATION,
    FRAME,
    FRAME_AMP_HELP,
    HAMMER_CONTACT_MS,
    MAX_FRAME_AMP,
    MAX_IMPULSE,
    MAX_PULSE_MS,
    MAX_TAP_RADIUS_M,
    MIN_CONTACT_SAMPLES,
    SETTLE_TRACKS,
    STANDARD_GRAVITY_M_S2,
    BangBangCurrent,
    FrameHalfSine,
    FrameSine,
    HDAImpulse,
    Scenario,
    ScenarioDef,
    _accel_si,
    check_for_drive,
    compose,
    frame_acceleration,
    half_sine_pulse_samples,
)
from adcs_mj.simulation.schema import Metric, Option, with_default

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
    "steady_amplitude",
    "SCENARIOS",
]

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


def steady_amplitude(t_s: np.ndarray, x: np.ndarray, freq_hz: float) -> float:
    """Amplitude of the component of ``x`` at ``freq_hz`` by least squares (with a mean term).

    Parameters
    ----------
    t_s : ndarray
        Sample times, s.
    x : ndarray
        Signal at those times.
    freq_hz : float
        Frequency of the fundamental, Hz.

    Returns
    -------
    float
        ``sqrt(a^2 + b^2)`` of the fit ``x ~ a sin(w t) + b cos(w t) + c``.
    """
    w = 2 * np.pi * freq_hz
    basis = np.column_stack([np.sin(w * t_s), np.cos(w * t_s), np.ones_like(t_s)])
    coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
    return float(np.hypot(coef[0], coef[1]))


def _steady_amplitude_metric(signals: dict, scenario: Scenario, window) -> dict:
    """``pes_amplitude_tracks``: the steady track error's component at the one drive
    frequency (least squares), for track following under one sine only."""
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

# ------------------------------------------------------------------------ the definitions
def _nyquist(cfg) -> float | None:
    return None if cfg is None else 0.5 * cfg.servo.sample_rate_hz


#: The built-in scenarios, in the order of --help and of the sweep's scenario list (the
#: registry registers these, then :data:`adcs_mj.simulation.random_vibration.SCENARIOS`).
SCENARIOS = (
    ScenarioDef(
        "vibration", "sinusoidal frame acceleration (steady-state metrics)",
        options=(AXIS, FREQ, VIB_AMP, replace(
            DURATION, default_text="0.15 s of transient + max(0.15 s, 10 periods)")),
        build=lambda o, cfg: vibration(o["axis"], o["freq"], o["amp"],
                                       duration_s=o["duration"], max_freq_hz=_nyquist(cfg)),
        metrics=(STEADY_AMPLITUDE,), sweep_metric="pes_amplitude_tracks"),
    ScenarioDef(
        "seek", "servo seek from rest on track 0",
        options=(TRACKS, FRAME, replace(DURATION, default_text="the seek time + 30 ms"),
                 SETTLE_TRACKS, SEEK_VIBRATION),
        build=_build_seek,
        # the post-arrival RMS is the sweep's own measure (adcs_mj.scale.sweep)
        metrics=(SEEK_METRICS,), sweep_metric="pes_rms_post_arrival_tracks"),
    ScenarioDef(
        "shock", "half-sine frame acceleration pulse",
        options=(AXIS, SHOCK_AMP, PULSE_MS,
                 replace(DURATION, default_text="the pulse + 0.1 s of ring-down"),
                 SNUBBERS, WRITE_FAULT),
        build=lambda o, cfg: shock(o["axis"], o["amp"], o["duration_ms"],
                                   duration_s=o["duration"], snubbers=o["snubbers"],
                                   write_fault_tracks=o["write_fault_tracks"]),
        metrics=(SHOCK_METRICS,), sweep_metric="pes_peak_tracks"),
    ScenarioDef(
        "impulse", "hammer impulse on the HDA",
        options=(IMPULSE_AXIS, IMPULSE_AMP, AT, TAP_TIME, with_default(DURATION, 0.1),
                 FRAME, CONTACT_MS),
        build=lambda o, cfg: impulse(o["axis"], o["amp"], at_m=o["at"], time_s=o["time"],
                                     duration_s=o["duration"], frame=o["frame"],
                                     contact_ms=o["contact_ms"]),
        sweep_metric="pes_peak_tracks"),
    ScenarioDef(
        "windup", "open-loop idealised bang-bang seek current",
        options=(SEEK_MS, WINDUP_AMP, replace(DURATION, default_text="the seek + 60 ms")),
        build=lambda o, cfg: windup(o["seek_ms"], amp_a=o["amp"], duration_s=o["duration"]),
        closed_loop=False, metrics=(RESIDUAL,)),
)
