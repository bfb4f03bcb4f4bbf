"""Keep an invalid ``MUJOCO_GL`` from breaking ``import mujoco`` (and so every command).

MuJoCo's Python bindings read ``MUJOCO_GL`` once, while ``import mujoco`` runs, and raise
``RuntimeError`` for a value they do not know -- before any adcs-mj code could report it
clearly, and even for commands that never render. ``adcs_mj/__init__.py`` imports this
module first, before anything imports mujoco: an unknown value is taken out of the
environment (so simulation and analysis work) and remembered in
:data:`INVALID_MUJOCO_GL`, and :func:`adcs_mj.viz.gl.select_backend` turns it into one
clear :class:`~adcs_mj.errors.RenderBackendError` when a video is asked for.

Imports nothing but the standard library, on purpose.
"""

from __future__ import annotations

import os
import platform
import sys

__all__ = ["INVALID_MUJOCO_GL", "DISABLED_VALUES", "valid_values"]

#: Values with which MuJoCo loads no GL back-end at all (rendering off).
DISABLED_VALUES = ("disable", "disabled", "off", "false", "0")

#: The user's ``MUJOCO_GL`` if MuJoCo would have rejected it at import time, else None.
INVALID_MUJOCO_GL: str | None = None


def valid_values(system: str | None = None) -> tuple[str, ...]:
    """``MUJOCO_GL`` values that MuJoCo 4 accepts on ``system`` (default: this machine).

    Mirrors ``mujoco/rendering/classic/gl_context.py``: the comparison there is made on
    the lower-cased, stripped value.
    """
    system = platform.system() if system is None else system
    values = DISABLED_VALUES + ("enable", "enabled", "on", "true", "1", "glfw", "")
    if system == "Linux":
        values += ("glx", "egl", "osmesa")
    elif system == "Windows":
        values += ("wgl",)
    elif system == "Darwin":
        values += ("cgl",)
    return values


def _guard() -> None:
    global INVALID_MUJOCO_GL
    raw = os.environ.get("MUJOCO_GL")
    if raw is None or "mujoco" in sys.modules:
        return  # nothing set, or too late to help (mujoco already imported fine)
    if raw.lower().strip() not in valid_values():
        INVALID_MUJOCO_GL = raw
        del os.environ["MUJOCO_GL"]


_guard()
