"""Provenance of saved results: package versions and machine, recorded with every output."""

from __future__ import annotations

import platform
import sys
from importlib import metadata

__all__ = ["package_versions", "machine_info"]

_PACKAGES = ("adcs-mj", "mujoco", "numpy", "scipy", "control", "mediapy", "matplotlib",
             "imageio-ffmpeg")


def package_versions() -> dict[str, str]:
    """Versions of Python and of the packages results depend on (``"absent"`` if missing)."""
    out = {"python": sys.version.split()[0]}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def machine_info() -> dict[str, str | int]:
    """The machine a benchmark or result was produced on."""
    import os

    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or "unknown",
        "cpu_count": os.cpu_count() or 0,
    }
