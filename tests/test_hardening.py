"""Issue 21: nothing unbounded, nothing left behind, nothing misleading.

One table per class of defect, each row a new input that used to hang, crash, run
unbounded, leave files or say the wrong thing; every row now ends in one error line
naming the option or field, exit status 2, and nothing written (the harness of
``tests/test_bad_inputs.py``). Then the mechanisms themselves: the work estimate's
physics steps, SIGTERM, stale partial files, resumed sweep chunks, the Python API's
type errors.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_bad_inputs import _error_line, _run, _tree, workdir  # noqa: F401 - the fixture

from adcs_mj import budget as _budget

LONG_NAME = "a" * 300 + ".toml"

#: class 1: work estimated from what it costs -- physics steps, frames, rows, buffers
WORK = [
    ("simulate vibration --timestep 1e-12", r"--timestep = 1e-12 .*at most 100000 physics "
     r"steps per servo sample \(a timestep >= 5e-10 s at 20000 Hz; got 5e\+07 steps\)"),
    ("render windup --out v.mp4 --timestep 1e-12", r"--timestep = 1e-12 .*physics steps"),
    ("seek-stats --timestep 1e-12", r"--timestep = 1e-12 .*physics steps"),
    ("simulate vibration --config delaybig.toml", r"sensor\.delay_s = 1000000\.0 .*at most "
     r"200 servo periods \(0\.01 s at 20000 Hz\)"),
    ("analyze --config delaybig.toml", r"sensor\.delay_s = 1000000\.0"),
    ("sweep --scenario vibration --grid sensor.delay_s=0,100 --out sw",
     r"sensor\.delay_s = 100\.0 .*200 servo periods"),
    ("sweep --scenario vibration --grid freq=10:100:1000000000 --out sw",
     r"--grid = 'freq=10:100:1000000000' .*N <= 1000000"),
    ("sweep --scenario vibration --grid freq=10:100:1000 --grid amp=0.1:1:1000 "
     "--grid gain=0,opt --out sw", r"--grid = '2000000 points' .*at most 1000000 rows"),
    ("sweep --scenario vibration --mc 1000000000 --vary K_t=tol:0.03 --out sw",
     r"--mc = 1000000000 .*at most 1000000 rows: 1 grid point\(s\) x 1000000000"),
    ("sweep --scenario vibration --grid gain=0,opt --mc 600000 --vary K_t=tol:0.03 "
     "--out sw", r"--mc = 600000 .*2 grid point\(s\) x 600000 .*1\.2e\+06 rows"),
    ("sweep --study tolerances --mc 100000000 --out sw", r"--mc = 100000000 .*1000000 rows"),
    ("render windup --out v.mp4 --slowmo 1e6", r"--slowmo = 1000000\.0 .*plays at most "
     r"10 min: .*frames .*a slow motion of at most ~"),
    ("render vibration --out v.mp4 --slowmo 1e5 --fps 240", r"--slowmo = 100000\.0"),
    ("render rack --out v.mp4 --slowmo 30000", r"--slowmo = 30000\.0 .*0\.1 s replayed at "
     r"x30000 is 9e\+04 frames"),
]

#: class 2: every input file checked as a file (regular, bounded, shallow, nameable)
FILES = [
    (f"{cmd} --config {name}", pat)
    for cmd in ("analyze", "simulate vibration", "rack", "validate --quick",
                "sweep --scenario rack --out sw", "render rack --out v.mp4", "config --dump",
                "design --out d.toml")
    for name, pat in (
        ("fifo.toml", r"--config = 'fifo\.toml' .*\(it is a FIFO, not a regular file\)"),
        ("/dev/zero", r"--config = '/dev/zero' .*a character device, not a regular file"),
        ("adir.npz", r"--config = 'adir\.npz' .*\(it is a folder\)"),
        ("big.toml", r"--config = 'big\.toml' .*\(it is 2000000 bytes, at most 1048576"),
        ("deep.toml", r"--config = 'deep\.toml' .*nested at most 16 levels deep"),
        ("deeparray.toml", r"--config = 'deeparray\.toml' .*nested at most 16 levels"),
        (LONG_NAME, r"--config = 'a{300}\.toml' .*a name in it is 305 bytes long, at most "
                    r"255"),
    )
] + [
    ("analyze --config ''", r"--config = '' .*\(the path is empty\)"),
    ("analyze --config nul.toml", r"--config = 'nul\.toml' .*valid TOML"),
]

#: class 4: outputs checked before work (design used to design first)
OUTPUTS = [
    ("design --out d.txt", r"--out = 'd\.txt' .*ending in \.toml"),
    ("design --out /proc/d.toml", r"--out = '/proc/d\.toml' .*cannot create files"),
    ("design --out xdir.toml", r"--out = 'xdir\.toml' .*is a folder"),
    ("design --out afile.txt/d.toml", r"afile\.txt is a file, not a folder"),
    ("simulate vibration --out side.csv", r"--out = 'side\.csv' .*side\.csv\.json is a "
                                          r"folder"),
]

#: class 5: messages name what the user typed
MESSAGES = [
    ("sweep --mc 1e9 --scenario vibration --out sw",
     r"^adcs-mj sweep: error: argument --mc: invalid int value: '1e9'"),
    ("simulate vibration --axis q", r"^adcs-mj simulate: error: argument --axis"),
    ("config", r"^adcs-mj config: error: the following arguments are required: --dump"),
    ("config --dump --config neg.toml", r"hda\.mass_kg = -1\.0"),
]

#: class 3: physical ranges, and what the physics step can integrate
RANGES = [
    ("simulate vibration --config gainerr.toml",
     r"sensor\.gain_error = 1000000\.0 .*within \(-1, 1\]"),
    ("simulate vibration --config noisebig.toml",
     r"sensor\.noise_rms_g = 1000000\.0 .*0 to 10 g rms"),
    ("analyze --config density.toml", r"sensor\.noise_density_g_rthz = 1000\.0"),
    ("analyze --config resonance.toml", r"sensor\.resonance_hz = 1000000000000\.0 .*1 MHz"),
    ("analyze --config separation.toml", r"sensor\.separation_m = 100\.0 .*0\.5 m"),
    ("analyze --config coupling.toml", r"adcs\.coupling_error = 50\.0 .*\(-1, 10\]"),
    ("analyze --config mountfast.toml",
     r"hda\.rotation_freq_hz = 1000000000\.0 .*< 5000 Hz \(5% of the physics step rate"),
    ("simulate vibration --timestep 5e-5 --config mount2k.toml",
     r"hda\.translation_freq_hz = 2000\.0 .*< 1000 Hz"),
    ("simulate shock --snubbers on --config stiffstop.toml",
     r"snubber\.stiffness_n_per_m = 1000000000000000\.0 .*contact rings at 3\.16e\+06 Hz"),
    ("rack --config overlap.toml", r"rack\.positions_m = .*at least 0\.04 m apart \(drives 0 "
     r"and 1 are 0\.01 m apart: they overlap"),
    ("validate --quick --config overlap.toml", r"rack\.positions_m = .*overlap"),
    ("simulate random --duration 0.2 --psd 10:0.01,100:1e9",
     r"--psd = '10:0\.01,100:1e9' .*at most 333\.3 rms .*9\.129e\+04 rms"),
    # empty lists given to list options (they ran everything)
    ("seek-stats --lengths ''", r"--lengths = '' .*an empty list"),
    ("reproduce --out rep --only ''", r"--only = '' .*analysis numbers"),
    ("seek-stats --lengths 10,20 --mix 3", r"--mix = 3 .*nothing with --lengths"),
]

#: the fresh tour's findings (scripts/tour_bad_inputs.py), now refusals
TOUR = [
    ("simulate vibration --duration 1e308", r"--duration = 1e\+308 .*fits in memory"),
    ("simulate impulse --contact-ms 1e9", r"--contact-ms = 1000000000\.0 .*<= 100 ms"),
    ("simulate windup --seek-ms 1e9", r"--seek-ms = 1000000000\.0 .*fits in memory"),
    ("bench --worlds 1000000000", r"--worlds = 1000000000 .*within 7 days"),
    ("render windup --out v.mp4 --width 100000", r"--width = 100000 .*from 64 to 8192"),
    ("rack --render v.mp4 --render-size 100000x150", r"--render-size = '100000x150'"),
    ("simulate vibration --out " + "o" * 300 + ".npz",
     r"--out = 'o{300}\.npz' .*a name in it is 304 bytes long"),
    ("--config x.toml analyze", r"^adcs-mj: error: --config goes after the command"),
]

CASES = WORK + FILES + OUTPUTS + MESSAGES + RANGES + TOUR


@pytest.fixture
def files(workdir):  # noqa: F811 - the fixture of test_bad_inputs, plus this module's
    os.mkfifo(workdir / "fifo.toml")
    (workdir / "big.toml").write_text(" " * 2_000_000)
    (workdir / "deep.toml").write_text("[" + "a." * 2000 + "b]\n")
    (workdir / "deeparray.toml").write_text("x = " + "[" * 3000 + "]" * 3000 + "\n")
    (workdir / "delaybig.toml").write_text("[sensor]\ndelay_s = 1e6\n")
    (workdir / "nul.toml").write_bytes(b"[hda]\x00\n")
    (workdir / "side.csv.json").mkdir()
    (workdir / "xdir.toml").mkdir()
    for name, text in (("gainerr", "[sensor]\ngain_error = 1e6\n"),
                       ("noisebig", "[sensor]\nnoise_rms_g = 1e6\n"),
                       ("density", "[sensor]\nnoise_density_g_rthz = 1e3\n"),
                       ("resonance", "[sensor]\nresonance_hz = 1e12\n"),
                       ("separation", "[sensor]\nseparation_m = 100.0\n"),
                       ("coupling", "[adcs]\ncoupling_error = 50.0\n"),
                       ("mountfast", "[hda]\nrotation_freq_hz = 1e9\n"),
                       ("mount2k", "[hda]\ntranslation_freq_hz = 2000.0\n"
                                   "rotation_freq_hz = 2500.0\n"),
                       ("stiffstop", "[snubber]\nstiffness_n_per_m = 1e15\n"),
                       ("overlap", "[rack]\ndrives = 2\npositions_m = [[0.0, 0.0, 0.0], "
                                   "[0.01, 0.0, 0.0]]\n")):
        (workdir / f"{name}.toml").write_text(text)
    return workdir


def test_the_tables_are_large_enough():
    assert len(CASES) >= 100 and len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("line,pattern", CASES, ids=[c[0][:90] for c in CASES])
def test_refused_up_front(line, pattern, files, capsys, monkeypatch):
    from adcs_mj.simulation import simulator

    def no_run(self):
        raise AssertionError("simulated before refusing")

    monkeypatch.setattr(simulator.Simulator, "run", no_run)
    before = _tree(files)
    code, out, err = _run(shlex.split(line) + ["--quiet"], capsys)
    assert code == 2, err
    msg = _error_line(err)
    assert re.match(r"^adcs-mj( [a-z-]+)?: error: ", msg), msg
    assert re.search(pattern, msg), msg
    assert out == ""
    assert _tree(files) == before


# -- the work estimate ------------------------------------------------------------------
def test_estimate_counts_physics_steps():
    # 1e-9 s at 20 kHz: 50 000 steps per sample, each beyond the 2 measured costing
    # US_PER_STEP more than the per-sample figure
    est = _budget.estimate(0.3, 20000.0, steps_per_sample=50_000)
    samples = math.floor(0.3 * 20000 + 1e-9) + 1
    assert est["steps"] == samples * 50_000
    per = _budget.US_PER_SAMPLE + (50_000 - 2) * _budget.US_PER_STEP
    assert est["wall_s"] == pytest.approx(samples * per * 1e-6)
    assert _budget.estimate(0.3, 20000.0)["wall_s"] == pytest.approx(
        samples * _budget.US_PER_SAMPLE * 1e-6)


def test_a_tiny_timestep_is_announced_then_refused_naming_it(files, capsys, monkeypatch):
    from adcs_mj.simulation import simulator

    class Stop(Exception):
        pass

    def stop(self):
        raise Stop

    monkeypatch.setattr(simulator.Simulator, "run", stop)
    monkeypatch.setattr(_budget, "available_memory_bytes", lambda: 1 << 40)
    with pytest.raises(Stop):  # announced: the steps, not only the samples
        _run(["simulate", "vibration", "--timestep", "1e-9", "--duration", "0.05"], capsys)
    err = capsys.readouterr().err
    assert re.search(r"\[simulate\] estimate: 1e\+03 samples \(5e\+07 physics steps\)", err)
    # 100 s of it would take weeks: refused naming --timestep and a timestep that fits
    code, _, err = _run(["simulate", "vibration", "--timestep", "1e-9", "--duration", "100",
                         "--quiet"], capsys)
    assert code == 2
    msg = _error_line(err)
    assert msg.startswith("adcs-mj simulate: error: --timestep = 1e-09 is not allowed: "
                          "expected work that ends within 7 days: 50000 physics steps"), msg
    fits = float(re.search(r"a timestep of ~([0-9.e+-]+) s", msg).group(1))
    samples = 100 * 20000 + 1
    steps_fit = 1.0 / (20000 * fits)
    wall = samples * (_budget.US_PER_SAMPLE + (steps_fit - 2) * _budget.US_PER_STEP) * 1e-6
    assert wall <= _budget.MAX_WALL_S * 1.01


# -- interrupted is interrupted ------------------------------------------------------------
def test_sigterm_is_exit_143_and_leaves_nothing(tmp_path):
    exe = Path(sys.executable).with_name("adcs-mj")
    proc = subprocess.Popen([str(exe), "simulate", "vibration", "--duration", "20",
                             "--out", "new/sub/run.npz"], cwd=tmp_path, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    line = proc.stderr.readline()  # the first progress line: the run is under way
    assert line.startswith("[simulate"), line
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == "adcs-mj simulate: terminated"
    assert out == "" and list(tmp_path.iterdir()) == []


def test_stale_partials_of_a_killed_run_are_removed(files, capsys):
    dead = 4_194_999  # above Linux's largest pid: no such process
    stale = files / f".run.{dead}.k1ll3d00.npz"
    stale.write_bytes(b"PK\x03\x04 half a file")
    live = files / ".run.1.w0rk1ng0.npz"  # pid 1 runs: its writer may still be at work
    live.write_bytes(b"PK")
    other = files / f".other.{dead}.abcdefgh.npz"  # another target's: not ours to touch
    other.write_bytes(b"PK")
    code, _, err = _run(["simulate", "impulse", "--duration", "0.005", "--out", "run.npz",
                         "--quiet"], capsys)
    assert code == 0, err
    assert not stale.exists() and live.exists() and other.exists()
    assert np.load(files / "run.npz")["time_s"].size > 0


def test_resumed_sweep_reruns_a_truncated_chunk(files, capsys):
    args = ["sweep", "--scenario", "impulse", "--grid", "gain=0,opt", "--set",
            "duration=0.003", "--no-reference", "--no-plots", "--chunk-size", "1",
            "--workers", "1", "--executor", "threads", "--out", "sw", "--quiet", "--json"]
    code, out, err = _run(args, capsys)
    assert code == 0, err
    first = json.loads(out)
    chunks = sorted((files / "sw" / "chunks").glob("chunk-*.npz"))
    assert len(chunks) == 2
    data = chunks[1].read_bytes()
    chunks[1].write_bytes(data[: len(data) // 2])  # a run killed mid-write (old layout)
    code, out, err = _run(args + ["--resume"], capsys)
    assert code == 0, err
    again = json.loads(out)
    assert again["chunks_reused"] == 1 and again["chunks_run"] == 1
    assert again["error_with"] == first["error_with"]  # same rows, bit for bit


def test_design_checks_its_out_before_designing(files, capsys, monkeypatch):
    from adcs_mj.cli import design

    def no_design(*a, **k):
        raise AssertionError("designed before checking --out")

    monkeypatch.setattr(design, "design_compensator", no_design)
    code, _, err = _run(["design", "--out", "d.txt", "--quiet"], capsys)
    assert code == 2 and "--out = 'd.txt'" in _error_line(err)


# -- the Python API names the parameter ----------------------------------------------------
def _api_cases():
    from adcs_mj.config import default_config, load_config, with_overrides
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator

    cfg = default_config()
    scn = scenarios.impulse("x", 1e-3, duration_s=0.01)
    return [
        ("Simulator(path)", lambda: Simulator("models/thesis_drive.toml", scn),
         r"^cfg = 'models/thesis_drive\.toml' is not allowed: expected a DriveConfig "
         r"\(adcs_mj\.load_config\(PATH\) reads a file\)"),
        ("Simulator(dict)", lambda: Simulator({"hda": {}}, scn), r"^cfg = .*config_from_dict"),
        ("Simulator(None)", lambda: Simulator(None, scn), r"^cfg = None .*default_config"),
        ("Simulator(name)", lambda: Simulator(cfg, "vibration"),
         r"^scenario = 'vibration' .*a Scenario \(adcs_mj\.scenarios\.vibration\(\.\.\.\)"),
        ("with_overrides(list)", lambda: with_overrides(cfg, [("hda.mass_kg", 2.0)]),
         r"^overrides = \[\('hda\.mass_kg', 2\.0\)\] .*a mapping"),
        ("with_overrides(str cfg)", lambda: with_overrides("x.toml", {}), r"^cfg = 'x\.toml'"),
        ("load_config(int)", lambda: load_config(5), r"^path = 5 .*a path to a TOML file"),
        ("load_config(cfg)", lambda: load_config(cfg), r"^path = DriveConfig|^path = <"),
        ("load_config(list overrides)", lambda: load_config(None, [("adcs.path", "x")]),
         r"^overrides = .*a mapping"),
    ]


@pytest.mark.parametrize("i", range(9))
def test_api_type_errors_name_the_parameter(i):
    name, call, pattern = _api_cases()[i]
    with pytest.raises(TypeError) as info:
        call()
    assert re.search(pattern, str(info.value)), (name, str(info.value))


# -- class 7: videos at every accepted size -------------------------------------------------
@pytest.mark.parametrize("what", ["rack --drives 2", "windup --tracks 20 --compare"])
def test_the_smallest_accepted_frame_renders(what, tmp_path, monkeypatch, capsys):
    from adcs_mj.viz.video import read_video

    monkeypatch.chdir(tmp_path)
    code, out, err = _run(["render", *what.split(), "--duration", "0.005", "--slowmo", "100",
                           "--width", "64", "--height", "150", "--out", "v.mp4", "--quiet",
                           "--json"], capsys)
    assert code == 0, err
    frames, fps = read_video(tmp_path / "v.mp4")
    assert frames.shape[1:3] == (150, 64)  # the size the checks accept, as asked
    # the frames the record announces; the run's last sample is one period before 5 ms
    assert len(frames) == json.loads(out)["frames"] == math.floor(
        (0.005 - 1 / 20000) * 100 * 30 + 1e-9) + 1
    assert frames.std() > 0  # drawn, not blank
