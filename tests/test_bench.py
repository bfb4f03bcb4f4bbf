"""``adcs-mj bench``: the report is complete and consistent with its own numbers.

A benchmark, not a timed test: nothing here asserts a wall-clock target.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adcs_mj.cli import main
from adcs_mj.errors import OptionError, ScenarioError
from adcs_mj.scale.bench import BENCH_KEYS, run_bench

SCRIPT = Path(sys.executable).with_name("adcs-mj")
TINY = dict(duration_s=0.004, worlds=3, threads=2, repeats=3, batched_repeats=2)


def _check(rec: dict, *, worlds: int, repeats: int, batched_repeats: int):
    for key in BENCH_KEYS:
        assert key in rec, key
    for key in ("raw_step_us", "raw_zero_input_step_us", "raw_physics_model_step_us",
                "controlled_step_us", "batched_world_step_us"):
        assert np.isfinite(rec[key]) and rec[key] > 0, key
    assert rec["controlled_ratio"] == rec["controlled_step_us"] / rec["raw_step_us"]
    assert rec["batched_ratio"] == rec["batched_world_step_us"] / rec["raw_step_us"]
    assert rec["random_step_us"] == statistics.median(rec["random_samples_us"]) > 0
    assert min(c / r for c, r in zip(rec["controlled_samples_us"], rec["raw_samples_us"],
                                     strict=True)) <= rec["controlled_ratio_paired"]
    assert rec["batched_ratio_paired"] > 0
    bat, par, beside = (rec[k] for k in ("batched_samples_us", "raw_parallel_samples_us",
                                         "raw_beside_batched_samples_us"))
    assert len(par) == len(beside) == batched_repeats and min(par) > 0
    assert rec["raw_parallel_world_step_us"] == statistics.median(par)
    assert rec["raw_parallel_threads"] == min(rec["threads"], worlds)
    assert rec["raw_parallel_ratio"] == statistics.median(
        c / r for c, r in zip(par, beside, strict=True))
    assert rec["batched_vs_raw_parallel"] == statistics.median(
        b / c for b, c in zip(bat, par, strict=True))
    assert rec["batched_ratio_paired"] == statistics.median(
        b / r for b, r in zip(bat, beside, strict=True))
    assert rec["rack_drives"] == 8 and rec["rack_drive_step_us"] > 0
    assert rec["rack_ratio"] == rec["rack_drive_step_us"] / rec["controlled_step_us"]
    assert rec["random_ratio"] == rec["random_step_us"] / rec["raw_step_us"]
    assert rec["raw_step_us"] == statistics.median(rec["raw_samples_us"])
    assert rec["controlled_step_us"] == statistics.median(rec["controlled_samples_us"])
    assert rec["batched_world_step_us"] == statistics.median(rec["batched_samples_us"])
    assert len(rec["raw_samples_us"]) == len(rec["controlled_samples_us"]) == repeats
    assert len(rec["batched_samples_us"]) == batched_repeats
    assert rec["worlds"] == worlds and rec["threads"] >= 1
    n = round(rec["duration_s"] * rec["sample_rate_hz"])
    assert rec["physics_steps"] == n * rec["steps_per_sample"]
    assert rec["machine"]["cpu_count"] >= 1 and rec["versions"]["mujoco"]
    assert rec["scenario"]["name"] == "vibration" and rec["scenario"]["freq_hz"] == 80.0


def test_run_bench_reports_consistent_figures():
    rec = run_bench(**TINY)
    _check(rec, worlds=3, repeats=3, batched_repeats=2)
    assert rec["threads"] == 2
    assert rec["raw_parallel_threads"] == 2
    assert len(rec["raw_held_ctrl"]) == 4 and any(rec["raw_held_ctrl"])  # motors driven


def test_cli_bench_json_is_strict(capsys):
    code = main(["bench", "--json", "--quiet", "--duration", "0.004", "--worlds", "1",
                 "--threads", "2", "--repeats", "1", "--batched-repeats", "1"])
    out = capsys.readouterr()
    assert code == 0 and out.err == ""

    def no_constant(name):
        raise ValueError(name)

    rec = json.loads(out.out, parse_constant=no_constant)
    _check(rec, worlds=1, repeats=1, batched_repeats=1)
    assert rec["raw_parallel_threads"] == 1  # one world keeps one thread busy


def test_bench_script_prints_the_same_report():
    script = Path(__file__).resolve().parents[1] / "bench" / "bench_step.py"
    res = subprocess.run([sys.executable, str(script), "--duration", "0.004", "--worlds", "2",
                          "--repeats", "1", "--batched-repeats", "1"],
                         capture_output=True, text=True, timeout=120, check=True)
    _check(json.loads(res.stdout), worlds=2, repeats=1, batched_repeats=1)


@pytest.mark.parametrize("kwargs, error, match", [
    # the bench's own options are not scenario options; the messages name the parameter
    ({"repeats": 0}, OptionError, "repeats = 0"),
    ({"batched_repeats": 0}, OptionError, "batched_repeats = 0"),
    ({"worlds": 0}, OptionError, "worlds = 0"),
    ({"threads": 0}, OptionError, "threads = 0"),
    ({"duration_s": 0.0}, ScenarioError, "duration"),
])
def test_bad_bench_options_are_named(kwargs, error, match):
    with pytest.raises(error, match=match):
        run_bench(**{**TINY, **kwargs})


def test_cli_bad_option_exits_2():
    res = subprocess.run([str(SCRIPT), "bench", "--repeats", "0"], capture_output=True,
                         text=True, timeout=60)
    # the command line names the flag the user typed
    assert res.returncode == 2 and "--repeats = 0" in res.stderr and res.stdout == ""


def test_render_frame_cost_is_reported_and_adds_up():
    from adcs_mj.scale.bench import RENDER_KEYS, render_frame_bench

    rec = render_frame_bench(frames=2, width=320, height=240)
    for key in RENDER_KEYS:
        assert key in rec, key
    assert rec["render_error"] is None and rec["render_backend"]
    assert rec["render_frames"] == 2 and rec["render_size"] == [320, 240]
    for key in ("render_scene_ms", "render_overlay_ms"):
        assert np.isfinite(rec[key]) and rec[key] > 0, key
    assert np.isfinite(rec["render_encode_ms"]) and rec["render_encode_ms"] >= 0
    assert rec["render_frame_ms"] == (rec["render_scene_ms"] + rec["render_overlay_ms"]
                                      + rec["render_encode_ms"])
    assert rec["render_scene_ms"] == statistics.median(rec["render_scene_samples_ms"])
    assert rec["render_overlay_ms"] == statistics.median(rec["render_overlay_samples_ms"])
    assert len(rec["render_scene_samples_ms"]) == 2


def test_bench_report_carries_the_render_cost():
    from adcs_mj.scale.bench import RENDER_KEYS

    rec = run_bench(**{**TINY, "repeats": 1, "batched_repeats": 1}, render_frames=2)
    for key in RENDER_KEYS:
        assert key in rec, key
    assert rec["render_frame_ms"] > 0 and rec["render_size"] == [640, 480]
    off = run_bench(**{**TINY, "repeats": 1, "batched_repeats": 1}, render_frames=0)
    assert all(off[k] is None for k in RENDER_KEYS if k not in ("render_frames",
                                                                "render_size"))


@pytest.mark.parametrize("frames", [1, -1, 2.5])
def test_bad_render_frames_are_named(frames):
    from adcs_mj.scale.bench import render_frame_bench

    with pytest.raises(OptionError, match="render_frames"):
        render_frame_bench(frames=frames)
