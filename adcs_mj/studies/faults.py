"""The fault study: every fault kind against ADCS off, ADCS unsupervised and supervised;
recovery after a fault ends; the false-alarm census over the registry's scenarios.

The targets of ``docs/faults.md`` (issue 20), measured by :func:`fault_study`,
:func:`recovery_study` and :func:`false_alarm_census` (``scripts/fault_targets.py``
prints them; the report's ``faults`` section draws them):

- **never worse than off**: with the supervisor, the PES peak after the fault and its
  sigma over the last 0.1 s are at most 1.1 times those of the same run with ADCS off;
- **detection** within 2 ms of the fault for the abrupt kinds
  (:data:`~adcs_mj.physics.faults.ABRUPT_KINDS`);
- **recovery**: full gain within 20 ms of the sensor being healthy again;
- **no false alarms**: with healthy sensors the supervised run equals the unsupervised
  one bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import SimulationDiverged
from adcs_mj.physics.faults import ABRUPT_KINDS, FAULT_KINDS, FAULT_PARAMETERS

__all__ = ["FAULT_SCENES", "MODES", "PEAK_RATIO", "DETECT_S", "RECOVER_S", "FaultScene",
           "fault_study", "recovery_study", "false_alarm_census", "census_scenarios",
           "target_summary", "QUICK_SCENES"]

#: The three ways each fault run is simulated.
MODES = ("off", "adcs", "supervised")
#: Targets: supervised / off, at most; detection and recovery times, s.
PEAK_RATIO = 1.1
DETECT_S = 2e-3
RECOVER_S = 20e-3
#: The tail over which the PES sigma is taken, s.
TAIL_S = 0.1


@dataclass(frozen=True)
class FaultScene:
    """Where a fault is injected: a scenario, when the fault starts, and the peak measure."""

    name: str
    start_s: float
    duration_s: float

    def scenario(self):
        from adcs_mj.simulation import scenarios
        from adcs_mj.simulation.random_vibration import random_vibration

        if self.name == "vibration-80hz":
            return scenarios.vibration("x", 80.0, 0.5, duration_s=self.duration_s)
        if self.name == "rv-enterprise":
            return random_vibration("rv-enterprise", duration_s=self.duration_s)
        return scenarios.seek(400, duration_s=self.duration_s)


#: Track following under 80 Hz frame vibration (0.5 g along x), under rv-enterprise,
#: and a 400-track seek with the fault 2 ms into it.
FAULT_SCENES = (FaultScene("vibration-80hz", 0.05, 0.2),
                FaultScene("rv-enterprise", 0.1, 0.25),
                FaultScene("seek-400", 0.002, 0.15))
#: The quick setting's one scene (the report's ``--quick``).
QUICK_SCENES = (FaultScene("vibration-80hz", 0.05, 0.1),)


def _faulty(cfg: DriveConfig, kind: str, sensor: str, start_s: float, end_s=None,
            params=None) -> DriveConfig:
    row = {"sensor": sensor, "kind": kind, "start_s": start_s, **(params or {})}
    if end_s is not None:
        row["end_s"] = end_s
    return with_overrides(cfg, {"sensor.faults": [row]})


def _run(cfg, scn, gain, seed):
    from adcs_mj.simulation.simulator import Simulator

    try:
        return Simulator(cfg, scn, gain=gain, seed=seed, quiet=True).run()
    except SimulationDiverged as exc:
        return exc


def _measures(res, scene: FaultScene, period: float) -> dict:
    """Peak |PES| after the fault (after arrival for the seek), sigma over the tail."""
    if isinstance(res, SimulationDiverged):
        return {"peak_tracks": float("inf"), "sigma_tracks": float("inf"),
                "diverged": f"{res}"}
    pes, t = res.signals["pes_tracks"], res.signals["time_s"]
    if scene.name.startswith("seek"):
        peak = res.metrics.get("pes_peak_after_arrival_tracks")
    else:
        peak = float(np.abs(pes[t >= scene.start_s - 1e-12]).max())
    tail_s = min(TAIL_S, scene.duration_s - scene.start_s)  # a short run: after the fault
    tail = pes[-int(round(tail_s / period)):]
    return {"peak_tracks": peak, "sigma_tracks": float(tail.std())}


def fault_study(cfg: DriveConfig, *, kinds=FAULT_KINDS, scenes=FAULT_SCENES,
                sensor: str = "a", seed: int = 0, progress=None,
                traces: dict | None = None) -> list[dict]:
    """Every fault kind in every scene, ADCS off / unsupervised / supervised.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (its own ``sensor.faults`` are replaced, ``adcs.supervisor`` set per mode).
    kinds : sequence of str
        Fault kinds, each with its default parameters (:data:`FAULT_PARAMETERS`).
    scenes : sequence of FaultScene
    sensor : {"a", "b", "both"}
    seed : int
    progress : callable, optional
        ``progress(text)`` after each case.
    traces : dict, optional
        Filled with the first scene's PES per kind and mode (``None``: diverged), its
        ``time_s`` and ``start_s``, for the small multiples.

    Returns
    -------
    list of dict
        Per scene and kind: ``peak_tracks``/``sigma_tracks`` of each mode, the ratios
        supervised/off, ``detection_s`` (after the fault's start; ``None``: not
        detected), whether it meets the targets, and the supervised run's events.
    """
    period = cfg.servo.sample_period_s
    rows = []
    for scene in scenes:
        scn = scene.scenario()
        for kind in kinds:
            faulty = _faulty(cfg, kind, sensor, scene.start_s)
            row: dict = {"scene": scene.name, "kind": kind, "sensor": sensor,
                         "start_s": scene.start_s,
                         "params": dict(FAULT_PARAMETERS[kind])}
            for mode in MODES:
                c = with_overrides(faulty, {"adcs.supervisor":
                                            "on" if mode == "supervised" else "off"})
                res = _run(c, scn, 0.0 if mode == "off" else "opt", seed)
                row[mode] = _measures(res, scene, period)
                if traces is not None and scene is scenes[0]:
                    ok = not isinstance(res, SimulationDiverged)
                    traces.setdefault("kinds", {}).setdefault(kind, {})[mode] = (
                        res.signals["pes_tracks"] if ok else None)
                    if ok:
                        traces["time_s"], traces["start_s"] = (res.signals["time_s"],
                                                               scene.start_s)
                if mode == "supervised" and not isinstance(res, SimulationDiverged):
                    m = res.metrics
                    det = m["fault_detected_s"]
                    row["detection_s"] = None if det is None else det - scene.start_s
                    row["events"] = m["supervisor_events"]
                    row["adcs_off_fraction"] = m["adcs_off_fraction"]
            off, sup = row["off"], row["supervised"]
            row["peak_ratio"] = sup["peak_tracks"] / off["peak_tracks"]
            row["sigma_ratio"] = sup["sigma_tracks"] / off["sigma_tracks"]
            det = row.get("detection_s")
            # the same bias on both sensors cancels in their difference: the feed never
            # sees it, and there is nothing to detect
            row["abrupt"] = kind in ABRUPT_KINDS and not (kind == "bias_step"
                                                          and sensor == "both")
            row["meets"] = bool(row["peak_ratio"] <= PEAK_RATIO
                                and row["sigma_ratio"] <= PEAK_RATIO
                                and (not row["abrupt"] or (det is not None
                                                           and det <= DETECT_S)))
            rows.append(row)
            if progress is not None:
                progress(f"{scene.name} {kind}")
    return rows


def recovery_study(cfg: DriveConfig, *, kinds=FAULT_KINDS, length_s: float = 0.02,
                   seed: int = 0) -> list[dict]:
    """Each kind for ``length_s`` under 80 Hz vibration: when is ADCS back at full gain?

    Returns
    -------
    list of dict
        ``kind``, ``detected`` (the supervisor left full gain during the fault),
        ``recovery_s`` (from the fault's end to the first sample from which the fade
        factor stays 1; 0 if it never left full gain), ``meets`` (within 20 ms).
    """
    scene = FaultScene("vibration-80hz", 0.05, 0.05 + length_s + 0.05)
    scn = scene.scenario()
    end = scene.start_s + length_s
    rows = []
    for kind in kinds:
        c = with_overrides(_faulty(cfg, kind, "a", scene.start_s, end),
                           {"adcs.supervisor": "on"})
        res = _run(c, scn, "opt", seed)
        t, fade = res.signals["time_s"], res.signals["ctl_adcs_fade"]
        detected = bool(np.any(fade[(t >= scene.start_s) & (t < end)] < 1.0))
        low = np.flatnonzero(fade < 1.0)
        last = t[low[-1]] if low.size else None
        rec = 0.0 if last is None or last < end else last + t[1] - end
        rows.append({"kind": kind, "detected": detected, "recovery_s": float(rec),
                     "meets": bool(rec <= RECOVER_S)})
    return rows


def census_scenarios(cfg: DriveConfig, *, quick: bool = False, seed: int = 0) -> list:
    """``(label, scenario, drive)`` of the false-alarm census (healthy sensors).

    The registry's scenarios: seeks of every length of the report's seek mix, shocks up
    to the snubbers' range (the HDA meets its stops; x 12 g, y 10 g), every random
    vibration profile, hammer taps, sinusoidal vibration, and the sensor chain's
    realistic sheet (``docs/sensors.md``). ``quick`` keeps a few of each.
    """
    from adcs_mj.simulation import registry, scenarios
    from adcs_mj.simulation.random_vibration import PROFILES, random_vibration
    from adcs_mj.studies.seek_stats import seek_mix

    out = []
    lengths = seek_mix(2 if quick else 32, 3000, seed)
    out += [(f"seek {n}", scenarios.seek(float(n)), cfg) for n in sorted(lengths)]
    shocks = [("y", 10.0)] if quick else [
        ("x", 5.0), ("x", 10.0), ("x", 12.0), ("y", 5.0), ("y", 10.0),
        ("theta", 100.0), ("theta", 1000.0)]
    for axis, amp in shocks:
        out.append((f"shock {axis} {amp:g} snubbers", scenarios.shock(axis, amp, 2.0,
                                                                      snubbers="on"), cfg))
    out.append(("shock x 5 (no snubbers)", scenarios.shock("x", 5.0, 2.0), cfg))
    dur = 0.15 if quick else 0.3
    for name in (list(PROFILES)[:1] if quick else PROFILES):
        out.append((f"random {name}", random_vibration(name, duration_s=dur), cfg))
    imp = registry.get("impulse")
    for axis in (("theta",) if quick else ("theta", "x", "y")):
        vals = {o.name: o.default for o in imp.options}
        vals["axis"] = axis
        out.append((f"hammer tap {axis}", imp.make(vals, cfg), cfg))
    for axis, freq in ((("x", 80.0),) if quick else
                       (("x", 20.0), ("x", 80.0), ("y", 80.0), ("theta", 80.0),
                        ("x", 150.0))):
        out.append((f"vibration {axis} {freq:g} Hz",
                    scenarios.vibration(axis, freq, 0.5, duration_s=0.1), cfg))
    sheet = with_overrides(cfg, SPEC_SHEET)
    if not quick:
        out.append(("vibration x 80 Hz, realistic sheet",
                    scenarios.vibration("x", 80.0, 0.5, duration_s=0.1), sheet))
        out.append(("seek 400, realistic sheet", scenarios.seek(400.0), sheet))
    out.append(("rv-enterprise, realistic sheet",
                random_vibration("rv-enterprise", duration_s=dur), sheet))
    return out


#: The sensor chain's spec values (docs/sensors.md, "Spec values").
SPEC_SHEET = {"sensor.gain_error_a": 0.025, "sensor.gain_error_b": -0.025,
              "sensor.transverse_sensitivity": 0.05, "sensor.discharge_time_s": 0.1,
              "sensor.resonance_hz": 120e3, "sensor.resonance_damping_ratio": 0.025,
              "sensor.noise_density_g_rthz": 2e-4, "sensor.range_g": 1000.0,
              "sensor.adc_bits": 16, "sensor.adc_range_g": 1000.0}


def _same(a, b) -> bool:
    return all(np.array_equal(a.signals[k], b.signals[k])
               for k in ("pes_tracks", "current_a"))


def false_alarm_census(cfg: DriveConfig, *, quick: bool = False, seed: int = 0,
                       rack: bool = True, progress=None) -> list[dict]:
    """Each census scenario (and the rack's victim and neighbours) with the supervisor
    off and on, healthy sensors: ``{label, events, identical}`` per run."""
    rows = []
    for label, scn, drive in census_scenarios(cfg, quick=quick, seed=seed):
        off = _run(with_overrides(drive, {"adcs.supervisor": "off"}), scn, "opt", seed)
        on = _run(with_overrides(drive, {"adcs.supervisor": "on"}), scn, "opt", seed)
        if isinstance(off, SimulationDiverged) or isinstance(on, SimulationDiverged):
            rows.append({"label": label, "events": None, "identical": False,
                         "diverged": str(off if isinstance(off, Exception) else on)})
            continue
        rows.append({"label": label, "events": len(on.metrics["supervisor_events"]),
                     "identical": _same(off, on)})
        if progress is not None:
            progress(label)
    if rack:
        rows += _rack_census(cfg, seed=seed, duration_s=0.05 if quick else 0.1)
    return rows


def _rack_census(cfg: DriveConfig, *, seed: int, duration_s: float) -> list[dict]:
    """The rack's idle victim (drive 0) and its seeking neighbours, supervisor off/on."""
    from adcs_mj.physics.rack import RackConfig
    from adcs_mj.simulation.rack import run_rack, workload_targets
    from adcs_mj.studies.rack_study import RACK_STUDY_SETTINGS

    rack = RackConfig()
    s = RACK_STUDY_SETTINGS
    sched = workload_targets("idle-victim", rack.drives, seek_rate_hz=s["seek_rate_hz"],
                             max_tracks=s["max_tracks"], duration_s=duration_s,
                             sample_rate_hz=cfg.servo.sample_rate_hz, seed=seed, victim=0)
    runs = {mode: run_rack(with_overrides(cfg, {"adcs.supervisor": mode}), rack,
                           duration_s=duration_s, targets=sched, seed=seed)
            for mode in ("off", "on")}
    rows = []
    for i, (off, on) in enumerate(zip(runs["off"], runs["on"], strict=True)):
        rows.append({"label": f"rack drive {i} ({'victim' if i == 0 else 'neighbour'})",
                     "events": len(on.metrics.get("supervisor_events", [])),
                     "identical": _same(off, on)})
    return rows


def target_summary(study: list[dict], recovery: list[dict], census: list[dict]) -> dict:
    """Which targets hold: counts of cases meeting each, and the worst figures."""
    finite = [r for r in study if np.isfinite(r["peak_ratio"])]
    det = [r["detection_s"] for r in study if r["abrupt"]]
    return {
        "cases": len(study),
        "never_worse_than_off": sum(r["peak_ratio"] <= PEAK_RATIO
                                    and r["sigma_ratio"] <= PEAK_RATIO for r in study),
        "worst_peak_ratio": max((r["peak_ratio"] for r in finite), default=None),
        "worst_sigma_ratio": max((r["sigma_ratio"] for r in finite), default=None),
        "abrupt_cases": len(det),
        "abrupt_detected_within_2ms": sum(d is not None and d <= DETECT_S for d in det),
        "worst_abrupt_detection_s": (None if any(d is None for d in det)
                                     else max(det, default=None)),
        "recovery_cases": len(recovery),
        "recovered_within_20ms": sum(r["meets"] for r in recovery),
        "worst_recovery_s": max((r["recovery_s"] for r in recovery), default=None),
        "census_runs": len(census),
        "census_false_alarms": sum(1 for r in census if r["events"] != 0),
        "census_identical": sum(1 for r in census if r["identical"]),
    }
