"""``adcs-mj render WHAT``: headless videos of the drive (H.264 MP4).

- ``windup``: a servo seek of ``--tracks`` tracks, the HDA winding up on its mounts as
  the heads arrive; ``--compare`` shows it without ADCS (L = 0) and with ADCS side by
  side, at the same simulated time.
- ``vibration``: sinusoidal frame vibration while the heads follow a track; with
  ``--compare`` likewise without and with ADCS.
- ``rack``: a rack of ``--drives`` drives on one cage (``adcs-mj rack``), its
  neighbours seeking while the victim track-follows, always without | with ADCS side by
  side, the victim's heads marked and its PES in the strip.

The motions are exaggerated and slowed down by the factors printed on every frame
(see :mod:`adcs_mj.viz.video`).
"""

from __future__ import annotations

import math
import time

from adcs_mj.cli.simulate import config_for_run
from adcs_mj.config import DriveConfig
from adcs_mj.errors import OptionError
from adcs_mj.simulation.scenarios import check_for_drive as scenarios_check

NAME = "render"
HELP = ("headless video of a seek's wind-up, a vibration or a rack of drives, optionally "
        "without | with ADCS")

__all__ = ["NAME", "HELP", "WHAT", "add_arguments", "load_config", "load_run_config", "run",
           "summary", "outputs"]


def load_config(path, overrides=None) -> DriveConfig:
    """The drive of ``--config``; a rack file's ``[rack]`` table is read again for ``rack``."""
    from adcs_mj.cli.sweep import load_config as load

    return load(path, overrides)


def load_run_config(args) -> DriveConfig:
    """``--config`` checked together with ``--sample-rate``/``--timestep`` (the CLI's hook)."""
    from adcs_mj.cli.simulate import load_run_config as load_with_flags

    return load_with_flags(args, load=load_config)

#: What ``render`` can show.
WHAT = ("windup", "vibration", "rack")


def add_arguments(p) -> None:
    p.add_argument("what", choices=list(WHAT), metavar="WHAT",
                   help=f"what to show: {', '.join(WHAT)}")
    p.add_argument("--out", required=True, metavar="FILE.mp4", help="the video to write")
    p.add_argument("--compare", action="store_true",
                   help="side by side: without ADCS (L = 0) | with ADCS (L = --gain)")
    p.add_argument("--tracks", type=float, default=400.0, metavar="N",
                   help="windup: seek length, tracks (default 400)")
    p.add_argument("--frame", choices=["rigid", "mounted"], default="rigid",
                   help="windup: frame bolted to a plate (default) or on its joints")
    p.add_argument("--axis", choices=["x", "y", "theta"], default="x",
                   help="vibration: axis of the frame acceleration")
    p.add_argument("--freq", type=float, default=80.0, metavar="HZ",
                   help="vibration: frequency, Hz (default 80)")
    p.add_argument("--amp", type=float, default=0.5, metavar="A",
                   help="vibration: amplitude, g for x/y, rad/s^2 for theta (default 0.5)")
    p.add_argument("--gain", default="opt", metavar="{opt,FLOAT}",
                   help="ADCS gain L of the (second) run (default opt = L_opt)")
    p.add_argument("--filter", default=None, choices=["none", "lp200", "lp400"],
                   help="ADCS sensor filter (default: the configuration's)")
    p.add_argument("--slowmo", type=float, default=None, metavar="K",
                   help="slow-motion factor (default: the run plays in 2.4-6 s)")
    p.add_argument("--exaggerate", type=float, default=None, metavar="G",
                   help="factor on the HDA's motion relative to the frame (default automatic)")
    p.add_argument("--head-exaggerate", type=float, default=None, metavar="A",
                   help="factor on the heads' offset from the track (default automatic)")
    p.add_argument("--width", type=int, default=640, metavar="W", help="pixels (even)")
    p.add_argument("--height", type=int, default=480, metavar="H", help="pixels (even)")
    p.add_argument("--fps", type=float, default=30.0, metavar="FPS")
    p.add_argument("--camera", default="auto",
                   help="auto (framing the drive) or a camera of scene.xml: top, "
                        "perspective, closeup")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated time, s (default: chosen per scenario; rack 0.1)")
    from adcs_mj.cli._rack_options import add_workload_arguments
    from adcs_mj.simulation.rack import WRITE_FAULT_TRACKS

    add_workload_arguments(p, prefix="rack: ",
                           victim_help="the drive whose heads and PES are shown")
    p.add_argument("--write-fault", type=float, default=WRITE_FAULT_TRACKS, metavar="TRACKS",
                   help="rack: the victim's heads turn red beyond it")
    p.add_argument("--cage-exaggerate", type=float, default=None, metavar="C",
                   help="rack: factor on the cage's motion (default automatic)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed")
    p.add_argument("--sample-rate", type=float, default=None, metavar="HZ",
                   help="servo sample rate, Hz")
    p.add_argument("--timestep", type=float, default=None, metavar="S",
                   help="physics timestep, s")
    p.add_argument("--fault", action="append", default=None,
                   metavar="KIND:SENSOR@START[-END][,PARAM=VALUE]",
                   help="an accelerometer fault (repeatable, docs/faults.md); the PES strip "
                        "marks its start and, with --supervisor on, the feed's state")
    p.add_argument("--supervisor", choices=["off", "on"], default=None,
                   help="the ADCS supervisor (default: the configuration's adcs.supervisor)")


def _scenario(args, cfg: DriveConfig):
    from adcs_mj.simulation import scenarios

    if args.what == "windup":
        return scenarios.seek(args.tracks, frame=args.frame, duration_s=args.duration)
    return scenarios.vibration(args.axis, args.freq, args.amp, duration_s=args.duration,
                               max_freq_hz=0.5 * cfg.servo.sample_rate_hz)


def outputs(args) -> list:
    """The video and its ``.json`` sidecar."""
    from adcs_mj.cli._outputs import file_output

    if not args.out.lower().endswith(".mp4"):
        raise OptionError("--out", args.out, "a file name ending in .mp4")
    return [file_output("--out", args.out, ".json")]


def rack_of(args):
    """The rack of ``--config`` (``[rack]``), with ``--drives`` and ``--cage`` applied."""
    from dataclasses import replace

    from adcs_mj.physics.rack import load_rack

    rack = load_rack(args.config)[1]
    if args.drives is not None and args.drives != rack.drives:
        from adcs_mj.cli._flags import config_in_flag_terms

        # the default layout for that many; a refusal names --drives, which set it
        rack = config_in_flag_terms(lambda: rack.with_drives(args.drives),
                                    {"rack.drives": args.drives})
    if args.cage is not None:
        rack = replace(rack, cage=args.cage)
    return rack


def run_rack_video(args, cfg: DriveConfig, *, runs=None) -> dict:
    """``render rack`` (and ``rack --render``): the record of the rack's video."""
    from adcs_mj.studies.videos import render_rack
    from adcs_mj.viz.gl import select_backend

    wall0 = time.perf_counter()
    rack = rack_of(args)
    duration = 0.1 if args.duration is None else args.duration
    if not (math.isfinite(duration) and duration > 0):
        raise OptionError("--duration", duration, "a finite simulated time > 0 s")
    if not (math.isfinite(args.write_fault) and args.write_fault > 0):
        raise OptionError("--write-fault", args.write_fault, "a finite threshold > 0 tracks")
    if args.seed < 0:
        raise OptionError("--seed", args.seed, "an integer >= 0")
    if not 0 <= args.victim < rack.drives:  # shown even when it seeks (random-seeks)
        raise OptionError("--victim", args.victim, f"a drive index from 0 to {rack.drives - 1}")
    from adcs_mj.simulation.rack import check_rack_memory, rack_gain
    from adcs_mj.viz.plan import _check_size, _check_timing, _is_number

    rack_gain(cfg, args.gain)  # before the panel without ADCS runs
    # the video's own checks, before the two simulations rather than after them
    _check_size(args.width, args.height)
    _check_timing(args.fps, args.slowmo)
    for name in ("exaggerate", "head_exaggerate", "cage_exaggerate"):
        v = getattr(args, name)
        if v is not None and not (_is_number(v) and v >= 1):
            raise OptionError(name, v, "a factor >= 1 (1 = true scale)")

    # both panels' runs are held at once, N drives each
    check_rack_memory(rack.drives, duration, cfg.servo.sample_rate_hz, held=2)
    from adcs_mj.viz.plan import check_video

    check_video("--slowmo", args.slowmo, duration, args.slowmo, args.fps, panels=2,
                length=("--duration", duration))
    backend = select_backend()  # fail early, before simulating, if nothing can render
    path, rec, runs = render_rack(
        cfg, rack, args.out, workload=args.workload, victim=args.victim,
        seek_rate_hz=args.seek_rate, max_tracks=args.max_tracks, duration_s=duration,
        gain=args.gain, filter=args.filter, seed=args.seed,
        write_fault_tracks=args.write_fault, exaggerate=args.exaggerate,
        head_exaggerate=args.head_exaggerate, cage_exaggerate=args.cage_exaggerate,
        slowmo=args.slowmo, width=args.width, height=args.height, fps=args.fps, runs=runs,
        quiet=args.quiet)
    from adcs_mj.simulation.rack import rack_metrics

    panels = []
    for run in runs:
        v = run[args.victim]
        m = rack_metrics(v, (), write_fault_tracks=args.write_fault) \
            if args.workload != "random-seeks" else None
        panels.append({"gain": v.gain, "victim_pes_peak_tracks": float(
            max(abs(v.signals["pes_tracks"]))),
            "victim_pes_sigma_tracks": None if m is None else m["pes_sigma_tracks"]})
    return {"what": "rack", "out": str(path), "compare": True, "backend": backend,
            **rec, "drives": rack.drives, "cage": rack.cage, "workload": args.workload,
            "duration_s": duration, "seed": args.seed, "runs": panels,
            "wall_time_s": time.perf_counter() - wall0}


def run(args, cfg: DriveConfig) -> dict:
    from adcs_mj.cli.simulate import check_budget

    if args.what == "rack":
        return run_rack_video(args, cfg)
    from adcs_mj.studies.videos import render_runs
    from adcs_mj.viz.gl import select_backend

    wall0 = time.perf_counter()
    cfg = config_for_run(cfg, args)
    from adcs_mj.viz.plan import _check_size

    _check_size(args.width, args.height)  # before simulating (it was checked at render)
    scn = scenarios_check(_scenario(args, cfg), cfg)  # what the run would refuse, first
    check_budget(NAME, args, cfg, scn, runs=2 if args.compare else 1)
    from adcs_mj.viz.plan import _check_timing, check_video

    _check_timing(args.fps, args.slowmo)  # the frames are counted before any run
    check_video("--slowmo", args.slowmo, scn.duration_s, args.slowmo, args.fps,
                panels=2 if args.compare else 1, length=("--duration", scn.duration_s))
    filt = args.filter or cfg.sensor.filter
    backend = select_backend()  # fail early, before simulating, if nothing can render
    path, runs, plan = render_runs(
        cfg, scn, args.out, compare=args.compare, gain=args.gain, filter=filt, seed=args.seed,
        slowmo=args.slowmo, exaggerate=args.exaggerate, head_exaggerate=args.head_exaggerate,
        width=args.width, height=args.height, fps=args.fps, camera=args.camera,
        quiet=args.quiet)
    keys = ("pes_peak_tracks", "pes_rms_tracks", "arrival_ms", "settle_ms",
            "pes_peak_after_arrival_tracks", "pes_amplitude_tracks", "hda_theta_peak_rad")
    return {
        "what": args.what,
        "out": str(path),
        "compare": bool(args.compare),
        "backend": backend,
        "width": args.width,
        "height": args.height,
        **plan.record(),
        "filter": filt,
        "scenario_options": scn.options,
        "runs": [{"gain": r.gain, **{k: r.metrics[k] for k in keys if k in r.metrics}}
                 for r in runs],
        "wall_time_s": time.perf_counter() - wall0,
    }


def summary(rec: dict) -> str:
    if rec["what"] == "rack":
        lines = [f"wrote {rec['out']}: {rec['frames']} frames {rec['width']}x{rec['height']} "
                 f"at {rec['fps']:g} fps ({rec['video_s']:.1f} s of video for "
                 f"{rec['span_ms']:.1f} ms simulated), back-end {rec['backend']}",
                 f"  {rec['drives']} drives, cage {rec['cage']}, {rec['workload']}; "
                 f"{rec['factors']}"]
        for r in rec["runs"]:
            sig = r["victim_pes_sigma_tracks"]
            lines.append(f"  L = {r['gain']:.4g}: victim PES peak "
                         f"{r['victim_pes_peak_tracks']:.4g} tracks"
                         + ("" if sig is None else f", sigma {sig:.4g}"))
        lines.append(f"  {rec['wall_time_s']:.1f} s wall time")
        return "\n".join(lines)
    lines = [f"wrote {rec['out']}: {rec['frames']} frames {rec['width']}x{rec['height']} at "
             f"{rec['fps']:g} fps ({rec['video_s']:.1f} s of video for {rec['span_ms']:.1f} ms "
             f"simulated), back-end {rec['backend']}",
             f"  HDA motion x{rec['exaggerate']:g}, head offset from track "
             f"x{rec['head_exaggerate']:g}, slow motion x{rec['slowmo']:g}"]
    for r in rec["runs"]:
        line = f"  L = {r['gain']:.4g}: "
        if "settle_ms" in r:
            peak = r.get("pes_peak_after_arrival_tracks")
            line += "never arrives" if peak is None else f"PES peak after arrival {peak:.4g} tracks"
            line += ", does not settle" if r["settle_ms"] is None else \
                f", settles at {r['settle_ms']:.2f} ms"
        elif "pes_amplitude_tracks" in r:
            line += f"steady PES amplitude {r['pes_amplitude_tracks']:.4g} tracks"
        else:
            line += f"PES peak {r['pes_peak_tracks']:.4g} tracks"
        lines.append(line)
    lines.append(f"  {rec['wall_time_s']:.1f} s wall time")
    return "\n".join(lines)
