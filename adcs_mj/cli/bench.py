"""``adcs-mj bench``: step cost of bare MuJoCo, the controlled Simulator and the batched engine."""

from __future__ import annotations

from adcs_mj.config import DriveConfig
from adcs_mj.errors import OptionError

NAME = "bench"
HELP = ("benchmark: microseconds per physics step of bare mj_step, the controlled "
        "simulator and the batched engine, and their ratios")

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary"]


def add_arguments(p) -> None:
    p.add_argument("--duration", type=float, default=0.1, metavar="S",
                   help="simulated time of every run, s (default 0.1)")
    p.add_argument("--worlds", type=int, default=256, metavar="N",
                   help="drives in the batched run (default 256)")
    p.add_argument("--threads", type=int, default=None, metavar="N",
                   help="threads of the batched run (default: every core)")
    p.add_argument("--repeats", type=int, default=5, metavar="N",
                   help="repeats of the raw and controlled runs, median reported (default 5)")
    p.add_argument("--batched-repeats", type=int, default=3, metavar="N",
                   help="repeats of the batched run (default 3)")


#: Most threads the batched run may start: beyond the cores they only queue, and 1e5
#: threads ran out of the machine's process limit before any number came out.
MAX_THREADS = 1024


def run(args, cfg: DriveConfig) -> dict:
    from adcs_mj.budget import check_runs
    from adcs_mj.scale.bench import bench_scenario, run_bench

    if args.threads is not None and args.threads > MAX_THREADS:
        raise OptionError("--threads", args.threads, f"an integer from 1 to {MAX_THREADS}")

    if args.duration > 0 and args.worlds > 0 and args.repeats > 0:  # else run_bench says why
        # the option that makes the work long: --worlds when the batched runs dominate
        batched = args.batched_repeats * args.worlds // 4
        option, value = (("--worlds", args.worlds) if batched > 4 * args.repeats
                         and args.worlds > 256 else
                         ("--batched-repeats", args.batched_repeats)
                         if batched > 4 * args.repeats and args.batched_repeats > 3 else
                         ("--repeats", args.repeats) if args.repeats > 5 and batched
                         <= 4 * args.repeats else ("--duration", args.duration))
        check_runs(NAME, option, value, bench_scenario(args.duration).duration_s,
                   cfg.servo.sample_rate_hz, quiet=args.quiet,
                   runs=4 * args.repeats + args.batched_repeats * args.worlds // 4)

    return run_bench(cfg, duration_s=args.duration, worlds=args.worlds, threads=args.threads,
                     repeats=args.repeats, batched_repeats=args.batched_repeats,
                     quiet=args.quiet)


def summary(rec: dict) -> str:
    return "\n".join([
        f"{rec['duration_s']:g} s simulated, h = {rec['timestep_s']:g} s "
        f"({rec['integrator']}), {rec['steps_per_sample']} steps per servo sample; "
        f"medians of {rec['repeats']} (batched {rec['batched_repeats']}) repeats",
        f"  raw mj_step          {rec['raw_step_us']:8.3f} us per physics step",
        f"  controlled simulator {rec['controlled_step_us']:8.3f} us   "
        f"ratio {rec['controlled_ratio']:.3f}",
        f"  batched, {rec['worlds']} worlds, {rec['threads']} threads "
        f"{rec['batched_world_step_us']:8.3f} us per world   ratio {rec['batched_ratio']:.3f}",
        f"  bare loops on {rec['threads']} threads at once "
        f"{rec['raw_parallel_world_step_us']:8.3f} us per loop    ratio "
        f"{rec['raw_parallel_ratio']:.3f} (what the cores give; batched / this "
        f"{rec['batched_vs_raw_parallel']:.3f})",
        *([f"  IEEJ 2022 benchmark: a linear case {rec['score_linear_case_s']:.2f} s; MuJoCo "
           f"engine / bare mj_step loop {rec['score_mujoco_ratio']:.3f}"]
          if rec.get("score_linear_case_s") is not None else []),
        f"  on {rec['machine']['cpu_count']} cores, mujoco {rec['versions']['mujoco']}; "
        f"bench took {rec['bench_wall_s']:.1f} s",
    ])
