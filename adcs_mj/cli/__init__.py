"""The ``adcs-mj`` command: one module per subcommand, sharing the options of
``docs/commands.md``.

Each subcommand module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args, cfg) -> dict``. ``run`` returns the JSON-able result; this module prints
it (strict JSON with ``--json``, else the module's ``summary(result)`` text) and
turns every user error into one line on stderr and exit status 2.

One mechanism here serves every command:

- a module's ``outputs(args)`` lists the files and folders it will write; they are
  checked before any work (:mod:`adcs_mj.cli._outputs`), and a failure at write time
  is one line (exit 1), with folders the run created but left empty removed again;
- Ctrl-C ends every command with one line and exit status 130, SIGTERM with 143
  (:mod:`adcs_mj.cli._signals`), leaving no partial file (files are written
  atomically; empty folders the run made are removed);
- warnings (a loop above its stability limit, ...) are one line,
  ``adcs-mj COMMAND: warning: ...``, on stderr, also under ``--quiet`` (they are not
  progress).
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
import warnings

from adcs_mj.cli._flags import FlagParser, in_flag_terms
from adcs_mj.errors import (
    ConfigError,
    OptionError,
    RenderBackendError,
    ScenarioError,
    SimulationDiverged,
)
from adcs_mj.jsonio import strict_json, to_jsonable

__all__ = ["main", "strict_json", "to_jsonable", "SUBCOMMANDS"]

#: Subcommand modules under adcs_mj.cli, in the order ``--help`` lists them.
SUBCOMMANDS = [
    "analyze", "simulate", "validate", "seek_stats", "render", "reproduce", "demo",
    "bench", "sweep",
    "rack",
    "design",
    "score",
    "identify",
    "config",
]


def _add_common(p: argparse.ArgumentParser, config_help: str | None = None) -> None:
    p.add_argument("--config", metavar="FILE.toml", default=None,
                   help=config_help or "drive parameters (default: the shipped thesis drive)")
    p.add_argument("--json", action="store_true",
                   help="print one strict JSON object on stdout and nothing else")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


#: What argparse must take as a (negative) number, not an option: ``-1e-5``, ``-.5``,
#: ``-inf`` (its own pattern misses exponents, so ``--timestep -1e-5`` was "expected one
#: argument" instead of a message about the value); a list that starts with one,
#: ``--lengths -5,10``, is a value too.
_NEGATIVE_NUMBER = re.compile(
    r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(,[^,]*)*$|^-(inf|infinity|nan)(,[^,]*)*$",
    re.IGNORECASE)


class _Parser(FlagParser):
    """argparse that reports usage errors as one line and exit status 2 (and records its
    flags, :class:`~adcs_mj.cli._flags.FlagParser`)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):  # noqa: D401 - argparse API
        command = " ".join(self.prog.split()[:2])  # "adcs-mj sweep", as every error says
        sys.stderr.write(f"{command}: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> tuple[argparse.ArgumentParser, dict]:
    """The argument parser and the subcommand modules by name."""
    parser = _Parser(
        prog="adcs-mj",
        description="A MuJoCo testbed for active compensation of shock, vibration and seek "
                    "wind-up in disk drives (after D. B. Davies, MIT 1991).",
        epilog="Every command takes --config FILE.toml, --json and --quiet; "
               "'adcs-mj COMMAND --help' lists its options.")
    from adcs_mj import __version__

    parser.add_argument("--version", action="version", version=f"adcs-mj {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    modules = {}
    for modname in SUBCOMMANDS:
        try:
            mod = importlib.import_module(f"adcs_mj.cli.{modname}")
        except ModuleNotFoundError as exc:  # a subcommand not built yet
            if exc.name == f"adcs_mj.cli.{modname}":
                continue
            raise
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        parser.commands[mod.NAME] = p  # whose flags name its errors (cli/_flags.py)
        _add_common(p, getattr(mod, "CONFIG_HELP", None))  # a command's own kind of drive
        mod.add_arguments(p)
        modules[mod.NAME] = mod
    return parser, modules


def _one_line_warnings(command: str):
    """A ``warnings.showwarning`` printing ``adcs-mj COMMAND: warning: MESSAGE``."""
    def show(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        sys.stderr.write(f"adcs-mj {command}: warning: {text}\n")
        sys.stderr.flush()
    return show


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    from adcs_mj.cli._signals import exit_status, terminating

    command = "adcs-mj"
    try:
        with terminating():  # SIGTERM unwinds as Ctrl-C does (exit 143, not 130)
            parser, modules = build_parser()
            first = (sys.argv[1:] if argv is None else argv)[:1]
            if first and first[0] in ("--config", "--json", "--quiet"):
                parser.error(f"{first[0]} goes after the command: adcs-mj COMMAND "
                             f"{first[0]} ... (e.g. adcs-mj analyze {first[0]}"
                             + (" FILE.toml)" if first[0] == "--config" else ")"))
            args = parser.parse_args(argv)
            command = args.command
            with warnings.catch_warnings():
                warnings.showwarning = _one_line_warnings(command)
                return _run(parser, modules[command], args)
    except KeyboardInterrupt as exc:
        status, word = exit_status(exc)
        sys.stderr.write(f"{'adcs-mj ' if command != 'adcs-mj' else ''}{command}: "
                         f"{word}\n")
        return status


def _check_servo(cfg, args) -> None:
    """Refuse a drive whose position loop is unstable by itself (L = 0), at load time.

    ``analyze`` says so from its own pole analysis; every command that runs the servo
    would otherwise simulate first and diagnose a divergence after.
    """
    if args.command == "analyze" or getattr(args, "scenario", None) == "windup":
        return
    if args.command == "score":  # a benchmark drive: its own servo, checked by its loader
        return
    import numpy as np

    from adcs_mj.simulation.engine import UNSTABLE_RADIUS, detent_pole_radius

    try:
        radius = detent_pole_radius(cfg, 0.0, "none")
    except (ValueError, np.linalg.LinAlgError):  # no closed form: the run will tell
        return
    if radius < UNSTABLE_RADIUS:
        return
    den = list(cfg.servo.detent_lead_den)
    lead_unstable = bool(np.any(np.roots(den).real > 0)) if len(den) > 1 else False
    field, value = (("servo.detent_lead_den", den) if lead_unstable
                    else ("servo.detent_gain", cfg.servo.detent_gain))
    raise ConfigError(field, value,
                      "a position loop that is stable by itself (without ADCS, L = 0): "
                      f"it has a sampled pole at |z| = {radius:.4g}"
                      + (" (the lead filter's own pole is in the right half-plane)"
                         if lead_unstable else ""))


def _run(parser, mod, args) -> int:
    from adcs_mj.cli import _outputs

    guard = None
    ok = False
    try:
        from adcs_mj.config import load_config

        if hasattr(mod, "load_run_config"):  # the file checked with the flags' fields
            cfg = mod.load_run_config(args)
        else:
            cfg = getattr(mod, "load_config", load_config)(args.config)  # a rack has [rack]
        _check_servo(cfg, args)
        targets = mod.outputs(args) if hasattr(mod, "outputs") else []
        _outputs.check(targets)  # before any work: a bad path costs nothing
        guard = _outputs.Guard(targets)
        result = mod.run(args, cfg)
        text = (strict_json(result) if args.json else
                getattr(mod, "summary", strict_json)(result))
        ok = True
    except (ConfigError, ScenarioError, OptionError) as exc:
        exc = in_flag_terms(exc, parser, args.command)  # the library names parameters
        sys.stderr.write(f"adcs-mj {args.command}: error: {exc}\n")
        return 2
    except SimulationDiverged as exc:
        sys.stderr.write(f"adcs-mj {args.command}: error: {exc}\n")
        return 3
    except RenderBackendError as exc:
        sys.stderr.write(f"adcs-mj {args.command}: error: {exc}\n")
        return 4
    except OSError as exc:  # at write time (disk full, a folder removed meanwhile)
        where = guard.describe(exc) if guard is not None else str(exc)
        sys.stderr.write(f"adcs-mj {args.command}: error: {where}\n")
        return 1
    finally:
        if guard is not None and not ok:
            guard.remove_empty()
    sys.stdout.write(text + "\n")
    status = getattr(mod, "exit_status", None)
    return int(status(result)) if status else 0
