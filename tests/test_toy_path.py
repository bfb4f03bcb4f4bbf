"""An ADCS path defined in this file alone runs everywhere a built-in path does.

The toy path is "digital with one sample of extra delay": the digital path's voltage,
held one servo period before it reaches the amplifier. Nothing outside this file knows
it; registering it makes ``adcs.path = "toy_delayed"`` a valid configuration, a
``--adcs-path`` choice, a sweep value and a path of the sampled analytic loop.

The independent reference is the digital path behind an accelerometer delayed by one
more servo period (``sensor.delay_s + T``): the path's filter and gain are linear and
time-invariant, so delaying their output by a sample is delaying their input by one,
and at rest (the first readings are exactly 0) the two runs compute the same numbers
in the same order: the records are equal bit for bit, and so are the analytic limits'
loops (the same state-space loop, states in another order).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from adcs_mj.analytic import sampled_stability_limit
from adcs_mj.cli import main
from adcs_mj.config import config_to_dict, default_config, with_overrides
from adcs_mj.controllers.paths import (
    DigitalPath,
    path_names,
    register_path,
    sampled_path_names,
    unregister_path,
)
from adcs_mj.errors import ConfigError
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.scale.executors import InProcessExecutor
from adcs_mj.scale.spec import SweepSpec, parse_grid, parse_set, plan_rows
from adcs_mj.scale.sweep import Sweep, read_table
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator
from adcs_mj.studies.analysis import adcs_path_limits

DUR = 0.02
CFG = default_config()
T = CFG.servo.sample_period_s


class DelayedDigital(DigitalPath):
    """The digital path's voltage one servo period late."""

    name = "toy_delayed"

    def reset(self, n_worlds=None):
        super().reset(n_worlds)
        inner = self.sample
        held = [0.0 if self.n_worlds is None else np.zeros(self.n_worlds)]

        def delayed(accel_a_m_s2, accel_b_m_s2):
            out, held[0] = held[0], inner(accel_a_m_s2, accel_b_m_s2)
            return out

        self.sample = delayed

    @classmethod
    def analytic_stage(cls, cfg):
        return [1.0], [1.0, 0.0]  # z^-1


@pytest.fixture(autouse=True)
def toy():
    register_path(DelayedDigital)
    yield DelayedDigital
    unregister_path("toy_delayed")


def _toy(cfg=CFG, **over):
    return with_overrides(cfg, {"adcs.path": "toy_delayed", **over})


def _reference(cfg=CFG, **over):
    """The digital path with the accelerometers one servo period later."""
    return with_overrides(cfg, {"adcs.path": "digital",
                                "sensor.delay_s": cfg.sensor.delay_s + T, **over})


def _scn():
    return scenarios.vibration("x", 80.0, 0.5, duration_s=DUR)


def test_registered_everywhere_and_gone_after():
    assert path_names()[-1] == "toy_delayed" and "toy_delayed" in sampled_path_names()
    assert _toy().adcs.path == "toy_delayed"
    unregister_path("toy_delayed")
    with pytest.raises(ConfigError, match="adcs.path = 'toy_delayed'.*'digital'"):
        _toy()
    register_path(DelayedDigital)


def test_a_builtin_name_cannot_be_taken():
    class Other(DigitalPath):
        name = "digital"

    with pytest.raises(ValueError, match="'digital'.*built-ins"):
        register_path(Other)


@pytest.mark.parametrize("filter", ["none", "lp400"])
def test_simulate_equals_the_digital_path_behind_one_more_sample_of_delay(filter):
    toy = Simulator(_toy(), _scn(), gain="opt", filter=filter).run()
    ref = Simulator(_reference(), _scn(), gain="opt", filter=filter).run()
    for k in ("pes_tracks", "ctl_adcs_v", "current_a", "hda_theta_rad", "qpos"):
        assert_array_equal(toy.signals[k], ref.signals[k], err_msg=k)
    # and the delay is real: not the digital path's record
    dig = Simulator(with_overrides(CFG, {"adcs.path": "digital"}), _scn(), gain="opt",
                    filter=filter).run()
    assert not np.array_equal(toy.signals["ctl_adcs_v"], dig.signals["ctl_adcs_v"])


def test_batched_worlds_equal_their_single_runs():
    worlds = [World(_toy(), _scn(), g, f, 0) for g, f in ((1e-4, "none"), ("opt", "lp200"))]
    out = BatchSimulator(worlds, threads=1).run()
    for w, res in zip(worlds, out.results, strict=True):
        ref = Simulator(_reference(), w.scenario, gain=w.gain, filter=w.filter).run()
        assert_array_equal(res.signals["pes_tracks"], ref.signals["pes_tracks"])
        assert_array_equal(res.signals["ctl_adcs_v"], ref.signals["ctl_adcs_v"])


def test_sweep_over_adcs_path(tmp_path):
    fixed = dict([parse_set(f"duration={DUR}", "vibration"), parse_set("gain=opt", "vibration")])
    spec = SweepSpec("vibration", config_to_dict(CFG), fixed=fixed,
                     grid=(parse_grid("adcs.path=digital,toy_delayed", "vibration"),), seed=3)
    ex = InProcessExecutor(1)
    Sweep(spec, tmp_path, executor=ex, chunk_size=2, quiet=True).run()
    ex.close()
    table = read_table(tmp_path / "table.npz")[0]
    rows = plan_rows(spec)
    for i, cfg in enumerate((with_overrides(CFG, {"adcs.path": "digital"}), _reference())):
        want = Simulator(cfg, _scn(), gain="opt", seed=rows[i].seed).run().metrics
        assert table["error"][i] == want["pes_amplitude_tracks"]
    assert table["error"][1] != table["error"][0]


@pytest.mark.parametrize("filter", ["none", "lp400"])
def test_analytic_limit_is_the_delayed_digital_loop(filter):
    toy = sampled_stability_limit(_toy(), filter)
    ref = sampled_stability_limit(_reference(), filter)
    assert_allclose(toy, ref, rtol=1e-9)
    # and the stage is in the loop: not the digital path's limit
    dig = sampled_stability_limit(with_overrides(CFG, {"adcs.path": "digital"}), filter)
    assert abs(toy / dig - 1.0) > 1e-3


def test_analyze_lists_its_limits():
    limits = adcs_path_limits(CFG, coupling_errors=())
    assert list(limits)[:3] == ["digital", "decoupled", "toy_delayed"]
    assert_allclose(limits["toy_delayed"]["none"]["limit"],
                    sampled_stability_limit(_reference(), "none"), rtol=1e-9)


def test_cli_takes_it_as_a_choice(capsys):
    assert main(["simulate", "--quiet", "--json", "--adcs-path", "toy_delayed",
                 "--duration", str(DUR), "vibration"]) == 0
    toy = json.loads(capsys.readouterr().out)
    ref = Simulator(_reference(), scenarios.vibration("x", 80.0, 0.5, duration_s=DUR),
                    gain="opt").run().metrics
    assert toy["config"]["adcs"]["path"] == "toy_delayed"
    assert toy["pes_amplitude_tracks"] == ref["pes_amplitude_tracks"]
    assert toy["pes_peak_tracks"] == ref["pes_peak_tracks"]
