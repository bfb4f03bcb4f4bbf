"""Closed-loop track error under frame vibration: the MuJoCo simulator against the analytic loop.

Each case runs the full simulator (digital servo in detent, ADCS at gain L, no sensor
filter) under :func:`adcs_mj.simulation.scenarios.vibration` and takes the steady-state
amplitude of the track error at the drive frequency (metric ``pes_amplitude_tracks``).
The reference is the *sampled* analytic loop
(:func:`adcs_mj.analytic.sampled_track_error_response`), which follows the same timing
contract (``docs/timing.md``); the continuous loop
(:func:`adcs_mj.analytic.track_error_response`) is reported for context -- at
``L = L_opt`` it is exactly zero, and what remains in both MuJoCo and the sampled
loop is the effect of sampling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adcs_mj.analytic import sampled_track_error_response, track_error_response
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

__all__ = [
    "GAINS",
    "ClosedLoopCase",
    "ClosedLoopComparison",
    "DEFAULT_CASES",
    "QUICK_CASES",
    "FLEX_CASES",
    "closed_loop_case",
    "compare_closed_loop",
]

#: Gains of the comparison: ADCS off and at its optimum.
GAINS = ("0", "opt")
_INPUTS = {"x": "xs_dd", "y": "ys_dd", "theta": "thetas_dd"}


@dataclass(frozen=True)
class ClosedLoopCase:
    """One vibration case.

    Attributes
    ----------
    axis : str
        ``"x"``, ``"y"`` or ``"theta"``.
    freq_hz : float
        Frame vibration frequency, Hz.
    amp : float
        Amplitude in the user's unit: g for x/y, rad/s^2 for theta.
    gain : str
        ``"0"`` (no ADCS) or ``"opt"`` (``L = L_opt``).
    """

    axis: str
    freq_hz: float
    amp: float
    gain: str

    @property
    def name(self) -> str:
        """Readable case label, e.g. ``"x 80 Hz 0.5 g, L = L_opt"``."""
        unit = "rad/s^2" if self.axis == "theta" else "g"
        gain = "L_opt" if self.gain == "opt" else "0"
        return f"{self.axis} {self.freq_hz:g} Hz {self.amp:g} {unit}, L = {gain}"


def _cases(specs) -> tuple[ClosedLoopCase, ...]:
    return tuple(ClosedLoopCase(a, f, amp, g) for a, f, amp in specs for g in GAINS)


#: Frame x at 40, 80 and 150 Hz, y at 80 Hz and theta at 40 and 150 Hz; each at L = 0
#: and L = L_opt.
DEFAULT_CASES = _cases([("x", 40.0, 0.5), ("x", 80.0, 0.5), ("x", 150.0, 0.5),
                        ("y", 80.0, 0.5), ("theta", 40.0, 50.0), ("theta", 150.0, 50.0)])
#: The short set of ``validate --quick``: x and theta at 80 Hz.
QUICK_CASES = _cases([("x", 80.0, 0.5), ("theta", 80.0, 50.0)])
#: Added with ``hda.flexible`` enabled: frame x and theta at 540 Hz, on the rotational
#: flexible mode (the default configuration's), at L = 0 and L = L_opt.
FLEX_CASES = _cases([("x", 540.0, 0.5), ("theta", 540.0, 50.0)])


@dataclass(frozen=True)
class ClosedLoopComparison:
    """Steady track-error amplitude of one case, MuJoCo and analytic.

    Attributes
    ----------
    case : ClosedLoopCase
    gain : float
        The ADCS gain L used, V/V.
    amp_si : float
        Amplitude in m/s^2 (x, y) or rad/s^2 (theta).
    mujoco_tracks : float
        Simulator's ``pes_amplitude_tracks``, tracks.
    analytic_tracks : float
        ``|sampled_track_error_response| * amp_si``, tracks.
    continuous_tracks : float
        The continuous loop's amplitude, tracks (0 at ``L_opt``: exact cancellation).
    current_peak_a : float
        Largest coil current of the run, A (a clipped current would void the linear
        comparison: see :attr:`saturated`).
    current_limit_a : float
        The actuator's limit, A.
    duration_s, steady_from_s : float
        Simulated time and start of the measuring window, s.
    """

    case: ClosedLoopCase
    gain: float
    amp_si: float
    mujoco_tracks: float
    analytic_tracks: float
    continuous_tracks: float
    current_peak_a: float
    current_limit_a: float
    duration_s: float
    steady_from_s: float

    @property
    def rel_error(self) -> float:
        """``|mujoco - analytic| / analytic`` (sampled reference)."""
        return abs(self.mujoco_tracks - self.analytic_tracks) / self.analytic_tracks

    @property
    def saturated(self) -> bool:
        """Whether the coil current reached its limit during the run."""
        return self.current_peak_a >= self.current_limit_a * (1.0 - 1e-9)


def closed_loop_case(cfg: DriveConfig, case: ClosedLoopCase, *,
                     analytic_cfg: DriveConfig | None = None) -> ClosedLoopComparison:
    """Simulate one vibration case and evaluate the analytic loops for it.

    Parameters
    ----------
    cfg : DriveConfig
        The drive simulated in MuJoCo.
    case : ClosedLoopCase
    analytic_cfg : DriveConfig, optional
        Drive of the analytic reference (default ``cfg``); it runs the same gain as
        the simulated drive (``cfg.l_opt`` for ``"opt"``).

    Returns
    -------
    ClosedLoopComparison

    Raises
    ------
    ScenarioError
        If the case's axis, frequency, amplitude or gain is invalid.
    """
    if case.axis not in _INPUTS:
        raise ScenarioError("axis", case.axis, f"one of {list(_INPUTS)}")
    if case.gain not in GAINS:
        raise ScenarioError("gain", case.gain, f"one of {list(GAINS)}")
    if case.amp == 0:
        raise ScenarioError("amp", case.amp, "a non-zero amplitude (g, or rad/s^2 for theta)")
    ref = cfg if analytic_cfg is None else analytic_cfg
    scn = scenarios.vibration(case.axis, case.freq_hz, case.amp,
                              max_freq_hz=0.5 * cfg.servo.sample_rate_hz)
    gain = cfg.l_opt if case.gain == "opt" else 0.0
    res = Simulator(cfg, scn, gain=gain, filter="none").run()
    amp_si = abs(case.amp) * (scenarios.STANDARD_GRAVITY_M_S2 if case.axis != "theta" else 1.0)
    # The same controller on both plants: the gain of the simulated drive.
    inp = _INPUTS[case.axis]
    sampled = sampled_track_error_response(ref, gain, "none", [case.freq_hz], inp)[0]
    cont = track_error_response(ref, gain, "none", [case.freq_hz], inp)[0]
    return ClosedLoopComparison(
        case=case, gain=gain, amp_si=amp_si,
        mujoco_tracks=float(res.metrics["pes_amplitude_tracks"]),
        analytic_tracks=float(np.abs(sampled) * amp_si),
        continuous_tracks=float(np.abs(cont) * amp_si),
        current_peak_a=float(res.metrics["current_peak_a"]),
        current_limit_a=float(cfg.servo.current_limit_a),
        duration_s=float(scn.duration_s), steady_from_s=float(scn.steady_from_s))


def compare_closed_loop(cfg: DriveConfig, cases=DEFAULT_CASES, *,
                        analytic_cfg: DriveConfig | None = None,
                        progress=None) -> list[ClosedLoopComparison]:
    """Run :func:`closed_loop_case` for every case.

    Parameters
    ----------
    cfg : DriveConfig
    cases : sequence of ClosedLoopCase
        Default :data:`DEFAULT_CASES`.
    analytic_cfg : DriveConfig, optional
    progress : adcs_mj.progress.Progress, optional
        Advanced by one per case.

    Returns
    -------
    list of ClosedLoopComparison
    """
    out = []
    for case in cases:
        out.append(closed_loop_case(cfg, case, analytic_cfg=analytic_cfg))
        if progress is not None:
            progress.advance(1, case.name)
    return out
