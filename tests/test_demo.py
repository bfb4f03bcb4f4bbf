"""``adcs-mj demo --quick``: completes, writes its video and plots, and its summary numbers
match independent computations."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
from numpy.testing import assert_allclose
from PIL import Image

from adcs_mj.analytic import (
    sampled_closed_loop_poles,
    sampled_track_error_response,
    stability_limit,
)
from adcs_mj.cli import demo as demo_cli
from adcs_mj.cli import main
from adcs_mj.config import DriveConfig
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(["demo", "--out", str(out), "--quick", "--json", "--quiet"])
    assert status == 0
    return out, json.loads(buf.getvalue(), parse_constant=lambda t: pytest.fail(t))


def test_summary_numbers(quick):
    _, rec = quick
    assert rec["L_opt"] == CFG.l_opt
    lim = stability_limit(CFG, "none")
    assert_allclose(rec["stability_limit"], lim, rtol=1e-12)
    assert_allclose(rec["stability_margin"], lim / CFG.l_opt, rtol=1e-12)
    # the digital loop's limit: |z| crosses 1 there
    dig = rec["digital_stability_limit"]
    assert np.abs(sampled_closed_loop_poles(CFG, 0.999 * dig, "none")).max() < 1.0
    assert np.abs(sampled_closed_loop_poles(CFG, 1.001 * dig, "none")).max() > 1.0


def test_seek_saving_matches_independent_runs(quick):
    _, rec = quick
    s = rec["seek"]
    ref = [Simulator(CFG, scenarios.seek(400), gain=g).run().metrics["settle_ms"]
           for g in (0.0, "opt")]
    assert (s["settle_ms_without"], s["settle_ms_with"]) == tuple(ref)
    assert_allclose(s["settle_saved_ms"], ref[0] - ref[1], atol=1e-12)
    assert s["settle_saved_ms"] > 5.0, "ADCS removes the wind-up ringing after a seek"


def test_vibration_reduction_matches_sampled_loop(quick):
    _, rec = quick
    v = rec["vibration"]
    assert v["filter"] == "lp400" and v["freq_hz"] == 80.0
    e = [abs(sampled_track_error_response(CFG, g, f, [80.0])[0])
         for g, f in ((0.0, "none"), (CFG.l_opt, "lp400"))]
    assert_allclose(v["amplitude_without_tracks"], v["amp_g"] * 9.80665 * e[0], rtol=1e-3)
    assert_allclose(v["reduction_factor"], e[0] / e[1], rtol=2e-3)
    assert v["reduction_factor"] > 2.0
    # the unfiltered path cancels far more (the 20 kHz loop's residual only)
    e_unf = abs(sampled_track_error_response(CFG, CFG.l_opt, "none", [80.0])[0])
    assert_allclose(v["unfiltered_reduction_factor"], e[0] / e_unf, rtol=2e-3)
    assert v["unfiltered_reduction_factor"] > 20.0


def test_files_written(quick):
    out, rec = quick
    f = rec["files"]
    for key in ("seek_plot", "vibration_plot", "root_locus_plot", "error_surface_plot",
                "still"):
        data = open(f[key], "rb").read()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, key
        assert str(out) in f[key]
    img = np.asarray(Image.open(f["still"]).convert("RGB"), float)
    assert img.shape[:2] == (240, 320) and img.std() > 20
    # the two halves (without / with ADCS) differ
    left, right = img[:, :160], img[:, 160:]
    assert np.mean(np.abs(left - right)) > 1.0
    video = open(f["video"], "rb").read()
    assert len(video) > 5000 and video[4:8] == b"ftyp", "an MP4"
    # the numbers are saved with what produced them
    saved = json.loads(open(f["summary"]).read())
    assert saved["L_opt"] == rec["L_opt"] and saved["seed"] == rec["seed"]
    assert saved["config"]["servo"]["sample_rate_hz"] == CFG.servo.sample_rate_hz
    assert "mujoco" in saved["versions"]


def test_summary_text(quick):
    _, rec = quick
    text = demo_cli.summary(rec)
    assert f"{rec['L_opt']:.5g}" in text
    assert f"{rec['stability_margin']:.1f} x L_opt" in text
    assert f"{rec['seek']['settle_saved_ms']:.2f} ms saved" in text
    assert f"{rec['vibration']['reduction_factor']:.2f} x smaller" in text
    assert rec["files"]["video"] in text


def test_default_is_the_real_demo():
    import argparse

    p = argparse.ArgumentParser()
    demo_cli.add_arguments(p)
    args = p.parse_args([])
    assert not args.quick and args.out == "renders" and args.tracks == 400.0


def test_bad_filter_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["demo", "--out", str(tmp_path), "--quick", "--vib-filter", "lp300"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--vib-filter" in err[0] and "lp300" in err[0], err


@pytest.mark.parametrize("tracks", ["0", "nan"])
def test_bad_tracks_exit_2_before_any_work(tracks, tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "d"), "--quick", "--quiet",
                 "--tracks", tracks]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--tracks" in err[0], err
    assert not (tmp_path / "d").exists(), "nothing written"
