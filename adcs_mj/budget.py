"""What a run will cost, known before it starts: samples, memory and wall time.

A run keeps every signal at every servo sample in memory until it is summarised and
saved, so its memory grows with ``duration x sample rate``; its wall time grows with its
physics steps (``sample rate / timestep`` per simulated second: a 1e-9 s timestep is
50 000 steps per sample). :func:`check_runs` refuses work that cannot fit (one
:class:`~adcs_mj.errors.OptionError` naming the option that made it long, what it would
need and what is available) and prints an estimate on stderr for work that fits but
takes long. The same estimator counts what else a command materialises before it
works: video frames (:func:`adcs_mj.viz.plan.check_video`), sweep rows -- grid points
times Monte Carlo draws (:data:`MAX_SWEEP_ROWS`, checked by :mod:`adcs_mj.scale.spec`
before a row is built) -- and the delay line a configuration asks for
(``sensor.delay_s``, bounded at load by :mod:`adcs_mj.config`).
"""

from __future__ import annotations

import math
import os
import sys

from adcs_mj.errors import OptionError

__all__ = ["BYTES_PER_SAMPLE", "US_PER_SAMPLE", "US_PER_RACK_DRIVE_SAMPLE", "LONG_RUN_S",
           "US_PER_STEP", "MAX_VIDEO_S", "MAX_SWEEP_ROWS",
           "available_memory_bytes",
           "estimate", "check_runs", "human_bytes"]

#: Memory per servo sample of one run, bytes: 22 signals (~256 B) measured on the shipped
#: drive, times ~2.5 for the engine's work arrays and the copies made when saving, rounded
#: up.
BYTES_PER_SAMPLE = 1024
#: Wall time per servo sample of one single-world run, microseconds (the shipped drive at
#: h = 1e-5 s, 2 RK4 steps per sample: ~100-250 us measured on a loaded 2-core machine).
US_PER_SAMPLE = 150.0
#: Steps per sample the figures above were measured at (h = 1e-5 s at 20 kHz).
BASE_STEPS_PER_SAMPLE = 2
#: Wall time per further physics step of one single-world run, microseconds (RK4 on the
#: shipped drive: 16.6-17.8 us measured at h = 1e-6 and 2.5e-7 s on a loaded 2-core
#: machine).
US_PER_STEP = 15.0
#: Longest video a command renders, seconds of playing time (the default slow motion
#: plays a run in 2.4-6 s; a --slowmo that asks for 300 000 frames is a typo).
MAX_VIDEO_S = 600.0
#: Most rows a sweep plans (grid points x Monte Carlo draws): its table and its row
#: list are held in memory before the first run (a 1e9-point grid was materialised).
MAX_SWEEP_ROWS = 1_000_000
#: Per world and sample in the batched engine (sweeps), microseconds.
US_PER_WORLD_SAMPLE = 20.0
#: Per drive and sample of a rack (N drives in one world, stepped one after another),
#: microseconds: measured ~60 with its run against the rigid cage (``adcs-mj rack``).
US_PER_RACK_DRIVE_SAMPLE = 60.0
#: Work expected to take longer than this prints its estimate on stderr, s.
LONG_RUN_S = 20.0
#: Work estimated to take longer than this is refused, s (a week: a typo, not a plan).
MAX_WALL_S = 7 * 86400.0
#: Share of the available memory a run may plan to use.
MEMORY_SHARE = 0.8


def available_memory_bytes() -> int:
    """Memory available to a new allocation, bytes (Linux ``MemAvailable``; else the
    free physical pages; else 8 GiB)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def human_bytes(n: float) -> str:
    """``n`` bytes in binary units (``'1.5 GiB'``)."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if abs(n) < 1024 or unit == "EiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} EiB"  # pragma: no cover


def _human_time(s: float) -> str:
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    if s < 3 * 86400:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:.3g} days"


def estimate(duration_s: float, sample_rate_hz: float, *, runs: int = 1,
             at_once: int = 1, batched: bool = False, workers: int = 1,
             cost_us: float | None = None,
             steps_per_sample: int = BASE_STEPS_PER_SAMPLE) -> dict:
    """Samples, peak memory and wall time of ``runs`` runs of ``duration_s``.

    Parameters
    ----------
    duration_s : float
        Simulated time of each run, s.
    sample_rate_hz : float
        Servo sample rate, Hz.
    runs : int
        How many such runs the command makes.
    at_once : int
        How many are held in memory at the same time (a batched chunk's worlds).
    batched : bool
        On the batched engine (sweeps), else the single-world simulator.
    workers : int
        Processes sharing the runs (and each holding ``at_once`` in memory).
    cost_us : float, optional
        Wall time per run and sample, us, where the engine's usual figure does not hold
        (a rack: :data:`US_PER_RACK_DRIVE_SAMPLE` per drive).
    steps_per_sample : int
        Physics steps per servo sample; beyond :data:`BASE_STEPS_PER_SAMPLE` each costs
        :data:`US_PER_STEP` more (the batched engine's cost scales with the steps).

    Returns
    -------
    dict
        ``samples`` (per run), ``steps`` (physics steps per run), ``memory_bytes``
        (peak), ``wall_s`` (about).
    """
    if not math.isfinite(duration_s * sample_rate_hz):  # 1e308 s: no integer count of samples
        return {"samples": math.inf, "steps": math.inf, "memory_bytes": math.inf,
                "wall_s": math.inf}
    samples = math.floor(duration_s * sample_rate_hz + 1e-9) + 1
    if cost_us is None:
        cost_us = US_PER_WORLD_SAMPLE if batched else US_PER_SAMPLE
    extra = max(0, int(steps_per_sample) - BASE_STEPS_PER_SAMPLE)
    if extra:  # the physics steps, not only the servo samples, cost time
        cost_us = (cost_us * steps_per_sample / BASE_STEPS_PER_SAMPLE if batched
                   else cost_us + extra * US_PER_STEP)
    return {"samples": samples, "steps": samples * int(steps_per_sample),
            "memory_bytes": samples * BYTES_PER_SAMPLE * at_once * max(1, workers),
            "wall_s": samples * runs * cost_us * 1e-6 / max(1, workers)}


def check_runs(command: str, option: str, value, duration_s: float, sample_rate_hz: float,
               *, quiet: bool = False, **kwargs) -> dict:
    """Refuse work that cannot fit in memory; announce work that takes long.

    Parameters
    ----------
    command : str
        The subcommand, for the stderr line.
    option, value
        The option (and its value) that decides the length, named in the refusal.
    duration_s, sample_rate_hz, **kwargs
        As for :func:`estimate`.
    quiet : bool
        No estimate on stderr.
    length_option, rate_option : str, optional (keyword)
        What the refusal's hint calls the length and the sample rate (default
        ``--duration``, ``--sample-rate``).
    step_option : (str, value), optional (keyword)
        The option or field that set the physics timestep (``("--timestep", 1e-9)``),
        named instead of ``option`` when the steps, not the samples, make the work long.

    Raises
    ------
    OptionError
        When the estimated peak memory exceeds :data:`MEMORY_SHARE` of what is available.
    """
    # what sets the length, in the hint (a sweep's rows take it from their duration)
    length = kwargs.pop("length_option", "--duration")
    rate = kwargs.pop("rate_option", "--sample-rate")
    step_option = kwargs.pop("step_option", None)
    est = estimate(duration_s, sample_rate_hz, **kwargs)
    avail = available_memory_bytes()
    if est["memory_bytes"] > MEMORY_SHARE * avail:
        at_once = kwargs.get("at_once", 1) * max(1, kwargs.get("workers", 1))
        fits_s = MEMORY_SHARE * avail / (BYTES_PER_SAMPLE * at_once * sample_rate_hz)
        raise OptionError(
            option, value,
            f"a run that fits in memory: {duration_s:.4g} s at {sample_rate_hz:g} Hz is "
            f"{est['samples']:.3g} samples and needs ~{human_bytes(est['memory_bytes'])}, "
            f"{human_bytes(avail)} are available (at most ~{fits_s:.3g} s of simulated time "
            f"fits; every sample is kept in memory, so what helps is a shorter {length}"
            + (", a smaller --chunk-size" if kwargs.get("batched") else "")
            + f" or a lower {rate})")
    runs = kwargs.get("runs", 1)
    steps = kwargs.get("steps_per_sample", BASE_STEPS_PER_SAMPLE)
    if est["wall_s"] > MAX_WALL_S:
        base = estimate(duration_s, sample_rate_hz,
                        **dict(kwargs, steps_per_sample=BASE_STEPS_PER_SAMPLE))
        if step_option is not None and base["wall_s"] <= MAX_WALL_S:
            # the steps make it long: name the timestep, and the coarsest one that fits
            name, h = step_option
            fits = max(1, int(steps * MAX_WALL_S / est["wall_s"]))
            raise OptionError(
                name, h,
                f"work that ends within {_human_time(MAX_WALL_S)}: {steps} physics steps "
                f"per servo sample make {est['steps'] * runs:.3g} steps, about "
                f"{_human_time(est['wall_s'])} of wall time (at most ~{fits} steps per "
                f"sample fit, a timestep of ~{1.0 / (sample_rate_hz * fits):.3g} s)")
        raise OptionError(
            option, value,
            f"work that ends within {_human_time(MAX_WALL_S)}: "
            f"{est['samples'] * runs:.3g} samples would take about "
            f"{_human_time(est['wall_s'])} of wall time")
    if est["wall_s"] > LONG_RUN_S and not quiet:
        steps_note = (f" ({est['steps'] * runs:.3g} physics steps)"
                      if steps > BASE_STEPS_PER_SAMPLE else "")
        sys.stderr.write(
            f"[{command}] estimate: {est['samples'] * runs:.3g} samples{steps_note}, "
            f"~{human_bytes(est['memory_bytes'])} of memory, about "
            f"{_human_time(est['wall_s'])} of wall time\n")
        sys.stderr.flush()
    return est
