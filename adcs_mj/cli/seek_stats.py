"""``adcs-mj seek-stats``: average seek time over a seeded mix, with and without ADCS."""

from __future__ import annotations

# load_run_config: the CLI loads --config with it, checked with --sample-rate/--timestep
from adcs_mj.cli.simulate import config_for_run, load_run_config  # noqa: F401
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError

NAME = "seek-stats"
HELP = "average seek time over a seeded mix of seek lengths, with and without ADCS"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary"]


def _lengths(text: str) -> list[int]:
    try:  # an empty item ("10,,20") is a typo, not a length to drop
        return [int(v) for v in text.split(",")]
    except ValueError:
        raise ScenarioError("--lengths", text,
                            "a comma-separated list of whole track counts") from None


def add_arguments(p) -> None:
    p.add_argument("--lengths", default=None, metavar="N1,N2,...",
                   help="explicit seek lengths, tracks")
    p.add_argument("--mix", type=int, default=None, metavar="N",
                   help="number of random lengths (default 32; not with --lengths)")
    p.add_argument("--max-tracks", type=int, default=2000, metavar="N")
    p.add_argument("--seed", type=int, default=0, metavar="N")
    p.add_argument("--gain", default="opt", metavar="{opt,FLOAT}",
                   help="ADCS gain of the 'with' runs")
    p.add_argument("--filter", default=None, choices=["none", "lp200", "lp400"])
    p.add_argument("--sample-rate", type=float, default=None, metavar="HZ")
    p.add_argument("--timestep", type=float, default=None, metavar="S")
    p.add_argument("--settle-tracks", type=float, default=0.1, metavar="TRACKS")
    from adcs_mj.fault_table import add_fault_arguments

    add_fault_arguments(p)  # each seek of the mix with the faults (docs/faults.md)


def run(args, cfg: DriveConfig) -> dict:
    from adcs_mj.budget import check_runs
    from adcs_mj.simulation.scenarios import ARM_STROKE_RAD, seek
    from adcs_mj.studies.seek_stats import seek_mix, seek_stats

    cfg = config_for_run(cfg, args)
    stroke = ARM_STROKE_RAD * cfg.servo.tracks_per_rad
    if args.lengths is not None and args.mix is not None:
        raise ScenarioError("--mix", args.mix, "nothing with --lengths (the lengths are the "
                            "mix); give one of them")
    if args.lengths is not None and not args.lengths.strip():  # it ran the default mix
        raise ScenarioError("--lengths", args.lengths, "a list of seek lengths N1,N2,... "
                            "(an empty list leaves nothing to average)")
    if args.mix is None:
        args.mix = 32
    if args.lengths:
        lengths = _lengths(args.lengths)
        bad = [n for n in lengths if n == 0 or abs(n) > stroke]
        if bad or not lengths:
            raise ScenarioError("--lengths", args.lengths, "non-zero seek lengths within the "
                                f"arm's stroke, |N| <= {stroke:.0f} tracks")
    else:
        if args.max_tracks > stroke:
            raise ScenarioError("--max-tracks", args.max_tracks,
                                f"a length within the arm's stroke, <= {stroke:.0f} tracks")
        if args.max_tracks < 1 or args.mix < 1:
            raise ScenarioError("--mix" if args.mix < 1 else "--max-tracks",
                                min(args.mix, args.max_tracks), "a whole number >= 1")
    # the longest seek bounds the estimate
    longest = seek(max(map(abs, lengths)) if args.lengths else args.max_tracks).duration_s
    check_runs(NAME, "--lengths" if args.lengths else "--mix",
               args.lengths or args.mix, longest, cfg.servo.sample_rate_hz,
               runs=2 * (len(lengths) if args.lengths else args.mix), quiet=args.quiet)
    if not args.lengths:
        lengths = seek_mix(args.mix, args.max_tracks, args.seed)
    out = seek_stats(cfg, lengths, gain=args.gain, filter=args.filter or cfg.sensor.filter,
                     settle_tracks=args.settle_tracks, quiet=args.quiet)
    out["seed"] = args.seed
    return out


def summary(rec: dict) -> str:
    m = rec["mean_settle_ms"]
    return (f"{len(rec['lengths_tracks'])} seeks: mean seek time {m['without']:.3f} ms "
            f"without ADCS, {m['with']:.3f} ms with ADCS ({rec['improvement_pct']:.1f} % faster)")
