"""``adcs-mj simulate SCENARIO``: one MuJoCo simulation with the digital servo and ADCS."""

from __future__ import annotations

import argparse
import dataclasses

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ConfigError, ScenarioError
from adcs_mj.simulation import scenarios

NAME = "simulate"
HELP = "run one MuJoCo simulation (servo + ADCS) of a disturbance scenario"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "add_sim_options",
           "config_for_run", "parse_point"]


def parse_point(text: str) -> tuple[float, float]:
    """Parse ``"X,Y"`` (metres) for ``--at``."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--at = {text!r} is not allowed: expected X,Y in metres, e.g. 0.05,0") from None
    return x, y


def parse_vibration(text: str) -> tuple[str, float, float]:
    """Parse ``"AXIS,HZ,AMP"`` for ``seek --vibration``."""
    parts = text.split(",")
    try:
        axis, freq, amp = parts[0].strip(), float(parts[1]), float(parts[2])
        if len(parts) != 3:
            raise ValueError
    except (ValueError, IndexError):
        raise argparse.ArgumentTypeError(
            f"--vibration = {text!r} is not allowed: expected AXIS,HZ,AMP, e.g. x,80,0.5"
        ) from None
    return axis, freq, amp


def add_sim_options(p: argparse.ArgumentParser, *, suppress: bool = False) -> None:
    """Options every simulation takes (also used by ``render`` and ``seek-stats``)."""
    dflt = (lambda v: argparse.SUPPRESS) if suppress else (lambda v: v)
    p.add_argument("--gain", default=dflt("opt"), metavar="{0,opt,FLOAT}",
                   help="ADCS gain L (opt = L_opt of the configured drive)")
    p.add_argument("--filter", default=dflt(None), choices=["none", "lp200", "lp400"],
                   help="ADCS sensor filter (default: the configuration's sensor.filter)")
    p.add_argument("--sample-rate", type=float, default=dflt(None), metavar="HZ",
                   help="servo sample rate, Hz (default 20000)")
    p.add_argument("--timestep", type=float, default=dflt(None), metavar="S",
                   help="physics timestep, s (default 1e-5)")
    p.add_argument("--duration", type=float, default=dflt(None), metavar="S",
                   help="simulated time, s (default: chosen per scenario)")
    p.add_argument("--seed", type=int, default=dflt(0), metavar="N", help="random seed")
    p.add_argument("--settle-tracks", type=float, default=dflt(0.1), metavar="TRACKS",
                   help="settle band for settle_ms")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_sim_options(p)
    p.add_argument("--out", default=argparse.SUPPRESS, metavar="FILE.npz",
                   help="save signals, configuration, seed and versions (.npz, or .csv)")
    p.add_argument("--render", default=argparse.SUPPRESS, metavar="FILE.mp4",
                   help="also render a video of the run")
    sub = p.add_subparsers(dest="scenario", metavar="SCENARIO", parser_class=type(p))
    sub.required = True

    def scenario_parser(name, help_):
        sp = sub.add_parser(name, help=help_, description=help_)
        # the common options may also follow the scenario name
        sp.add_argument("--config", default=argparse.SUPPRESS, metavar="FILE.toml")
        sp.add_argument("--json", action="store_true", default=argparse.SUPPRESS)
        sp.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS)
        sp.add_argument("--out", default=argparse.SUPPRESS, metavar="FILE.npz")
        sp.add_argument("--render", default=argparse.SUPPRESS, metavar="FILE.mp4")
        add_sim_options(sp, suppress=True)
        return sp

    axes = list(scenarios.AXES)
    sp = scenario_parser("vibration", "sinusoidal frame acceleration (steady-state metrics)")
    sp.add_argument("--axis", choices=axes, default="x")
    sp.add_argument("--freq", type=float, default=80.0, metavar="HZ")
    sp.add_argument("--amp", type=float, default=0.5, metavar="A",
                    help="amplitude: g for x/y, rad/s^2 for theta")
    sp = scenario_parser("shock", "half-sine frame acceleration pulse")
    sp.add_argument("--axis", choices=axes, default="x")
    sp.add_argument("--amp", type=float, default=5.0, metavar="A",
                    help="peak: g for x/y, rad/s^2 for theta")
    sp.add_argument("--duration-ms", type=float, default=2.0, metavar="T")
    sp = scenario_parser("seek", "servo seek from rest on track 0")
    sp.add_argument("--tracks", type=float, default=1300.0, metavar="N")
    sp.add_argument("--frame", choices=["rigid", "mounted"], default="rigid")
    sp.add_argument("--vibration", type=parse_vibration, default=None, metavar="AXIS,HZ,AMP",
                    help="seek during a sinusoidal frame vibration (amp in g, or rad/s^2 "
                         "for theta), e.g. x,80,0.5; the frame is then mounted")
    sp = scenario_parser("impulse", "hammer impulse on the HDA")
    sp.add_argument("--axis", choices=axes, default="theta")
    sp.add_argument("--amp", type=float, default=1e-4, metavar="J",
                    help="impulse: N s for x/y, N m s for theta")
    sp.add_argument("--at", type=parse_point, default=(0.0, 0.0), metavar="X,Y",
                    help="point of application on the HDA, m from the mount centre")
    sp.add_argument("--contact-ms", type=float, default=scenarios.HAMMER_CONTACT_MS,
                    metavar="T",
                    help="hammer contact time, ms: a half-sine force pulse of that length "
                         f"(default {scenarios.HAMMER_CONTACT_MS:g}: a hard-tipped hammer on "
                         "the aluminium casting; at least 2 servo periods); 0 = the ideal "
                         "impulse, a velocity jump the accelerometers never see")
    sp = scenario_parser("windup", "open-loop idealised bang-bang seek current")
    sp.add_argument("--seek-ms", type=float, default=14.0, metavar="T")
    sp.add_argument("--amp", type=float, default=1.0, metavar="A", help="current amplitude, A")


def config_for_run(cfg: DriveConfig, args) -> DriveConfig:
    """Apply ``--sample-rate``/``--timestep`` to the configuration, naming the option on error."""
    over = {}
    if getattr(args, "sample_rate", None) is not None:
        over["servo.sample_rate_hz"] = args.sample_rate
    if getattr(args, "timestep", None) is not None:
        over["simulation.timestep_s"] = args.timestep
    try:
        return with_overrides(cfg, over) if over else cfg
    except ConfigError as exc:
        option = {"servo.sample_rate_hz": "--sample-rate",
                  "simulation.timestep_s": "--timestep"}.get(exc.field, exc.field)
        raise ScenarioError(option, exc.value, exc.allowed) from None


def build_scenario(args, cfg: DriveConfig) -> scenarios.Scenario:
    """The scenario described by the parsed command line."""
    dur = getattr(args, "duration", None)
    name = args.scenario
    if name == "vibration":
        scn = scenarios.vibration(args.axis, args.freq, args.amp, duration_s=dur,
                                  max_freq_hz=0.5 * cfg.servo.sample_rate_hz)
    elif name == "shock":
        scn = scenarios.shock(args.axis, args.amp, args.duration_ms, duration_s=dur)
    elif name == "seek":
        scn = scenarios.seek(args.tracks, frame=args.frame, duration_s=dur,
                             settle_tracks=args.settle_tracks)
        if args.vibration is not None:
            axis, freq, amp = args.vibration
            vib = scenarios.vibration(axis, freq, amp, duration_s=scn.duration_s,
                                      max_freq_hz=0.5 * cfg.servo.sample_rate_hz)
            # the seek's metrics (arrival, settle) stay those of the whole run
            scn = dataclasses.replace(scenarios.compose(scn, vib), steady_from_s=None)
    elif name == "impulse":
        scn = scenarios.impulse(args.axis, args.amp, at_m=args.at, contact_ms=args.contact_ms,
                                **({"duration_s": dur} if dur else {}))
    else:
        scn = scenarios.windup(args.seek_ms, amp_a=args.amp, duration_s=dur)
    return scn


def run(args, cfg: DriveConfig) -> dict:
    from adcs_mj.simulation.simulator import Simulator

    cfg = config_for_run(cfg, args)
    scn = build_scenario(args, cfg)
    filt = args.filter or cfg.sensor.filter
    out = getattr(args, "out", None)
    render = getattr(args, "render", None)
    if out is not None and not out.endswith((".npz", ".csv")):
        raise ScenarioError("--out", out, "a file name ending in .npz or .csv")
    if render is not None and not render.endswith(".mp4"):
        raise ScenarioError("--render", render, "a file name ending in .mp4")
    sim = Simulator(cfg, scn, gain=args.gain, filter=filt, seed=args.seed, quiet=args.quiet)
    res = sim.run()
    rec = res.record()
    if out is not None:
        path = res.save_csv(out) if out.endswith(".csv") else res.save_npz(out)
        rec["out"] = str(path)
    if render is not None:
        from adcs_mj.viz.video import render_result

        rec["render"] = str(render_result(res, render, quiet=args.quiet))
    return rec


def _fmt(v, unit="", digits=4):
    return "-" if v is None else f"{v:.{digits}g}{unit}"


def summary(rec: dict) -> str:
    if rec["controller"] == "open-loop current":
        how = "open-loop current (no servo)"
    else:
        how = f"{rec['controller']}  L = {rec['gain']:.4g}  filter {rec['filter']}"
    lines = [f"scenario {rec['scenario']}  {how}  {rec['sample_rate_hz']:g} Hz servo, "
             f"{rec['duration_s'] * 1e3:.1f} ms simulated",
             f"  PES peak {_fmt(rec['pes_peak_tracks'], ' tracks')}, "
             f"rms {_fmt(rec['pes_rms_tracks'], ' tracks')}",
             f"  HDA angle peak {_fmt(rec['hda_theta_peak_rad'], ' rad')}"]
    if "arrival_ms" in rec:
        lines.append(f"  arrival {_fmt(rec['arrival_ms'], ' ms')}, settle "
                     f"{_fmt(rec['settle_ms'], ' ms')}, peak after arrival "
                     f"{_fmt(rec['pes_peak_after_arrival_tracks'], ' tracks')}")
    for key in ("out", "render"):
        if key in rec:
            lines.append(f"  wrote {rec[key]}")
    return "\n".join(lines)
