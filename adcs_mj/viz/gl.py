"""Headless OpenGL for MuJoCo: choose the back-end once, before the first render.

Order: ``MUJOCO_GL`` if the user set it, else EGL, else OSMesa. When neither works,
:class:`~adcs_mj.errors.RenderBackendError` says which system packages are missing and
how to install them.

How MuJoCo 4.0.1 behaves, and why this module is built the way it is:

- ``import mujoco`` imports ``mujoco.rendering.classic.gl_context``, which reads
  ``MUJOCO_GL`` *at that moment* and binds ``GLContext`` to the GLFW, EGL or OSMesa class
  (unset means GLFW, which needs a display). An unknown value raises ``RuntimeError``
  inside ``import mujoco`` itself -- see :mod:`adcs_mj._glenv`, which keeps that from
  breaking every command. ``mujoco.Renderer`` looks ``gl_context.GLContext`` up each time
  one is created, so re-importing (``importlib.reload``) that one module after setting
  ``MUJOCO_GL`` rebinds the back-end in a running process. The GLFW binding imports no
  PyOpenGL, so the first rebinding to EGL or OSMesa starts from a clean slate.
- ``mujoco.egl`` and ``mujoco.osmesa`` set ``PYOPENGL_PLATFORM`` when they are imported,
  and PyOpenGL fixes its platform the first time it is imported: a failed EGL attempt in
  this process could not fall back to OSMesa. So each candidate is *probed in a child
  process* (import, create a context, render a 16 x 16 image); this also survives a
  driver that crashes. The probe costs about half a second, once per process.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys

from adcs_mj import _glenv
from adcs_mj.errors import RenderBackendError

__all__ = [
    "HEADLESS_BACKENDS",
    "SYSTEM_PACKAGES",
    "select_backend",
    "probe_backend",
    "backend_error_message",
    "make_renderer",
]

#: Headless back-ends tried, in order, when the user has not set ``MUJOCO_GL``.
HEADLESS_BACKENDS = ("egl", "osmesa")

#: Debian/Ubuntu packages each back-end needs.
SYSTEM_PACKAGES = {
    "egl": "libegl1 libgl1-mesa-dri",
    "osmesa": "libosmesa6",
}

_PROBE_TIMEOUT_S = 60.0
_PROBE = """
import mujoco
model = mujoco.MjModel.from_xml_string(
    "<mujoco><worldbody><light pos='0 0 1'/><geom type='sphere' size='0.1'/></worldbody></mujoco>")
data = mujoco.MjData(model)
mujoco.mj_forward(model, data)
with mujoco.Renderer(model, 16, 16) as r:
    r.update_scene(data)
    img = r.render()
assert img.shape == (16, 16, 3), img.shape
print("adcs-mj-gl-ok")
"""

# The back-end this process renders with, once chosen.
_selected: str | None = None


def backend_error_message(reason: str) -> str:
    """The one-line message of :class:`RenderBackendError`: ``reason`` plus the remedy.

    Parameters
    ----------
    reason : str
        What failed, e.g. ``"EGL failed (...); OSMesa failed (...)"``.
    """
    return (
        f"no headless OpenGL for rendering: {reason}. Install the system packages "
        f"for EGL (Debian/Ubuntu: {SYSTEM_PACKAGES['egl']}) or OSMesa "
        f"({SYSTEM_PACKAGES['osmesa']}): `sudo apt-get install {SYSTEM_PACKAGES['egl']} "
        f"{SYSTEM_PACKAGES['osmesa']}`, or `make system-deps` "
        "(scripts/install-system-deps.sh) as root; or set MUJOCO_GL to a back-end that "
        "works on this machine (egl, osmesa; glfw with a display)"
    )


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1][:200] if lines else "no output"


def probe_backend(backend: str) -> tuple[bool, str]:
    """Try ``backend`` in a child process: import MuJoCo with it and render 16 x 16 pixels.

    Parameters
    ----------
    backend : str
        A ``MUJOCO_GL`` value (``"egl"``, ``"osmesa"``, ...).

    Returns
    -------
    ok : bool
        The child rendered an image.
    detail : str
        Why not (the last line the child printed), or ``"ok"``.
    """
    env = dict(os.environ, MUJOCO_GL=backend)
    if backend in HEADLESS_BACKENDS:
        env["PYOPENGL_PLATFORM"] = backend
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                              text=True, timeout=_PROBE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return False, f"no answer within {_PROBE_TIMEOUT_S:g} s"
    except OSError as exc:
        return False, str(exc)
    if proc.returncode == 0 and "adcs-mj-gl-ok" in proc.stdout:
        return True, "ok"
    if proc.returncode < 0:
        return False, f"the probe crashed (signal {-proc.returncode})"
    return False, _last_line(proc.stderr or proc.stdout)


def _bind(backend: str) -> None:
    """Make this process's MuJoCo use ``backend`` (re-import its GL-context module)."""
    os.environ["MUJOCO_GL"] = backend
    if backend in HEADLESS_BACKENDS and not os.environ.get("PYOPENGL_PLATFORM"):
        os.environ["PYOPENGL_PLATFORM"] = backend
    mod = sys.modules.get("mujoco.rendering.classic.gl_context")
    if mod is None:
        return  # mujoco not imported yet: it will read MUJOCO_GL itself
    if getattr(mod, "_MUJOCO_GL", None) == backend:
        return
    mod = importlib.reload(mod)
    import mujoco

    if hasattr(mod, "GLContext"):
        mujoco.GLContext = mod.GLContext  # keep the top-level name in step


def select_backend() -> str:
    """Choose MuJoCo's OpenGL back-end for this process and return its name.

    ``MUJOCO_GL`` if the user set it, else the first of :data:`HEADLESS_BACKENDS` that
    renders (probed in a child process). Sets ``os.environ["MUJOCO_GL"]`` and, for EGL and
    OSMesa, ``PYOPENGL_PLATFORM``, and rebinds an already imported MuJoCo to the choice.
    The answer is kept for the rest of the process.

    Returns
    -------
    str
        ``"egl"``, ``"osmesa"`` or the user's value (lower case).

    Raises
    ------
    RenderBackendError
        If ``MUJOCO_GL`` is invalid or disables rendering, or if no back-end works; the
        message names the system packages to install.
    """
    global _selected
    if _selected is not None:
        return _selected
    if _glenv.INVALID_MUJOCO_GL is not None:
        allowed = ", ".join(v for v in _glenv.valid_values() if v and v not in
                            _glenv.DISABLED_VALUES + ("enable", "enabled", "on", "true", "1"))
        raise RenderBackendError(backend_error_message(
            f"MUJOCO_GL = {_glenv.INVALID_MUJOCO_GL!r} is not a back-end MuJoCo knows "
            f"(expected one of {allowed}, or unset to let adcs-mj choose)"))
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user in _glenv.DISABLED_VALUES:
        raise RenderBackendError(backend_error_message(
            f"MUJOCO_GL = {os.environ['MUJOCO_GL']!r} turns rendering off"))
    if user:
        if user not in _glenv.valid_values():  # set after adcs_mj was imported
            raise RenderBackendError(backend_error_message(
                f"MUJOCO_GL = {os.environ['MUJOCO_GL']!r} is not a back-end MuJoCo knows"))
        backend = user
    else:
        failures = []
        pyopengl = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
        # a PYOPENGL_PLATFORM set by the user pins PyOpenGL: only its back-end can work
        candidates = (pyopengl,) if pyopengl in HEADLESS_BACKENDS else HEADLESS_BACKENDS
        for cand in candidates:
            ok, detail = probe_backend(cand)
            if ok:
                backend = cand
                break
            failures.append(f"{cand.upper() if cand == 'egl' else 'OSMesa'} failed ({detail})")
        else:
            raise RenderBackendError(backend_error_message("; ".join(failures)))
    _bind(backend)
    _selected = backend
    return backend


def make_renderer(model, height: int, width: int):
    """A :class:`mujoco.Renderer` on the selected back-end, with back-end errors made clear.

    Parameters
    ----------
    model : mujoco.MjModel
        Its ``vis.global_.offwidth/offheight`` are set to the image size: the offscreen
        buffer is allocated at that size, and a larger one costs time in every frame
        with a software rasteriser.
    height, width : int
        Image size, pixels.

    Raises
    ------
    RenderBackendError
        If the GL context cannot be created (names the back-end and the packages).
    """
    backend = select_backend()
    import mujoco

    model.vis.global_.offwidth = int(width)
    model.vis.global_.offheight = int(height)
    try:
        return mujoco.Renderer(model, int(height), int(width))
    except Exception as exc:  # noqa: BLE001 - every GL failure gets the same clear message
        raise RenderBackendError(backend_error_message(
            f"MUJOCO_GL = {backend!r} could not create an OpenGL context "
            f"({type(exc).__name__}: {_last_line(str(exc))}); if MuJoCo was imported with "
            "another back-end before, set MUJOCO_GL before starting Python")) from exc
