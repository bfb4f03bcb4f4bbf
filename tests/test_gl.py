"""Headless OpenGL back-end selection (adcs_mj.viz.gl) against MuJoCo's own behaviour."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adcs_mj import _glenv
from adcs_mj.errors import RenderBackendError
from adcs_mj.viz import gl

ADCS_MJ = str(Path(sys.executable).with_name("adcs-mj"))
PACKAGES = ("libegl1 libgl1-mesa-dri", "libosmesa6", "make system-deps")


def _env(**over):
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.update(over)
    return env


def test_select_backend_renders_the_drive():
    backend = gl.select_backend()
    assert backend in gl.HEADLESS_BACKENDS or os.environ.get("MUJOCO_GL"), backend
    assert os.environ["MUJOCO_GL"] == backend
    if backend in gl.HEADLESS_BACKENDS:
        assert os.environ["PYOPENGL_PLATFORM"] == backend
    import mujoco

    from adcs_mj.config import default_config
    from adcs_mj.physics.model import build_model

    m = build_model(default_config())
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    with gl.make_renderer(m, 60, 80) as r:
        r.update_scene(d, camera="top")
        img = r.render()
    assert img.shape == (60, 80, 3)
    # a real picture: many distinct colours, not a cleared buffer
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    assert gl.select_backend() == backend, "the choice is kept for the process"


@pytest.mark.parametrize("value, mujoco_accepts", [
    ("egl", True), (" EGL ", True), ("osmesa", True), ("glfw", True), ("off", True),
    ("bogus", False), ("egl2", False),
])
def test_valid_values_agree_with_mujoco(value, mujoco_accepts):
    """_glenv's table is MuJoCo's: a child `import mujoco` fails exactly on the rejected."""
    ours = value.lower().strip() in _glenv.valid_values()
    proc = subprocess.run([sys.executable, "-c", "import mujoco"], env=_env(MUJOCO_GL=value),
                          capture_output=True, text=True, timeout=60)
    assert (proc.returncode == 0) is mujoco_accepts, proc.stderr[-300:]
    assert ours is mujoco_accepts
    if not mujoco_accepts:
        assert "invalid value for environment variable MUJOCO_GL" in proc.stderr


def test_invalid_mujoco_gl_clear_error_from_the_cli(tmp_path):
    out = tmp_path / "w.mp4"
    proc = subprocess.run(
        [ADCS_MJ, "render", "windup", "--tracks", "50", "--width", "160", "--height", "150",
         "--slowmo", "1", "--out", str(out)],
        env=_env(MUJOCO_GL="bogus"), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 4, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "MUJOCO_GL = 'bogus'" in lines[0]
    for pkg in PACKAGES:
        assert pkg in lines[0], (pkg, lines[0])
    assert not out.exists()


def test_invalid_mujoco_gl_leaves_simulation_working():
    """The guard takes the bad value out before `import mujoco`; only rendering refuses."""
    code = (
        "from adcs_mj.simulation import scenarios\n"
        "from adcs_mj.simulation.simulator import simulate\n"
        "from adcs_mj.config import default_config\n"
        "r = simulate(default_config(), scenarios.seek(50), gain='opt')\n"
        "print('arrival', r.metrics['arrival_ms'])\n"
        "from adcs_mj.viz.gl import select_backend\n"
        "from adcs_mj.errors import RenderBackendError\n"
        "try:\n"
        "    select_backend()\n"
        "except RenderBackendError as e:\n"
        "    print('ERR', e)\n")
    proc = subprocess.run([sys.executable, "-c", code], env=_env(MUJOCO_GL="not-a-backend"),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "arrival" in proc.stdout
    err = [ln for ln in proc.stdout.splitlines() if ln.startswith("ERR ")]
    assert len(err) == 1 and "MUJOCO_GL = 'not-a-backend'" in err[0], proc.stdout


def test_no_working_backend_names_the_packages(monkeypatch):
    tried = []

    def failing_probe(backend):
        tried.append(backend)
        return False, f"libfake-{backend}.so: cannot open shared object file"

    monkeypatch.setattr(gl, "_selected", None)
    monkeypatch.setattr(gl, "probe_backend", failing_probe)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    with pytest.raises(RenderBackendError) as info:
        gl.select_backend()
    msg = str(info.value)
    assert tried == list(gl.HEADLESS_BACKENDS)
    assert "EGL failed (libfake-egl.so" in msg and "OSMesa failed (libfake-osmesa.so" in msg
    for pkg in PACKAGES:
        assert pkg in msg
    assert "\n" not in msg


@pytest.mark.parametrize("value, match", [
    ("off", r"MUJOCO_GL = 'off' turns rendering off"),
    ("0", r"MUJOCO_GL = '0' turns rendering off"),
    ("wgl-ish", r"MUJOCO_GL = 'wgl-ish' is not a back-end MuJoCo knows"),
])
def test_user_values_that_cannot_render(monkeypatch, value, match):
    monkeypatch.setattr(gl, "_selected", None)
    monkeypatch.setenv("MUJOCO_GL", value)
    with pytest.raises(RenderBackendError, match=match):
        gl.select_backend()


def test_probe_reports_why_a_backend_fails():
    ok, detail = gl.probe_backend("bogus")
    assert not ok
    assert "invalid value for environment variable MUJOCO_GL" in detail
