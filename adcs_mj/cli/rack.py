"""``adcs-mj rack``: N drives in one enclosure, neighbours' seeks as rotational vibration.

Every drive's servo and ADCS run in one MuJoCo world (:mod:`adcs_mj.simulation.rack`);
the same workload is run again with the cage rigid (each drive alone), so the penalty
of the enclosure is explicit. ``--validate`` adds the rack's checks against the
analytic model (:mod:`adcs_mj.validation.rack`).
"""

from __future__ import annotations

from dataclasses import replace

from adcs_mj.cli._rack_options import add_workload_arguments
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.physics.rack import load_rack, rack_to_dict

NAME = "rack"
HELP = "a rack of drives in one MuJoCo world: neighbours' seeks as rotational vibration"

__all__ = ["NAME", "HELP", "add_arguments", "load_config", "outputs", "run", "summary",
           "exit_status"]


def load_config(path) -> DriveConfig:
    """The drive of a rack file (its ``[rack]`` table is read again by :func:`run`)."""
    return load_rack(path)[0]


def add_arguments(p) -> None:
    from adcs_mj.simulation.rack import WRITE_FAULT_TRACKS

    add_workload_arguments(p)
    p.add_argument("--duration", type=float, default=0.5, metavar="S", help="simulated time, s")
    p.add_argument("--seed", type=int, default=0, metavar="N")
    p.add_argument("--gain", default="opt", metavar="{opt,FLOAT}",
                   help="ADCS gain of every drive (0: no ADCS)")
    p.add_argument("--filter", default=None, choices=["none", "lp200", "lp400"])
    p.add_argument("--write-fault", type=float, default=WRITE_FAULT_TRACKS, metavar="TRACKS",
                   help="write-fault threshold of offtrack_fraction, tracks")
    p.add_argument("--no-alone", action="store_true",
                   help="skip the comparison run with each drive alone (rigid cage)")
    p.add_argument("--validate", action="store_true",
                   help="also check the rack's modes and FRF against the analytic model")
    p.add_argument("--out", default=None, metavar="FILE.npz",
                   help="save every drive's signals (drive i's keys prefixed d{i}_)")
    p.add_argument("--render", default=None, metavar="FILE.mp4",
                   help="also render the rack without ADCS | at --gain (L_opt if --gain 0) "
                        "side by side (as 'render rack')")
    p.add_argument("--render-size", default="640x360", metavar="WxH",
                   help="--render: frame size, even pixels (default 640x360)")
    p.add_argument("--render-fps", type=float, default=30.0, metavar="FPS",
                   help="--render: frames per second (default 30; the run plays in 2.4-6 s)")


def outputs(args) -> list:
    """``--out`` (the signals) and ``--render`` (a video and its ``.json`` sidecar)."""
    from adcs_mj.cli._outputs import file_output

    if args.out is not None and not args.out.endswith(".npz"):
        raise ScenarioError("--out", args.out, "a file name ending in .npz")
    if args.render is not None and not args.render.lower().endswith(".mp4"):
        raise ScenarioError("--render", args.render, "a file name ending in .mp4")
    return ([file_output("--out", args.out)] if args.out is not None else []) + \
        ([file_output("--render", args.render, ".json")] if args.render is not None else [])


def _drive_record(m: dict, alone: dict | None) -> dict:
    out = {k: v for k, v in m.items() if k != "res"}
    if alone is not None:
        out["alone"] = {k: v for k, v in alone.items() if k != "res"}
    return out


def run(args, cfg: DriveConfig) -> dict:
    import numpy as np

    from adcs_mj.simulation.rack import (
        check_rack_memory,
        rack_gain,
        rack_metrics,
        run_rack,
        workload_targets,
    )

    _, rack = load_rack(args.config)
    if args.drives is not None and args.drives != rack.drives:
        from adcs_mj.cli._flags import config_in_flag_terms

        # the default layout for that many; a refusal names --drives, which set it
        rack = config_in_flag_terms(lambda: rack.with_drives(args.drives),
                                    {"rack.drives": args.drives})
    if args.cage is not None:
        rack = replace(rack, cage=args.cage)
    _check_options(args)
    if not 0 <= args.victim < rack.drives:  # also with random-seeks (it has no victim)
        raise ScenarioError("--victim", args.victim, f"a drive index from 0 to {rack.drives - 1}")
    gain_l = rack_gain(cfg, args.gain)
    render_size = _render_size(args) if args.render else None
    n_runs = 1 if args.no_alone or rack.cage == "rigid" else 2
    # held at once: the run and its alone (or its video's other) run, N drives each
    check_rack_memory(rack.drives, args.duration, cfg.servo.sample_rate_hz,
                      held=2 if n_runs == 2 or args.render else 1)
    sched = workload_targets(args.workload, rack.drives, seek_rate_hz=args.seek_rate,
                             max_tracks=args.max_tracks, duration_s=args.duration,
                             sample_rate_hz=cfg.servo.sample_rate_hz, seed=args.seed,
                             victim=args.victim)

    from adcs_mj.progress import Progress

    n_samples = int(round(args.duration * cfg.servo.sample_rate_hz))
    progress = Progress("rack", total=n_runs * n_samples, quiet=args.quiet,
                        min_interval_s=2.0)

    def metrics(r):
        res = run_rack(cfg, r, duration_s=args.duration, targets=sched, gain=args.gain,
                       filter=args.filter, seed=args.seed, progress=progress)
        return res, [rack_metrics(x, s, write_fault_tracks=args.write_fault)
                     for x, s in zip(res, sched, strict=True)]

    res, drives = metrics(rack)
    alone = None
    if n_runs == 2:
        alone = metrics(replace(rack, cage="rigid"))[1]
    progress.finish()
    recs = [_drive_record(m, None if alone is None else alone[i]) for i, m in enumerate(drives)]
    out = {
        "drives": recs,
        "rack": rack_to_dict(rack),
        "workload": args.workload, "seek_rate_hz": args.seek_rate,
        "max_tracks": args.max_tracks, "duration_s": args.duration, "seed": args.seed,
        "gain": args.gain, "gain_L": gain_l, "filter": args.filter or cfg.sensor.filter,
        "write_fault_tracks": args.write_fault,
        "cage": {"angacc_peak_rad_s2": max(m.get("cage_angacc_peak_rad_s2", 0.0)
                                           for m in drives),
                 "acc_peak_g": max(m.get("cage_acc_peak_g", 0.0) for m in drives)},
    }
    if args.workload != "random-seeks":
        out["victim"] = dict(recs[args.victim], index=args.victim)
    if args.validate:
        from adcs_mj.validation.rack import validate_rack

        out["validation"] = validate_rack(rack, cfg)
    from adcs_mj.config import config_to_dict
    from adcs_mj.provenance import package_versions

    # what made these numbers, as every command records it (simulate's record, sweep.json)
    out["config"] = config_to_dict(cfg)
    out["versions"] = package_versions()
    if args.out:
        import json

        from adcs_mj.jsonio import to_jsonable
        from adcs_mj.simulation.results import atomic_write

        arrays = {f"d{i}_{k}": np.asarray(v) for i, r in enumerate(res)
                  for k, v in r.signals.items()}
        meta = json.dumps(to_jsonable(dict(out, out=args.out)))

        def write(tmp):  # atomically: an interrupted save leaves no partial file
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, metadata=np.array(meta), **arrays)

        atomic_write(args.out, write)
        out["out"] = args.out
    if args.render:
        out["render"] = _render(args, cfg, rack, sched, res, render_size)
    return out


def _check_options(args) -> None:
    """The run's numbers that no library call checks before the simulation."""
    import math

    if not (math.isfinite(args.duration) and args.duration > 0):
        raise ScenarioError("--duration", args.duration, "a finite simulated time > 0 s")
    if not (math.isfinite(args.write_fault) and args.write_fault > 0):
        raise ScenarioError("--write-fault", args.write_fault, "a finite threshold > 0 tracks")


def _render_size(args) -> tuple[int, int]:
    """``--render-size`` and ``--render-fps``, checked before any simulation."""
    from adcs_mj.viz.plan import _check_size, _check_timing

    try:  # an OptionError of the size is a ValueError too
        width, height = (int(v) for v in args.render_size.lower().split("x"))
        _check_size(width, height)
    except ValueError:
        raise ScenarioError("--render-size", args.render_size,
                            "WIDTHxHEIGHT in even pixels, width >= 64 and height >= 150 "
                            "(each at most 8192), e.g. 640x360") from None
    try:
        _check_timing(args.render_fps, None)
    except ValueError as exc:
        raise ScenarioError("--render-fps", args.render_fps, exc.allowed) from None
    return width, height


def _render(args, cfg, rack, sched, res, size) -> dict:
    """The video of ``--render``: without ADCS | the run's gain (L_opt if it is 0)."""
    from types import SimpleNamespace

    from adcs_mj.cli.render import run_rack_video
    from adcs_mj.simulation.rack import rack_gain, run_rack

    def again(gain):
        return run_rack(cfg, rack, duration_s=args.duration, targets=sched, gain=gain,
                        filter=args.filter, seed=args.seed)

    width, height = size
    off = rack_gain(cfg, args.gain) == 0.0
    runs = [res, again("opt")] if off else [again(0.0), res]
    video_args = SimpleNamespace(
        config=args.config, drives=rack.drives, cage=rack.cage, duration=args.duration,
        workload=args.workload, victim=args.victim if args.workload != "random-seeks" else 0,
        seek_rate=args.seek_rate, max_tracks=args.max_tracks,
        gain="opt" if off else args.gain, filter=args.filter, seed=args.seed,
        write_fault=args.write_fault, exaggerate=None, head_exaggerate=None,
        cage_exaggerate=None, slowmo=None, width=width, height=height, fps=args.render_fps,
        out=args.render, quiet=args.quiet)
    rec = run_rack_video(video_args, cfg, runs=runs)
    return {k: rec[k] for k in ("out", "frames", "fps", "width", "height", "slowmo",
                                "cage_exaggerate", "exaggerate", "head_exaggerate")}


def exit_status(rec: dict) -> int:
    val = rec.get("validation")
    return 0 if val is None or val["pass"] else 1


def _fmt(v, spec=".4g") -> str:
    return "-" if v is None else format(v, spec)


def summary(rec: dict) -> str:
    r = rec["rack"]
    lines = [f"rack: {r['drives']} drives, cage {r['cage']}, HDA mounts {r['hda_mounting']}, "
             f"{rec['workload']} at {rec['seek_rate_hz']:g} Hz, {rec['duration_s']:g} s, "
             f"gain {rec['gain']}, seed {rec['seed']}",
             "drive  PES sigma  3 sigma  offtrack  seeks done/cmd  settle ms  latency ms"
             "  cage rad/s^2  (alone: sigma, seeks)"]
    for i, d in enumerate(rec["drives"]):
        a = d.get("alone")
        alone = "" if a is None else f"  ({_fmt(a['pes_sigma_tracks'])}, {a['seeks_completed']})"
        lat = d["mean_latency_s"]
        lines.append(f"{i:5d}  {_fmt(d['pes_sigma_tracks']):>9}  "
                     f"{_fmt(d['pes_3sigma_tracks']):>7}  {_fmt(d['offtrack_fraction'], '.3f'):>8}"
                     f"  {d['seeks_completed']:>5d}/{d['seeks_commanded']:<5d}     "
                     f"{_fmt(d['settle_ms_mean'], '.3f'):>9}  "
                     f"{_fmt(lat if lat is None else 1e3 * lat, '.2f'):>10}  "
                     f"{_fmt(d.get('cage_angacc_peak_rad_s2'), '.3g'):>12}{alone}")
    val = rec.get("validation")
    if val is not None:
        worst = max(m["freq_error"] for m in val["modes"]) if val["modes"] else 0.0
        lines.append(f"validation: {len(val['modes'])} modes, worst frequency error "
                     f"{worst:.2e} ({'pass' if val['modes_pass'] else 'FAIL'})")
        if val["frf"]:
            f = val["frf"]
            lines.append(f"  FRF coil {f['source']} -> PES {f['victim']}, 10-1000 Hz: "
                         f"{f['max_db_error']:.2e} dB, {f['max_deg_error']:.2e} deg "
                         f"({'pass' if val['frf_pass'] else 'FAIL'})")
    return "\n".join(lines)
