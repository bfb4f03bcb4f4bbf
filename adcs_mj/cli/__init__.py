"""The ``adcs-mj`` command: one module per subcommand, sharing the options of
``docs/commands.md``.

Each subcommand module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args, cfg) -> dict``. ``run`` returns the JSON-able result; this module prints
it (strict JSON with ``--json``, else the module's ``summary(result)`` text) and
turns every user error into one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from adcs_mj.cli._flags import in_flag_terms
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
]


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE.toml", default=None,
                   help="drive parameters (default: the shipped thesis drive)")
    p.add_argument("--json", action="store_true",
                   help="print one strict JSON object on stdout and nothing else")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        sys.stderr.write(f"adcs-mj: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> tuple[argparse.ArgumentParser, dict]:
    """The argument parser and the subcommand modules by name."""
    parser = _Parser(
        prog="adcs-mj",
        description="A MuJoCo testbed for active compensation of shock, vibration and seek "
                    "wind-up in disk drives (after D. B. Davies, MIT 1991).",
        epilog="Every command takes --config FILE.toml, --json and --quiet; "
               "'adcs-mj COMMAND --help' lists its options.")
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
        _add_common(p)
        mod.add_arguments(p)
        modules[mod.NAME] = mod
    return parser, modules


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    parser, modules = build_parser()
    args = parser.parse_args(argv)
    mod = modules[args.command]
    try:
        from adcs_mj.config import load_config

        cfg = getattr(mod, "load_config", load_config)(args.config)  # a rack file has [rack]
        result = mod.run(args, cfg)
    except (ConfigError, ScenarioError, OptionError) as exc:
        if isinstance(exc, ScenarioError):  # the library names parameters, users typed flags
            from adcs_mj.simulation.registry import cli_error

            exc = cli_error(exc)
        exc = in_flag_terms(exc, parser, args.command)  # the flag the user typed
        sys.stderr.write(f"adcs-mj {args.command}: error: {exc}\n")
        return 2
    except SimulationDiverged as exc:
        sys.stderr.write(f"adcs-mj {args.command}: error: {exc}\n")
        return 3
    except RenderBackendError as exc:
        sys.stderr.write(f"adcs-mj {args.command}: error: {exc}\n")
        return 4
    except KeyboardInterrupt:
        sys.stderr.write(f"adcs-mj {args.command}: interrupted\n")
        return 130
    if args.json:
        sys.stdout.write(strict_json(result) + "\n")
    else:
        summary = getattr(mod, "summary", None)
        sys.stdout.write((summary(result) if summary else strict_json(result)) + "\n")
    status = getattr(mod, "exit_status", None)
    return int(status(result)) if status else 0
