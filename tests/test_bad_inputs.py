"""Bad inputs across every command: each ends with its exit status, ONE error line on
stderr naming the option (or field) and the value, and no file left behind.

Every case runs ``adcs-mj`` in-process in an empty folder that holds only the fixtures
below; the folder's contents are compared before and after. Cases that would simulate
are refused before any work (the table runs in seconds); the few that must run a
little (a divergence, the interrupt, a full disk) are separate tests.
"""

from __future__ import annotations

import errno
import math
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from adcs_mj.cli import main

#: (command line, exit status, regex the one error line must match)
CASES = [
    # -- output paths, checked before any work (section 1 of the issue) -----------------
    ("simulate vibration --out /proc/run.npz", 2,
     r"--out = '/proc/run\.npz' .*cannot create files in /proc"),
    ("simulate vibration --out afile.txt/run.npz", 2,
     r"--out = 'afile\.txt/run\.npz' .*afile\.txt is a file, not a folder"),
    ("simulate vibration --out adir.npz", 2, r"--out = 'adir\.npz' .*is a folder"),
    ("simulate vibration --out run.txt", 2, r"--out = 'run\.txt' .*\.npz or \.csv"),
    ("simulate vibration --out ''", 2, r"--out = '' .*\.npz or \.csv"),
    ("simulate vibration --render adir.mp4", 2, r"--render = 'adir\.mp4' .*is a folder"),
    ("simulate vibration --render afile.txt/v.mp4", 2,
     r"--render = 'afile\.txt/v\.mp4' .*not a folder"),
    ("simulate vibration --render v.avi", 2, r"--render = 'v\.avi' .*\.mp4"),
    ("simulate vibration --render side.mp4", 2,
     r"--render = 'side\.mp4' .*side\.json is a folder"),
    ("simulate vibration --render /proc/v.mp4", 2, r"--render = '/proc/v\.mp4'"),
    ("render windup --out v.avi", 2, r"--out = 'v\.avi' .*\.mp4"),
    ("render windup --out /proc/v.mp4", 2, r"--out = '/proc/v\.mp4' .*cannot create"),
    ("render windup --out adir.mp4", 2, r"--out = 'adir\.mp4' .*is a folder"),
    ("render vibration --out afile.txt/v.mp4", 2, r"--out = 'afile\.txt/v\.mp4'"),
    ("render windup --out side.mp4", 2, r"--out = 'side\.mp4' .*side\.json is a folder"),
    ("reproduce --out afile.txt", 2, r"--out = 'afile\.txt' .*not a folder"),
    ("reproduce --out /proc/report", 2, r"--out = '/proc/report' .*cannot create"),
    ("reproduce --out afile.txt/report", 2, r"--out = 'afile\.txt/report' .*not a folder"),
    ("demo --out afile.txt", 2, r"--out = 'afile\.txt' .*not a folder"),
    ("demo --out /proc/renders", 2, r"--out = '/proc/renders' .*cannot create"),
    ("demo --out dd", 2, r"--out = 'dd' .*dd/demo\.json is a folder"),
    ("sweep --scenario vibration --out afile.txt", 2, r"--out = 'afile\.txt' .*not a folder"),
    ("sweep --scenario vibration --out /proc/sw", 2, r"--out = '/proc/sw' .*cannot create"),
    ("sweep --scenario vibration --out sj", 2, r"--out = 'sj' .*sj/sweep\.json is a folder"),
    ("sweep --study tolerances --out afile.txt/tol", 2, r"--out = 'afile\.txt/tol'"),
    # -- a refused sweep leaves no sweep.json -------------------------------------------
    ("sweep --scenario vibration --set duration=0.02 --retries -1 --out sw", 2,
     r"--retries = -1 is not allowed: expected an integer >= 0"),
    ("sweep --scenario vibration --set duration=0.02 --workers 0 --out sw", 2,
     r"--workers = 0 .*>= 1"),
    ("sweep --scenario vibration --set duration=0.02 --chunk-size 0 --out sw", 2,
     r"--chunk-size = 0 .*>= 1"),
    ("sweep --scenario vibration --mc 0 --out sw", 2, r"--mc = 0 .*>= 1"),
    ("sweep --scenario vibration --reference-timestep -1 --out sw", 2,
     r"--reference-timestep = -1\.0 .*> 0 s"),
    ("sweep --scenario vibration --reference-timestep 3e-5 --out sw", 2,
     r"--reference-timestep = 3e-05 .*whole fraction"),
    ("sweep --scenario vibration --no-reference --reference-timestep 5e-5 --out sw", 2,
     r"--reference-timestep = 5e-05 .*--no-reference"),
    ("sweep --scenario vibration --vary K_t=tol:0.03 --out sw", 2, r"--vary = .*--mc"),
    ("sweep --scenario vibration --metric nonsense --out sw", 2, r"--metric = 'nonsense'"),
    ("sweep --study tolerances --grid gain=0 --out sw", 2, r"--grid = \['gain=0'\]"),
    ("sweep --scenario vibration --threshold 3 --out sw", 2, r"--threshold = 3\.0"),
    ("sweep --scenario windup --out sw", 2, r"argument --scenario: invalid choice: 'windup'"),
    ("sweep --scenario vibration --grid amp=1e9 --out sw", 2,
     r"--amp = 1000000000\.0 .*within \+-1000"),
    ("sweep --scenario impulse --grid at_x=10 --out sw", 2,
     r"--at = \(10\.0, 0\.0\) .*within 0\.1 m of the mount centre"),
    ("sweep --scenario seek --grid tracks=1e12 --out sw", 2,
     r"--tracks = 1000000000000\.0 .*stroke"),
    ("sweep --scenario vibration --set duration=1e6 --out sw", 2,
     r"--set duration = 1000000\.0 .*fits in memory: .*needs ~.*available"),
    ("sweep --scenario vibration --grid duration=0.01,1e6 --out sw", 2,
     r"--grid duration = 1000000\.0 .*fits in memory: .*a shorter duration, a smaller "
     r"--chunk-size or a lower servo\.sample_rate_hz\)"),
    ("sweep --scenario vibration --grid freq=1e9 --out sw", 2, r"--freq = 1000000000\.0 .*Nyquist"),
    ("sweep --scenario vibration --grid nosuch=1,2 --out sw", 2, r"nosuch"),
    # -- the analog ADCS path and its current loop ----------------------------------------
    ("sweep --scenario vibration --grid adcs.path=analog "
     "--set actuator.current_loop_bandwidth_hz=0 --out sw", 2,
     r"actuator\.current_loop_bandwidth_hz = 0\.0 .*> 0, or inf"),
    ("sweep --scenario vibration --grid adcs.path=digital,analog "
     "--set actuator.current_loop_bandwidth_hz=1e4 --out sw", 2,
     r"actuator\.current_loop_bandwidth_hz = 10000\.0 .*'analog' only"),
    ("simulate vibration --adcs-path analogue", 2, r"--adcs-path: invalid choice: 'analogue'"),
    ("simulate vibration --adcs-path analog --gain adaptive", 2,
     r"--gain = 'adaptive' .*adcs\.path = 'analog'"),
    # refused up front, not in a worker (it was a BrokenProcessPool, a sweep.json left)
    ("sweep --scenario vibration --grid adcs.path=analog --set gain=adaptive --out sw", 2,
     r"gain = 'adaptive' .*adcs\.path = 'analog' .*row 0: \{'adcs\.path': 'analog'\}"),
    ("sweep --scenario vibration --grid adcs.path=digital,analog --grid gain=opt,adaptive "
     "--out sw", 2, r"gain = 'adaptive' .*row 3: "),
    ("sweep --scenario vibration --grid adcs.path=analog "
     "--grid actuator.current_loop_bandwidth_hz=2000,inf --out sw", 2,
     r"--grid = .*a finite bandwidth in Hz .*inf, the ideal current source, is the default"),
    ("sweep --scenario vibration --grid adcs.path=analog "
     "--set actuator.current_loop_bandwidth_hz=nan --out sw", 2,
     r"--set = 'actuator\.current_loop_bandwidth_hz=nan' .*a finite bandwidth in Hz"),
    ("sweep --scenario rack --grid adcs.path=analog --out sw", 2,
     r"adcs\.path = 'analog' .*runs the digital ADCS paths only"),
    ("simulate vibration --config bwneg.toml", 2,
     r"actuator\.current_loop_bandwidth_hz = -5\.0 .*> 0, or inf"),
    ("simulate vibration --config bwnan.toml", 2, r"current_loop_bandwidth_hz = nan .*> 0"),
    ("simulate vibration --config bwtext.toml", 2,
     r"current_loop_bandwidth_hz = 'fast' .*a bandwidth in Hz > 0, or inf"),
    ("simulate vibration --config bwbool.toml", 2, r"current_loop_bandwidth_hz = True"),
    ("simulate vibration --config bwnopath.toml", 2,
     r"current_loop_bandwidth_hz = 10000\.0 .*inf with adcs\.path = 'digital'"),
    # a flag's field is checked with the file, and the file's own value still is
    ("simulate vibration --adcs-path analog --config path5.toml", 2,
     r"^adcs-mj simulate: error: adcs\.path = 5 is not allowed: expected one of"),
    ("simulate vibration --config ts4.toml", 2,
     r"simulation\.timestep_s = 4e-05 .*whole fraction of the servo sample period"),
    ("simulate vibration --config ts4.toml --sample-rate 12345", 2,
     r"--sample-rate = 12345\.0 .*whole number of physics steps of 4e-05 s"),
    ("validate --quick --config rack1.toml", 2, r"rack\.drives = 1 .*no neighbour"),
    ("simulate vibration --adcs-path decoupled --config bw.toml", 2,
     r"current_loop_bandwidth_hz = 10000\.0 .*adcs\.path = 'decoupled'"),
    ("simulate vibration --adcs-path analog --config delay.toml", 2,
     r"sensor\.delay_s = 1e-05 .*0 with adcs\.path = 'analog'"),
    ("simulate vibration --adcs-path analog --config noise.toml", 2,
     r"sensor\.noise_rms_g = 0\.01 .*0 with adcs\.path = 'analog'"),
    ("simulate vibration --adcs-path analog --config adc.toml", 2,
     r"sensor\.adc_bits = 12\.0 .*through a converter"),
    ("simulate vibration --adcs-path analog --config cz.toml", 2,
     r"adcs\.compensator_num = \[1\.0, -0\.5\] .*no C\(z\)"),
    ("sweep --scenario vibration --grid adcs.path=analog --config cz.toml --out sw", 2,
     r"adcs\.compensator_num = .*row 0: "),
    ("bench --config bw.toml --duration 0.01", 2, r"adcs\.path = 'analog' .*bench's"),
    ("rack --config bw.toml", 2, r"adcs\.path = 'analog' .*runs the digital ADCS"),
    ("render rack --out v.mp4 --config bw.toml", 2, r"adcs\.path = 'analog' .*rack"),
    ("render vibration --out v.mp4 --config bwnopath.toml", 2,
     r"current_loop_bandwidth_hz = 10000\.0"),
    ("render vibration --out v.mp4 --config andelay.toml", 2, r"sensor\.delay_s = 1e-05"),
    ("sweep --out sw", 2, r"--scenario = None"),
    # -- work bounded (section 2) --------------------------------------------------------
    ("simulate vibration --duration 1e9", 2,
     r"--duration = 1000000000\.0 .*fits in memory: .*2e\+13 samples .*PiB.*available"),
    ("simulate shock --duration 1e9", 2, r"--duration = 1000000000\.0 .*fits in memory"),
    ("simulate vibration --amp 1e9", 2, r"--amp = 1000000000\.0 .*within \+-1000"),
    ("simulate shock --amp -5000", 2, r"--amp = -5000\.0 .*within \+-1000"),
    ("simulate shock --duration-ms 1e6", 2, r"--duration-ms = 1000000\.0 .*<= 100 ms"),
    ("simulate impulse --at 10,0", 2, r"--at = \(10\.0, 0\.0\) .*within 0\.1 m"),
    ("simulate impulse --amp 5", 2, r"--amp = 5\.0 .*within \+-0\.01"),
    ("simulate seek --tracks 1e12", 2,
     r"--tracks = 1000000000000\.0 .*stroke, \|tracks\| <= 17138"),
    ("simulate seek --tracks -20000", 2, r"--tracks = -20000\.0 .*stroke"),
    ("simulate seek --vibration x,80,1e9", 2, r"--vibration = 'x,80,1e\+09'"),
    ("render windup --out v.mp4 --tracks 1e12", 2, r"--tracks = 1000000000000\.0 .*stroke"),
    ("render windup --out v.mp4 --duration 1e9", 2, r"--duration = 1000000000\.0 .*memory"),
    ("render vibration --out v.mp4 --amp 1e9", 2, r"--amp = 1000000000\.0"),
    ("render vibration --out v.mp4 --freq 1e9", 2, r"--freq = 1000000000\.0 .*Nyquist"),
    ("demo --out d --tracks 1e12", 2, r"--tracks = 1000000000000\.0 .*stroke"),
    ("seek-stats --max-tracks 100000", 2, r"--max-tracks = 100000 .*stroke"),
    ("seek-stats --lengths 0,5", 2, r"--lengths = '0,5' .*non-zero"),
    ("seek-stats --lengths 1,a", 2, r"--lengths = '1,a' .*whole track counts"),
    ("seek-stats --mix 0", 2, r"--mix = 0 .*>= 1"),
    ("seek-stats --mix 100000000", 2, r"--mix = 100000000 .*work that ends within 7 days"),
    ("bench --duration 1e9", 2, r"--duration = 1000000000\.0 .*memory"),
    ("bench --duration -1", 2, r"--duration = -1\.0 .*> 0 s"),
    ("bench --worlds 0", 2, r"--worlds = 0 .*>= 1"),
    ("bench --repeats 0", 2, r"--repeats = 0 .*>= 1"),
    # -- messages name the option the user gave (section 4) ------------------------------
    ("simulate vibration --sample-rate 30000", 2,
     r"--sample-rate = 30000\.0 .*whole number of physics steps .*--timestep"),
    ("simulate vibration --sample-rate -1", 2, r"--sample-rate = -1\.0"),
    ("simulate vibration --sample-rate 0", 2, r"--sample-rate = 0\.0"),
    ("simulate vibration --timestep -1e-5", 2, r"--timestep = -1e-05 .*> 0"),
    ("simulate vibration --timestep 3e-5", 2, r"--timestep = 3e-05 .*whole fraction"),
    ("simulate vibration --timestep -inf", 2, r"--timestep = -inf"),
    ("simulate vibration --duration -1", 2, r"--duration = -1\.0 .*> 0 s"),
    ("simulate vibration --duration 0", 2, r"--duration = 0\.0 .*> 0 s"),
    ("simulate vibration --duration nan", 2, r"--duration = nan"),
    ("simulate vibration --amp inf", 2, r"--amp = inf"),
    ("simulate vibration --freq -80", 2, r"--freq = -80\.0 .*> 0 Hz"),
    ("simulate vibration --freq 1e9", 2, r"--freq = 1000000000\.0 .*Nyquist"),
    ("simulate vibration --axis q", 2, r"argument --axis: invalid choice: 'q'"),
    ("simulate seek --vibration q,80,0.5", 2, r"--vibration = 'q,80,0\.5'"),
    ("simulate seek --tracks 0", 2, r"--tracks = 0\.0 .*non-zero"),
    ("simulate impulse --at 1,2,3", 2, r"--at = '1,2,3'"),
    ("simulate impulse --contact-ms -1", 2, r"--contact-ms = -1\.0"),
    ("simulate windup --gain 0.01", 2, r"--gain"),
    ("simulate windup --filter lp400", 2, r"--filter"),
    ("simulate windup --seek-ms -3", 2, r"--seek-ms = -3\.0 .*> 0 ms"),
    ("simulate vibration --gain abc", 2, r"--gain = 'abc'"),
    ("simulate vibration --seed -1", 2, r"--seed = -1 .*>= 0"),
    ("simulate nosuch", 2, r"invalid choice: 'nosuch'"),
    ("render windup --out v.mp4 --width -2", 2, r"--width = -2 .*even number"),
    ("render windup --out v.mp4 --timestep -1e-5", 2, r"--timestep = -1e-05"),
    ("render windup --out v.mp4 --sample-rate 30000", 2, r"--sample-rate = 30000\.0"),
    ("reproduce --out rep --only 42", 2, r"--only = '42' .*1 to 16"),
    ("seek-stats --timestep -1e-5", 2, r"--timestep = -1e-05"),
    ("seek-stats --sample-rate 30000", 2, r"--sample-rate = 30000\.0"),
    # -- configurations --------------------------------------------------------------------
    ("simulate vibration --config missing.toml", 2, r"--config = 'missing\.toml' .*readable"),
    ("analyze --config afile.txt", 2, r"--config = 'afile\.txt' .*valid TOML"),
    ("validate --config neg.toml", 2, r"hda\.mass_kg = -1\.0 .*> 0"),
    ("simulate vibration --config unstable.toml", 2,
     r"servo\.detent_lead_den = \[1\.0, -4628\.9\] .*position loop that is stable by itself"),
    ("seek-stats --config unstable.toml", 2, r"servo\.detent_lead_den = .*stable by itself"),
    ("analyze --config unstable.toml", 2, r"servo = 'detent loop' .*stable without ADCS"),
    ("sweep --scenario vibration --config unstable.toml --out sw", 2,
     r"servo\.detent_lead_den"),
    ("bench --config neg.toml", 2, r"hda\.mass_kg = -1\.0"),
    ("nosuchcommand", 2, r"invalid choice: 'nosuchcommand'"),
    # -- the rack of drives (issue 11) ---------------------------------------------------
    ("rack --drives 0", 2, r"--drives = 0 .*integer from 1 to 16"),
    ("rack --drives 17", 2, r"--drives = 17 .*integer from 1 to 16"),
    ("rack --drives 2.5", 2, r"argument --drives: invalid int value: '2\.5'"),
    ("rack --seek-rate -5", 2, r"--seek-rate = -5\.0 .*rate > 0 Hz"),
    ("rack --seek-rate nan", 2, r"--seek-rate = nan"),
    ("rack --seek-rate 1e12", 2, r"--seek-rate = 1000000000000\.0 .*at most the servo rate"),
    ("sweep --scenario rack --grid seek_rate=1e12 --out sw", 2,
     r"--seek-rate = 1000000000000\.0 .*servo rate \(20000 Hz\)"),
    ("rack --victim 4", 2, r"--victim = 4 .*drive index from 0 to 3"),
    ("rack --drives 2 --victim -1", 2, r"--victim = -1 .*drive index from 0 to 1"),
    ("rack --workload random-seeks --victim 9", 2, r"--victim = 9 .*drive index from 0 to 3"),
    ("rack --workload nosuch", 2, r"argument --workload: invalid choice: 'nosuch'"),
    ("rack --max-tracks 0", 2, r"--max-tracks = 0 .*integer >= 1"),
    ("rack --max-tracks 100000 --duration 0.01", 2,
     r"targets = -?[0-9.]+ .*arm's stroke, \|track\| <= 17138 \(drive [1-3]'s walk"),
    ("render rack --out v.mp4 --max-tracks 100000 --duration 0.01", 2, r"targets = .*stroke"),
    ("sweep --scenario rack --grid max_tracks=100000 --set duration=0.01 --out sw", 2,
     r"targets = .*stroke"),
    ("rack --duration 0", 2, r"--duration = 0\.0 .*> 0 s"),
    ("rack --duration -1", 2, r"--duration = -1\.0 .*> 0 s"),
    ("rack --duration inf", 2, r"--duration = inf .*finite simulated time > 0 s"),
    ("rack --duration 1e9", 2, r"--duration = 1000000000\.0 .*fits in memory: .*available"),
    ("rack --seed -1", 2, r"--seed = -1 .*integer >= 0"),
    ("rack --write-fault 0", 2, r"--write-fault = 0\.0 .*threshold > 0 tracks"),
    ("rack --write-fault nan", 2, r"--write-fault = nan"),
    ("rack --gain abc", 2, r"--gain = 'abc'"),
    ("rack --out run.txt", 2, r"--out = 'run\.txt' .*\.npz"),
    ("rack --out /proc/run.npz", 2, r"--out = '/proc/run\.npz' .*cannot create"),
    ("rack --render v.avi", 2, r"--render = 'v\.avi' .*\.mp4"),
    ("rack --render /proc/v.mp4", 2, r"--render = '/proc/v\.mp4' .*cannot create"),
    ("rack --render adir.mp4", 2, r"--render = 'adir\.mp4' .*is a folder"),
    ("rack --render side.mp4", 2, r"--render = 'side\.mp4' .*side\.json is a folder"),
    ("rack --render v.mp4 --render-size 641x360", 2,
     r"--render-size = '641x360' .*even pixels, width >= 64 and height >= 150"),
    ("rack --render v.mp4 --render-size abc", 2, r"--render-size = 'abc'"),
    ("rack --render v.mp4 --render-fps 0", 2, r"--render-fps = 0\.0 .*between 1 and 240"),
    ("rack --config missing.toml", 2, r"--config = 'missing\.toml' .*readable"),
    ("rack --config afile.txt", 2, r"--config = 'afile\.txt' .*valid TOML"),
    ("rack --config rackfield.toml", 2, r"rack\.wheels = 3 .*a field of \[rack\]"),
    ("rack --config rackpos.toml", 2, r"rack\.positions_m = 'abc' .*finite points"),
    ("rack --config rackang.toml", 2, r"rack\.angles_deg = \['x', 'y'\] .*finite angles"),
    ("rack --config racktable.toml", 2, r"rack = 5 .*a table \[rack\]"),
    ("rack --config rackbool.toml", 2, r"rack\.cage_mass_kg = True .*finite number > 0"),
    ("render rack --out v.mp4 --drives 17", 2, r"--drives = 17"),
    ("render rack --out v.mp4 --duration inf", 2, r"--duration = inf .*finite"),
    ("render rack --out v.mp4 --duration 1e9", 2, r"--duration = 1000000000\.0 .*memory"),
    ("render rack --out v.mp4 --victim 7", 2, r"--victim = 7 .*0 to 3"),
    ("render rack --out v.mp4 --workload random-seeks --victim 9", 2, r"--victim = 9 .*0 to 3"),
    ("render rack --out v.mp4 --seed -1", 2, r"--seed = -1 .*>= 0"),
    ("render rack --out v.mp4 --write-fault 0", 2, r"--write-fault = 0\.0 .*> 0 tracks"),
    ("render rack --out v.avi", 2, r"--out = 'v\.avi' .*\.mp4"),
    ("render rack --out v.mp4 --config rackpos.toml", 2, r"rack\.positions_m = 'abc'"),
    ("render windup --out v.mp4 --config missing.toml", 2, r"--config = 'missing\.toml'"),
    ("render windup --out v.mp4 --config afile.txt", 2, r"--config = 'afile\.txt' .*TOML"),
    ("sweep --scenario rack --grid rack.drives=0 --out sw", 2, r"rack\.drives = 0\.0 .*1 to 16"),
    ("sweep --scenario rack --grid rack.wheels=1 --out sw", 2, r"--grid = 'rack\.wheels'"),
    ("sweep --scenario rack --grid workload=nosuch --out sw", 2, r"--workload = 'nosuch'"),
    ("sweep --scenario rack --grid victim=5 --out sw", 2, r"victim = 5\.0 .*0 to 3"),
    ("sweep --scenario rack --grid seek_rate=-1 --out sw", 2, r"--seek-rate = -1\.0"),
    ("sweep --scenario rack --grid duration=0 --out sw", 2, r"--duration = 0\.0 .*> 0 s"),
    ("sweep --scenario rack --grid duration=1e9 --out sw", 2,
     r"--duration = 1000000000\.0 .*fits in memory"),
    ("sweep --scenario rack --grid gain=adaptive --out sw", 2, r"gain = 'adaptive'"),
    ("sweep --scenario rack --config missing.toml --out sw", 2, r"--config = 'missing\.toml'"),
    ("sweep --scenario rack --config rackpos.toml --out sw", 2, r"rack\.positions_m"),
    ("validate --rack-drives 17", 2, r"--rack-drives = 17 .*2 to 16"),
]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """An empty folder with the fixtures the cases point at, as the working directory."""
    (tmp_path / "afile.txt").write_text("not a folder\n")
    for d in ("adir.npz", "adir.mp4", "side.json", "sj/sweep.json", "dd/demo.json"):
        (tmp_path / d).mkdir(parents=True)
    (tmp_path / "unstable.toml").write_text("[servo]\ndetent_lead_den = [1.0, -4628.9]\n")
    (tmp_path / "neg.toml").write_text("[hda]\nmass_kg = -1\n")
    for name, text in (("rackfield", "[rack]\nwheels = 3\n"),
                       ("rackpos", "[rack]\npositions_m = \"abc\"\n"),
                       ("rackang", "[rack]\ndrives = 2\nangles_deg = [\"x\", \"y\"]\n"),
                       ("racktable", "rack = 5\n"), ("rackbool", "[rack]\ncage_mass_kg = true\n"),
                       ("bw", "[actuator]\ncurrent_loop_bandwidth_hz = 1e4\n"
                              "[adcs]\npath = 'analog'\n"),
                       ("bwnopath", "[actuator]\ncurrent_loop_bandwidth_hz = 1e4\n"),
                       ("bwneg", "[actuator]\ncurrent_loop_bandwidth_hz = -5.0\n"),
                       ("bwnan", "[actuator]\ncurrent_loop_bandwidth_hz = nan\n"),
                       ("bwtext", "[actuator]\ncurrent_loop_bandwidth_hz = 'fast'\n"),
                       ("bwbool", "[actuator]\ncurrent_loop_bandwidth_hz = true\n"),
                       ("delay", "[sensor]\ndelay_s = 1e-5\n"),
                       ("andelay", "[sensor]\ndelay_s = 1e-5\n[adcs]\npath = 'analog'\n"),
                       ("noise", "[sensor]\nnoise_rms_g = 0.01\n"),
                       ("adc", "[sensor]\nadc_bits = 12\nadc_range_g = 10\n"),
                       ("path5", "[adcs]\npath = 5\n"),
                       ("ts4", "[simulation]\ntimestep_s = 4e-5\n"),
                       ("rack1", "[rack]\ndrives = 1\n"),
                       ("cz", "[adcs]\ncompensator_num = [1.0, -0.5]\n"
                              "compensator_den = [1.0, 0.2]\n")):
        (tmp_path / f"{name}.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _tree(root: Path) -> set:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _error_line(err: str) -> str:
    """The one error line; any other line must be a one-line warning."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ": warning: " not in ln]
    assert len(errors) == 1, f"expected one error line, got:\n{err}"
    assert "Traceback" not in err
    return errors[0]


def test_the_table_is_large_enough():
    assert len(CASES) >= 60
    assert len({c[0] for c in CASES}) == len(CASES)
    commands = {shlex.split(c[0])[0] for c in CASES}
    assert commands >= {"analyze", "simulate", "validate", "seek-stats", "render",
                        "reproduce", "demo", "bench", "sweep", "rack"}


@pytest.mark.parametrize("line,status,pattern", CASES, ids=[c[0] for c in CASES])
def test_bad_input(line, status, pattern, workdir, capsys):
    before = _tree(workdir)
    code, out, err = _run(shlex.split(line) + ["--quiet"], capsys)
    assert code == status, err
    msg = _error_line(err)
    assert re.match(r"^adcs-mj( [a-z-]+)?: error: ", msg), msg
    assert re.search(pattern, msg), msg
    assert out == ""
    assert _tree(workdir) == before  # nothing left behind, not even an empty folder


def test_a_negative_number_is_a_value_on_the_real_command_line(tmp_path):
    # through the console script, as a shell passes it
    exe = Path(sys.executable).with_name("adcs-mj")
    proc = subprocess.run([str(exe), "simulate", "vibration", "--timestep", "-1e-5"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("adcs-mj simulate: error: --timestep = -1e-05 is not "
                                   "allowed: expected a finite number > 0")
    assert list(tmp_path.iterdir()) == []


def test_a_refused_sweep_does_not_block_the_next(workdir, capsys):
    args = ["sweep", "--scenario", "vibration", "--set", "duration=0.02", "--out", "sw",
            "--no-plots", "--quiet", "--workers", "1", "--executor", "threads"]
    code, _, err = _run(args + ["--retries", "-1"], capsys)
    assert code == 2 and not (workdir / "sw").exists(), err
    code, _, err = _run(args + ["--set", "gain=0"], capsys)  # the next sweep in that folder
    assert code == 0, err
    assert (workdir / "sw" / "sweep.json").is_file()


def test_library_sweep_refuses_retries_before_writing(tmp_path):
    from adcs_mj.config import config_to_dict, default_config
    from adcs_mj.errors import OptionError
    from adcs_mj.scale.spec import SweepSpec
    from adcs_mj.scale.sweep import Sweep

    spec = SweepSpec("vibration", config_to_dict(default_config()), fixed={"duration": 0.02})
    with pytest.raises(OptionError, match="retries = -1"):
        Sweep(spec, tmp_path / "sw", retries=-1)
    assert not (tmp_path / "sw").exists()


def test_interrupt_is_one_line_and_leaves_nothing(workdir, capsys, monkeypatch):
    from adcs_mj.simulation import simulator

    def interrupted(self):
        raise KeyboardInterrupt

    monkeypatch.setattr(simulator.Simulator, "run", interrupted)
    before = _tree(workdir)
    code, out, err = _run(["simulate", "vibration", "--out", "new/sub/run.npz"], capsys)
    assert code == 130
    assert err == "adcs-mj simulate: interrupted\n" and out == ""
    assert _tree(workdir) == before


def test_interrupt_while_parsing(capsys, monkeypatch):
    import adcs_mj.cli as cli

    def boom():
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", boom)
    code, _, err = _run(["analyze"], capsys)
    assert code == 130 and err == "adcs-mj: interrupted\n"


def test_disk_full_at_write_time_is_one_line_and_no_file(workdir, capsys, monkeypatch):
    import numpy as np

    def full(*a, **k):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(np, "savez_compressed", full)
    before = _tree(workdir)
    code, out, err = _run(["simulate", "impulse", "--duration", "0.005", "--quiet",
                           "--out", "out/run.npz"], capsys)
    assert code == 1, err
    assert _error_line(err) == ("adcs-mj simulate: error: --out = 'out/run.npz' could not "
                                "be written: no space left on the device")
    assert out == ""
    assert _tree(workdir) == before


def test_divergence_is_one_line_with_a_one_line_warning_and_no_mujoco_log(workdir, capsys):
    # above the lp400 loop's digital limit (0.0167): warned before the run, and the run
    # diverges (section 3); MuJoCo's own warnings never reach stderr raw
    code, out, err = _run(["simulate", "vibration", "--duration", "0.05", "--gain", "0.018",
                           "--filter", "lp400", "--quiet", "--json"], capsys)
    assert code == 3
    lines = err.splitlines()
    assert lines[0].startswith("adcs-mj simulate: warning: the detent loop is unstable at "
                               "L = 0.018 with filter 'lp400'")
    assert re.match(r"adcs-mj simulate: error: simulation diverged at t = [0-9.]+ s: ",
                    _error_line(err))
    assert out == "" and "mjWARN" not in err.split("error:")[0]
    assert not (workdir / "MUJOCO_LOG.TXT").exists()


def test_warning_is_shown_under_quiet_never_on_stdout(workdir, capsys):
    import json

    # unstable in the closed form but slow to grow: warned, and the run itself ends
    code, out, err = _run(["simulate", "impulse", "--duration", "0.01", "--gain", "0.0168",
                           "--filter", "lp400", "--quiet", "--json"], capsys)
    assert "warning" not in out
    warn = [ln for ln in err.splitlines() if ": warning: " in ln]
    assert warn and all(ln.startswith("adcs-mj simulate: warning: ") for ln in warn), err
    assert ".py:" not in err  # not Python's file:line format
    if code == 0:
        json.loads(out)


def test_rack_budget_counts_every_drive(workdir, capsys, monkeypatch):
    # 1 GiB: one drive's 5 s fit (~41 s would), sixteen drives held twice do not
    from adcs_mj import budget as _budget

    monkeypatch.setattr(_budget, "available_memory_bytes", lambda: 1 << 30)
    before = _tree(workdir)
    for line in ("rack --drives 16 --duration 5", "render rack --drives 16 --duration 5 "
                 "--out v.mp4", "sweep --scenario rack --grid drives=16 --set duration=5 "
                 "--out sw"):
        code, out, err = _run(shlex.split(line) + ["--quiet"], capsys)
        assert code == 2, (line, err)
        assert re.search(r"--duration = 5\.0 .*fits in memory", _error_line(err)), err
        assert out == ""
    assert _tree(workdir) == before


def test_rack_interrupt_is_one_line_and_leaves_nothing(workdir, capsys, monkeypatch):
    from adcs_mj.simulation import rack

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(rack, "run_rack", interrupted)
    before = _tree(workdir)
    for cmd in (["rack", "--out", "new/sub/run.npz", "--render", "new/v.mp4"],
                ["render", "rack", "--out", "new/sub/v.mp4"]):
        code, out, err = _run(cmd + ["--duration", "0.01"], capsys)
        assert code == 130, err
        assert err == f"adcs-mj {cmd[0]}: interrupted\n" and out == ""
        assert _tree(workdir) == before


@pytest.mark.parametrize("opts", ["--width 63", "--height 100", "--fps 0", "--slowmo 0",
                                  "--exaggerate 0.5", "--head-exaggerate -1",
                                  "--cage-exaggerate nan"])
def test_render_rack_video_options_refused_before_simulating(opts, workdir, capsys,
                                                             monkeypatch):
    # they were checked by the video, after both panels' rack runs
    from adcs_mj.simulation import rack

    def no_run(*a, **k):
        raise AssertionError("simulated before checking the video's options")

    monkeypatch.setattr(rack, "run_rack", no_run)
    code, out, err = _run(["render", "rack", "--out", "v.mp4", "--quiet"] + opts.split(),
                          capsys)
    assert code == 2, err
    assert _error_line(err).startswith(f"adcs-mj render: error: {opts.split()[0]} = ")


def test_rack_sweep_estimate_counts_a_rack_drive_sample(workdir, capsys, monkeypatch):
    # the announced wall time of a rack sweep: N drives x samples x runs at the rack's
    # cost per drive-sample, not the batched engine's (a third of it)
    from adcs_mj import budget as _budget

    # a tiny wall-time cap: the sweep stops at its budget check, after the estimate
    monkeypatch.setattr(_budget, "MAX_WALL_S", 1e-3)
    seen = {}
    estimate = _budget.estimate

    def spy(*a, **k):
        seen.update(k)
        return estimate(*a, **k)

    monkeypatch.setattr(_budget, "estimate", spy)
    code, _, err = _run(shlex.split("sweep --scenario rack --grid drives=8 --set duration=0.5 "
                                    "--no-reference --workers 1 --out sw"), capsys)
    assert code == 2 and "of wall time" in _error_line(err)
    assert seen["cost_us"] == _budget.US_PER_RACK_DRIVE_SAMPLE
    samples = math.floor(0.5 * 20000.0 + 1e-9) + 1
    assert seen["runs"] == 8  # one row, eight drives
    est = estimate(0.5, 20000.0, **seen)
    assert est["wall_s"] == pytest.approx(samples * 8 * 60e-6)


def test_bench_refuses_the_analog_path_before_timing(workdir, capsys, monkeypatch):
    # its rack benchmark refused it, after every single-drive timing had run
    from adcs_mj.scale import bench

    def no_run(*a, **k):
        raise AssertionError("timed runs before refusing the analog path")

    monkeypatch.setattr(bench, "Simulator", no_run)
    code, out, err = _run(["bench", "--config", "bw.toml", "--quiet"], capsys)
    assert code == 2, err
    assert "adcs.path = 'analog'" in _error_line(err) and out == ""
