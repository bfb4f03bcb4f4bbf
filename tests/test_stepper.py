"""The stepper contract: every stepper implements it, the engine reads nothing else, and
the rules the drive I/O base owns are written once."""

import ast
import re
import statistics
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_array_equal

from adcs_mj.analytic import sampled_stability_limit
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.physics.rack import RackConfig
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.analog import AnalogBatch, AnalogWorld
from adcs_mj.simulation.engine import Engine, LoopStabilityWarning, _PlantCache, prepare
from adcs_mj.simulation.rack import RackStepper, run_rack
from adcs_mj.simulation.simulator import Simulator
from adcs_mj.simulation.stepper import DriveIO, Stepper, pes_tracks, warning_text
from adcs_mj.simulation.worlds import BatchWorlds, OneWorld

PKG = Path(__file__).resolve().parents[1] / "adcs_mj"
CFG = DriveConfig()
ANALOG = with_overrides(CFG, {"adcs.path": "analog"})
VIB = scenarios.vibration("x", 80.0, 0.5, duration_s=0.005)


def _engine(cfgs, scn=VIB, **kw):
    plants = _PlantCache()
    preps = [prepare(i, World(c, scn, gain="opt", seed=i), plants) for i, c in enumerate(cfgs)]
    return Engine(preps, **kw)


@pytest.mark.parametrize("cfgs, cls", [
    ([CFG], OneWorld), ([CFG, CFG], BatchWorlds),
    ([ANALOG], AnalogWorld), ([ANALOG, ANALOG, ANALOG], AnalogBatch),
])
def test_every_engine_stepper_is_a_drive_io_stepper(cfgs, cls):
    sp = _engine(cfgs).stepper
    assert type(sp) is cls
    assert isinstance(sp, DriveIO) and isinstance(sp, Stepper)
    assert sp.n_worlds == (None if cls is OneWorld else len(cfgs))


def test_the_rack_stepper_is_one_too():
    seen = []

    class Spy(RackStepper):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            seen.append(self)

    import adcs_mj.simulation.rack as rack

    orig, rack.RackStepper = rack.RackStepper, Spy
    try:
        run_rack(CFG, RackConfig().with_drives(2), duration_s=0.002, signals="metrics")
    finally:
        rack.RackStepper = orig
    assert len(seen) == 1 and isinstance(seen[0], DriveIO) and isinstance(seen[0], Stepper)


def test_the_engine_reads_no_private_field_of_its_stepper():
    tree = ast.parse((PKG / "simulation" / "engine.py").read_text())
    names = {"sp", "stepper"}
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_"):
            owner = node.value
            if isinstance(owner, ast.Name) and owner.id in names:
                bad.append(f"{owner.id}.{node.attr}")
            if isinstance(owner, ast.Attribute) and owner.attr == "stepper":
                bad.append(f"self.stepper.{node.attr}")
    assert bad == []


def _sources():
    for path in sorted(PKG.rglob("*.py")):
        if "controllers" not in path.parts:
            yield path, path.read_text()


@pytest.mark.parametrize("pattern, home", [
    (r"mj_forwardSkip\(", "stepper.py"),           # the period's first step
    (r"mj_RungeKutta\(", "stepper.py"),
    (r"MuJoCo warned ", "stepper.py"),             # the warning text
    (r"ktpd\s*\*|tracks_per_rad\s*\*\s*(q|arm)", "stepper.py"),  # the PES formula
])
def test_each_run_rule_has_one_definition(pattern, home):
    where = [p.name for p, text in _sources() if re.search(pattern, text)]
    assert where == [home], where


def test_the_pes_is_the_track_minus_the_target():
    res = Simulator(CFG, scenarios.seek(50.0, duration_s=0.003), gain="opt").run()
    sig = res.signals
    expect = CFG.servo.tracks_per_rad * sig["arm_angle_rad"] - 50.0
    assert_array_equal(sig["pes_tracks"], expect)
    assert pes_tracks(2.0, np.array([1.0, 3.0]), 1.0).tolist() == [1.0, 5.0]


def test_a_healthy_world_has_no_warning_text():
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    d = mujoco.MjData(m)
    assert warning_text(d) is None
    d.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)].number = 2
    assert warning_text(d) == "MuJoCo warned mjWARN_BADQACC x2"


def test_the_analog_batch_advances_its_worlds_together():
    eng = _engine([ANALOG] * 3)
    sp = eng.stepper
    calls = {"step": 0, "forward": 0}
    batch = sp.batch

    class Counting:
        def __getattr__(self, name):
            return getattr(batch, name)

        def step(self, ids=None, nstep=1, *stage):
            calls["step"] += 1
            batch.step(ids, nstep, *stage)

        def forward(self, ids=None):
            calls["forward"] += 1
            batch.forward(ids)

    sp.batch = Counting()
    sp.command(0, np.zeros(3))
    sp.advance()
    n = CFG.steps_per_sample
    # one batch call per physics step over all worlds: each step call closes with the
    # forward pass that gives the next step's readings (and, after the last, the next
    # sample instant's); a forward call of its own only when the period's inputs changed
    # (here the new command)
    assert calls["step"] == n
    assert calls["forward"] == 1


def test_a_batched_analog_world_that_diverges_leaves_the_others_bit_for_bit():
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.02)
    unstable = 5.0 * sampled_stability_limit(ANALOG, "none")  # a pole far outside |z| = 1
    worlds = [World(ANALOG, scn, gain="opt"), World(ANALOG, scn, gain=unstable),
              World(ANALOG, scn, gain=0.0)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LoopStabilityWarning)
        out = BatchSimulator(worlds, on_diverge="record").run()
    assert out.results[1] is None and out.errors[1] is not None
    for i in (0, 2):
        one = Simulator(ANALOG, scn, gain=worlds[i].gain).run()
        for key in ("pes_tracks", "current_a", "coil_current_a", "qpos"):
            assert_array_equal(out.results[i].signals[key], one.signals[key], err_msg=key)


def test_bench_reports_the_analog_ratios():
    from adcs_mj.scale.bench import BENCH_KEYS, run_bench

    rec = run_bench(duration_s=0.004, worlds=3, threads=2, repeats=2, batched_repeats=2,
                    render_frames=0, score=False)
    for key in ("analog_step_us", "analog_ratio", "analog_batched_world_step_us",
                "analog_batched_ratio"):
        assert key in BENCH_KEYS and rec[key] > 0, key
    assert rec["analog_step_us"] == statistics.median(rec["analog_samples_us"])
    assert rec["analog_ratio"] == rec["analog_step_us"] / rec["raw_step_us"]
    assert rec["analog_batched_world_step_us"] == statistics.median(
        rec["analog_batched_samples_us"])
    assert rec["analog_batched_ratio"] == rec["analog_batched_world_step_us"] / rec["raw_step_us"]
    assert rec["analog_batched_ratio_paired"] == statistics.median(
        a / r for a, r in zip(rec["analog_batched_samples_us"],
                              rec["raw_beside_analog_batched_samples_us"], strict=True))
