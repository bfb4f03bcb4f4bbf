"""``adcs-mj sweep``: grids and Monte Carlo studies of many drives on the batched engine."""

from __future__ import annotations

import argparse
import json
import math
import os

from adcs_mj.config import DriveConfig, config_to_dict
from adcs_mj.errors import ConfigError, OptionError, ScenarioError

NAME = "sweep"
HELP = ("sweep drive parameters, gains and scenario options over a grid or a seeded "
        "Monte Carlo (chunked, resumable, local processes or Dask)")

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "exit_status", "build_spec",
           "outputs"]

EPILOG_TEMPLATE = """\
factors (NAME):
  gain          ADCS gain L: a number, opt (each drive's own L_opt), nominal
                (L_opt of the un-varied drive, what production programs into every unit)
                or adaptive (starts at L_opt, calibrates L online; not for the rack)
  filter        sensor filter: none, lp200, lp400 or a corner in Hz
  scenario options, by scenario:
{scenario_options}
  any configuration field by its dotted TOML name (hda.mass_kg, sensor.gain_error, ...),
  or an alias: I_act, K_t, gain_error, sample_rate, timestep

grid (--grid NAME=SPEC, repeatable; the product of all, the last varying fastest):
  V1,V2,...            listed values (numbers may be fractions: 0.05/3)
  START:STOP:N         N evenly spaced numbers, both ends included

Monte Carlo (--mc N with --vary NAME=DIST, repeatable; --seed S):
  normal:MEAN:SD[:LO:HI]   normal, optionally truncated to [LO, HI] (redrawn)
  uniform:LO:HI            uniform
  tol:T[:uniform]          nominal x (1 + e): e normal with 3 sigma = T, truncated
                           at +-T (default), or uniform on +-T
  choice:V1,V2,...         one of the values, equally likely
  Sample j draws from SeedSequence(S, spawn_key=(j, 0)); each grid point is crossed
  with the same N samples. Same seed, same table, whatever the executor or chunking.

improvement factor = error without ADCS / error with ADCS, same drive:
  vibration  pes_amplitude_tracks (steady-state amplitude at the drive frequency)
  seek       pes_rms_post_arrival_tracks (RMS track error over 20 ms starting 2 ms
             after the heads arrive)
  shock, impulse  pes_peak_tracks
  rack       pes_sigma_tracks (the victim's PES sigma while track following; each row
             is one rack run, every drive at the row's gain, against gain 0)

built-in study:
  --study tolerances [--mc 1000]   accelerometer sensitivity +-5 %, I_act and K_t
                                   +-3 % (normal, 3 sigma = tolerance, truncated),
                                   nominal gain, on the 80 Hz vibration and the
                                   400-track seek: yield of drives keeping >= 5x

output in DIR: table.csv, table.npz, sweep.json, plots/*.png, chunks/ (one file per
finished chunk; rerun the same command, or add --resume, to finish an interrupted
sweep). Exit status 1 if a chunk failed on every attempt (it is reported with its
parameters; the other chunks are kept).

examples:
  adcs-mj sweep --scenario vibration --grid gain=0,opt --grid freq=40,80 --out /tmp/g
  adcs-mj sweep --scenario vibration --set duration=0.1 --mc 200 --seed 1 \\
      --vary sensor.gain_error=normal:0:0.05/3 --vary K_t=tol:0.03 --out /tmp/mc
  adcs-mj sweep --study tolerances --mc 1000 --out /tmp/tol
  adcs-mj sweep --scenario rack --grid rack.drives=2,4,8 --grid gain=0,opt \\
      --set duration=0.2 --no-reference --out /tmp/rack
"""


def scenario_options_text() -> str:
    """The epilog's list of scenario options, from the registry's schema."""
    import textwrap

    from adcs_mj.simulation import registry

    lines = []
    for name in registry.sweep_scenarios():
        sdef = registry.get(name)
        # a long list (the rack's) goes on continuation lines under its first option
        lines += textwrap.wrap(", ".join(registry.sweep_options(name)), width=95,
                               initial_indent=f"                {name}: ",
                               subsequent_indent=" " * (18 + len(name)),
                               break_long_words=False, break_on_hyphens=False)
        if name == "impulse":
            contact = sdef.option("contact_ms").default
            lines.append(f"                (hammer contact, ms; default {contact:g}, "
                         "0 = the ideal impulse)")
        table = getattr(sdef.stepper, "table", None)
        if sdef.aliases or table:
            notes = ([f"aliases {', '.join(sdef.aliases)}"] if sdef.aliases else []) + \
                ([f"a --config file's [{table}] table is the base {table}"] if table else [])
            lines.append(f"                ({'; '.join(notes)})")
    return "\n".join(lines)


def epilog() -> str:
    """The ``--help`` epilog (factors, grids, Monte Carlo, metrics, outputs)."""
    # str.replace, not format: the examples contain no braces, the template is literal
    return EPILOG_TEMPLATE.replace("{scenario_options}", scenario_options_text())


def load_config(path, overrides=None) -> DriveConfig:
    """The drive of ``--config`` (a rack file's ``[rack]`` table is read by :func:`build_spec`),
    with ``overrides`` as :func:`adcs_mj.config.load_config` takes them (a drive file)."""
    from adcs_mj.config import load_config as load_drive
    from adcs_mj.config import with_overrides
    from adcs_mj.physics.rack import has_rack_table, load_rack

    if has_rack_table(path):
        cfg = load_rack(path)[0]
        return with_overrides(cfg, overrides) if overrides else cfg
    return load_drive(path, overrides)  # it names --config and a file's fault in one line


def add_arguments(p) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    from adcs_mj.scale.spec import SWEEP_SCENARIOS

    p.epilog = epilog()
    p.add_argument("--scenario", default=None, choices=list(SWEEP_SCENARIOS),
                   help="what every drive is subjected to")
    p.add_argument("--study", default=None, choices=["tolerances"],
                   help="a built-in study instead of --scenario (see below)")
    p.add_argument("--grid", action="append", default=[], metavar="NAME=SPEC",
                   help="a grid factor (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a fixed setting, not a factor (repeatable)")
    p.add_argument("--mc", type=int, default=None, metavar="N",
                   help="Monte Carlo samples (per grid point); the study's default 1000")
    p.add_argument("--vary", action="append", default=[], metavar="NAME=DIST",
                   help="a Monte Carlo factor (repeatable)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="sweep seed (default 0)")
    p.add_argument("--metric", default=None, metavar="NAME",
                   help="error measure of the improvement factor (default per scenario)")
    p.add_argument("--no-reference", action="store_true",
                   help="skip the runs without ADCS (no improvement factor)")
    p.add_argument("--reference-timestep", type=float, default=None, metavar="S",
                   help="physics step of the runs without ADCS (default the drive's)")
    p.add_argument("--threshold", type=float, default=None, metavar="X",
                   help="--study: improvement that passes (default 5)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--executor", default="processes", choices=["processes", "threads"],
                   help="local processes (default) or one process with rollout threads")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes, threads or local Dask workers (default every core)")
    p.add_argument("--dask", default=None, metavar="local|tcp://HOST:PORT",
                   help="run the chunks on Dask: start a LocalCluster or join a scheduler")
    p.add_argument("--chunk-size", type=int, default=None, metavar="N",
                   help="drives per chunk (default ~4 chunks per worker, at most 64)")
    p.add_argument("--retries", type=int, default=2, metavar="N",
                   help="further attempts of a failing chunk (default 2)")
    p.add_argument("--resume", action="store_true",
                   help="finish the interrupted sweep in DIR (rerunning does it too)")
    p.add_argument("--restart", action="store_true",
                   help="discard earlier results in DIR and start over")
    p.add_argument("--no-plots", action="store_true", help="write no plots")


def build_spec(args, cfg: DriveConfig):
    """The :class:`~adcs_mj.scale.spec.SweepSpec` of a ``--scenario`` command line."""
    from adcs_mj.scale.spec import (
        SWEEP_SCENARIOS,
        SweepSpec,
        parse_grid,
        parse_set,
        parse_vary,
        stepper_of,
    )
    from adcs_mj.scale.sweep import metric_columns

    scn = args.scenario
    if scn is None:
        raise ScenarioError("--scenario", None, f"one of {', '.join(SWEEP_SCENARIOS)} "
                            "(or --study tolerances)")
    if args.vary and args.mc is None:
        raise ScenarioError("--vary", args.vary[0], "a Monte Carlo: add --mc N")
    metric = args.metric
    if metric is not None and metric not in metric_columns(scn):
        raise ScenarioError("--metric", metric, f"one of {list(metric_columns(scn))}")
    fixed = dict(parse_set(t, scn) for t in args.set)
    rack = None
    own = stepper_of(scn)
    if own is not None and own.table and getattr(args, "config", None):
        rack = own.read_table(args.config)  # the base of its runs (the rack's [rack])
    return SweepSpec(
        scn, config_to_dict(cfg), fixed=fixed,
        grid=tuple(parse_grid(t, scn) for t in args.grid),
        vary=tuple(parse_vary(t, scn) for t in args.vary),
        mc=1 if args.mc is None else args.mc, seed=args.seed,
        reference=not args.no_reference,
        reference_timestep_s=args.reference_timestep, metric=metric or "", rack=rack)


def outputs(args) -> list:
    """The sweep's folder and what it writes there (the study: one sweep per case)."""
    from adcs_mj.cli._outputs import dir_output

    if args.study is not None:
        return [dir_output("--out", args.out, "study.json", "study.csv", "vibration/",
                           "seek/")]
    return [dir_output("--out", args.out, "table.csv", "table.npz", "sweep.json", "plots/",
                       "chunks/")]


def _on_sigterm(signum, frame):
    # a terminated sweep stops like an interrupted one: pending chunks are cancelled,
    # the finished ones are already on disk, workers are shut down
    raise KeyboardInterrupt


def run(args, cfg: DriveConfig) -> dict:
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
        try:
            return _run(args, cfg)
        finally:
            signal.signal(signal.SIGTERM, previous)
    return _run(args, cfg)


def _check_plain_options(args) -> None:
    """The sweep's own numbers, before anything is planned or written."""
    for flag, value, low in (("--retries", args.retries, 0), ("--workers", args.workers, 1),
                             ("--chunk-size", args.chunk_size, 1), ("--mc", args.mc, 1)):
        if value is not None and value < low:
            raise OptionError(flag, value, f"an integer >= {low}")
    ref = args.reference_timestep
    if ref is not None and not (math.isfinite(ref) and ref > 0):
        raise OptionError("--reference-timestep", ref, "a physics timestep > 0 s")
    if args.no_reference and ref is not None:
        raise OptionError("--reference-timestep", ref, "nothing with --no-reference "
                          "(there are no runs without ADCS)")


def _check_budget(args, spec, rows) -> None:
    """Refuse a sweep whose chunks cannot fit in memory; announce a long one."""
    from adcs_mj.budget import check_runs
    from adcs_mj.config import with_overrides
    from adcs_mj.scale.spec import build_scenario, row_settings, stepper_of

    base = spec.base_config()
    longest, rate, samples, seen, most = 0.0, base.servo.sample_rate_hz, 0.0, {}, 1
    for row in rows:
        cfg_over, opts, _, _ = row_settings(spec, row)
        key = json.dumps([cfg_over, opts], sort_keys=True, default=str)
        if key not in seen:
            cfg = with_overrides(base, cfg_over) if cfg_over else base
            seen[key] = (build_scenario(spec.scenario, opts, cfg).duration_s,
                         cfg.servo.sample_rate_hz)
        dur, fs = seen[key]
        n = 1
        own = stepper_of(spec.scenario)
        if own is not None:  # a rack row is N drives in one world, rows one by one
            n = own.drives(spec, opts)
            most = max(most, n)
        samples += dur * fs * n
        if dur * fs > longest * rate:
            longest, rate = dur, fs
    runs = len(rows) * (2 if spec.reference else 1)
    chunk = args.chunk_size or min(64, max(1, len(rows)))
    own = stepper_of(spec.scenario)
    if own is not None:
        chunk = most  # in memory at once: one row's drives
    workers = args.workers or (os.cpu_count() or 1)
    # a rack's samples above count each drive: its own cost per drive-sample
    cost = None if own is None else own.us_per_drive_sample
    # the option that sets the longest row's length, as the user gave it
    grid = dict(spec.grid)
    if "duration" in grid:
        option, value = "--grid duration", max(float(v) for v in grid["duration"])
    elif "duration" in dict(spec.vary):
        option, value = "--vary duration", longest
    elif "duration" in spec.fixed:
        option, value = "--set duration", spec.fixed["duration"]
    else:
        option, value = "--scenario", spec.scenario
    check_runs(NAME, option, value, longest, rate, length_option="duration",
               rate_option="servo.sample_rate_hz",
               runs=max(1, round(runs * samples / max(1.0, len(rows) * longest * rate))),
               at_once=chunk, batched=True, workers=min(workers, max(1, len(rows))),
               cost_us=cost, quiet=args.quiet)


def _run(args, cfg: DriveConfig) -> dict:
    from adcs_mj.scale.executors import make_executor
    from adcs_mj.scale.sweep import Sweep, study_tolerances

    _check_plain_options(args)
    if args.study is not None:
        for opt, val in (("--scenario", args.scenario), ("--grid", args.grid),
                         ("--vary", args.vary), ("--set", args.set),
                         ("--metric", args.metric)):
            if val:
                raise ScenarioError(opt, val, f"nothing with --study {args.study} "
                                    "(the study fixes its own cases and distributions)")
        mc = 1000 if args.mc is None else args.mc
        if mc < 1:
            raise ScenarioError("--mc", mc, "a whole number of drives >= 1")
        from adcs_mj.scale.spec import _check_rows

        _check_rows(1, mc)  # the drives are drawn before any runs
        if args.seed < 0:
            raise ScenarioError("--seed", args.seed, "an integer >= 0")
        executor = make_executor(args.executor, workers=args.workers, dask=args.dask)
        try:
            return study_tolerances(cfg, mc=mc, seed=args.seed, out_dir=args.out,
                                    executor=executor, chunk_size=args.chunk_size,
                                    retries=args.retries, restart=args.restart,
                                    resume=args.resume, threshold=args.threshold,
                                    quiet=args.quiet)
        finally:
            executor.close()
    if args.threshold is not None:
        raise ScenarioError("--threshold", args.threshold, "only with --study")
    spec = build_spec(args, cfg)
    from adcs_mj.scale.spec import plan_rows, validate_rows

    rows = plan_rows(spec)
    try:
        validate_rows(spec, rows)  # bad values fail before any worker starts
    except ConfigError as exc:
        if exc.field == "simulation.timestep_s" and args.reference_timestep is not None \
                and exc.value == args.reference_timestep:  # name the flag the user gave
            raise OptionError("--reference-timestep", exc.value, exc.allowed) from None
        raise
    _check_budget(args, spec, rows)
    executor = make_executor(args.executor, workers=args.workers, dask=args.dask)
    try:
        return Sweep(spec, args.out, executor=executor, chunk_size=args.chunk_size,
                     retries=args.retries, restart=args.restart, resume=args.resume,
                     plots=not args.no_plots, quiet=args.quiet).run()
    finally:
        executor.close()


def exit_status(rec: dict) -> int:
    """1 if any chunk failed on every attempt, else 0."""
    if "study" in rec:
        return int(any(c["failed_chunks"] for c in rec["cases"].values()))
    return int(bool(rec["failed_chunks"]))


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _fmt(q: dict) -> str:
    if not q:
        return "-"
    return (f"min {q['min']:.3g}, 5 % {q['p05']:.3g}, median {q['median']:.3g}, "
            f"95 % {q['p95']:.3g}, max {q['max']:.3g}")


def _failed_lines(failed: list) -> list[str]:
    return [f"  FAILED rows {f['rows'][0]}-{f['rows'][1]} after {f['attempts']} attempts: "
            f"{f['error']}\n    parameters: {f['params']}" for f in failed]


def summary(rec: dict) -> str:
    if "study" in rec:
        lines = [f"tolerance study: {rec['drives']} drives (seed {rec['seed']}), "
                 f"pass = improvement >= {rec['threshold']:g}x, {rec['wall_s']:.1f} s"]
        for name, c in rec["cases"].items():
            lines.append(f"  {name}: yield {_pct(rec['yield'][name])}; improvement "
                         f"{_fmt(c['improvement'])}")
            lines += _failed_lines(c["failed_chunks"])
        lines.append(f"  both cases: yield {_pct(rec['yield']['both'])}")
        for k, v in rec.get("reference_timestep_check", {}).items():
            lines.append(f"  reference runs at {rec['settings']['reference_timestep_s']:g} s "
                         f"({k}): error without ADCS within {v['max_rel_change']:.2g} "
                         f"relative of the {rec['settings']['timestep_s']:g} s runs")
        return "\n".join(lines)
    unit = "racks" if rec["scenario"] == "rack" else "drives"  # a rack row: N drives
    lines = [f"sweep {rec['scenario']}: {rec['rows']} {unit}, {rec['ok']} ok, "
             f"{rec['diverged']} diverged, {rec['failed']} failed; {rec['chunks_run']} "
             f"chunks run, {rec['chunks_reused']} reused; {rec['wall_s']:.1f} s",
             f"  error with ADCS ({rec['metric']}): {_fmt(rec['error_with'])}"]
    if "improvement" in rec:
        lines.append(f"  improvement: {_fmt(rec['improvement'])}")
        lines.append("  yield: " + ", ".join(f">= {k} {_pct(v)}"
                                             for k, v in rec["yield"].items()))
    lines += _failed_lines(rec["failed_chunks"])
    lines.append(f"  wrote {rec['files']['table_csv']}, {rec['files']['table_npz']}, "
                 f"{len(rec['files'].get('plots', []))} plots")
    return "\n".join(lines)
