"""``adcs-mj simulate SCENARIO``: one MuJoCo simulation with the digital servo and ADCS.

The scenarios, their options and defaults come from
:mod:`adcs_mj.simulation.registry`; this module parses, calls and prints.
"""

from __future__ import annotations

import argparse

from adcs_mj.cli._flags import (  # noqa: F401 - RUN_FLAG_FIELDS: importable from here
    RUN_FLAG_FIELDS,
    config_in_flag_terms,
)
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ScenarioError
from adcs_mj.simulation import registry, scenarios
from adcs_mj.simulation.random_vibration import SEEDED_OPTION
from adcs_mj.simulation.scenarios import parse_vibration

NAME = "simulate"
HELP = "run one MuJoCo simulation (servo + ADCS) of a disturbance scenario"

__all__ = ["NAME", "HELP", "add_arguments", "run", "summary", "add_sim_options",
           "config_for_run", "config_overrides", "load_run_config", "parse_point",
           "parse_vibration", "build_scenario", "outputs", "check_budget"]


def parse_point(text: str) -> tuple[float, float]:
    """Parse ``"X,Y"`` (metres) for ``--at``."""
    return registry._parse_point(text)


def add_sim_options(p: argparse.ArgumentParser, *, suppress: bool = False) -> None:
    """The run options (gain, filter, sample rate, timestep, seed) and the scenario
    options accepted before the scenario name (``--duration``, ``--settle-tracks``).

    Every option defaults to 'not given' (:func:`adcs_mj.simulation.registry.cli_values`
    fills in the defaults of the scenario's schema and refuses what it does not take);
    ``suppress`` is kept for callers of the old signature.
    """
    registry.add_run_options(p)
    registry.add_leading_cli_options(p)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_sim_options(p)
    p.add_argument("--out", default=argparse.SUPPRESS, metavar="FILE.npz",
                   help="save signals, configuration, seed and versions (.npz, or .csv)")
    p.add_argument("--render", default=argparse.SUPPRESS, metavar="FILE.mp4",
                   help="also render a video of the run")
    sub = p.add_subparsers(dest="scenario", metavar="SCENARIO", parser_class=type(p))
    sub.required = True
    for sdef in registry.all_defs():  # one subcommand per registered scenario
        sp = sub.add_parser(sdef.name, help=sdef.help, description=sdef.help)
        # the common options may also follow the scenario name
        sp.add_argument("--config", default=argparse.SUPPRESS, metavar="FILE.toml")
        sp.add_argument("--json", action="store_true", default=argparse.SUPPRESS)
        sp.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS)
        sp.add_argument("--out", default=argparse.SUPPRESS, metavar="FILE.npz")
        sp.add_argument("--render", default=argparse.SUPPRESS, metavar="FILE.mp4")
        registry.add_run_options(sp)
        registry.add_cli_options(sp, sdef)




def config_overrides(args) -> dict:
    """The configuration fields the run flags set (``--sample-rate``, ``--timestep``,
    ``--adcs-path``, ``--supervisor``, ``--fault``), by dotted name."""
    over = {}
    for name, attr in (("servo.sample_rate_hz", "sample_rate"),
                       ("simulation.timestep_s", "timestep"), ("adcs.path", "adcs_path"),
                       ("adcs.supervisor", "supervisor")):
        if getattr(args, attr, None) is not None:
            over[name] = getattr(args, attr)
    if getattr(args, "fault", None):  # --fault, repeated: the run's fault table
        from adcs_mj.physics.faults import parse_fault

        over["sensor.faults"] = [parse_fault(t).to_dict() for t in args.fault]
    return over


def load_run_config(args, load=None) -> DriveConfig:
    """``--config`` with the run flags, checked together.

    A file valid only with a flag (a finite current loop with ``--adcs-path analog``, a
    timestep that divides the period of ``--sample-rate`` only) is accepted; the file's
    own values are still checked (:func:`adcs_mj.config.load_config`).

    Parameters
    ----------
    args : argparse.Namespace
    load : callable, optional
        ``load(path, overrides=...)``; default :func:`adcs_mj.config.load_config`.
    """
    from adcs_mj.config import load_config

    over = config_overrides(args)
    load = load or load_config
    return config_in_flag_terms(lambda: load(args.config, overrides=over), over)


def config_for_run(cfg: DriveConfig, args) -> DriveConfig:
    """Apply ``--sample-rate``/``--timestep``/``--adcs-path`` to the configuration,
    naming the option on error."""
    over = config_overrides(args)
    return config_in_flag_terms(lambda: with_overrides(cfg, over) if over else cfg, over)


def outputs(args) -> list:
    """``--out`` (a file) and ``--render`` (a video and its ``.json`` sidecar)."""
    from adcs_mj.cli._outputs import file_output

    out = getattr(args, "out", None)
    render = getattr(args, "render", None)
    if out is not None and not out.endswith((".npz", ".csv")):
        raise ScenarioError("--out", out, "a file name ending in .npz or .csv")
    if render is not None and not render.endswith(".mp4"):
        raise ScenarioError("--render", render, "a file name ending in .mp4")
    sidecars = (".csv.json",) if out is not None and out.endswith(".csv") else ()
    return ([file_output("--out", out, *sidecars)] if out is not None else []) + \
        ([file_output("--render", render, ".json")] if render is not None else [])


def check_budget(command: str, args, cfg: DriveConfig, scn, runs: int = 1) -> dict:
    """Refuse a run that cannot fit in memory, naming ``--duration`` (or the option that
    made the run long); print an estimate on stderr for a long one (see
    :mod:`adcs_mj.budget`)."""
    from adcs_mj.budget import check_runs

    if getattr(args, "duration", None) is not None:
        option, value = "--duration", args.duration
    elif getattr(args, "seek_ms", None) is not None:  # the wind-up's run follows its seek
        option, value = "--seek-ms", args.seek_ms
    elif getattr(args, "sample_rate", None) is not None:
        option, value = "--sample-rate", args.sample_rate
    else:
        option, value = "--duration", scn.duration_s
    # the physics steps count too: the option (or field) that set the timestep
    step = (("--timestep", args.timestep) if getattr(args, "timestep", None) is not None
            else ("simulation.timestep_s", cfg.simulation.timestep_s))
    return check_runs(command, option, value, scn.duration_s, cfg.servo.sample_rate_hz,
                      runs=runs, quiet=args.quiet, steps_per_sample=cfg.steps_per_sample,
                      step_option=step)


def build_scenario(args, cfg: DriveConfig) -> scenarios.Scenario:
    """The scenario described by the parsed command line (checked against the drive).

    Raises
    ------
    ScenarioError
        Naming the flag: a bad value, or an option this scenario does not take.
    """
    sdef = registry.get(args.scenario)
    values, run = registry.cli_values(args, sdef)
    if any(o.name == SEEDED_OPTION for o in sdef.options):  # a seeded disturbance
        values[SEEDED_OPTION] = run["seed"]
    return sdef.make(values, cfg)


def run(args, cfg: DriveConfig) -> dict:
    from adcs_mj.simulation.simulator import Simulator

    sdef = registry.get(args.scenario)
    _, opts = registry.cli_values(args, sdef)  # refuses ignored options before any work
    cfg = config_for_run(cfg, args)
    scn = build_scenario(args, cfg)
    if sdef.closed_loop:
        gain, filt = opts["gain"], opts["filter"] or cfg.sensor.filter
    else:  # no servo runs: record no ADCS rather than a gain nobody applied
        gain, filt = 0.0, "none"
    out = getattr(args, "out", None)
    render = getattr(args, "render", None)
    check_budget(NAME, args, cfg, scn)
    sim = Simulator(cfg, scn, gain=gain, filter=filt, seed=opts["seed"], quiet=args.quiet)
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
