"""The run kernel's divergence detection: the first sample past the limit, an envelope
that keeps growing, a loop beyond its closed-form limit, an unstable position loop,
and MuJoCo's own warnings named in the one message (never printed, never logged)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import SimulationDiverged
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.engine import (
    CHECK_EVERY_SAMPLES,
    GROWTH_RATIO,
    LoopStabilityWarning,
    detent_pole_radius,
)
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
T = CFG.servo.sample_period_s


class _Growing:
    """Track following with a current that grows by 2x per check window (a mock of an
    unstable loop the current limit never reaches)."""

    telemetry = ()

    def __init__(self):
        self.mode = 1.0

    def reset(self, *, target_tracks, n_worlds=None):
        self.k = 0

    def update(self, pes, vel, a, b):
        self.k += 1
        growth = 2.0 ** (self.k / CHECK_EVERY_SAMPLES)
        return 1e-5 * growth * math.sin(2 * math.pi * 300.0 * self.k * T)


def test_a_growing_envelope_diverges_before_the_track_is_lost():
    scn = scenarios.impulse("theta", 1e-6, contact_ms=0.0, duration_s=0.4)
    assert 2.0 >= GROWTH_RATIO
    with pytest.raises(SimulationDiverged, match="envelope grew") as info:
        Simulator(CFG, scn, controller=_Growing()).run()
    assert info.value.time_s < 0.4


class _Push:
    """Track following with the full current one way: the arm runs off the track."""

    telemetry = ()
    mode = 1.0

    def reset(self, *, target_tracks, n_worlds=None):
        pass

    def update(self, pes, vel, a, b):
        return 0.35


def test_a_lost_track_is_timed_at_its_first_sample():
    scn = scenarios.impulse("theta", 1e-6, contact_ms=0.0, duration_s=0.05)
    with pytest.raises(SimulationDiverged, match="track error reached") as info:
        Simulator(CFG, scn, controller=_Push()).run()
    t = info.value.time_s
    k = round(t / T)
    assert math.isclose(t, k * T, rel_tol=1e-9)
    # within the first check window, not rounded up to its end (0.01 s)
    assert 0 < k < CHECK_EVERY_SAMPLES
    value = float(str(info.value).split("reached ")[1].split(" tracks")[0])
    assert 100.0 < value < 110.0, "the first sample past the 100-track limit"


def test_just_beyond_the_closed_form_limit_warns_then_diverges_at_the_end():
    """0.018 with lp400 is 0.08 % beyond the limit: the error grows 1.2x per window, too
    slowly for the window checks, and used to exit 0 with 79 tracks of error."""
    radius = detent_pole_radius(CFG, 0.018, "lp400")
    assert 1.0 < radius < 1.001
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.1)
    with pytest.warns(LoopStabilityWarning, match="unstable"):
        with pytest.raises(SimulationDiverged, match="would keep growing"):
            Simulator(CFG, scn, gain=0.018, filter="lp400").run()
    # just inside the limit: no warning, a finished run
    with warnings.catch_warnings():
        warnings.simplefilter("error", LoopStabilityWarning)
        Simulator(CFG, scn, gain=0.0160, filter="lp400").run()


def test_an_unstable_lead_is_named_as_the_position_loop():
    cfg = with_overrides(CFG, {"servo.detent_lead_den": [1.0, -4628.9]})
    with pytest.warns(LoopStabilityWarning):
        with pytest.raises(SimulationDiverged, match="position loop itself is unstable"):
            Simulator(cfg, scenarios.seek(100)).run()


class _Huge:
    """A controller gone wrong: a current far beyond anything physical (MuJoCo warns)."""

    telemetry = ()
    mode = 1.0

    def reset(self, *, target_tracks, n_worlds=None):
        pass

    def update(self, pes, vel, a, b):
        return 1e30


def test_mujoco_warnings_are_named_and_neither_printed_nor_logged(tmp_path, monkeypatch,
                                                                   capfd):
    monkeypatch.chdir(tmp_path)
    scn = scenarios.seek(100, duration_s=0.01)
    unlimited = with_overrides(CFG, {"servo.current_limit_a": 1e30})  # no ctrlrange clip
    with pytest.raises(SimulationDiverged, match="Nan, Inf or huge value") as one:
        Simulator(unlimited, scn, controller=_Huge()).run()
    assert one.value.time_s < 2 * T, "MuJoCo's own time stamp: the first steps"
    out, err = capfd.readouterr()
    assert "WARNING" not in out + err
    assert not list(tmp_path.iterdir()), "no MUJOCO_LOG.TXT or other file"


def test_a_batch_names_the_world_mujoco_reset():
    """The rollout answers MuJoCo's warning by resetting the world; the batch says so and
    the other worlds go on."""
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.02)
    bad = with_overrides(CFG, {"servo.current_limit_a": 1e30})
    batch = BatchSimulator([World(bad, scn, gain=0.05), World(CFG, scn, gain="opt")],
                           threads=2, on_diverge="record").run()
    assert batch.errors[0] is not None and "MuJoCo" in str(batch.errors[0]), batch.errors[0]
    assert batch.errors[1] is None and batch.results[1] is not None


def test_the_library_checks_what_the_command_line_checks():
    scn = scenarios.Scenario("vibration", 0.01, frame="mounted",
                             frame_motion=(scenarios.FrameSine("x", 1e9, 9.8),),
                             steady_from_s=0.005)
    with pytest.raises(ValueError, match="freq_hz"):
        Simulator(CFG, scn)
    assert np.isfinite(CFG.l_opt)


def test_the_library_refuses_a_run_that_cannot_fit_in_memory():
    with pytest.raises(ValueError, match=r"fits in memory: .* needed, .* available"):
        Simulator(CFG, scenarios.vibration("x", 80.0, 0.5, duration_s=1e9))


@pytest.mark.parametrize("integrator", ["implicitfast", "Euler", "RK4"])
def test_every_integrator_gives_one_drive_what_a_batch_gives_it(integrator):
    """The single-drive engine reuses the sample's forward as RK4's first stage; with any
    other integrator it must step plainly, as the batch's rollout does."""
    cfg = with_overrides(CFG, {"simulation.integrator": integrator})
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.03)
    one = Simulator(cfg, scn, gain="opt").run()
    batch = BatchSimulator([World(cfg, scn, gain="opt"), World(cfg, scn, gain=0.0)],
                           threads=2).run()
    np.testing.assert_array_equal(one.signals["pes_tracks"],
                                  batch.results[0].signals["pes_tracks"])
