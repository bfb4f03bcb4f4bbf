"""One chunk of a sweep's rows, run: the unit of work of every executor, and the chunk
files that make a sweep resumable.

:func:`run_chunk` is the one chunk runner of every scenario. A row of a single-drive
scenario is one world of the batched engine (:mod:`adcs_mj.scale.batch`), its
reference ("without", ``gain = 0``) another world, shared by the rows that differ only
in what L = 0 ignores. A row of a scenario on its own stepper (its registry entry's
``stepper``, :class:`~adcs_mj.simulation.scenario_data.OwnStepper`: the rack) is one
run of that stepper, its reference the same run at ``gain = 0`` (the run itself when
the row's gain is 0). Both give each row the same columns: status, cause, the
resolved gain, the error with and without ADCS, the improvement factor and the
scenario's metric columns (each also as ``without_NAME``).
"""

from __future__ import annotations

import json
import math
import re
import zipfile
from pathlib import Path

import numpy as np

from adcs_mj.config import with_overrides
from adcs_mj.scale.spec import (
    Row,
    SweepSpec,
    build_scenario,
    resolve_row_gain,
    row_settings,
    stepper_of,
)
from adcs_mj.simulation.results import atomic_write

__all__ = ["run_chunk", "post_arrival_rms", "metric_columns", "spec_columns",
           "ADAPTIVE_COLUMNS", "improvement_factor"]


def post_arrival_rms(t_s: np.ndarray, pes_tracks: np.ndarray, arrival_ms: float | None,
                     skip_ms: float, window_ms: float) -> float:
    """RMS track error over ``[arrival + skip, arrival + skip + window)``, tracks.

    Parameters
    ----------
    t_s, pes_tracks : ndarray
        Sample times (s) and track error (tracks).
    arrival_ms : float or None
        Arrival time (first ``|PES| <= 0.5`` track), ms.
    skip_ms, window_ms : float
        Start of the window after the arrival and its length, ms.

    Returns
    -------
    float
        NaN if the heads never arrived or the run ends before the window starts; a
        window cut short by the end of the run uses the samples it has.
    """
    if arrival_ms is None:
        return math.nan
    t_ms = t_s * 1e3
    start = arrival_ms + skip_ms
    w = (t_ms >= start - 1e-9) & (t_ms < start + window_ms - 1e-9)
    if not w.any():
        return math.nan
    return float(np.sqrt(np.mean(pes_tracks[w] ** 2)))



ADAPTIVE_COLUMNS = ("adcs_gain_initial", "adcs_gain_final", "adcs_gain_optimum",
                    "adaptation_settle_s")



def metric_columns(scenario: str, adaptive: bool = False) -> tuple[str, ...]:
    """The metrics a scenario's rows carry (with and, prefixed ``without_``, without):
    the registry's numeric metric keys, a seek's post-arrival RMS (the sweep's own), or
    the columns a scenario on its own stepper declares (the rack's
    :data:`~adcs_mj.simulation.rack_scenario.RACK_COLUMNS`); with ``adaptive`` the
    :data:`ADAPTIVE_COLUMNS`."""
    from adcs_mj.simulation import registry

    own = stepper_of(scenario)
    if own is not None:
        return own.columns
    keys = tuple(k for k in registry.metric_keys(scenario)
                 if k not in _NON_NUMERIC_METRICS)
    if scenario == "seek":
        keys += ("pes_rms_post_arrival_tracks",)
    if adaptive:
        keys += ADAPTIVE_COLUMNS
    return keys


def _adaptive(spec: SweepSpec) -> bool:
    """Whether any row of the sweep runs the adaptive gain."""
    values = [spec.fixed.get("gain")]
    values += [v for n, vs in spec.grid if n == "gain" for v in vs]
    values += [v for n, d in spec.vary if n == "gain" and d.kind == "choice" for v in d.params]
    return "adaptive" in values


def spec_columns(spec: SweepSpec) -> tuple[str, ...]:
    """The metric columns of this sweep's rows."""
    return metric_columns(spec.scenario, _adaptive(spec))


#: Metric keys that are no numbers (a table column needs numbers) or are arrays.
_NON_NUMERIC_METRICS = ("input_axis", "pes_psd_freq_hz", "pes_psd_tracks2_per_hz")


def _metrics(spec: SweepSpec, res) -> dict[str, float]:
    """The row's metric values (NaN where absent: a diverged run, a seek that never
    settles within the run)."""
    cols = spec_columns(spec)
    if res is None:
        return dict.fromkeys(cols, math.nan)
    m = dict(res.metrics)
    if "pes_rms_post_arrival_tracks" in cols:
        m["pes_rms_post_arrival_tracks"] = post_arrival_rms(
            res.signals["time_s"], res.signals["pes_tracks"], m.get("arrival_ms"),
            spec.post_arrival_skip_ms, spec.post_arrival_window_ms)
    return {c: (math.nan if m.get(c) is None else float(m[c])) for c in cols}



def improvement_factor(e_with: float, e_without: float) -> float:
    """Error without / with ADCS (NaN if either is missing, inf for no error with)."""
    if math.isnan(e_with) or math.isnan(e_without):
        return math.nan
    return math.inf if e_with == 0 else e_without / e_with


def run_chunk(spec_json: dict, rows_json: list[dict], threads: int = 1) -> dict:
    """Simulate one chunk of rows (the unit of work of every executor).

    Parameters
    ----------
    spec_json : dict
        :meth:`SweepSpec.to_json`.
    rows_json : list of dict
        :meth:`Row.to_json` of the chunk's rows.
    threads : int
        Rollout threads of the batch.

    Returns
    -------
    dict
        ``{"rows": [index, ...], "columns": {name: [value per row]}}`` (plain data).
    """
    spec = SweepSpec.from_json(spec_json)
    rows = [Row.from_json(r) for r in rows_json]
    own = stepper_of(spec.scenario)
    if own is None:
        runs = _batched_runs(spec, rows, threads)
        improvement, names = improvement_factor, spec_columns(spec)
    else:
        runs = _own_runs(spec, rows, own)
        improvement, names = own.improvement, own.columns
    return {"rows": [r.index for r in rows],
            "columns": _columns(spec, runs, names, improvement, paired=own is not None)}


def _batched_runs(spec: SweepSpec, rows: list[Row], threads: int) -> list[tuple]:
    """Each row's ``(metrics, metrics without, error, error without, gain_L)``: the
    rows and their references as worlds of one batch."""
    from adcs_mj.scale.batch import BatchSimulator, World
    from adcs_mj.simulation import registry
    from adcs_mj.simulation.engine import resolve_gain
    from adcs_mj.simulation.random_vibration import SEEDED_OPTION

    base = spec.base_config()
    seeded = any(o.name == SEEDED_OPTION for o in registry.get(spec.scenario).options)
    worlds, ref_worlds, ref_of, refs = [], [], [], {}
    for row in rows:
        cfg_over, opts, gain, filt = row_settings(spec, row)
        cfg = with_overrides(base, cfg_over) if cfg_over else base
        if seeded:
            opts = {**opts, SEEDED_OPTION: row.seed}  # a seeded disturbance: one per world
        scn = build_scenario(spec.scenario, opts, cfg)
        filt = cfg.sensor.filter if filt is None else filt
        worlds.append(World(cfg, scn, resolve_row_gain(gain, cfg, base), filt, row.seed))
        if spec.reference:
            rcfg = cfg
            if spec.reference_timestep_s is not None:
                rcfg = with_overrides(cfg, {"simulation.timestep_s": spec.reference_timestep_s})
            # at L = 0 the ADCS path outputs exact zeros whatever its filter and sensor
            # gain error: drives differing only in those share one reference run
            rcfg = with_overrides(rcfg, {"sensor.gain_error": 0.0, "sensor.filter": "none"})
            key = (rcfg, json.dumps(opts, sort_keys=True), row.seed)
            if key not in refs:
                refs[key] = len(ref_worlds)
                ref_worlds.append(World(rcfg, scn, 0.0, "none", row.seed))
            ref_of.append(refs[key])
    ref_of = [len(worlds) + j for j in ref_of]
    # a shock's travel and contact impulses are computed from the HDA's motion and the
    # stops' forces, which only the full signal set holds (short runs: affordable)
    signals = "all" if spec.scenario == "shock" else "metrics"
    out = BatchSimulator(worlds + ref_worlds, threads=threads, signals=signals,
                         on_diverge="record").run()
    runs = []
    for j in range(len(rows)):
        ref = out.results[ref_of[j]] if spec.reference else None
        ref_err = out.errors[ref_of[j]] if spec.reference else None
        # "adaptive": the gain the adaptation starts from
        runs.append((_metrics(spec, out.results[j]),
                     _metrics(spec, ref) if spec.reference else {},
                     out.errors[j], ref_err,
                     float(resolve_gain(worlds[j].cfg, worlds[j].gain))))
    return runs


def _own_runs(spec: SweepSpec, rows: list[Row], own) -> list[tuple]:
    """Each row's ``(metrics, metrics without, error, error without, gain_L)``: one run
    of the scenario's own stepper per row and per reference."""
    from adcs_mj.simulation.engine import resolve_gain

    base = spec.base_config()
    runs = []
    for row in rows:
        cfg_over, opts, gain, filt = row_settings(spec, row)
        cfg = with_overrides(base, cfg_over) if cfg_over else base
        setup = own.setup(spec, opts, cfg, row.seed)
        g = float(resolve_gain(cfg, resolve_row_gain(gain, cfg, base)))
        res, err = own.run(cfg, setup, g, filt, row.seed)
        mw, ref_err = {}, ""
        if spec.reference:  # a row at gain 0 is its own reference
            ref, ref_err = (res, err) if g == 0.0 else own.run(cfg, setup, 0.0, filt, row.seed)
            mw = own.metrics(ref, setup)
        runs.append((own.metrics(res, setup), mw, err or None, ref_err or None, g))
    return runs


def _columns(spec: SweepSpec, runs: list[tuple], names, improvement, *, paired: bool) -> dict:
    """The chunk's columns from its rows' runs. ``paired``: each metric column followed
    by its ``without_`` twin (the order of a rack chunk's file, kept so that chunk files
    do not change), else every metric column, then every ``without_`` one."""
    cols: dict[str, list] = {"status": [], "cause": [], "gain_L": [], "error": [],
                             "error_without": [], "improvement": []}
    for c in names:
        cols[c] = []
        if paired and spec.reference:
            cols[f"without_{c}"] = []
    if spec.reference and not paired:
        for c in names:
            cols[f"without_{c}"] = []
    for m, mw, err, ref_err, gain_l in runs:
        cause = ""
        if err is not None:
            cause = f"with ADCS: {err}"
        elif ref_err is not None:
            cause = f"without ADCS: {ref_err}"
        e_with = m[spec.metric]
        e_without = mw.get(spec.metric, math.nan)
        cols["status"].append("ok" if err is None and ref_err is None else "diverged")
        cols["cause"].append(cause)
        cols["gain_L"].append(gain_l)
        cols["error"].append(e_with)
        cols["error_without"].append(e_without)
        cols["improvement"].append(improvement(e_with, e_without))
        for c in names:
            cols[c].append(m[c])
            if spec.reference:
                cols[f"without_{c}"].append(mw[c])
    return cols


# -- chunk files ---------------------------------------------------------------------
def _chunk_path(out: Path, first: int, last: int) -> Path:
    return out / "chunks" / f"chunk-{first:06d}-{last:06d}.npz"


def _write_chunk(path: Path, fingerprint: str, result: dict) -> None:
    meta = json.dumps({"fingerprint": fingerprint, "rows": result["rows"]})
    arrays = {}
    for name, values in result["columns"].items():
        arrays[f"col_{name}"] = (np.array(values, dtype=str) if name in ("status", "cause")
                                 else np.array(values, dtype=float))

    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, metadata=np.array(meta), rows=np.array(result["rows"]), **arrays)

    atomic_write(path, write)


def _read_chunk(path: Path, fingerprint: str) -> dict | None:
    """A chunk file's rows and columns, or None if it belongs to another sweep, is
    unreadable or is not whole (it is then recomputed).

    Verified before reuse: the archive opens and every member reads (a truncated chunk
    was a ``BadZipFile`` that ended the resumed sweep), its rows are the ones its name
    says, and every column has one value per row.
    """
    m = re.fullmatch(r"chunk-(\d+)-(\d+)\.npz", path.name)
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["metadata"]))
            if meta.get("fingerprint") != fingerprint:
                return None
            rows = [int(r) for r in z["rows"]]
            cols = {k[4:]: z[k].tolist() for k in z.files if k.startswith("col_")}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None
    if m is not None and (not rows or rows[0] != int(m.group(1))
                          or rows[-1] != int(m.group(2)) or rows != sorted(set(rows))):
        return None  # a resumed sweep's chunk may skip rows, never reorder them
    if meta.get("rows") != rows or any(len(v) != len(rows) for v in cols.values()):
        return None
    return {"rows": rows, "columns": cols}

