"""Parameter sweeps and Monte Carlo studies of many drives, chunked, resumable, on any executor.

A sweep (:class:`SweepSpec`, see :mod:`adcs_mj.scale.spec` for the factors, grid and
distribution syntax) expands to rows, one drive each. Each row is simulated with its
ADCS gain ("with") and, for the improvement factor, the same drive without ADCS
(``gain = 0``, "without"); the rows are split into chunks, each chunk one call of the
batched engine (:mod:`adcs_mj.scale.batch`), run on an executor
(:mod:`adcs_mj.scale.executors`).

Error measures (``metric``; the improvement factor is error without / error with)
-------------------------------------------------------------------------------
- vibration: ``pes_amplitude_tracks``, the steady-state amplitude of the track error
  at the drive frequency (least-squares fit over the scenario's steady window);
- seek: ``pes_rms_post_arrival_tracks``, the RMS track error over the 20 ms that
  start 2 ms after the heads arrive (first ``|PES| <= 0.5`` track). The first 2 ms are
  the detent loop capturing the track -- its own transient, a few periods of the
  ~400 Hz position loop, which ADCS does not address; what follows is the HDA's
  wind-up ringing (75 Hz, decaying over ~10 ms) that ADCS cancels. Both window
  lengths are settings of the spec and recorded with the results;
- shock, impulse: ``pes_peak_tracks`` (a shock's runs keep every signal, so the
  snubbers' travel and contact impulses are columns too);
- rack: ``pes_sigma_tracks``, the victim's PES sigma while track following; each row
  is one rack run (:func:`adcs_mj.simulation.rack.run_rack`, every drive at the row's
  gain) and its reference the same rack and requests at ``gain = 0``. Its columns
  (:data:`RACK_COLUMNS`) are the victim's, the throughput over every drive and the
  cage's peak acceleration. The rack is a registered scenario on its own stepper
  (:mod:`adcs_mj.simulation.rack_scenario`), run by the same chunk runner
  (:func:`adcs_mj.scale.chunks.run_chunk`) as every other.

With ``gain = adaptive`` (``docs/adaptive.md``) ``gain_L`` is the gain the adaptation
starts from and :data:`ADAPTIVE_COLUMNS` are added.

Outputs in the sweep directory
------------------------------
``chunks/chunk-FIRST-LAST.npz``
    one per finished chunk, written atomically as it finishes, holding its rows'
    results and the sweep's fingerprint; a rerun with the same arguments (or
    ``--resume``) reuses every chunk whose fingerprint matches and runs the rest, so
    the final table is the one an uninterrupted run writes.
``table.csv``, ``table.npz``
    every row: its indices, seed, factor values, resolved gain, status (``ok``,
    ``diverged``, ``failed``), error with and without ADCS, improvement, and the
    metrics of both runs; the CSV's first line is ``# `` plus the JSON record
    (spec, configuration, seed, distributions, versions), the ``.npz`` holds the
    same record as ``metadata``.
``sweep.json``
    the record plus the summary (yields, improvement quantiles, failed chunks with
    their parameters, timings).
``plots/``
    ``improvement.png`` (distribution of the improvement factor) and
    ``error_vs_FACTOR.png`` for every factor.
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from adcs_mj.config import config_to_dict
from adcs_mj.constants import YIELD_THRESHOLDS
from adcs_mj.errors import OptionError, ScenarioError
from adcs_mj.jsonio import to_jsonable
from adcs_mj.progress import Progress
from adcs_mj.provenance import machine_info, package_versions
from adcs_mj.scale.chunks import (  # noqa: F401 (the chunk runner's names, re-exported)
    ADAPTIVE_COLUMNS,
    _chunk_path,
    _read_chunk,
    _write_chunk,
    metric_columns,
    post_arrival_rms,
    run_chunk,
    spec_columns,
)
from adcs_mj.scale.spec import (
    Row,
    SweepSpec,
    parse_vary,
    plan_rows,
    validate_rows,
)
from adcs_mj.simulation.rack_scenario import RACK_COLUMNS  # noqa: F401 (kept importable here)
from adcs_mj.simulation.results import atomic_write

__all__ = [
    "YIELD_THRESHOLDS",
    "TOLERANCE_STUDY",
    "Sweep",
    "run_chunk",
    "post_arrival_rms",
    "metric_columns",
    "RACK_COLUMNS",
    "ADAPTIVE_COLUMNS",
    "read_table",
    "study_tolerances",
]

_STATUS = ("ok", "diverged", "failed")


# -- the sweep -------------------------------------------------------------------------
class Sweep:
    """One sweep into one directory (see the module docstring).

    Parameters
    ----------
    spec : SweepSpec
    out_dir : str or Path
    executor : executor, optional
        Default: a :class:`~adcs_mj.scale.executors.ProcessExecutor` on every core,
        closed at the end (an executor passed in is left open for the caller).
    chunk_size : int, optional
        Rows per chunk; default about four chunks per worker, at most 64 rows.
    retries : int
        Further attempts of a failed chunk.
    restart : bool
        Discard the directory's earlier results of another (or this) sweep.
    resume : bool
        Require earlier results of this same sweep in the directory.
    plots : bool
        Draw the plots.
    quiet : bool
        No progress on stderr.
    """

    def __init__(self, spec: SweepSpec, out_dir, *, executor=None, chunk_size: int | None = None,
                 retries: int = 2, restart: bool = False, resume: bool = False,
                 plots: bool = True, quiet: bool = False):
        if chunk_size is not None and (isinstance(chunk_size, bool)
                                       or not isinstance(chunk_size, int) or chunk_size < 1):
            raise ScenarioError("chunk_size", chunk_size, "an integer >= 1")
        if restart and resume:
            raise ScenarioError("resume", True, "not together with --restart")
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            # checked here, not only by run_tasks: a refused sweep writes nothing
            raise OptionError("retries", retries, "an integer >= 0")
        self.spec = spec
        self.out = Path(out_dir)
        self.executor = executor
        self.chunk_size = chunk_size
        self.retries = retries
        self.restart = restart
        self.resume = resume
        self.plots = plots
        self.quiet = quiet
        self.fingerprint = spec.fingerprint()

    # -- directory -----------------------------------------------------------------
    def _prepare_dir(self) -> None:
        rec = self.out / "sweep.json"
        if self.out.exists() and not self.out.is_dir():
            raise ScenarioError("out_dir", str(self.out), "a directory")
        if rec.exists():
            try:
                old = json.loads(rec.read_text()).get("fingerprint")
            except (OSError, ValueError):
                old = None
            if old != self.fingerprint and not self.restart:
                raise ScenarioError(
                    "out_dir", str(self.out),
                    "an empty directory or one holding this same sweep (it holds another "
                    "sweep's results; add --restart to discard them, or choose another --out)")
        elif self.resume:
            raise ScenarioError("resume", str(self.out),
                                "a directory holding an interrupted run of this sweep "
                                "(no sweep.json found)")
        if self.restart:
            for p in (self.out / "chunks").glob("chunk-*.npz"):
                p.unlink()
        self.out.mkdir(parents=True, exist_ok=True)

    def _record(self) -> dict:
        spec = self.spec
        return {
            "fingerprint": self.fingerprint,
            "spec": spec.to_json(),
            "scenario": spec.scenario,
            "factors": spec.factors,
            "distributions": spec.distributions(),
            "seed": spec.seed,
            "mc": spec.mc,
            "metric": spec.metric,
            "metric_definition": _metric_definition(spec),
            "reference_timestep_s": spec.reference_timestep_s,
            "timestep_s": spec.base_config().simulation.timestep_s,
            "versions": package_versions(),
        }

    # -- run -------------------------------------------------------------------------
    def run(self) -> dict:
        """Run (or finish) the sweep and write its outputs; returns the summary.

        Raises
        ------
        ConfigError, ScenarioError
            On bad factors or values, before anything is simulated.
        """

        wall0 = time.perf_counter()
        spec = self.spec
        rows = plan_rows(spec)
        validate_rows(spec, rows)
        self._prepare_dir()
        record = self._record()
        fresh = not (self.out / "sweep.json").exists()
        atomic_write(self.out / "sweep.json",
                     lambda tmp: Path(tmp).write_text(json.dumps(
                         to_jsonable({**record, "status": "running"}), indent=2)))
        try:
            return self._run(wall0, rows, record)
        except ValueError:
            # refused before any chunk finished: leave no sweep.json that would make the
            # next sweep in this folder look like "another sweep's results"
            if fresh and not any((self.out / "chunks").glob("chunk-*.npz")):
                (self.out / "sweep.json").unlink(missing_ok=True)
            raise

    def _run(self, wall0: float, rows: list, record: dict) -> dict:
        from adcs_mj.scale.executors import ProcessExecutor, run_tasks

        spec = self.spec

        done: dict[int, dict] = {}
        reused = 0
        for path in sorted((self.out / "chunks").glob("chunk-*.npz")):
            chunk = _read_chunk(path, self.fingerprint)
            if chunk is None:
                continue
            reused += 1
            for j, r in enumerate(chunk["rows"]):
                done.setdefault(r, {k: v[j] for k, v in chunk["columns"].items()})
        pending = [r for r in rows if r.index not in done]

        own = self.executor is None
        executor = self.executor
        failures = []
        chunks = {}
        if pending:
            if own:
                executor = ProcessExecutor()
            size = self.chunk_size or max(1, min(64, math.ceil(
                len(pending) / (4 * executor.workers))))
            chunks = _split(pending, size)
            progress = Progress(f"sweep {spec.label or spec.scenario}", total=len(chunks),
                                quiet=self.quiet, min_interval_s=0.0)
            if done:
                progress.log(f"resuming: {len(done)} of {len(rows)} rows done, "
                             f"{len(pending)} to go in {len(chunks)} chunks")
            spec_json = spec.to_json()
            threads = executor.chunk_threads
            tasks = {first: (spec_json, [r.to_json() for r in chunk], threads)
                     for first, chunk in chunks.items()}

            def on_done(first, result):
                last = chunks[first][-1].index
                _write_chunk(_chunk_path(self.out, first, last), self.fingerprint, result)
                for j, r in enumerate(result["rows"]):
                    done[r] = {k: v[j] for k, v in result["columns"].items()}
                progress.advance(note=f"rows {first}-{last}")

            def on_retry(first, attempt, error):
                progress.log(f"chunk of rows {first}-{chunks[first][-1].index} failed "
                             f"(attempt {attempt}): {error}; retrying")

            try:
                failures = run_tasks(executor, run_chunk, tasks, retries=self.retries,
                                     on_done=on_done, on_retry=on_retry)
            finally:
                if own:
                    executor.close()
            progress.finish()
        failed = []
        for f in failures:
            chunk = chunks[f.task_id]
            failed.append({"rows": [chunk[0].index, chunk[-1].index], "attempts": f.attempts,
                           "error": f.error, "params": [r.params for r in chunk],
                           "seeds": [r.seed for r in chunk]})
            if not self.quiet:
                Progress("sweep", quiet=False).log(
                    f"chunk of rows {chunk[0].index}-{chunk[-1].index} FAILED after "
                    f"{f.attempts} attempts: {f.error}; parameters: "
                    f"{[r.params for r in chunk]}")
        table = _assemble(spec, rows, done, failed)
        summary = _summary(spec, table)
        record = {**record, "executor": (executor.describe() if executor is not None
                                         else {"executor": "none (all rows reused)"}),
                  "machine": machine_info()}
        files = _write_outputs(self.out, record, table)
        if self.plots:
            from adcs_mj.scale.plots import sweep_plots

            files["plots"] = [str(p) for p in sweep_plots(self.out / "plots", spec, table)]
        result = {
            "out": str(self.out),
            "scenario": spec.scenario,
            "label": spec.label,
            "rows": len(rows),
            "chunks_run": len(chunks) - len(failures),
            "chunks_reused": reused,
            "failed_chunks": failed,
            **summary,
            "files": files,
            "wall_s": time.perf_counter() - wall0,
        }
        atomic_write(self.out / "sweep.json", lambda tmp: Path(tmp).write_text(json.dumps(
            to_jsonable({**record, "status": "complete" if not failed else "incomplete",
                         "summary": result}), indent=2)))
        return result


def _split(rows: list[Row], size: int) -> dict[int, list[Row]]:
    """Chunks of at most ``size`` consecutive rows, keyed by their first row index."""
    chunks, cur = {}, []
    for r in rows:
        if cur and (len(cur) == size or r.index != cur[-1].index + 1):
            chunks[cur[0].index] = cur
            cur = []
        cur.append(r)
    if cur:
        chunks[cur[0].index] = cur
    return chunks


def _metric_definition(spec: SweepSpec) -> str:
    if spec.metric == "pes_rms_post_arrival_tracks":
        return (f"RMS track error over the {spec.post_arrival_window_ms:g} ms starting "
                f"{spec.post_arrival_skip_ms:g} ms after the heads arrive (first |PES| <= "
                "0.5 track); improvement = that error without ADCS / with ADCS")
    if spec.metric == "pes_amplitude_tracks":
        return ("steady-state amplitude of the track error at the drive frequency "
                "(least-squares fit over the scenario's steady window); improvement = "
                "without ADCS / with ADCS")
    return f"{spec.metric}; improvement = without ADCS / with ADCS"


def _assemble(spec: SweepSpec, rows: list[Row], done: dict, failed: list) -> dict:
    """The full table as columns (numpy arrays), in row order."""
    failed_rows = {}
    for f in failed:
        for i in range(f["rows"][0], f["rows"][1] + 1):
            failed_rows[i] = f["error"]
    names = ["status", "cause", "gain_L", "error", "error_without", "improvement"]
    names += list(spec_columns(spec))
    if spec.reference:
        names += [f"without_{c}" for c in spec_columns(spec)]
    table: dict[str, Any] = {
        "row": np.array([r.index for r in rows]),
        "grid_index": np.array([r.grid_index for r in rows]),
        "mc_index": np.array([r.mc_index for r in rows]),
        "seed": np.array([r.seed for r in rows], dtype=np.int64),
    }
    for f in spec.factors:
        vals = [r.params[f] for r in rows]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)
        table[f] = np.array(vals, dtype=float) if numeric else np.array([str(v) for v in vals])
    for name in names:
        vals = []
        for r in rows:
            if r.index in done:
                vals.append(done[r.index].get(name, math.nan))
            elif name == "status":
                vals.append("failed")
            elif name == "cause":
                vals.append(failed_rows.get(r.index, "not run"))
            else:
                vals.append(math.nan)
        table[name] = (np.array(vals, dtype=str) if name in ("status", "cause")
                       else np.array(vals, dtype=float))
    return table


def _quantiles(x: np.ndarray) -> dict:
    x = x[~np.isnan(x)]
    if x.size == 0:
        return {}
    return {"min": float(x.min()), "p05": float(np.quantile(x, 0.05)),
            "median": float(np.median(x)), "p95": float(np.quantile(x, 0.95)),
            "max": float(x.max())}


def _summary(spec: SweepSpec, table: dict) -> dict:
    status = table["status"]
    ok = status == "ok"
    out = {"ok": int(ok.sum()), "diverged": int((status == "diverged").sum()),
           "failed": int((status == "failed").sum()), "metric": spec.metric,
           "error_with": _quantiles(table["error"][ok])}
    if spec.reference:
        imp = table["improvement"][ok]
        out["error_without"] = _quantiles(table["error_without"][ok])
        out["improvement"] = _quantiles(imp)
        # yield among the drives simulated (a diverged drive fails every threshold)
        judged = int((status != "failed").sum())
        out["yield"] = {f"{t:g}x": (float(np.sum(imp >= t)) / judged if judged else None)
                        for t in YIELD_THRESHOLDS}
        out["yield_drives"] = judged
    return out


def _write_outputs(out: Path, record: dict, table: dict) -> dict:
    meta = json.dumps(to_jsonable(record))
    names = list(table)

    def write_csv(tmp):
        with open(tmp, "w", newline="") as fh:
            fh.write(f"# {meta}\n")
            fh.write(",".join(names) + "\n")
            n = len(table["row"])
            for i in range(n):
                cells = []
                for k in names:
                    v = table[k][i]
                    if isinstance(v, str | np.str_):
                        cells.append('"' + str(v).replace('"', '""') + '"' if ("," in v or
                                     '"' in v) else str(v))
                    elif isinstance(v, (np.integer, int)):
                        cells.append(str(int(v)))
                    else:
                        cells.append(repr(float(v)))
                fh.write(",".join(cells) + "\n")

    def write_npz(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, metadata=np.array(meta), **table)

    csv = atomic_write(out / "table.csv", write_csv)
    npz = atomic_write(out / "table.npz", write_npz)
    return {"table_csv": str(csv), "table_npz": str(npz), "record": str(out / "sweep.json")}


def read_table(path) -> tuple[dict, dict]:
    """A sweep's ``table.npz``: ``(columns, record)``."""
    with np.load(Path(path), allow_pickle=False) as z:
        record = json.loads(str(z["metadata"]))
        return {k: z[k] for k in z.files if k != "metadata"}, record


# -- the built-in tolerance study ----------------------------------------------------
#: Manufacturing tolerances of the thesis' closing question, and the two cases.
TOLERANCE_STUDY = {
    "vary": (
        # accelerometer sensitivity +-5 %: the sensor's gain error, normal, 3 sigma = 5 %,
        # parts outside +-5 % rejected (truncated)
        "sensor.gain_error=normal:0:0.05/3:-0.05:0.05",
        # actuator inertia and torque constant +-3 %: normal, 3 sigma = 3 %, truncated
        "actuator.inertia_kg_m2=tol:0.03",
        "actuator.torque_constant_n_m_per_a=tol:0.03",
    ),
    # the production line programs the nominal drive's L_opt into every unit
    "gain": "nominal",
    "cases": {
        # steady state from 0.05 s: the amplitude over [0.05, 0.1) s is within 0.13 %
        # of the one over [0.15, 0.3) s (measured, L = 0 and L_opt)
        "vibration": {"scenario": "vibration",
                      "set": {"axis": "x", "freq": 80.0, "amp": 0.5, "duration": 0.1}},
        "seek": {"scenario": "seek", "set": {"tracks": 400.0, "frame": "rigid"}},
    },
    # without ADCS the accelerometer timing plays no part and RK4 at 5e-5 s gives the
    # error to 1e-6 relative: the reference runs use the coarser step (checked per study)
    "reference_timestep_s": 5e-5,
    "threshold": 5.0,
}


def study_tolerances(cfg=None, *, mc: int = 1000, seed: int = 0, out_dir, executor=None,
                     chunk_size: int | None = None, retries: int = 2, restart: bool = False,
                     resume: bool = False, threshold: float | None = None, check_drives: int = 4,
                     quiet: bool = False) -> dict:
    """Monte Carlo of manufacturing tolerances: the yield of drives keeping >= 5x.

    Draws ``mc`` drives from :data:`TOLERANCE_STUDY` (the same drives in both cases:
    same seed, same draws), runs the 80 Hz vibration and the 400-track seek with the
    nominal gain and without ADCS, and reports per case and jointly the fraction of
    drives whose improvement factor is at least ``threshold``.

    Parameters
    ----------
    cfg : DriveConfig, optional
        The nominal drive (default the shipped one).
    mc, seed : int
        Drives and seed.
    out_dir : str or Path
        ``out_dir/vibration``, ``out_dir/seek`` (one sweep each) and
        ``out_dir/study.json``, ``out_dir/study.csv`` (per drive, both cases).
    executor, chunk_size, retries, restart, resume, quiet
        As for :class:`Sweep`; one executor serves both cases.
    threshold : float, optional
        Improvement that passes (default 5).
    check_drives : int
        Drives whose reference runs are repeated at the main timestep, to record the
        reference timestep's error in the study's output.

    Returns
    -------
    dict
        Per-case summaries, joint yield, settings and timings.
    """
    from adcs_mj.config import default_config
    from adcs_mj.scale.executors import ProcessExecutor
    from adcs_mj.scale.spec import parse_set

    wall0 = time.perf_counter()
    cfg = cfg or default_config()
    st = TOLERANCE_STUDY
    thr = float(st["threshold"] if threshold is None else threshold)
    if not (math.isfinite(thr) and thr > 0):
        raise ScenarioError("threshold", threshold, "an improvement factor > 0")
    out = Path(out_dir)
    own = executor is None
    cases, specs = {}, {}
    try:
        for name, case in st["cases"].items():
            scn = case["scenario"]
            fixed = dict(parse_set(f"{k}={v}", scn) for k, v in case["set"].items())
            fixed["gain"] = st["gain"]
            spec = SweepSpec(scn, config_to_dict(cfg), fixed=fixed,
                             vary=tuple(parse_vary(v, scn) for v in st["vary"]), mc=mc,
                             seed=seed, reference=True,
                             reference_timestep_s=st["reference_timestep_s"],
                             label=f"tolerances/{name}")
            specs[name] = spec
            if executor is None:
                plan_rows(spec)  # bad --mc/--seed fail before workers start
                executor = ProcessExecutor()
            cases[name] = Sweep(spec, out / name, executor=executor, chunk_size=chunk_size,
                                retries=retries, restart=restart, resume=resume,
                                quiet=quiet).run()
    finally:
        if own and executor is not None:
            executor.close()
    tables = {name: read_table(out / name / "table.npz")[0] for name in cases}
    imps = {name: t["improvement"] for name, t in tables.items()}
    status = {name: t["status"] for name, t in tables.items()}
    judged = np.logical_and.reduce([s != "failed" for s in status.values()])
    passes = {name: (imps[name] >= thr) & (status[name] == "ok") for name in cases}
    both = np.logical_and.reduce(list(passes.values()))
    n = int(judged.sum())
    result = {
        "study": "tolerances",
        "drives": mc,
        "seed": seed,
        "threshold": thr,
        "yield": {**{name: (float(np.sum(p & judged)) / n if n else None)
                     for name, p in passes.items()},
                  "both": float(np.sum(both & judged)) / n if n else None},
        "drives_judged": n,
        "cases": {name: {k: c[k] for k in ("improvement", "error_with", "error_without",
                                           "yield", "ok", "diverged", "failed",
                                           "failed_chunks", "wall_s", "metric")}
                  for name, c in cases.items()},
        "settings": {
            "distributions": specs["vibration"].distributions(),
            "gain": f"nominal L_opt = {cfg.l_opt:.6g} (the un-varied drive's)",
            "cases": {name: {"scenario": c["scenario"], **c["set"],
                             "metric": specs[name].metric,
                             "metric_definition": _metric_definition(specs[name])}
                      for name, c in st["cases"].items()},
            "timestep_s": cfg.simulation.timestep_s,
            "reference_timestep_s": st["reference_timestep_s"],
            "sample_rate_hz": cfg.servo.sample_rate_hz,
            "integrator": cfg.simulation.integrator,
        },
    }
    if check_drives:
        result["reference_timestep_check"] = _check_reference_timestep(
            specs, tables, check_drives)
    result["wall_s"] = time.perf_counter() - wall0
    _write_study(out, result, tables, specs["vibration"], passes)
    return result


def _check_reference_timestep(specs: dict, tables: dict, k: int) -> dict:
    """Rerun the first ``k`` drives' reference runs at the main timestep: the largest
    relative change of the error without ADCS, per case."""
    out = {}
    for name, spec in specs.items():
        exact = SweepSpec.from_json({**spec.to_json(), "reference_timestep_s": None})
        rows = plan_rows(exact)[:k]
        res = run_chunk(exact.to_json(), [r.to_json() for r in rows],
                        threads=os.cpu_count() or 1)
        fine = np.array(res["columns"]["error_without"])
        coarse = tables[name]["error_without"][:len(rows)]
        rel = np.abs(coarse / fine - 1.0)
        out[name] = {"drives": len(rows), "max_rel_change": float(np.nanmax(rel))}
    return out


def _write_study(out: Path, result: dict, tables: dict, spec: SweepSpec, passes: dict) -> None:
    names = list(tables)
    first = tables[names[0]]
    cols = ["drive"] + spec.factors + [f"improvement_{n}" for n in names] + \
        [f"pass_{n}" for n in names] + ["pass_both"]

    def write_csv(tmp):
        with open(tmp, "w") as fh:
            fh.write(f"# {json.dumps(to_jsonable(result))}\n")
            fh.write(",".join(cols) + "\n")
            for i in range(len(first["row"])):
                cells = [str(int(first["row"][i]))]
                cells += [repr(float(first[f][i])) for f in spec.factors]
                cells += [repr(float(tables[n]["improvement"][i])) for n in names]
                cells += [str(bool(passes[n][i])).lower() for n in names]
                cells.append(str(all(bool(passes[n][i]) for n in names)).lower())
                fh.write(",".join(cells) + "\n")

    atomic_write(out / "study.csv", write_csv)
    atomic_write(out / "study.json", lambda tmp: Path(tmp).write_text(
        json.dumps(to_jsonable(result), indent=2)))
