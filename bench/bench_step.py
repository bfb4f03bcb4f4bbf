"""Step-cost benchmark (issues 3 and 5): bare mj_step, the controlled simulator, the
batched engine. The same measurement as ``adcs-mj bench``; prints its JSON.

    .venv/bin/python bench/bench_step.py [--duration S] [--worlds N] [--threads N]
"""

from __future__ import annotations

import argparse
import sys

from adcs_mj.jsonio import strict_json
from adcs_mj.scale.bench import run_bench


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=0.1)
    p.add_argument("--worlds", type=int, default=256)
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--batched-repeats", type=int, default=3)
    a = p.parse_args(argv)
    rec = run_bench(duration_s=a.duration, worlds=a.worlds, threads=a.threads,
                    repeats=a.repeats, batched_repeats=a.batched_repeats, quiet=False)
    sys.stdout.write(strict_json(rec, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
