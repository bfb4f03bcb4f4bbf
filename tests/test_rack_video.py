"""The rack's video: real headless MuJoCo rendering and real ffmpeg, at a tiny size.

Checked against independent facts: the frame count is the replay's arithmetic, the two
panels are the same picture at rest (t = 0: both runs start from the same state) and
differ once the neighbours seek, and the strip's trace of the victim's PES without ADCS
spans more pixels than with ADCS, by the ratio of their peaks.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from adcs_mj.cli import main
from adcs_mj.config import default_config
from adcs_mj.errors import OptionError
from adcs_mj.physics.rack import RackConfig
from adcs_mj.studies.videos import render_rack
from adcs_mj.viz.overlay import _RUN_COLOURS
from adcs_mj.viz.rack_video import RackVideo
from adcs_mj.viz.video import frame_times, read_video

CFG = default_config()
RACK = RackConfig(drives=2)
W, H, FPS, SLOWMO, DUR = 192, 240, 10.0, 50.0, 0.02


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    out = tmp_path_factory.mktemp("rackvid") / "rack.mp4"
    path, rec, runs = render_rack(CFG, RACK, out, duration_s=DUR, seek_rate_hz=300.0,
                                  width=W, height=H, fps=FPS, slowmo=SLOWMO, quiet=True)
    return path, rec, runs


def _panels(frame, view_h, top=34):
    """The two 3-D views below their labels, as int arrays."""
    half = frame.shape[1] // 2
    v = frame[top:view_h].astype(int)
    return v[:, 2:half - 2], v[:, half + 2:2 * half - 2]


def test_video_file_frames_and_size(video):
    path, rec, runs = video
    frames, fps = read_video(path)
    span = float(runs[0][0].signals["time_s"][-1])
    n = len(frame_times(span, SLOWMO, FPS))
    assert n == math.floor(span * SLOWMO * FPS + 1e-9) + 1 == 10
    assert frames.shape == (n, H, W, 3) and fps == FPS and rec["frames"] == n
    side = json.loads(path.with_suffix(".json").read_text())
    assert side["frames"] == n and side["rack"]["drives"] == 2
    assert [r[0]["gain"] for r in side["runs"]] == [0.0, CFG.l_opt]
    assert side["runs"][0][0]["config"] and side["runs"][0][0]["versions"]["mujoco"]


def test_panels_agree_at_rest_and_differ_once_the_neighbours_seek(video):
    path, rec, runs = video
    v = RackVideo(runs, RACK, ["a", "b"], 0, width=W, height=H, fps=FPS, slowmo=SLOWMO)
    try:
        first, last = v.frame(0.0), v.frame(float(v.t_frames[-1]))
        view_h = v.view_h
        # at t = 0 both runs are at rest in the same state: the same picture
        a0, b0 = _panels(first, view_h)
        assert np.array_equal(a0, b0)
        # at the end the HDAs (x100) and the victim's heads differ between the runs
        a1, b1 = _panels(last, view_h)
        assert np.mean(np.abs(a1 - b1)) > 0.5
        # the strip: the victim's PES without ADCS (first colour) spans more rows than
        # with ADCS (second colour); its peak is over 10x larger
        strip = last[view_h + v.info_h:].astype(int)

        def rows(colour):
            hit = np.all(np.abs(strip - np.array(colour)) < 40, axis=2)
            return int(np.count_nonzero(hit.any(axis=1)))

        p0 = max(abs(runs[0][0].signals["pes_tracks"]))
        p1 = max(abs(runs[1][0].signals["pes_tracks"]))
        assert p0 > 10 * p1
        assert rows(_RUN_COLOURS[0]) > 3 * max(1, rows(_RUN_COLOURS[1]))
    finally:
        v.close()
    # the encoded video keeps it: panels near-equal at first, apart at last
    frames, _ = read_video(path)
    a0, b0 = _panels(frames[0], view_h)
    a1, b1 = _panels(frames[-1], view_h)
    assert np.mean(np.abs(a0 - b0)) < 0.25 * np.mean(np.abs(a1 - b1))


def test_bad_video_options_are_named(video):
    _, _, runs = video
    with pytest.raises(OptionError, match="victim"):
        RackVideo(runs, RACK, ["a", "b"], 2, width=W, height=H)
    with pytest.raises(OptionError, match="height"):
        RackVideo(runs, RACK, ["a", "b"], 0, width=W, height=241)
    with pytest.raises(OptionError, match="labels"):
        RackVideo(runs, RACK, ["a"], 0, width=W, height=H)


def test_cli_render_rack_and_rack_render(tmp_path, capsys):
    out = tmp_path / "r.mp4"
    assert main(["render", "rack", "--drives", "2", "--duration", "0.01", "--width", "128",
                 "--height", "150", "--fps", "10", "--slowmo", "50", "--out", str(out),
                 "--json", "--quiet"]) == 0
    rec = json.loads(capsys.readouterr().out)
    frames, _ = read_video(out)
    assert rec["what"] == "rack" and rec["frames"] == len(frames) == 5
    assert rec["runs"][0]["gain"] == 0.0 and rec["runs"][1]["gain"] == CFG.l_opt
    assert rec["runs"][0]["victim_pes_sigma_tracks"] > rec["runs"][1]["victim_pes_sigma_tracks"]
    # rack --render: the command's own run is the right panel
    v = tmp_path / "v.mp4"
    assert main(["rack", "--drives", "2", "--duration", "0.01", "--no-alone", "--render",
                 str(v), "--render-size", "128x150", "--render-fps", "2", "--json",
                 "--quiet"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["render"]["out"] == str(v) and v.exists() and v.with_suffix(".json").exists()
    got = read_video(v)[0]
    assert got.shape[0] == rec["render"]["frames"] and got.shape[1:] == (150, 128, 3)
    assert main(["rack", "--drives", "2", "--duration", "0.01", "--render",
                 str(tmp_path / "x.avi")]) == 2
    assert main(["rack", "--drives", "2", "--duration", "0.01", "--no-alone", "--render",
                 str(tmp_path / "y.mp4"), "--render-size", "100x151"]) == 2
    assert "height" in capsys.readouterr().err and not (tmp_path / "y.mp4").exists()
