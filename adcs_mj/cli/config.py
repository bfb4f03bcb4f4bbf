"""``adcs-mj config --dump``: the full resolved configuration as TOML.

``--dump`` prints every field of the drive of ``--config`` (default: the shipped
thesis drive), defaults filled in, as TOML that ``--config`` reads back to an equal
configuration: a pip user's starting point for a drive file of their own. A rack file
(one with a ``[rack]`` table) keeps its rack, every field of it.
"""

from __future__ import annotations

import argparse
import dataclasses

from adcs_mj.config import DriveConfig, config_to_dict

NAME = "config"
HELP = "the resolved configuration: --dump prints every field as TOML"

__all__ = ["NAME", "HELP", "add_arguments", "load_config", "run", "summary"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dump", action="store_true", required=True,
                   help="print the full configuration of --config (default: the shipped "
                        "thesis drive) as TOML, every field with its value")


def load_config(path) -> DriveConfig:
    """The drive of ``--config``: a drive file, or a rack file (its ``[rack]`` too)."""
    from adcs_mj.physics.rack import has_rack_table, load_rack

    if has_rack_table(path):
        return load_rack(path)[0]
    from adcs_mj.config import load_config as load_drive

    return load_drive(path)


def run(args: argparse.Namespace, cfg: DriveConfig) -> dict:
    """The TOML text, and the same configuration as a JSON-able record."""
    from adcs_mj import __version__
    from adcs_mj.physics.rack import has_rack_table, load_rack
    from adcs_mj.tomlio import config_document, dumps

    doc = config_document(cfg)
    if has_rack_table(args.config):
        rack = dataclasses.asdict(load_rack(args.config)[1])
        doc["rack"] = {k: [list(x) if isinstance(x, tuple) else x for x in v]
                       if isinstance(v, tuple) else v for k, v in rack.items()}
    source = args.config or "the shipped thesis drive (models/thesis_drive.toml)"
    header = [f"adcs-mj {__version__} config --dump: every field of {source}",
              "units are in the field names; docs/ranges.md gives each field's range"]
    return {"source": args.config, "toml": dumps(doc, header),
            "config": config_to_dict(cfg), "rack": doc.get("rack")}


def summary(result: dict) -> str:
    """The TOML itself (what ``--dump`` is for)."""
    return result["toml"].rstrip("\n")
