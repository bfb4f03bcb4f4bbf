"""Headless videos (adcs_mj.viz.video): real EGL/OSMesa rendering of short clips.

Clips are small (320 x 240 unless size is what is tested) and short (10-13 frames), so
the whole file runs in well under a minute on two cores.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from adcs_mj.config import default_config
from adcs_mj.errors import OptionError
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import simulate
from adcs_mj.viz import plan, scene3d, video
from adcs_mj.viz.video import (
    Exaggeration,
    auto_exaggeration,
    auto_slowmo,
    frame_times,
    nice_floor,
    read_video,
    render_comparison,
    render_result,
    render_still,
    visual_pes,
    visual_qpos,
)

ADCS_MJ = str(Path(sys.executable).with_name("adcs-mj"))
SMALL = {"width": 320, "height": 240}


@pytest.fixture(scope="module")
def seeks():
    """The same 400-track seek without (L = 0) and with ADCS (L = L_opt)."""
    cfg = default_config()
    scn = scenarios.seek(400)
    return [simulate(cfg, scn, gain=g) for g in (0.0, "opt")]


def _view_height(height: int) -> int:
    # the 3-D view's share of the frame (see video._Composer): info bar and strip below
    font_px = max(10, round(height / 40))
    return height - (font_px + 10) - max(80, round(height * 0.25))


# --------------------------------------------------------------- pure functions
@pytest.mark.parametrize("x, expected", [
    (1.0, 1.0), (1.99, 1.0), (2.0, 2.0), (4.99, 2.0), (5.0, 5.0), (9.99, 5.0),
    (212.0, 200.0), (0.037, 0.02), (1e5, 1e5),
])
def test_nice_floor(x, expected):
    assert nice_floor(x) == pytest.approx(expected, rel=1e-12)


def test_frame_times_sample_the_run_at_the_video_spacing():
    t = frame_times(0.03, 10.0, 30.0)
    # t = 0, 1/300 s, ..., 9/300 s = 30 ms: ten frames, spaced 1/(slowmo fps)
    assert len(t) == 10
    np.testing.assert_allclose(np.diff(t), 1 / 300, rtol=1e-12, err_msg="frame spacing")
    assert t[0] == 0.0 and t[-1] <= 0.03 + 1e-15
    # a 50 ms event at x100 and 30 fps: 5 s of video
    assert len(frame_times(0.05, 100.0, 30.0)) == 151


def test_auto_slowmo_plays_the_event_in_a_few_seconds():
    for span in (0.01, 0.0397, 0.05, 0.3, 3.0):
        k = auto_slowmo(span)
        assert 2.4 - 1e-9 <= span * k <= 6.0 + 1e-9 or k == 1.0, (span, k)
    assert auto_slowmo(0.0397) == 100.0  # the default seek: 4 s of video


def test_visual_pes_is_exaggerated_near_the_track_and_saturates():
    a, b = 2000.0, 2.4
    p = np.array([-1e-6, 1e-6])
    slope = np.diff(visual_pes(p, a, b))[0] / 2e-6
    assert slope == pytest.approx(a, rel=1e-6), "small-signal factor A"
    far = visual_pes(np.array([400.0, -400.0]), a, b)
    np.testing.assert_allclose(far - [400.0, -400.0], [(a - 1) * b, -(a - 1) * b], rtol=1e-12,
                               err_msg="saturated offset (A - 1) B beyond the true PES")
    x = np.linspace(-500, 500, 2001)
    np.testing.assert_array_equal(visual_pes(x, 1.0, b), x)  # A = 1: the true PES
    assert np.all(np.diff(visual_pes(x, a, b)) > 0), "monotonic: no fold-over"


def test_visual_qpos_applies_the_factors_exactly(seeks):
    import mujoco

    from adcs_mj.physics.model import build_model

    res = seeks[0]
    m = build_model(res.config, frame=res.scenario.frame)
    joints = scene3d._Joints(m)
    ex = Exaggeration(hda=200.0, head=50.0, band_tracks=3.0)
    t = np.array([0.0, 0.0041234, 0.0123, 0.030])
    q = visual_qpos(res, t, ex, joints)
    sig = res.signals
    for name, col in (("hda_x_m", 0), ("hda_y_m", 1), ("hda_theta_rad", 2)):
        np.testing.assert_allclose(q[:, joints.hda[col]],
                                   200.0 * np.interp(t, sig["time_s"], sig[name]),
                                   rtol=1e-12, atol=0, err_msg=name)
    pes = np.interp(t, sig["time_s"], sig["pes_tracks"])
    k = res.config.servo.tracks_per_rad
    arm = (400.0 + pes + 49.0 * 3.0 * np.tanh(pes / 3.0)) / k
    np.testing.assert_allclose(q[:, joints.arm], arm, rtol=1e-12, err_msg="arm hinge")
    assert m.nq == q.shape[1] and mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "arm_hinge") >= 0


def test_auto_exaggeration_keeps_the_hda_inside_its_frame(seeks):
    ex = auto_exaggeration(seeks)
    theta = max(np.max(np.abs(r.signals["hda_theta_rad"])) for r in seeks)
    shown = ex.hda * theta
    # rounded down to 1-2-5: between 0.1 / 2.5 and 0.1 rad on screen
    assert 0.04 - 1e-12 <= shown <= video.TARGET_ROTATION_RAD + 1e-12, shown
    assert nice_floor(ex.hda) == ex.hda and nice_floor(ex.head) == ex.head
    ref = max(r.metrics["pes_peak_after_arrival_tracks"] for r in seeks)
    head_m = ex.head * ref * plan._HEAD_RADIUS_M / default_config().servo.tracks_per_rad
    assert 0.4 * video.TARGET_HEAD_OFFSET_M <= head_m <= video.TARGET_HEAD_OFFSET_M + 1e-12
    assert ex.band_tracks == pytest.approx(2 * ref)
    fixed = auto_exaggeration(seeks, exaggerate=1000, head_exaggerate=1)
    assert (fixed.hda, fixed.head) == (1000.0, 1.0)


# --------------------------------------------------------------- rendered clips
def test_clip_has_the_requested_frames_size_and_motion(tmp_path, seeks):
    out = render_result(seeks[0], tmp_path / "clip.mp4", slowmo=10, fps=30, duration_s=0.03,
                        quiet=True, **SMALL)
    assert out == tmp_path / "clip.mp4" and out.stat().st_size > 1000
    frames, fps = read_video(out)
    assert frames.shape == (10, 240, 320, 3), "t = 0 .. 30 ms every 1/300 s"
    assert fps == 30.0
    meta = next(imageio_ffmpeg.read_frames(str(out)))
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p"), meta
    view = frames[:, :_view_height(240)].astype(float)
    step = np.abs(np.diff(view, axis=0)).mean(axis=(1, 2, 3))
    assert np.count_nonzero(step > 0.05) >= 7, f"the 3-D view moves: {step}"
    assert np.abs(view[-1] - view[0]).mean() > 0.5
    strip = frames[:, _view_height(240) + 20:].astype(float)
    assert np.abs(strip[-1] - strip[0]).mean() > 0.5, "the PES trace grows"
    assert not list(tmp_path.glob(".clip*")), "no temporary file left behind"
    # the sidecar records what was rendered: configuration, seed, versions, factors
    side = json.loads((tmp_path / "clip.json").read_text())
    run = side["runs"][0]
    assert run["seed"] == seeks[0].seed and run["gain"] == seeks[0].gain
    assert run["config"]["hda"]["mass_kg"] == seeks[0].config.hda.mass_kg
    assert "mujoco" in run["versions"] and "slow motion" in side["factors"]


def test_default_size_is_at_least_640x480(tmp_path, seeks):
    out = render_result(seeks[1], tmp_path / "full.mp4", slowmo=1, quiet=True)
    frames, _ = read_video(out)
    # 39.7 ms at real time and 30 fps: t = 0 and 33.3 ms
    assert frames.shape == (2, 480, 640, 3)


def test_comparison_halves_differ_only_once_the_runs_do(tmp_path, seeks):
    # frames at 0, 4, 8, 12 ms: at 0 both runs rest on the start track; at 12 ms L = 0
    # still rings while L_opt has settled
    out = render_comparison(seeks, ["without", "with"], tmp_path / "cmp.mp4", slowmo=10,
                            fps=25, duration_s=0.012, quiet=True, **SMALL)
    frames, _ = read_video(out)
    assert len(frames) == 4

    def worst_block(frame):
        # largest mean difference over 8 x 8 blocks between the halves' 3-D views, below
        # the labels (which differ by design) and right of the 2-pixel panel separator
        v = frame[40:136].astype(float)
        d = np.abs(v[:, 4:156] - v[:, 164:316]).mean(axis=2)
        return d.reshape(12, 8, 19, 8).mean(axis=(1, 3)).max()

    worst = [worst_block(f) for f in frames]
    assert worst[0] < 12.0, f"identical runs at t = 0: only codec noise differs: {worst}"
    assert worst[-1] > 20.0 and worst[-1] > 3 * worst[0], f"the heads differ at 12 ms: {worst}"


def test_exaggeration_1_versus_1000_moves_the_hda(tmp_path, seeks):
    t = 0.004  # HDA angle -4.0e-4 rad: x1000 is 0.4 rad on screen, x1 a tenth of a pixel
    imgs = {}
    for g in (1, 1000):
        p = render_still(seeks[:1], tmp_path / f"g{g}.png", t_s=t, exaggerate=g,
                         head_exaggerate=1, **SMALL)
        from PIL import Image

        imgs[g] = np.asarray(Image.open(p)).astype(float)
    rest = render_still(seeks[:1], tmp_path / "rest.png", t_s=0.0, exaggerate=1,
                        head_exaggerate=1, **SMALL)
    from PIL import Image

    imgs["rest"] = np.asarray(Image.open(rest)).astype(float)
    # HDA region: the middle of the 3-D view, below the labels, above the strip
    h = _view_height(240)
    region = (slice(40, h), slice(40, 280))
    moved = np.abs(imgs[1000][region] - imgs[1][region]).mean()
    true_scale = np.abs(imgs[1][region] - imgs["rest"][region]).mean()
    assert moved > 5.0, moved  # measured 13.9 (grey levels, mean over the region)
    assert moved > 20 * true_scale, (moved, true_scale)  # true scale: 0.11


def test_head_marker_turns_green_inside_the_settle_band(tmp_path, seeks):
    from PIL import Image

    t = 0.012  # L = 0: PES ~ +0.1 to +0.4 tracks (outside 0.1); L_opt: settled at 9.65 ms
    pes = [float(np.interp(t, r.signals["time_s"], r.signals["pes_tracks"])) for r in seeks]
    assert abs(pes[0]) >= 0.1 > abs(pes[1]), pes
    img = np.asarray(Image.open(render_still(seeks, tmp_path / "s.png", t_s=t, **SMALL)))
    view = img[40:_view_height(240)].astype(int)
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    red = (r > 170) & (g < 100) & (b < 100)
    green = (g > 170) & (r < 110) & (b < 130)
    assert red[:, :160].sum() >= 4 and green[:, :160].sum() == 0, "off track: red"
    assert green[:, 160:].sum() >= 4 and red[:, 160:].sum() == 0, "on track: green"


def test_still_frames_are_deterministic(tmp_path, seeks):
    from PIL import Image

    a = np.asarray(Image.open(render_still(seeks, tmp_path / "a.png", t_s=0.01, **SMALL)))
    b = np.asarray(Image.open(render_still(seeks, tmp_path / "b.png", t_s=0.01, **SMALL)))
    np.testing.assert_array_equal(a, b)


def test_failed_render_leaves_no_file(tmp_path, seeks, monkeypatch):
    calls = []

    def boom(self, t_s):
        calls.append(t_s)
        if len(calls) == 3:
            raise RuntimeError("disk on fire")
        return np.zeros((self.height, self.width, 3), np.uint8)

    monkeypatch.setattr(video._Composer, "frame", boom)
    with pytest.raises(RuntimeError, match="disk on fire"):
        render_result(seeks[0], tmp_path / "x.mp4", slowmo=10, duration_s=0.03, quiet=True,
                      **SMALL)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kwargs, match", [
    # video options are not scenario options, and the library names the parameter
    ({"width": 321}, r"^width = 321 is not allowed: expected an even number"),
    ({"height": 30}, r"^height = 30 is not allowed: expected an even number of pixels >= 150"),
    ({"height": 149}, r"^height = 149 is not allowed"),
    ({"fps": 0}, r"^fps = 0 is not allowed"),
    ({"slowmo": -1.0}, r"^slowmo = -1.0 is not allowed"),
    ({"exaggerate": 0.5}, r"^exaggerate = 0.5 is not allowed: expected a factor >= 1"),
    ({"head_exaggerate": math.inf}, r"^head_exaggerate = inf is not allowed"),
    ({"duration_s": -0.01}, r"^duration_s = -0.01 is not allowed"),
    ({"out": "clip.avi"}, r"^out_path = '.*clip.avi' is not allowed: expected a file name ending"),
    ({"camera": "nope"}, r"^camera = 'nope' is not allowed: expected 'auto' or one of"),
])
def test_bad_options(tmp_path, seeks, kwargs, match):
    kwargs = dict(kwargs)
    out = tmp_path / kwargs.pop("out", "clip.mp4")
    with pytest.raises(OptionError, match=match):
        render_result(seeks[0], out, quiet=True, **{**SMALL, **kwargs})
    assert not out.exists()


def test_comparison_needs_one_label_per_run(tmp_path, seeks):
    with pytest.raises(OptionError, match=r"labels = \['one'\] is not allowed: expected 2"):
        render_comparison(seeks, ["one"], tmp_path / "c.mp4", quiet=True)


# --------------------------------------------------------------- the command line
def test_cli_render_windup_compare(tmp_path):
    out = tmp_path / "renders" / "windup.mp4"
    proc = subprocess.run(
        [ADCS_MJ, "render", "windup", "--tracks", "200", "--compare", "--slowmo", "5",
         "--width", "320", "--height", "240", "--out", str(out), "--json"],
        capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rec = json.loads(proc.stdout)
    frames, fps = read_video(out)
    assert rec["out"] == str(out) and rec["compare"] is True
    assert frames.shape == (rec["frames"], 240, 320, 3)
    assert rec["frames"] == len(frame_times(rec["span_ms"] * 1e-3, 5.0, 30.0))
    assert rec["backend"] in ("egl", "osmesa") or rec["backend"]
    gains = [r["gain"] for r in rec["runs"]]
    assert gains == [0.0, pytest.approx(default_config().l_opt, rel=1e-12)]
    s = [r["settle_ms"] for r in rec["runs"]]
    assert s[1] < s[0], f"ADCS settles the seek sooner: {s}"
    assert "[render]" in proc.stderr, "progress on stderr"


def test_cli_render_rejects_a_non_mp4_out(tmp_path):
    proc = subprocess.run([ADCS_MJ, "render", "windup", "--out", str(tmp_path / "w.gif")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "--out" in proc.stderr and ".mp4" in proc.stderr and "Traceback" not in proc.stderr


def test_cli_render_vibration_in_process(tmp_path, capsys):
    from adcs_mj.cli import main

    out = tmp_path / "vib.mp4"
    assert main(["render", "vibration", "--duration", "0.05", "--slowmo", "1", "--fps", "60",
                 "--width", "160", "--height", "150", "--out", str(out), "--json",
                 "--quiet"]) == 0
    rec = json.loads(capsys.readouterr().out)
    frames, fps = read_video(out)
    # 50 ms (last sample 49.95 ms) at real time and 60 fps: t = 0, 1/60 s, 2/60 s
    assert frames.shape == (3, 150, 160, 3) and fps == 60.0
    assert rec["frames"] == 3 and rec["compare"] is False and len(rec["runs"]) == 1


# --------------------------------------------------------------- media round trip, interrupts
def test_mediapy_reads_the_videos_back(tmp_path, seeks):
    """What a notebook user calls: ``mediapy.read_video`` on a rendered clip.

    mediapy 1.2 passes ``-vsync`` to ffmpeg, which the ffmpeg 9 of imageio-ffmpeg 0.8
    rejects ("Unable to parse video header"); pyproject.toml bounds imageio-ffmpeg below
    0.8. Rendering points mediapy at the ffmpeg it encoded with.
    """
    import mediapy

    out = render_result(seeks[0], tmp_path / "clip.mp4", slowmo=10, fps=30, duration_s=0.03,
                        quiet=True, **SMALL)
    video_ = mediapy.read_video(out)
    ours, fps = read_video(out)
    assert video_.shape == (10, 240, 320, 3) and video_.dtype == np.uint8
    assert video_.metadata.fps == fps == 30.0
    np.testing.assert_array_equal(np.asarray(video_), ours, err_msg="the same decoded frames")


def test_mediapy_reads_the_videos_in_a_fresh_process(tmp_path, seeks):
    """With the ffmpeg imageio-ffmpeg ships, set as mediapy's documentation says."""
    out = render_result(seeks[0], tmp_path / "clip.mp4", slowmo=10, fps=30, duration_s=0.02,
                        quiet=True, **SMALL)
    code = ("import sys, shutil, mediapy, imageio_ffmpeg\n"
            "if shutil.which('ffmpeg') is None:\n"
            "    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())\n"
            "v = mediapy.read_video(sys.argv[1])\n"
            "print(v.shape, v.metadata.fps)\n")
    proc = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["(7,", "240,", "320,", "3)", "30.0"]


def test_ctrl_c_during_render_exits_130_with_one_line_and_no_file(tmp_path):
    import os
    import signal
    import time

    out = tmp_path / "w.mp4"
    # a terminal's Ctrl-C: SIGINT to the whole foreground process group
    proc = subprocess.Popen([ADCS_MJ, "render", "windup", "--width", "320", "--height", "240",
                             "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        lines = []
        for line in proc.stderr:  # wait until frames are being encoded
            lines.append(line)
            if line.startswith("[render]"):
                break
        time.sleep(1.0)
        os.killpg(proc.pid, signal.SIGINT)
        _, rest = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = "".join(lines) + rest
    assert proc.returncode == 130, err
    messages = [ln for ln in err.splitlines() if not ln.startswith("[")]
    assert messages == ["adcs-mj render: interrupted"], err
    assert list(tmp_path.iterdir()) == [], "no partial video, temporary file or sidecar"
