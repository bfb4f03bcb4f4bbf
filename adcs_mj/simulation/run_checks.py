"""Divergence checks of a run: lost track, chatter, growth, MuJoCo's warnings, stability.

:class:`~adcs_mj.simulation.engine.Engine` checks every world every
:data:`CHECK_EVERY_SAMPLES` samples and at the end, the same way for every world: a
non-finite state, a MuJoCo warning, a track error beyond :func:`divergence_limit_tracks`
(reported at the first sample past it), a current chattering between its limits while
track following, and a track-error envelope that keeps growing (:data:`GROWTH_WINDOWS`).
A run of the drive's own servo also checks its detent loop in closed form before it
starts (:func:`detent_pole_radius`) and at the end (:meth:`RunChecks._check_unstable`).
"""

from __future__ import annotations

import functools
import math
import re

import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.constants import MODE_DETENT, SATURATION_FRACTION
from adcs_mj.errors import SimulationDiverged
from adcs_mj.fault_table import fault_divergence_cause
from adcs_mj.simulation.scenarios import Scenario
from adcs_mj.simulation.stepper import pes_tracks

__all__ = ["CHECK_EVERY_SAMPLES", "DIVERGENCE_PES_TRACKS", "GROWTH_WINDOWS", "GROWTH_RATIO",
           "GROWTH_FLOOR_TRACKS", "CHATTER_FRACTION", "UNSTABLE_RADIUS",
           "BATCH_CHECK_GAIN_FACTOR", "LoopStabilityWarning", "RunChecks",
           "detent_pole_radius", "divergence_limit_tracks", "current_chatter",
           "likely_divergence_cause", "unstable_text"]

#: A track error this many tracks beyond the seek length means the loop has lost the
#: track: unstable, or saturated by a disturbance it cannot hold (the coil current is
#: clipped, so an unstable loop shows as a bounded but huge oscillation, not as NaN).
DIVERGENCE_PES_TRACKS = 100.0
#: How many servo samples pass between two divergence checks.
CHECK_EVERY_SAMPLES = 200
#: An unstable loop that has not yet lost the track: the peak track error of this many
#: consecutive check windows (all track following) grows by at least
#: :data:`GROWTH_RATIO` each, up to at least :data:`GROWTH_FLOOR_TRACKS`. A transient
#: (shock, start-up, a seek's settling) grows for a window or two, then decays.
GROWTH_WINDOWS = 5
GROWTH_RATIO = 1.5
GROWTH_FLOOR_TRACKS = 1.0
#: Fraction of a check window's track-following samples in which the current flipping
#: sign at its limit means the loop is oscillating at the sample rate.
CHATTER_FRACTION = 0.25
#: A loop whose sampled poles reach this radius is unstable (round-off aside).
UNSTABLE_RADIUS = 1.0 + 1e-9


#: MuJoCo's time stamp in a warning's text ("... Time = 0.0012.").
_WARNING_TIME = re.compile(r"Time = ([0-9.eE+-]+?)\.?(?:\s|$)")
#: A batch checks the closed-form stability of worlds whose gain is above this many L_opt.
BATCH_CHECK_GAIN_FACTOR = 4.0


class LoopStabilityWarning(UserWarning):
    """A run's detent loop is unstable at its gain and filter (see ``docs/timing.md``)."""


@functools.lru_cache(maxsize=4096)
def detent_pole_radius(cfg: DriveConfig, gain: float, filter) -> float:
    """Largest ``|z|`` of the drive's sampled detent loop with ADCS (frame states left out).

    The closed form of :func:`adcs_mj.analytic.sampled_closed_loop_poles`, cached per
    drive, gain and filter: a run checks its own loop before it starts.
    """
    from adcs_mj.analytic import sampled_closed_loop_poles

    return float(np.abs(sampled_closed_loop_poles(cfg, gain, filter)).max())

def divergence_limit_tracks(scenario: Scenario) -> float:
    """|PES| beyond which a run has lost the track (infinite open loop: the arm travels)."""
    if scenario.open_loop is not None:
        return math.inf
    if scenario.pes_limit_tracks is not None:  # a non-operating shock may throw the heads far
        return scenario.pes_limit_tracks
    return DIVERGENCE_PES_TRACKS + abs(float(scenario.target_tracks))



class RunChecks:
    """The engine's divergence checks (a mixin of :class:`~adcs_mj.simulation.engine.Engine`).

    It reads the engine's ``stepper``, ``preps``, ``on_diverge``, ``name_worlds`` and the
    per-run state :meth:`start_checks` sets.
    """

    def start_checks(self, preps, tlog) -> None:
        """Per-world constants of the checks, and their state, at a run's start."""
        self._saturated = np.zeros(len(preps), bool)
        self._peaks: list[np.ndarray] = []
        self._lim = np.array([p.cfg.servo.current_limit_a for p in preps])
        self._ktpd = np.array([p.cfg.servo.tracks_per_rad for p in preps])
        self._target = np.array([float(p.world.scenario.target_tracks) for p in preps])
        self._period = np.array([p.cfg.servo.sample_period_s for p in preps])
        self._tlog = tlog

    # -- checks -------------------------------------------------------------------
    def _check(self, start, stop, qlog, cur_log, mode_log, limit, alive, errors) -> None:
        """Divergence per world over the window ``[start, stop)`` and the state after it.

        In order: track following at the current limit marks the world saturated (for
        the diagnosis); a non-finite state, a MuJoCo warning (one world: its counters;
        many: MuJoCo answers a bad acceleration by resetting the world, which shows as its
        clock falling behind), a lost track (|PES| beyond
        :func:`divergence_limit_tracks`, timed at the first sample past it), a current
        chattering between its limits, and a growing track-error envelope diverge.
        """
        sp, preps = self.stepper, self.preps
        cur, mode = cur_log[start:stop], mode_log[start:stop]
        lim, ktpd, target, period = self._lim, self._ktpd, self._target, self._period
        detent = mode == MODE_DETENT
        self._saturated |= np.any((np.abs(cur) >= SATURATION_FRACTION * lim) & detent, axis=0)
        qpos, qvel = sp.state()
        qpos, qvel = np.atleast_2d(qpos), np.atleast_2d(qvel)
        ia = preps[0].plant.arm_qpos_adr
        finite = np.all(np.isfinite(qpos), axis=1) & np.all(np.isfinite(qvel), axis=1)
        t_win = t_end = target
        if self._tlog is not None:  # targets change mid-run: the one in effect per sample
            t_win, t_end = self._tlog[start:stop], sp.target
        with np.errstate(invalid="ignore"):
            pes_win = np.abs(pes_tracks(ktpd, qlog[start:stop, :, ia], t_win))
            pes_end = np.abs(pes_tracks(ktpd, qpos[:, ia], t_end))
            peak = np.where(detent.all(axis=0), pes_win.max(axis=0), np.nan)
        self._peaks.append(peak)
        warned = sp.warned()
        if sp.n_worlds is None:
            reset = np.zeros(1, bool)
        else:
            reset = finite & (sp.time < (stop - 0.5) * period)
        for j in np.flatnonzero(alive):
            what, t = None, stop * float(period[j])
            over = np.flatnonzero(~(pes_win[:, j] <= limit[j]))
            if not finite[j]:
                what = "the state became non-finite"
                bad = np.flatnonzero(~np.all(np.isfinite(qlog[start:stop, j]), axis=1))
                if bad.size:  # the first logged sample that was
                    t = (start + int(bad[0])) * float(period[j])
            elif warned is not None or reset[j]:
                text = self._warning_text()
                if warned is not None:
                    what = warned + (f" ({text})" if text else "")
                else:
                    what = ("MuJoCo reset the world after a warning ("
                            + (text or "non-finite or huge state") + ")")
                when = _WARNING_TIME.search(text)
                if when:  # MuJoCo's own time stamp of the first warning
                    t = float(when.group(1))
            elif over.size or not pes_end[j] <= limit[j]:
                if over.size:
                    t = (start + int(over[0])) * float(period[j])
                    value = pes_win[over[0], j]
                else:
                    value = pes_end[j]
                what = f"the track error reached {value:.3g} tracks"
            else:
                what = current_chatter(cur[:, j], mode[:, j], float(lim[j]))
                if what is not None:
                    flips = _chatter_samples(cur[:, j], mode[:, j], float(lim[j]))
                    t = (start + 1 + int(flips[0])) * float(period[j])
                else:
                    what = self._growth(j)
                    if what is not None:
                        big = np.flatnonzero(pes_win[:, j] >= GROWTH_FLOOR_TRACKS)
                        t = (start + int(big[0])) * float(period[j])
            if what is None:
                continue
            p = preps[j]
            cause = (fault_divergence_cause(p.cfg.sensor.faults, p.gain,
                                            p.cfg.adcs.supervisor == "on", t)
                     or likely_divergence_cause(p.cfg, p.gain, p.filter,
                                                saturated=bool(self._saturated[j])))
            err = SimulationDiverged(t, f"{what}; {cause}")
            self._diverged(j, err, errors, alive)

    def _check_unstable(self, n, qlog, alive, errors) -> None:
        """At the end of a run: an unstable loop whose error left the settle band diverged.

        Slightly beyond its limit a loop grows by a few percent per check window, too
        slowly for the window checks; its closed-form poles tell it for certain.
        """
        for j in np.flatnonzero(alive & (self._radius >= UNSTABLE_RADIUS)):
            p = self.preps[j]
            with np.errstate(invalid="ignore"):
                target = self._target[j] if self._tlog is None else self._tlog[:, j]
                pes = np.abs(pes_tracks(self._ktpd[j], qlog[:, j, p.plant.arm_qpos_adr], target))
            tail = pes[-min(n, CHECK_EVERY_SAMPLES):]
            if not tail.max() > p.world.scenario.settle_tracks:
                continue
            k = int(np.argmax(pes))
            err = SimulationDiverged(
                k * float(self._period[j]),
                f"{unstable_text(p, self._radius[j])}: the track error reached "
                f"{pes[k]:.3g} tracks and would keep growing")
            self._diverged(j, err, errors, alive)

    def _diverged(self, j: int, err: SimulationDiverged, errors: list,
                  alive: np.ndarray) -> None:
        """World j diverged: raise (naming the world in a batch), or record it and stop it."""
        if self.on_diverge == "raise":
            if not self.name_worlds:
                raise err
            raise SimulationDiverged(err.time_s, f"world {self.preps[j].index}: {err.cause}")
        errors[j] = err
        alive[j] = False

    def _warning_text(self) -> str:
        """MuJoCo's captured warnings, the first few, for a message."""
        found = list(dict.fromkeys(getattr(self, "_warnings", [])))
        more = f" and {len(found) - 3} more" if len(found) > 3 else ""
        return "; ".join(found[:3]) + more

    def _growth(self, j: int) -> str | None:
        peaks = [p[j] for p in self._peaks[-(GROWTH_WINDOWS + 1):]]
        if len(peaks) < GROWTH_WINDOWS + 1 or not np.all(np.isfinite(peaks)):
            return None
        if peaks[-1] < GROWTH_FLOOR_TRACKS:
            return None
        ratios = np.array(peaks[1:]) / np.maximum(np.array(peaks[:-1]), 1e-300)
        if np.all(ratios >= GROWTH_RATIO):
            return (f"the track error's envelope grew {float(np.prod(ratios)):.3g}-fold over "
                    f"the last {GROWTH_WINDOWS} check windows to {peaks[-1]:.3g} tracks "
                    "(the loop is unstable)")
        return None


# -- diagnosis ---------------------------------------------------------------------------
def current_chatter(current_a: np.ndarray, mode: np.ndarray, limit_a: float) -> str | None:
    """Detect an unstable loop that the current limit keeps on track.

    A digital loop that goes unstable through a pole near z = -1 flips the coil current
    between its limits every sample; the clipped current moves the arm only hundredths
    of a track, so the track error alone never shows it.

    Parameters
    ----------
    current_a, mode : ndarray
        Commanded current (A) and controller mode over a window of samples.
    limit_a : float
        Current limit, A.

    Returns
    -------
    str or None
        A description of the chatter, or None if there is none.
    """
    if len(current_a) < 2:
        return None
    detent = mode[1:] == MODE_DETENT
    if not detent.any():
        return None
    frac = len(_chatter_samples(current_a, mode, limit_a)) / np.count_nonzero(detent)
    if frac < CHATTER_FRACTION:
        return None
    return (f"the coil current flipped between its +-{limit_a:g} A limits in {frac:.0%} of "
            "the track-following samples (an oscillation at the sample rate)")


def unstable_text(p, radius: float) -> str:
    """The detent loop of prepared world ``p`` is unstable at sampled-pole radius ``radius``."""
    fold_s = p.cfg.servo.sample_period_s / math.log(radius)
    return (f"the detent loop is unstable at L = {float(p.gain):.4g} with filter "
            f"{p.filter!r} (a sampled pole at |z| = {radius:.6g}: the error e-folds every "
            f"{fold_s * 1e3:.3g} ms)")


def _chatter_samples(current_a: np.ndarray, mode: np.ndarray, limit_a: float) -> np.ndarray:
    """Indices ``i`` (into ``current_a[1:]``) of track-following samples whose current
    is at its limit with the sign opposite to the sample before."""
    detent = mode[1:] == MODE_DETENT
    at_limit = np.abs(current_a[1:]) >= SATURATION_FRACTION * limit_a
    flips = np.sign(current_a[1:]) != np.sign(current_a[:-1])
    return np.flatnonzero(detent & at_limit & flips)


def likely_divergence_cause(cfg: DriveConfig, gain: float, filter, *,
                            saturated: bool = False) -> str:
    """Why a run probably diverged, in words for :class:`SimulationDiverged`.

    The position loop unstable by itself (L = 0); a gain above the digital loop's
    stability limit; else, if the current sat at its limit while track following, a
    disturbance larger than the actuator can hold; else the timestep or sample rate.
    """
    from adcs_mj.analytic import sampled_closed_loop_poles, sampled_stability_limit

    try:
        servo_alone = float(np.abs(sampled_closed_loop_poles(cfg, 0.0, filter)).max())
    except Exception:  # noqa: BLE001 - the diagnosis must not hide the divergence
        servo_alone = None
    if servo_alone is not None and servo_alone > 1.0:
        return ("the position loop itself is unstable (a pole at |z| = "
                f"{servo_alone:.4g} with L = 0): check servo.detent_lead_num, "
                "servo.detent_lead_den and servo.detent_gain")
    try:
        # the digital loop's limit: unfiltered it is ~4x below the continuous one
        limit = sampled_stability_limit(cfg, filter)
    except Exception:  # noqa: BLE001 - the diagnosis must not hide the divergence
        limit = None
    if limit is not None and gain >= limit:
        return (f"the ADCS gain L = {gain:.4g} is above the digital loop's stability "
                f"limit {limit:.4g} for filter {filter!r} at "
                f"{cfg.servo.sample_rate_hz:g} Hz")
    if saturated:
        return (f"the servo saturated at its {cfg.servo.current_limit_a:g} A current limit "
                "while track following: the disturbance is larger than the actuator can "
                "hold (servo.current_limit_a)")
    return (f"the loop or integration is unstable at timestep "
            f"{cfg.simulation.timestep_s:g} s and sample rate "
            f"{cfg.servo.sample_rate_hz:g} Hz (try a smaller timestep or a lower gain)")
