"""Random vibration: PSD profiles, a seeded Gaussian frame drive, its scenario and metrics.

A :class:`RandomProfile` is a one-sided acceleration power spectral density given by
breakpoints ``(f_i, S_i)``, interpolated linearly in log-log between them and zero
outside; its unit is g^2/Hz for the x and y axes and (rad/s^2)^2/Hz for theta. Two
profiles are built in (:data:`PROFILES`):

``rv-enterprise``
    Frame rotation, flat from 20 to 1500 Hz with 12.5 rad/s^2 rms in total (the
    rotational-vibration rating of enterprise drives): ``12.5^2 / 1480`` =
    0.10557 (rad/s^2)^2/Hz.
``btx``
    Frame x, 0.001 g^2/Hz at 5 Hz rising (log-log) to 0.01 g^2/Hz at 20 Hz, flat to
    500 Hz: 4.8733 g^2, 2.2076 g rms (closed form, :attr:`RandomProfile.rms`).

:class:`FrameRandom` is a frame-motion item like
:class:`~adcs_mj.simulation.scenarios.FrameSine`: a stationary Gaussian sequence at the
servo rate whose one-sided PSD is the profile, held over each servo period by the run
kernel. :func:`random_vibration` makes the ``random`` scenario; :func:`random_metrics`
its statistics.

Generation
----------
White Gaussian noise ``w`` (length ``M``) is shaped in the frequency domain,
``a = irfft(g * rfft(w))``. Bin ``j`` (``f_j = j fs / M``) stands for the band
``[f_j - df/2, f_j + df/2]`` (``df = fs / M``), and carries exactly the profile's power
in that band, ``P_j`` (closed form): ``g_j = sqrt(M P_j / 2)`` (``sqrt(M P_j)`` for the
unpaired DC and Nyquist bins). The sequence's variance is ``(1/M) sum_j g_j^2`` over
all ``M`` bins ``= sum_j P_j``, the PSD's integral *exactly* (in expectation), and its
one-sided PSD is ``P_j / df ~= S(f_j)``. ``M`` is at least the run's sample count and
makes ``df <= f_min / 16`` so that the profile's lowest band is resolved (no power in
the DC bin); the run uses the first ``n_samples`` of the (circular, stationary) sequence.

The PSD is that of the *sequence*, the values at the sample instants. The held,
continuous waveform the frame follows has it times ``sinc^2(f T)`` (plus images above
Nyquist, 1.8 % less power at 1500 Hz and 20 kHz): the sampled loop of
:mod:`adcs_mj.analytic.discrete` models that hold, so the prediction
``sigma^2 = int |H|^2 S df`` uses the sequence's PSD as it is.

The stream is ``default_rng(SeedSequence(seed, spawn_key=(VIBRATION_SPAWN_KEY,)))``:
the same seed gives the same sequence bit for bit, independent of the sensor-noise
stream ``default_rng(seed)`` a world with the same seed draws.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from scipy.signal import welch

from adcs_mj.config import ServoConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.simulation.scenario_data import (
    AXES,
    DURATION,
    MAX_FRAME_AMP,
    STANDARD_GRAVITY_M_S2,
    Scenario,
    ScenarioDef,
)
from adcs_mj.simulation.schema import Metric, Option

__all__ = [
    "RandomProfile",
    "PROFILES",
    "DEFAULT_DISCARD_S",
    "DEFAULT_WRITE_FAULT_TRACKS",
    "VIBRATION_SPAWN_KEY",
    "get_profile",
    "parse_psd",
    "FrameRandom",
    "generate_sequence",
    "random_vibration",
    "random_metrics",
]

#: Start-up left out of the statistics by default, s (``--discard``): the 35 Hz mount
#: mode's start-up transient decays by ~e^-4 in it.
DEFAULT_DISCARD_S = 0.1
#: Default write-fault threshold of ``offtrack_fraction``, tracks (``--write-fault-tracks``).
DEFAULT_WRITE_FAULT_TRACKS = 0.15
#: Spawn key of the vibration stream: keeps it apart from the sensor-noise stream.
VIBRATION_SPAWN_KEY = 0x52564942  # "RVIB"
#: The frequency grid of the generator resolves the lowest breakpoint by this many bins.
_BINS_BELOW_FMIN = 16
#: Upper bound of the generated length (2^23 samples: 419 s at 20 kHz).
_MAX_GENERATED = 2 ** 23
_G_AXES = ("x", "y")


def _unit(axis: str) -> str:
    return "g" if axis in _G_AXES else "rad/s^2"


def _si_factor(axis: str) -> float:
    """Amplitude factor from the user's unit (g or rad/s^2) to SI."""
    return STANDARD_GRAVITY_M_S2 if axis in _G_AXES else 1.0


@dataclass(frozen=True)
class RandomProfile:
    """A one-sided acceleration PSD from breakpoints, log-log interpolated, zero outside.

    Attributes
    ----------
    name : str
        A built-in name (``"rv-enterprise"``, ``"btx"``) or ``"custom"`` (``--psd``).
    freqs_hz : tuple of float
        Breakpoint frequencies, Hz, strictly increasing, > 0; at least two.
    levels : tuple of float
        PSD at the breakpoints, > 0: g^2/Hz (x, y) or (rad/s^2)^2/Hz (theta).
    axis : str or None
        The axis the profile is defined for (``None``: any; the unit follows the axis).

    Examples
    --------
    >>> p = RandomProfile("custom", (10.0, 100.0), (1.0, 1.0))
    >>> round(p.mean_square, 12), round(p.rms, 6)
    (90.0, 9.486833)
    """

    name: str
    freqs_hz: tuple
    levels: tuple
    axis: str | None = None

    def __post_init__(self):
        opt = self.option
        try:
            f = tuple(float(v) for v in self.freqs_hz)
            s = tuple(float(v) for v in self.levels)
        except (TypeError, ValueError):
            raise ScenarioError(opt, (self.freqs_hz, self.levels),
                                "breakpoint frequencies and levels that are numbers") from None
        object.__setattr__(self, "freqs_hz", f)
        object.__setattr__(self, "levels", s)
        if len(f) != len(s) or len(f) < 2:
            raise ScenarioError(opt, self.text, "at least two breakpoints F:S")
        if not all(math.isfinite(v) and v > 0 for v in f):
            raise ScenarioError(opt, self.text, "breakpoint frequencies that are finite "
                                "and > 0 Hz")
        if any(b <= a for a, b in pairwise(f)):
            raise ScenarioError(opt, self.text, "strictly increasing breakpoint frequencies")
        if not all(math.isfinite(v) and v > 0 for v in s):
            raise ScenarioError(opt, self.text, "PSD levels that are finite and > 0 "
                                "(log-log interpolation; the PSD is zero outside the "
                                "breakpoints)")
        if self.axis is not None and self.axis not in AXES:
            raise ScenarioError("axis", self.axis, f"one of {list(AXES)}")
        top = MAX_FRAME_AMP / 3.0  # its 3-sigma peaks within the other scenarios' range
        if not self.rms <= top:
            raise ScenarioError(opt, self.text, f"a PSD of at most {top:.4g} rms (g or "
                                f"rad/s^2; its 3-sigma peaks within the +-{MAX_FRAME_AMP:g} "
                                f"that vibration and shock allow): this one is "
                                f"{self.rms:.4g} rms")

    # -- description ---------------------------------------------------------------
    @property
    def option(self) -> str:
        """The parameter the profile came from (``psd`` or ``profile``; the command line
        names its flag)."""
        return "psd" if self.name == "custom" else "profile"

    @property
    def text(self) -> str:
        """The breakpoints as a ``--psd`` string."""
        pairs = zip(self.freqs_hz, self.levels, strict=True)
        return ",".join(f"{f:.12g}:{s:.12g}" for f, s in pairs)

    @property
    def f_min_hz(self) -> float:
        """Lowest breakpoint, Hz."""
        return self.freqs_hz[0]

    @property
    def f_max_hz(self) -> float:
        """Highest breakpoint, Hz."""
        return self.freqs_hz[-1]

    def _slopes(self) -> np.ndarray:
        f, s = np.array(self.freqs_hz), np.array(self.levels)
        return np.diff(np.log(s)) / np.diff(np.log(f))

    # -- values and integrals --------------------------------------------------------
    def level(self, freqs_hz) -> np.ndarray:
        """PSD at ``freqs_hz`` (log-log interpolated; 0 outside the breakpoints).

        Returns
        -------
        ndarray
            g^2/Hz or (rad/s^2)^2/Hz, the shape of ``freqs_hz``.
        """
        f = np.asarray(freqs_hz, dtype=float)
        out = np.zeros_like(f)
        inside = (f >= self.f_min_hz) & (f <= self.f_max_hz)
        if np.any(inside):
            out[inside] = np.exp(np.interp(np.log(f[inside]), np.log(self.freqs_hz),
                                           np.log(self.levels)))
        return out

    def band_power(self, f_lo_hz, f_hi_hz, power: int = 1) -> np.ndarray:
        """Exact ``int_{f_lo}^{f_hi} S(f)^power df`` (vectorised over the band edges).

        Each segment is a power law ``S_i (f/f_i)^a``, whose integral is closed form:
        ``S_i f_i / (a+1) [(b/f_i)^(a+1) - (c/f_i)^(a+1)]`` (``S_i f_i ln(b/c)`` at
        ``a = -1``). ``power=2`` integrates ``S^2`` (needed for statistical errors).

        Parameters
        ----------
        f_lo_hz, f_hi_hz : array_like
            Band edges, Hz (``f_lo <= f_hi``); parts outside the profile count zero.
        power : {1, 2}

        Returns
        -------
        ndarray
            units^2 (``power=1``: g^2 or (rad/s^2)^2) or units^4/Hz (``power=2``).
        """
        lo = np.asarray(f_lo_hz, dtype=float)
        hi = np.asarray(f_hi_hz, dtype=float)
        total = np.zeros(np.broadcast(lo, hi).shape)
        a = power * self._slopes()
        for i, (f0, f1) in enumerate(pairwise(self.freqs_hz)):
            c = np.clip(lo, f0, f1)
            b = np.clip(hi, f0, f1)
            s0 = self.levels[i] ** power
            e = a[i] + 1.0
            if abs(e) < 1e-12:
                seg = s0 * f0 * np.log(b / c)
            else:
                seg = s0 * f0 / e * ((b / f0) ** e - (c / f0) ** e)
            total = total + np.where(b > c, seg, 0.0)
        return total

    @property
    def mean_square(self) -> float:
        """``int S df`` over the profile: g^2 or (rad/s^2)^2 (closed form)."""
        return float(self.band_power(self.f_min_hz, self.f_max_hz))

    @property
    def rms(self) -> float:
        """RMS acceleration, g or rad/s^2 (closed form)."""
        return math.sqrt(self.mean_square)

    def axis_for(self, axis: str | None) -> str:
        """The axis a run drives: ``axis`` if given (checked against the unit), else the
        profile's own (``"x"`` for a custom profile without one).

        Raises
        ------
        ScenarioError
            Naming ``axis`` if it is unknown or its unit does not match the profile's
            (a g^2/Hz profile drives x or y, a (rad/s^2)^2/Hz one theta).
        """
        if axis is None:
            return self.axis or "x"
        if axis not in AXES:
            raise ScenarioError("axis", axis, f"one of {list(AXES)}")
        if self.axis is not None and _unit(axis) != _unit(self.axis):
            ok = list(_G_AXES) if self.axis in _G_AXES else ["theta"]
            raise ScenarioError("axis", axis, f"one of {ok} for profile {self.name!r} "
                                f"(in {_unit(self.axis)}^2/Hz)")
        return axis

    def check_nyquist(self, sample_rate_hz: float) -> None:
        """Refuse breakpoints at or above the servo's Nyquist frequency.

        Raises
        ------
        ScenarioError
            Naming ``psd`` (or ``profile``), the highest breakpoint and the limit.
        """
        nyq = 0.5 * float(sample_rate_hz)
        if self.f_max_hz >= nyq:
            raise ScenarioError(self.option, self.text,
                                f"breakpoint frequencies below the servo's Nyquist "
                                f"frequency, {nyq:g} Hz")


#: The built-in profiles by name (see the module docstring).
PROFILES = {
    "rv-enterprise": RandomProfile("rv-enterprise", (20.0, 1500.0),
                                   (12.5 ** 2 / 1480.0,) * 2, axis="theta"),
    "btx": RandomProfile("btx", (5.0, 20.0, 500.0), (0.001, 0.01, 0.01), axis="x"),
}


def get_profile(name: str) -> RandomProfile:
    """A built-in profile by name.

    Raises
    ------
    ScenarioError
        Naming ``profile`` and the known names.
    """
    try:
        return PROFILES[name]
    except (KeyError, TypeError):
        raise ScenarioError("profile", name, f"one of {sorted(PROFILES)} "
                            "(or --psd F1:S1,F2:S2,...)") from None


def parse_psd(text: str) -> RandomProfile:
    """Parse ``--psd F1:S1,F2:S2,...`` (Hz : g^2/Hz or (rad/s^2)^2/Hz) into a profile.

    Raises
    ------
    ScenarioError
        Naming ``psd``, the string and what is wrong (a malformed breakpoint, fewer than
        two, frequencies not strictly increasing or not > 0, levels not > 0).

    Examples
    --------
    >>> parse_psd("20:0.1, 1500:0.1").freqs_hz
    (20.0, 1500.0)
    """
    form = "breakpoints 'F1:S1,F2:S2,...' (Hz:level)"
    if not isinstance(text, str) or not text.strip():
        raise ScenarioError("psd", text, form)
    freqs, levels = [], []
    for i, item in enumerate(text.split(","), start=1):
        parts = item.split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            f, s = float(parts[0]), float(parts[1])
        except ValueError:
            raise ScenarioError("psd", text, f"{form}; breakpoint {i}, {item.strip()!r}, "
                                "is not two numbers F:S") from None
        freqs.append(f)
        levels.append(s)
    try:
        return RandomProfile("custom", tuple(freqs), tuple(levels))
    except ScenarioError as err:  # name the string as the user typed it
        raise ScenarioError("psd", text, err.allowed) from None


def _resolve_profile(profile) -> RandomProfile:
    if isinstance(profile, RandomProfile):
        return profile
    if isinstance(profile, str) and ":" in profile:
        return parse_psd(profile)
    return get_profile(profile)


# -- the sequence ------------------------------------------------------------------------
def generated_length(profile: RandomProfile, n_samples: int, sample_rate_hz: float) -> int:
    """Length ``M`` of the circular sequence the first ``n_samples`` are taken from."""
    need = int(math.ceil(_BINS_BELOW_FMIN * sample_rate_hz / profile.f_min_hz))
    return max(int(n_samples), min(need, _MAX_GENERATED))


def bin_powers(profile: RandomProfile, m: int, sample_rate_hz: float) -> np.ndarray:
    """Power of the profile in each rfft bin of a length-``m`` sequence (closed form).

    Returns
    -------
    ndarray, shape (m // 2 + 1,)
        ``P_j = int S df`` over ``[f_j - df/2, f_j + df/2]`` within ``[0, fs/2]``, user
        units^2; they sum to :attr:`RandomProfile.mean_square`.
    """
    df = sample_rate_hz / m
    f = np.arange(m // 2 + 1) * df
    return profile.band_power(np.maximum(f - 0.5 * df, 0.0),
                              np.minimum(f + 0.5 * df, 0.5 * sample_rate_hz))


def generate_sequence(profile: RandomProfile, seed: int, n_samples: int,
                      sample_rate_hz: float) -> np.ndarray:
    """The stationary Gaussian sequence with one-sided PSD ``profile``, user units.

    See the module docstring (Generation). Not cached; :class:`FrameRandom` caches.

    Parameters
    ----------
    profile : RandomProfile
    seed : int
        >= 0.
    n_samples : int
        Samples wanted.
    sample_rate_hz : float
        The servo rate, Hz (the profile must lie below its Nyquist frequency).

    Returns
    -------
    ndarray, shape (n_samples,)
        g (x, y) or rad/s^2 (theta) at ``t_k = k / sample_rate_hz``.
    """
    profile.check_nyquist(sample_rate_hz)
    m = generated_length(profile, n_samples, sample_rate_hz)
    rng = np.random.default_rng(np.random.SeedSequence(int(seed),
                                                       spawn_key=(VIBRATION_SPAWN_KEY,)))
    w = rng.standard_normal(m)
    p = bin_powers(profile, m, sample_rate_hz)
    # a paired bin j / m-j carries half its band's power each; DC and Nyquist are unpaired
    g = np.sqrt(0.5 * m * p)
    g[0] = math.sqrt(m * p[0])
    if m % 2 == 0:
        g[-1] = math.sqrt(m * p[-1])
    return np.fft.irfft(np.fft.rfft(w) * g, n=m)[:n_samples]


@functools.lru_cache(maxsize=16)
def _cached_sequence_si(profile, axis, seed, n_samples, sample_rate_hz) -> np.ndarray:
    a = generate_sequence(profile, seed, n_samples, sample_rate_hz) * _si_factor(axis)
    a.flags.writeable = False  # shared between callers
    return a


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ScenarioError("seed", seed, "an integer >= 0")
    return int(seed)


@dataclass(frozen=True)
class FrameRandom:
    """Stationary Gaussian frame acceleration with a given PSD, at the servo samples.

    Attributes
    ----------
    axis : str
        ``"x"``, ``"y"`` or ``"theta"``.
    psd : RandomProfile
        One-sided PSD, g^2/Hz (x, y) or (rad/s^2)^2/Hz (theta).
    seed : int
        Seed of the sequence (see the module docstring).
    n_samples : int
        Samples of the sequence: ``t_k = k / sample_rate_hz``, ``0 <= k < n_samples``.
    sample_rate_hz : float
        The servo rate the sequence is generated at, Hz.
    """

    axis: str
    psd: RandomProfile
    seed: int
    n_samples: int
    sample_rate_hz: float

    def __post_init__(self):
        if self.axis not in AXES:
            raise ScenarioError("axis", self.axis, f"one of {list(AXES)}")
        _check_seed(self.seed)
        if isinstance(self.n_samples, bool) or not isinstance(self.n_samples, (int, np.integer)) \
                or self.n_samples < 1:
            raise ScenarioError("n_samples", self.n_samples, "an integer >= 1")
        if not math.isfinite(self.sample_rate_hz) or self.sample_rate_hz <= 0:
            raise ScenarioError("sample_rate_hz", self.sample_rate_hz, "a rate > 0 Hz")
        self.psd.check_nyquist(self.sample_rate_hz)

    def sequence(self) -> np.ndarray:
        """The whole sequence in SI units (m/s^2 or rad/s^2), read-only, shape (n,)."""
        return _cached_sequence_si(self.psd, self.axis, self.seed, int(self.n_samples),
                                   float(self.sample_rate_hz))

    def accel(self, t_s: np.ndarray) -> np.ndarray:
        """Frame acceleration at sample instants ``t_s = k / sample_rate_hz``, shape (len, 3).

        Raises
        ------
        ScenarioError
            Naming ``t_s`` if a time is not a sample instant of the sequence (another
            servo rate, or beyond its ``n_samples``: rebuild the scenario for the run).
        """
        t = np.asarray(t_s, dtype=float)
        k = t * self.sample_rate_hz
        ki = np.rint(k)
        bad = (np.abs(k - ki) > 1e-6) | (ki < 0) | (ki >= self.n_samples)
        if np.any(bad):
            first = float(t[np.flatnonzero(bad)[0]])
            raise ScenarioError(
                "t_s", first, f"servo sample instants k / {self.sample_rate_hz:g} Hz with "
                f"0 <= k < {self.n_samples} (the random sequence's samples; a run at "
                "another servo rate or longer needs the scenario rebuilt for it)")
        out = np.zeros((len(t), 3))
        out[:, AXES.index(self.axis)] = self.sequence()[ki.astype(np.int64)]
        return out

    def initial_velocity(self) -> np.ndarray:
        """Frame velocity at t = 0 that gives the held drive zero mean velocity.

        The frame velocity at ``t_k`` is ``v0 + T sum_{i<k} a_i``; ``v0`` is minus the
        mean of that sum over the sequence, so the frame does not drift (the track error
        depends on relative motion only; this keeps the frame near its origin).
        """
        a = self.sequence()
        T = 1.0 / self.sample_rate_hz
        v_rel = T * (np.cumsum(a) - a)  # sum over i < k
        v = np.zeros(3)
        v[AXES.index(self.axis)] = -float(np.mean(v_rel))
        return v


def random_vibration(profile="rv-enterprise", axis: str | None = None, *, duration_s: float,
                     seed: int = 0, discard_s: float = DEFAULT_DISCARD_S,
                     sample_rate_hz: float | None = None) -> Scenario:
    """The ``random`` scenario: stationary Gaussian frame acceleration while track following.

    Parameters
    ----------
    profile : str or RandomProfile
        A built-in name (:data:`PROFILES`), a ``--psd`` string ``"F1:S1,F2:S2,..."`` or a
        :class:`RandomProfile`.
    axis : {"x", "y", "theta"}, optional
        Default: the profile's axis (``"x"`` for a custom PSD). The unit follows the axis.
    duration_s : float
        Simulated time, s (the statistics use ``duration_s - discard_s`` of it).
    seed : int
        Seed of the vibration sequence, >= 0.
    discard_s : float
        Start-up left out of the statistics, s, ``0 <= discard_s < duration_s``.
    sample_rate_hz : float, optional
        Servo rate the sequence is made for, Hz; default that of the default drive
        (``ServoConfig.sample_rate_hz``). A run at another rate is refused.

    Returns
    -------
    Scenario
        ``name="random"``, mounted frame, one :class:`FrameRandom`,
        ``steady_from_s=discard_s``.
    """
    prof = _resolve_profile(profile)
    axis = prof.axis_for(axis)
    seed = _check_seed(seed)
    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) \
            or not math.isfinite(duration_s) or duration_s <= 0:
        raise ScenarioError("duration_s", duration_s, "a simulated time > 0 s")
    if isinstance(discard_s, bool) or not isinstance(discard_s, (int, float)) \
            or not math.isfinite(discard_s) or not 0 <= discard_s < duration_s:
        raise ScenarioError("discard_s", discard_s,
                            f"a start-up time >= 0 s and below --duration ({duration_s:g} s)")
    fs = float(ServoConfig().sample_rate_hz if sample_rate_hz is None else sample_rate_hz)
    n = int(round(duration_s * fs))  # as the run kernel's sample_count
    motion = FrameRandom(axis, prof, seed, max(n, 1), fs)
    options = {"profile": prof.name, "psd": prof.text, "axis": axis, "unit": _unit(axis),
               "input_rms": prof.rms, "seed": seed, "discard_s": float(discard_s),
               "duration_s": float(duration_s)}
    return Scenario("random", float(duration_s), frame="mounted", frame_motion=(motion,),
                    steady_from_s=float(discard_s), options=options)


# -- metrics -------------------------------------------------------------------------------
def _welch_nperseg(n: int, fs: float) -> int:
    # ~2.4 Hz resolution at 20 kHz (8192 samples), fewer on short records
    want = 2 ** int(round(math.log2(fs / 2.5)))
    return int(min(n, max(want, 16)))


def random_metrics(signals: dict, discard_s: float = DEFAULT_DISCARD_S,
                   write_fault_tracks: float = DEFAULT_WRITE_FAULT_TRACKS, *,
                   axis: str | None = None) -> dict:
    """Statistics of a random-vibration run after the start-up ``discard_s``.

    Parameters
    ----------
    signals : dict
        A run's signals: ``time_s`` (s), ``pes_tracks``, ``mode`` (1 = track following)
        and, for ``input_rms``, ``frame_accel_cmd`` (n, 3) in SI units.
    discard_s : float
        Start-up left out, s.
    write_fault_tracks : float
        Write-fault threshold, tracks (> 0).
    axis : {"x", "y", "theta"}, optional
        Axis of ``input_rms``; default the one driven column of ``frame_accel_cmd``.

    Returns
    -------
    dict
        ``pes_sigma_tracks`` (standard deviation), ``pes_mean_tracks``,
        ``pes_3sigma_tracks``, ``pes_peak_tracks`` (max |PES|), ``input_rms`` (of the
        commanded frame acceleration over the same window, g for x/y, rad/s^2 for theta;
        ``None`` without ``frame_accel_cmd``), ``input_axis``, ``offtrack_fraction``
        (share of the track-following samples with ``|PES| > write_fault_tracks``;
        ``None`` if none is track following), ``write_fault_tracks``, ``discard_s``,
        ``record_s`` (length of the window, s), and the Welch one-sided PES spectrum
        ``pes_psd_freq_hz`` (Hz) and ``pes_psd_tracks2_per_hz`` (tracks^2/Hz) as arrays.
    """
    t = np.asarray(signals["time_s"], dtype=float)
    pes = np.asarray(signals["pes_tracks"], dtype=float)
    mode = np.asarray(signals["mode"], dtype=float)
    if not (isinstance(write_fault_tracks, (int, float)) and math.isfinite(write_fault_tracks)
            and write_fault_tracks > 0):
        raise ScenarioError("write_fault_tracks", write_fault_tracks, "a number > 0 tracks")
    window = t >= discard_s - 1e-12
    if window.sum() < 2:
        raise ScenarioError("discard_s", discard_s,
                            f"a start-up shorter than the record ({t[-1]:g} s)")
    x = pes[window]
    fs = 1.0 / float(t[1] - t[0])
    sigma = float(np.std(x))
    following = mode[window] == 1.0
    out = {
        "pes_sigma_tracks": sigma,
        "pes_mean_tracks": float(np.mean(x)),
        "pes_3sigma_tracks": 3.0 * sigma,
        "pes_peak_tracks": float(np.max(np.abs(x))),
        "offtrack_fraction": (float(np.mean(np.abs(x[following]) > write_fault_tracks))
                              if following.any() else None),
        "write_fault_tracks": float(write_fault_tracks),
        "discard_s": float(discard_s),
        "record_s": len(x) / fs,
        "input_rms": None,
        "input_axis": axis,
    }
    cmd = signals.get("frame_accel_cmd")
    if cmd is not None:
        cmd = np.asarray(cmd, dtype=float)[window]
        if axis is None:
            driven = [i for i in range(3) if np.any(cmd[:, i] != 0.0)]
            if len(driven) > 1:
                raise ScenarioError("axis", None, "the axis of input_rms (the frame moves "
                                    f"along {[AXES[i] for i in driven]})")
            axis = AXES[driven[0]] if driven else None
        if axis is not None:
            col = cmd[:, AXES.index(axis)] / _si_factor(axis)
            out["input_rms"] = float(np.sqrt(np.mean(col ** 2)))
            out["input_axis"] = axis
    f, p = welch(x, fs=fs, nperseg=_welch_nperseg(len(x), fs))
    out["pes_psd_freq_hz"] = f
    out["pes_psd_tracks2_per_hz"] = p
    return out


# --------------------------------------------------------------------------- registration
#: A scenario with this (hidden) option draws its disturbance from the run's seed: the
#: command line passes ``--seed``, a sweep each world's own seed.
SEEDED_OPTION = "disturbance_seed"


def _definition() -> ScenarioDef:
    """``random`` for the scenario registry: its options, factory and metrics, here."""
    from dataclasses import replace

    profile = Option("profile", str, None, choices=tuple(PROFILES), sweep=False,
                     help="built-in PSD profile (default rv-enterprise unless --psd is given)")
    psd = Option("psd", str, None, metavar="F1:S1,F2:S2,...", sweep=False,
                 help="one-sided PSD breakpoints, Hz:g^2/Hz (x, y) or Hz:(rad/s^2)^2/Hz "
                      "(theta), log-log interpolated")
    axis = Option("axis", str, None, choices=AXES,
                  help="axis of the frame acceleration (default: the profile's)")
    discard = Option("discard", float, DEFAULT_DISCARD_S, param="discard_s", unit="s",
                     low=0.0, low_open=False, allowed="a start-up time >= 0 s", metavar="S",
                     help="start-up left out of the statistics, s")
    fault = Option("write_fault_tracks", float, DEFAULT_WRITE_FAULT_TRACKS, unit="tracks",
                   low=0.0, allowed="a threshold > 0 tracks", metavar="T",
                   help="write-fault threshold of offtrack_fraction, tracks")
    # the vibration's seed is the run's --seed (its stream is apart from the noise's)
    seed = Option(SEEDED_OPTION, int, 0, cli=False, sweep=False, help="seed of the sequence")

    def build(o, cfg):
        if o["profile"] is not None and o["psd"] is not None:
            raise ScenarioError("psd", o["psd"], "either --profile or --psd, not both")
        if o["duration"] is None:
            raise ScenarioError("duration_s", None, "a simulated time > 0 s (the record's "
                                "length; random vibration has no default)")
        prof = o["psd"] if o["psd"] is not None else (o["profile"] or "rv-enterprise")
        if o["psd"] is not None:  # always a table: 'abc' is a bad --psd, not a profile name
            prof = parse_psd(o["psd"])
        scn = random_vibration(prof, o["axis"], duration_s=o["duration"], seed=o[SEEDED_OPTION],
                               discard_s=o["discard"],
                               sample_rate_hz=None if cfg is None else cfg.servo.sample_rate_hz)
        return replace(scn, options={**scn.options,
                                     "write_fault_tracks": o["write_fault_tracks"]})

    def metrics(signals, scenario, window):
        randoms = [m for m in scenario.frame_motion if isinstance(m, FrameRandom)]
        if not randoms:  # a scenario built by hand without random vibration
            return {}
        fault_tracks = scenario.options.get("write_fault_tracks", DEFAULT_WRITE_FAULT_TRACKS)
        out = random_metrics(signals, scenario.steady_from_s or 0.0, fault_tracks,
                             axis=scenario.options.get("axis"))
        if "frame_accel_cmd" not in signals:  # a sweep keeps only the metrics' signals
            motion = randoms[0]
            seq = motion.sequence()
            unit = STANDARD_GRAVITY_M_S2 if motion.axis in ("x", "y") else 1.0
            out["input_rms"] = float(np.sqrt(np.mean(seq ** 2))) / unit
        return out

    keys = ("pes_psd_freq_hz", "pes_psd_tracks2_per_hz", "pes_sigma_tracks", "pes_mean_tracks",
            "pes_3sigma_tracks", "input_rms", "input_axis", "offtrack_fraction",
            "write_fault_tracks", "discard_s", "record_s")
    return ScenarioDef(
        "random", "stationary Gaussian frame acceleration of a given PSD",
        options=(profile, psd, axis, replace(DURATION, default=None,
                                             default_text="required"), discard, fault, seed),
        build=build, metrics=(Metric(keys, metrics),), sweep_metric="pes_sigma_tracks")


#: The scenarios this module defines (the registry registers them after
#: :data:`adcs_mj.simulation.scenarios.SCENARIOS`).
SCENARIOS = (_definition(),)
