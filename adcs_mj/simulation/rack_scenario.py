"""The rack as a registered scenario: N drives on one cage, one MuJoCo world per run.

The rack is swept like every other scenario (``adcs-mj sweep --scenario rack``): its
factors are the :class:`~adcs_mj.simulation.schema.Option` s of its definition, its
error measure its ``sweep_metric``, and the sweep's one chunk runner runs it. What sets
it apart is declared here, by its :class:`RackRuns` (the ``stepper`` of its
:class:`~adcs_mj.simulation.scenario_data.ScenarioDef`, the
:class:`~adcs_mj.simulation.scenario_data.OwnStepper` protocol): a row is one rack
run (:func:`~adcs_mj.simulation.rack.run_rack`, every drive at the row's gain) on the
rack's own stepper, not one world of the batched engine; its reference is the same rack
and requests at ``gain = 0``; its columns are :data:`RACK_COLUMNS`.

Its factors: ``workload``, ``victim``, ``seek_rate``, ``max_tracks``, ``duration``,
``write_fault``, and the scalar ``[rack]`` fields as ``rack.drives``, ``rack.cage``,
``rack.rotation_freq_hz``, ... (aliases ``drives``, ``cage``); ``None`` defaults mean
the base rack's value (the ``[rack]`` table of ``--config``, else
:class:`~adcs_mj.physics.rack.RackConfig`'s). A row's workload stream is seeded from
its seed. It has no ``adcs-mj simulate`` subcommand: ``adcs-mj rack`` runs one.

The registry loads this definition; the engine reads the registry (a run's metrics),
and the rack's stepper (:mod:`adcs_mj.simulation.rack`) runs on the engine. So the
definition names the module it runs on, :data:`RUNS_ON`, and imports it by that name
when a sweep sets up, runs or measures a row, never at load: the definition stays below
the engine, no import chain comes back to the registry, and listing the scenarios does
not import MuJoCo.
"""

from __future__ import annotations

import importlib
import math
from typing import Any

from adcs_mj.budget import US_PER_RACK_DRIVE_SAMPLE
from adcs_mj.errors import ScenarioError
from adcs_mj.simulation.scenario_data import Scenario, ScenarioDef
from adcs_mj.simulation.schema import Option

__all__ = ["RACK", "RACK_OPTIONS", "RACK_ALIASES", "RACK_METRIC", "RACK_COLUMNS",
           "RUNS_ON", "RackRuns", "spec_rack", "rack_row_setup", "SCENARIOS"]

#: The rack's scenario name.
RACK = "rack"
#: The module of the rack's stepper, its runs, workloads and metrics (bound at run time).
RUNS_ON = "adcs_mj.simulation.rack"


def _rack():
    return importlib.import_module(RUNS_ON)
#: The rack's error measure: the victim's PES sigma while track following.
RACK_METRIC = "pes_sigma_tracks"
#: Short names of the rack's factors.
RACK_ALIASES = {"drives": "rack.drives", "cage": "rack.cage"}
#: A rack row's metrics: the victim's PES sigma, 3 sigma, peak and offtrack fraction
#: while track following, the throughput (seeks requested, completed, mean latency
#: over every drive with a completed seek, s) and the cage's peak accelerations at any
#: drive's frame.
RACK_COLUMNS = ("pes_sigma_tracks", "pes_3sigma_tracks", "pes_peak_tracks",
                "offtrack_fraction", "seeks_commanded", "seeks_completed",
                "mean_latency_s", "cage_angacc_peak_rad_s2", "cage_acc_peak_g")

_RACK_FIELDS = ("drives", "cage", "hda_mounting", "cage_mass_kg", "cage_inertia_kg_m2",
                "translation_freq_hz", "rotation_freq_hz", "translation_damping_ratio",
                "rotation_damping_ratio")
_FIELD_TYPES = {"drives": float, "cage": str, "hda_mounting": str}


def _factor(name: str, type_, default, help_: str) -> Option:
    # a sweep factor only: the rack's own command (adcs-mj rack) has its own flags
    return Option(name, type_, default, help=help_, cli=False)


#: The rack's sweep factors, in the order ``sweep --help`` lists them.
OPTIONS = (
    _factor("workload", str, "idle-victim", "the seek requests"),
    _factor("victim", float, 0.0, "the track-following drive"),
    _factor("seek_rate", float, 100.0, "Poisson arrival rate of seeks per drive, Hz"),
    _factor("max_tracks", float, 1000.0, "seek lengths uniform in 1..max_tracks tracks"),
    _factor("duration", float, 0.5, "simulated time, s"),
    _factor("write_fault", float, 0.15, "write-fault threshold of offtrack_fraction, tracks"),
    *(_factor(f"rack.{f}", _FIELD_TYPES.get(f, float), None, f"the rack's {f}")
      for f in _RACK_FIELDS),
)
#: The rack's sweep factors: name -> (type, default), as :data:`OPTIONS` declares them.
RACK_OPTIONS: dict[str, tuple[type, Any]] = {o.name: (o.type, o.default) for o in OPTIONS}


def _duration(o: dict) -> float:
    dur = float(o["duration"])
    if not (math.isfinite(dur) and dur > 0):
        raise ScenarioError("duration", dur, "a simulated time > 0 s")
    return dur


def _build(o: dict, cfg) -> Scenario:
    # the bare run of its duration: the rack and its requests are RackRuns.setup's
    return Scenario(name=RACK, duration_s=_duration(o))


def spec_rack(spec):
    """The base rack of a rack sweep (its ``rack`` table, else the default rack)."""
    from adcs_mj.physics.rack import RackConfig, rack_from_dict

    return RackConfig() if spec.rack is None else rack_from_dict(spec.rack)


def _whole(name: str, value, low: int, high: int | None = None) -> int:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and \
        math.isfinite(value) and value == int(value) and value >= low and \
        (high is None or value <= high)
    if not ok:
        raise ScenarioError(name, value, f"an integer from {low}"
                            + (f" to {high}" if high is not None else " up"))
    return int(value)


def rack_row_setup(spec, opts: dict, cfg, seed: int):
    """A rack row's rack, request streams and settings, checked.

    Parameters
    ----------
    spec : SweepSpec
        A rack sweep (its base rack).
    opts : dict
        The row's rack factors (:data:`RACK_OPTIONS` names).
    cfg : DriveConfig
        The row's drive (every drive of the rack).
    seed : int
        The row's seed: the workload's streams (and the sensors' noise).

    Returns
    -------
    rack : RackConfig
    schedules : list
        :func:`~adcs_mj.simulation.rack.workload_targets`.
    settings : dict
        ``workload``, ``victim``, ``seek_rate_hz``, ``max_tracks``, ``duration_s``,
        ``write_fault_tracks``.

    Raises
    ------
    ScenarioError, ConfigError
        Naming the factor and the value.
    """
    from dataclasses import replace

    from adcs_mj.physics.rack import MAX_DRIVES

    rack_runs = _rack()
    val = {k: opts.get(k, d) for k, (_, d) in RACK_OPTIONS.items()}
    rack = spec_rack(spec)
    over = {k.partition(".")[2]: v for k, v in val.items()
            if k.startswith("rack.") and v is not None}
    if "drives" in over:
        n = _whole("rack.drives", over.pop("drives"), 1, MAX_DRIVES)
        if n != rack.drives:
            rack = rack.with_drives(n)  # the default layout for that many
    rack = replace(rack, **over) if over else rack
    duration = _duration(val)
    wf = float(val["write_fault"])
    if not (math.isfinite(wf) and wf > 0):
        raise ScenarioError("write_fault", wf, "a threshold > 0 tracks")
    settings = {"workload": str(val["workload"]),
                "victim": _whole("victim", val["victim"], 0, rack.drives - 1),
                "seek_rate_hz": float(val["seek_rate"]),
                "max_tracks": _whole("max_tracks", val["max_tracks"], 1),
                "duration_s": duration, "write_fault_tracks": wf}
    sched = rack_runs.workload_targets(settings["workload"], rack.drives,
                             seek_rate_hz=settings["seek_rate_hz"],
                             max_tracks=settings["max_tracks"], duration_s=duration,
                             sample_rate_hz=cfg.servo.sample_rate_hz, seed=seed,
                             victim=settings["victim"])
    rack_runs.check_rack_targets(cfg, sched)  # here, not in a worker
    return rack, sched, settings


class RackRuns:
    """How a sweep runs the rack: each row one rack run on the rack's own stepper
    (:class:`~adcs_mj.simulation.scenario_data.OwnStepper`)."""

    #: The configuration-file table of the base rack (``SweepSpec.rack``, recorded).
    table = "rack"
    columns = RACK_COLUMNS
    #: What a sweep's budget charges per drive and servo sample of a rack run, us.
    us_per_drive_sample = US_PER_RACK_DRIVE_SAMPLE

    def read_table(self, path) -> dict:
        """The ``[rack]`` table of a rack file, as plain data (``SweepSpec.rack``)."""
        import dataclasses

        from adcs_mj.jsonio import to_jsonable
        from adcs_mj.physics.rack import load_rack

        return to_jsonable(dataclasses.asdict(load_rack(path)[1]))

    def nominal(self, spec, name: str, fallback):
        """The un-varied value of factor ``name``: a ``rack.*`` field's is the base
        rack's, any other the sweep's ``fallback``."""
        if name.startswith("rack."):
            return getattr(spec_rack(spec), name.partition(".")[2])
        return fallback

    def drives(self, spec, opts: dict) -> int:
        """Drives simulated together in one of this scenario's runs."""
        n = opts.get("rack.drives")
        return spec_rack(spec).drives if n is None else int(n)

    def setup(self, spec, opts: dict, cfg, seed: int):
        """The row's run, checked (:func:`rack_row_setup`)."""
        return rack_row_setup(spec, opts, cfg, seed)

    def check(self, spec, opts: dict, cfg, seed: int, gain) -> None:
        """Refuse a row before any work: its setup, and the adaptive gain."""
        self.setup(spec, opts, cfg, seed)
        if gain == "adaptive":
            raise ScenarioError("gain", gain, "0, opt, nominal or a number for the rack "
                                "(its drives run the static ADCS gain)")

    def run(self, cfg, setup, gain: float, filt, seed: int):
        """One rack run: ``(results, "")``, or ``(None, why)`` if it diverged."""
        from adcs_mj.errors import SimulationDiverged

        rack, sched, settings = setup
        try:
            return _rack().run_rack(cfg, rack, duration_s=settings["duration_s"], targets=sched,
                            gain=gain, filter=filt, seed=seed), ""
        except SimulationDiverged as exc:
            return None, str(exc)

    def metrics(self, res, setup) -> dict[str, float]:
        """One rack run's :data:`RACK_COLUMNS` (NaN for a diverged run)."""
        import numpy as np

        _, sched, settings = setup
        if res is None:
            return dict.fromkeys(RACK_COLUMNS, math.nan)
        ms = [_rack().rack_metrics(r, s, write_fault_tracks=settings["write_fault_tracks"])
              for r, s in zip(res, sched, strict=True)]
        v = ms[settings["victim"]]
        lat = [m["mean_latency_s"] for m in ms if m["mean_latency_s"] is not None]

        def num(x):
            return math.nan if x is None else float(x)

        return {"pes_sigma_tracks": num(v["pes_sigma_tracks"]),
                "pes_3sigma_tracks": num(v["pes_3sigma_tracks"]),
                "pes_peak_tracks": num(v["pes_peak_tracks"]),
                "offtrack_fraction": num(v["offtrack_fraction"]),
                "seeks_commanded": float(sum(m["seeks_commanded"] for m in ms)),
                "seeks_completed": float(sum(m["seeks_completed"] for m in ms)),
                "mean_latency_s": float(np.mean(lat)) if lat else math.nan,
                "cage_angacc_peak_rad_s2": max(m.get("cage_angacc_peak_rad_s2", 0.0)
                                               for m in ms),
                "cage_acc_peak_g": max(m.get("cage_acc_peak_g", 0.0) for m in ms)}

    @staticmethod
    def improvement(e_with: float, e_without: float) -> float:
        """Error without / with ADCS; none (NaN) when the victim does not move without
        ADCS (a rigid cage: nothing to improve; it was inf, and a rigid row passed
        every yield threshold)."""
        if math.isnan(e_with) or math.isnan(e_without) or e_without == 0:
            return math.nan
        return math.inf if e_with == 0 else e_without / e_with


#: The rack's definition (the registry registers it last: ``sweep --scenario`` lists
#: it after the single-drive scenarios, as it always has).
SCENARIOS = (ScenarioDef(
    RACK, "a rack of drives in one MuJoCo world: neighbours' seeks as rotational vibration",
    options=OPTIONS, build=_build, sweep_metric=RACK_METRIC, aliases=RACK_ALIASES,
    stepper=RackRuns()),)
