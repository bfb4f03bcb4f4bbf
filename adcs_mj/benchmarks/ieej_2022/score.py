"""Scoring a case as the benchmark's authors do, with the linear engine.

Per case: the plants from the drive's modal tables with the case's factors (the PZT
normalised to ``static_gain`` and then scaled by the case's gain), the disturbances
(computed once per process), one run of the loop with three excitations side by side
(RV, fan, run-out: their sum is the benchmark's run, the RV one alone is
``rv_only``), and the score over the scored window: 3 sigma of the true head position
in % of the track pitch, max |y_pzt| against the stroke limit, and the loop's
stability (the spectral radius of its servo-period map).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adcs_mj.errors import OptionError

from .disturbances import TERMS
from .drive import BenchmarkDrive, Case
from .engine import ClosedLoop, LinearRun, simulate_linear
from .plants import FastPlant, scaled_modes, static_gain

__all__ = ["ADCS_MODES", "PUBLISHED", "case_plants", "Disturbances", "disturbances",
           "score_window", "CaseResult", "run_case", "case_loop", "save_case",
           "unstable_result"]

#: ``--adcs`` choices.
ADCS_MODES = ("off", "ideal", "accelerometer")

#: The published table (manual, Fig. 8): case -> (3 sigma % of track, max |y_pzt| nm).
PUBLISHED = {1: (13.51, 14.33), 2: (13.17, 13.70), 3: (14.08, 14.30), 4: (13.17, 14.57),
             5: (12.80, 13.76), 6: (13.66, 14.42), 7: (13.88, 14.14), 8: (13.58, 13.62),
             9: (14.54, 14.12)}


def case_plants(drive: BenchmarkDrive, case: Case) -> dict[str, tuple]:
    """The case's modal tables: ``{"vcm": modes, "pzt": modes}``.

    The PZT table is scaled by ``static_gain / |P(0)|`` after the case's frequency and
    damping factors (so its static gain is ``static_gain``), then by the case's gain.
    """
    vcm = scaled_modes(drive.actuator_modes, case.actuator_freq_factor,
                       case.actuator_damping_factor)
    pzt = scaled_modes(drive.microactuator_modes, case.microactuator_freq_factor,
                       case.microactuator_damping_factor)
    norm = drive.microactuator_static_gain / abs(static_gain(pzt))
    pzt = scaled_modes(pzt, gain=norm * case.microactuator_gain)
    return {"vcm": vcm, "pzt": pzt}


def case_loop(drive: BenchmarkDrive, case: Case, servo) -> ClosedLoop:
    """The closed loop of ``servo`` around the case's plants."""
    tables = case_plants(drive, case)
    hold = drive.plant_substeps // drive.multirate_factor
    plants = {ch.name: FastPlant.from_modes(tables[ch.name], drive.fast_period_s,
                                            drive.plant_substeps, hold)
              for ch in servo.channels}
    return ClosedLoop(servo, plants, drive.servo_period_s)


@dataclass(frozen=True)
class Disturbances:
    """The benchmark's disturbance sequences, one per registered term
    (:data:`~adcs_mj.benchmarks.ieej_2022.disturbances.TERMS`).

    Attributes
    ----------
    n_fast : int
        Fast samples of the run (round(duration / Tsc) + 1, the benchmark's count).
    sequences : dict of str to ndarray
        Each term's sequence, in registration order.
    rv, fan_m, rro_m : ndarray
        The built-in terms': d_f at the VCM input and d_p at the head (m), every fast
        step; d_RRO at every servo sample, m.
    """

    n_fast: int
    sequences: dict

    @property
    def rv(self) -> np.ndarray:
        return self.sequences["rv"]

    @property
    def fan_m(self) -> np.ndarray:
        return self.sequences["fan"]

    @property
    def rro_m(self) -> np.ndarray:
        return self.sequences["rro"]


_CACHE: dict = {}


def disturbances(drive: BenchmarkDrive) -> Disturbances:
    """The drive's disturbances, every registered term's (computed once per process
    for the same parameters and terms)."""
    rv = drive.rotational_vibration
    key = (drive.fast_period_s, drive.duration_s, drive.plant_substeps, rv,
           drive.fan_modes, drive.fan_seeds, drive.run_out_m.tobytes(), tuple(TERMS.values()))
    if key not in _CACHE:
        _CACHE.clear()  # one drive's at a time: a worker scores one file
        n = round(drive.duration_s / drive.fast_period_s) + 1
        k = -(-n // drive.plant_substeps)
        _CACHE[key] = Disturbances(
            n, {name: term.sequence(drive, n, k) for name, term in TERMS.items()})
    return _CACHE[key]


def score_window(drive: BenchmarkDrive, n_fast: int) -> slice:
    """The scored samples: from the first fast sample with t >= score_start_s.

    The benchmark's time axis is t[n] = Tsc (n - 1); the window holds
    ``score_revolutions`` revolutions of fast samples, cut at the end of the run.
    """
    t = drive.fast_period_s * (np.arange(n_fast) - 1)
    start = int(np.argmax(t >= drive.score_start_s))
    length = drive.score_revolutions * drive.sectors_per_revolution * drive.plant_substeps
    return slice(start, min(n_fast, start + length))


@dataclass
class CaseResult:
    """One scored case (``summary`` is the JSON object of the ``cases`` list)."""

    summary: dict
    runs: dict
    window: slice


def _feedforward(drive: BenchmarkDrive, dist: Disturbances, adcs: str,
                 sensor=None) -> dict:
    """The ADCS input held at the VCM per servo sample (see :mod:`.adcs`)."""
    if adcs == "off":
        return {}
    from .adcs import feedforward

    return {"vcm": feedforward(drive, dist, adcs, sensor)}


def run_case(drive: BenchmarkDrive, case_number: int, servo, *, adcs: str = "off",
             sensor=None) -> CaseResult:
    """Score one case with the linear engine.

    Parameters
    ----------
    drive : BenchmarkDrive
    case_number : int
    servo : StateSpaceServo
    adcs : {"off", "ideal", "accelerometer"}
    sensor : DriveConfig, optional
        The accelerometer sheet for ``adcs="accelerometer"`` (default: see :mod:`.adcs`).

    Returns
    -------
    CaseResult
        ``summary`` keys: ``case``, ``three_sigma_percent_track``,
        ``rv_only_three_sigma_percent_track``, ``fan_only_three_sigma_percent_track``,
        ``rro_only_three_sigma_percent_track``, ``pzt_stroke_max_nm``,
        ``pzt_stroke_ok``, ``stable``, ``spectral_radius``; for an unstable loop
        (spectral radius >= 1) the scores are ``None`` and nothing is simulated
        (:func:`unstable_result`).
    """
    if adcs not in ADCS_MODES:
        raise OptionError("adcs", adcs, f"one of {list(ADCS_MODES)}")
    case = drive.case(case_number)
    loop = case_loop(drive, case, servo)
    radius = loop.spectral_radius()
    if radius >= 1.0:
        return unstable_result(drive, case.case, radius)
    dist = disturbances(drive)
    # the ADCS input cancels what enters at the VCM input (the RV it measures)
    ff = _feedforward(drive, dist, adcs, sensor)
    excitations = {name: term.excitation(dist.sequences[name],
                                         ff if term.enters == "vcm_input" else None)
                   for name, term in TERMS.items()}
    runs = simulate_linear(loop, dist.n_fast, excitations)
    parts = [runs[name] for name in TERMS]
    total: LinearRun = parts[0]
    for part in parts[1:]:  # in registration order: ((rv + fan) + rro)
        total = total + part
    runs["total"] = total
    w = score_window(drive, dist.n_fast)

    def three_sigma(run):
        return float(3.0 * np.std(run.y_m[w]) / drive.track_pitch_m * 100.0)

    stroke_nm = float(np.max(np.abs(total.y_actuator_m["pzt"][w])) * 1e9) \
        if "pzt" in total.y_actuator_m else 0.0
    summary = {
        "case": case.case,
        "three_sigma_percent_track": three_sigma(total),
        **{f"{name}_only_three_sigma_percent_track": three_sigma(runs[name])
           for name in TERMS},
        "pzt_stroke_max_nm": stroke_nm,
        "pzt_stroke_ok": bool(stroke_nm < drive.stroke_limit_m * 1e9),
        "stable": bool(radius < 1.0),
        "spectral_radius": radius,
    }
    return CaseResult(summary, runs, w)


def unstable_result(drive: BenchmarkDrive, case_number: int, radius: float) -> CaseResult:
    """A case whose loop is unstable: not simulated, scores ``None``, ``stable`` false.

    The period map's spectral radius >= 1 says so exactly; a run would only diverge.
    """
    summary = {"case": case_number, "three_sigma_percent_track": None,
               "rv_only_three_sigma_percent_track": None,
               "fan_only_three_sigma_percent_track": None,
               "rro_only_three_sigma_percent_track": None,
               "pzt_stroke_max_nm": None, "pzt_stroke_ok": False, "stable": False,
               "spectral_radius": radius}
    return CaseResult(summary, {}, slice(0, 0))


def save_case(result: CaseResult, drive: BenchmarkDrive, path: Path,
              record: dict | None = None) -> None:
    """The case's scored time series as an ``.npz`` (written atomically).

    At the fast period ``dt_s``: ``y_m`` (the true head position, what the score is
    computed from) and ``y_pzt_m`` (the stroke). At the servo samples of the window
    (every ``plant_substeps``-th fast sample, period ``servo_dt_s``): ``y_vcm_m``,
    ``y_rv_m``, ``y_fan_m``, ``y_rro_m`` (the head position with one disturbance alone;
    at full rate they sum to ``y_m``), ``u_vcm``, ``u_pzt`` (actuator inputs) and
    ``error_m`` (the sampled error the servo saw); ``metadata``: the JSON record (the
    case's scores, ``record``'s keys: controller, ADCS, engine, ...; the drive's
    configuration with its seeds, and the package versions).
    """
    w = result.window
    runs = result.runs
    tot = runs["total"]
    m = drive.plant_substeps
    k0 = -(-w.start // m)  # the first servo sample in the window
    servo = slice(k0 * m, w.stop, m)
    n_servo = len(range(k0 * m, w.stop, m))
    arrays = {
        "dt_s": np.float64(drive.fast_period_s),
        "servo_dt_s": np.float64(drive.servo_period_s),
        "y_m": tot.y_m[w],
        "y_pzt_m": tot.y_actuator_m["pzt"][w],
        "y_vcm_m": tot.y_actuator_m["vcm"][servo],
        "y_rv_m": runs["rv"].y_m[servo],
        "y_fan_m": runs["fan"].y_m[servo],
        "y_rro_m": runs["rro"].y_m[servo],
        "u_vcm": tot.u_held["vcm"][servo],
        "u_pzt": tot.u_held["pzt"][servo],
        "error_m": tot.error_m[k0:k0 + n_servo],
    }
    import json

    from adcs_mj.jsonio import to_jsonable
    from adcs_mj.provenance import package_versions
    from adcs_mj.simulation.results import atomic_write

    meta = {"benchmark": "ieej-2022", **result.summary, **(record or {}),
            "config": drive.to_dict(), "versions": package_versions()}
    arrays["metadata"] = np.array(json.dumps(to_jsonable(meta)))
    atomic_write(path, lambda tmp: np.savez_compressed(tmp, **arrays))
