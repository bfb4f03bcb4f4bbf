"""Scoring the benchmark: one case or all of them, on every core, with its record.

:func:`score_benchmark` is what ``adcs-mj score ieej-2022`` runs: each case is one task
(:func:`score_task`, plain data in and out) on the project's executors
(:mod:`adcs_mj.scale.executors`), a progress line per finished case on stderr, and the
record of the run: the per-case scores, the worst case, the controller, ADCS and
engine, the drive's configuration and the package versions.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from adcs_mj.errors import ConfigError, OptionError

__all__ = ["ENGINES", "score_task", "score_benchmark", "score_cases", "case_spectra"]

#: ``--engine`` choices.
ENGINES = ("linear", "mujoco")

#: Frequencies of the recorded spectra and sensitivity function, Hz.
SPECTRUM_SEGMENT = 2**15


def case_spectra(result, drive) -> dict:
    """Amplitude spectral densities of the head position, per disturbance, m/sqrt(Hz).

    Welch's method (Hann window, segments of ``SPECTRUM_SEGMENT`` fast samples) on the
    scored window; keys ``freq_hz``, ``total`` and each registered disturbance term's
    (:data:`~adcs_mj.benchmarks.ieej_2022.disturbances.TERMS`: ``rv``, ``fan``, ``rro``).
    """
    from scipy import signal

    from .disturbances import TERMS

    fs = 1.0 / drive.fast_period_s
    out = {}
    for key in ("total", *TERMS):
        f, p = signal.welch(result.runs[key].y_m[result.window], fs=fs,
                            nperseg=SPECTRUM_SEGMENT)
        keep = (f > 0) & (f <= 0.5 * drive.sample_rate_hz)
        out["freq_hz"] = f[keep]
        out[key] = np.sqrt(p[keep])
    return out


def score_task(drive_path: str, case_number: int, controller: str, adcs: str,
               engine: str, out_dir: str | None, details: bool = False,
               sensor_file: str | None = None) -> dict:
    """Score one case (a process task: plain data in and out).

    Parameters
    ----------
    drive_path : str
        The drive file.
    case_number : int
    controller : str
        ``"baseline"`` (the drive's ``servo.controller_file``) or an ``.npz`` path.
    adcs : {"off", "ideal", "accelerometer"}
    engine : {"linear", "mujoco"}
    out_dir : str or None
        Where to write ``case{N}.npz`` (the scored time series).
    details : bool
        Return the spectra and the sensitivity function (always with ``out_dir``).
    sensor_file : str, optional
        A drive file whose ``[sensor]`` is the accelerometer chain (default: the sheet
        of docs/sensors.md, :data:`.adcs.SENSOR_SHEET`).

    Returns
    -------
    dict
        ``summary`` (the case's JSON object), ``spectra`` and ``sensitivity``
        (arrays for the plot), ``wall_s``.
    """
    from .drive import load_benchmark_drive
    from .score import case_loop, run_case, save_case

    t0 = time.perf_counter()
    drive = load_benchmark_drive(drive_path)
    servo = drive.servo(None if controller == "baseline" else controller)
    sensor = None
    if sensor_file is not None:
        from .adcs import sensor_from_file

        sensor = sensor_from_file(drive, sensor_file)
    from adcs_mj.errors import SimulationDiverged

    try:
        if engine == "linear":
            result = run_case(drive, case_number, servo, adcs=adcs, sensor=sensor)
        elif engine == "mujoco":
            from .mujoco_engine import run_case_mujoco

            result = run_case_mujoco(drive, case_number, servo, adcs=adcs, sensor=sensor)
        else:
            raise OptionError("engine", engine, f"one of {list(ENGINES)}")
    except SimulationDiverged as exc:  # plain data back: the caller raises it again
        return {"diverged": [exc.time_s, f"case {case_number}: {exc.cause}"]}
    wall = time.perf_counter() - t0
    extra = {}
    stable = result.summary["stable"]
    if out_dir is not None and stable:
        save_case(result, drive, Path(out_dir) / f"case{case_number}.npz",
                  {"controller": controller, "adcs": adcs, "engine": engine,
                   "sensor_file": sensor_file})
    if (out_dir is not None or details) and stable:
        extra["spectra"] = case_spectra(result, drive)
        f = np.geomspace(10.0, 0.499 * drive.sample_rate_hz, 400)
        loop = case_loop(drive, drive.case(case_number), servo)
        extra["sensitivity"] = {"freq_hz": f,
                                "S": np.abs(loop.sensitivity(f, drive.servo_period_s))}
    return {"summary": result.summary, "wall_s": wall, **extra}


def score_benchmark(drive_path: str | None = None, *, cases="all",
                    controller: str = "baseline", adcs: str = "off",
                    engine: str = "linear", out_dir: str | None = None,
                    workers: int | None = None, quiet: bool = False,
                    sensor_file: str | None = None) -> dict:
    """Score the benchmark's cases: the record of :func:`score_cases`."""
    return score_cases(drive_path, cases=cases, controller=controller, adcs=adcs,
                       engine=engine, out_dir=out_dir, workers=workers, quiet=quiet,
                       sensor_file=sensor_file)[0]


def score_cases(drive_path: str | None = None, *, cases="all",
                controller: str = "baseline", adcs: str = "off",
                engine: str = "linear", out_dir: str | None = None,
                workers: int | None = None, quiet: bool = False,
                details: bool = False, sensor_file: str | None = None) -> tuple[dict, dict]:
    """Score the benchmark's cases.

    Parameters
    ----------
    drive_path : str, optional
        The drive file (default: the shipped ``models/ieej_2022.toml``).
    cases : "all" or int or list of int
    controller : str
        ``"baseline"`` or an ``.npz`` in the baseline's layout.
    adcs : {"off", "ideal", "accelerometer"}
    engine : {"linear", "mujoco"}
    out_dir : str, optional
        Write ``case{N}.npz`` per case and ``ieej_2022.png`` (spectra per disturbance,
        sensitivity function, case table) there.
    workers : int, optional
        Processes for more than one case (default: every core); 1 runs in this process.
    quiet : bool
        No progress on stderr.
    details : bool
        Compute every case's spectra and sensitivity function (also with ``out_dir``).
    sensor_file : str, optional
        A drive file whose ``[sensor]`` is the accelerometer chain of
        ``adcs="accelerometer"`` (default: the sheet of docs/sensors.md).

    Returns
    -------
    record : dict
        The record (see ``docs/commands.md``, ``adcs-mj score``).
    results : dict
        ``{case: score_task result}``.

    Raises
    ------
    ConfigError, OptionError
        A bad drive file, case, controller file or choice (before any work).
    """
    from adcs_mj.progress import Progress
    from adcs_mj.provenance import package_versions
    from adcs_mj.scale.executors import InProcessExecutor, ProcessExecutor, run_tasks

    from .drive import default_drive_path, load_benchmark_drive
    from .score import ADCS_MODES, PUBLISHED

    drive_path = str(default_drive_path() if drive_path is None else drive_path)
    drive = load_benchmark_drive(drive_path)
    if adcs not in ADCS_MODES:
        raise OptionError("adcs", adcs, f"one of {list(ADCS_MODES)}")
    if engine not in ENGINES:
        raise OptionError("engine", engine, f"one of {list(ENGINES)}")
    numbers = [c.case for c in drive.cases]
    if cases == "all":
        chosen = numbers
    else:
        chosen = [cases] if isinstance(cases, int) else list(cases)
        for c in chosen:
            if c not in numbers:
                raise OptionError("case", c, f"one of {numbers} or 'all'")
    if controller != "baseline":  # a bad file is refused before any work, as the
        try:                       # parameter the caller set (not the drive's field)
            drive.servo(controller)
        except ConfigError as exc:
            raise OptionError("controller", controller, exc.allowed) from None
    if sensor_file is not None:
        from .adcs import sensor_from_file

        sensor_from_file(drive, sensor_file)
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    progress = Progress("score", total=len(chosen), quiet=quiet, min_interval_s=0.0)
    tasks = {c: (drive_path, c, controller, adcs, engine, out_dir, details, sensor_file)
             for c in chosen}
    results: dict = {}

    def done(key, res):
        results[key] = res
        if "diverged" in res:
            progress.log(f"case {key}: diverged")
            return
        s = res["summary"]
        if not s["stable"]:
            progress.log(f"case {key}: UNSTABLE (spectral radius {s['spectral_radius']:.6g}"
                         f" >= 1), not simulated [{len(results)}/{len(chosen)}]")
            return
        progress.log(f"case {key}: 3 sigma {s['three_sigma_percent_track']:.4f} % of track "
                     f"(RV alone {s['rv_only_three_sigma_percent_track']:.4f} %), max |y_pzt| "
                     f"{s['pzt_stroke_max_nm']:.3f} nm, {'stable' if s['stable'] else 'UNSTABLE'}"
                     f" [{len(results)}/{len(chosen)}, {res['wall_s']:.1f} s]")

    n_workers = min(len(chosen), workers or (__import__("os").cpu_count() or 1))
    executor = InProcessExecutor(1) if n_workers <= 1 else ProcessExecutor(n_workers)
    try:
        failures = run_tasks(executor, score_task, tasks, retries=0, on_done=done)
    finally:
        executor.close()
    if failures:
        first = failures[0]
        raise RuntimeError(f"case {first.task_id} failed: {first.error}")
    for c in chosen:
        if "diverged" in results[c]:
            from adcs_mj.errors import SimulationDiverged

            raise SimulationDiverged(*results[c]["diverged"])
    summaries = [results[c]["summary"] for c in chosen]
    unstable = [s for s in summaries if not s["stable"]]
    # an unstable case is the worst: the benchmark's figure is then undefined (null)
    worst = unstable[0] if unstable else max(
        summaries, key=lambda s: s["three_sigma_percent_track"])
    record = {
        "benchmark": "ieej-2022",
        "cases": summaries,
        "worst_case": worst["case"],
        "worst_three_sigma_percent_track": worst["three_sigma_percent_track"],
        "all_pzt_stroke_ok": all(s["pzt_stroke_ok"] for s in summaries),
        "all_stable": all(s["stable"] for s in summaries),
        "controller": controller,
        "adcs": adcs,
        "sensor_file": sensor_file,
        "engine": engine,
        "published": [{"case": c, "three_sigma_percent_track": PUBLISHED[c][0],
                       "pzt_stroke_max_nm": PUBLISHED[c][1]} for c in chosen
                      if c in PUBLISHED],
        "wall_s": time.perf_counter() - t0,
        "config": drive.to_dict(),
        "versions": package_versions(),
    }
    if out_dir is not None:
        from .plots import plot_benchmark

        path = Path(out_dir) / "ieej_2022.png"
        plot_benchmark({c: results[c] for c in chosen}, record, path)
        record["out"] = {"plot": str(path),
                         "cases_npz": [str(Path(out_dir) / f"case{c}.npz") for c in chosen
                                       if results[c]["summary"]["stable"]]}
    return record, results
