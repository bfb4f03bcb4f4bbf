"""Measure the fault and supervisor targets of docs/faults.md (issue 20).

    PYTHONPATH=. python scripts/fault_targets.py [--quick] [--out FILE.json] [--report DIR]

Prints one line per case on stderr and the summary on stdout; ``--out`` saves every
row with the configuration, seed and versions (the project's provenance record);
``--report DIR`` writes the report's section 16 (``adcs_mj/studies/report/s16_faults.py``)
there, as a report of its own.
"""

from __future__ import annotations

import argparse
import sys

from adcs_mj.config import config_to_dict, default_config
from adcs_mj.jsonio import strict_json
from adcs_mj.provenance import package_versions
from adcs_mj.studies.faults import (
    false_alarm_census,
    fault_study,
    recovery_study,
    target_summary,
)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a few census runs of each kind")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sensors", default="a,b,both",
                   help="the faulty sensor(s) of the study, comma-separated (default a,b,both)")
    p.add_argument("--out", metavar="FILE.json")
    p.add_argument("--report", metavar="DIR", help="write the report section there")
    args = p.parse_args(argv)
    cfg = default_config()
    if args.report:
        from adcs_mj.studies.report import build_report
        from adcs_mj.studies.report.registry import load_sections
        from adcs_mj.studies.report.s16_faults import SECTION

        # section 16 on its own (not yet in SECTION_MODULES: test_reproduce pins 1-15)
        rep = build_report(cfg, args.report, quick=args.quick, seed=args.seed, quiet=False,
                           sections=load_sections(("s16_faults",)))
        print(strict_json(rep["sections"][str(SECTION.number)]["results"]["summary"],
                          indent=1))
        return 0

    def say(text):
        print(text, file=sys.stderr, flush=True)

    study = [r for sensor in args.sensors.split(",")
             for r in fault_study(cfg, sensor=sensor, seed=args.seed)]
    for r in study:
        det = r.get("detection_s")
        say(f"{r['sensor']:4s} {r['scene']:15s} {r['kind']:13s} off {r['off']['peak_tracks']:.3g}/"
            f"{r['off']['sigma_tracks']:.3g}  adcs {r['adcs']['peak_tracks']:.3g}/"
            f"{r['adcs']['sigma_tracks']:.3g}  supervised {r['supervised']['peak_tracks']:.3g}/"
            f"{r['supervised']['sigma_tracks']:.3g}  ratio {r['peak_ratio']:.3f}/"
            f"{r['sigma_ratio']:.3f}  detected "
            f"{'-' if det is None else f'{det * 1e3:.2f} ms'}  {'ok' if r['meets'] else 'MISS'}")
    recovery = recovery_study(cfg, seed=args.seed)
    for r in recovery:
        say(f"recovery {r['kind']:13s} {r['recovery_s'] * 1e3:.2f} ms "
            f"{'ok' if r['meets'] else 'MISS'}")
    census = false_alarm_census(cfg, quick=args.quick, seed=args.seed, progress=None)
    for r in census:
        say(f"census {r['label']:40s} events {r['events']}  identical {r['identical']}")
    summary = target_summary(study, recovery, census)
    print(strict_json(summary, indent=1))
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(strict_json({"summary": summary, "study": study, "recovery": recovery,
                                  "census": census, "seed": args.seed,
                                  "config": config_to_dict(cfg),
                                  "versions": package_versions()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
