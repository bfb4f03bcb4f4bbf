"""Which local executor is faster for sweeps: worker processes with single-threaded
rollouts, or one process with a rollout thread pool? Runs the same Monte Carlo (the
tolerance study's 80 Hz vibration case) with each, checks the tables are identical,
and prints the wall times as JSON.

    .venv/bin/python bench/bench_executors.py [--drives 64] [--workers N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from adcs_mj.config import config_to_dict, default_config
from adcs_mj.jsonio import strict_json
from adcs_mj.provenance import machine_info
from adcs_mj.scale.executors import InProcessExecutor, ProcessExecutor
from adcs_mj.scale.spec import SweepSpec, parse_set, parse_vary
from adcs_mj.scale.sweep import TOLERANCE_STUDY, Sweep, read_table


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--drives", type=int, default=64)
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--repeats", type=int, default=2, help="alternating runs of each")
    a = p.parse_args(argv)
    case = TOLERANCE_STUDY["cases"]["vibration"]
    fixed = dict(parse_set(f"{k}={v}", "vibration") for k, v in case["set"].items())
    fixed["gain"] = TOLERANCE_STUDY["gain"]
    spec = SweepSpec("vibration", config_to_dict(default_config()), fixed=fixed,
                     vary=tuple(parse_vary(v, "vibration") for v in TOLERANCE_STUDY["vary"]),
                     mc=a.drives, reference_timestep_s=TOLERANCE_STUDY["reference_timestep_s"])
    out = {"drives": a.drives, "machine": machine_info()}
    tables = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(a.repeats):  # alternate, so that other load hits both alike
            for name, make in (("processes", ProcessExecutor), ("threads", InProcessExecutor)):
                ex = make(a.workers)
                t0 = time.perf_counter()
                Sweep(spec, Path(tmp) / f"{name}{rep}", executor=ex, plots=False,
                      quiet=True).run()
                ex.close()
                out.setdefault(f"{name}_wall_s", []).append(time.perf_counter() - t0)
                out[f"{name}_workers"] = ex.workers
                tables[name] = read_table(Path(tmp) / f"{name}{rep}" / "table.npz")[0]
    out["tables_identical"] = all(
        np.array_equal(tables["processes"][k], tables["threads"][k]) for k in tables["threads"])
    sys.stdout.write(strict_json(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
