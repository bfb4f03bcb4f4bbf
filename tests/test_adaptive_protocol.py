"""The adaptive gain adapts a path's unit-gain output; a path that rewrites its sample
(or its free/commit halves) is refused in one line rather than adapted wrongly.

The independent reference for "unit-gain output": the same path built at ``L = 1``,
whose ``sample`` (or ``free``/``commit``) must give the unit-gain methods' numbers bit
for bit on the same readings. A toy path defined here ("digital, one sample late", as
in ``tests/test_toy_path.py``) rewrites ``sample`` in ``reset``; the adaptive servo
refuses it naming ``gain``, and the command line exits 2 writing nothing.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from adcs_mj.cli import main
from adcs_mj.config import default_config, with_overrides
from adcs_mj.controllers.adaptive import AdaptiveDriveServo
from adcs_mj.controllers.paths import DigitalPath, path_strategy, register_path, unregister_path
from adcs_mj.errors import ScenarioError
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

CFG = default_config()
RNG = np.random.default_rng(7)
A, B = RNG.normal(0.0, 3.0, 64), RNG.normal(0.0, 3.0, 64)


class LateDigital(DigitalPath):
    """The digital path's voltage one servo period late (rewrites ``sample``)."""

    __slots__ = ()
    name = "toy_late"

    def reset(self, n_worlds=None):
        super().reset(n_worlds)
        inner, held = self.sample, [0.0]

        def late(accel_a_m_s2, accel_b_m_s2):
            out, held[0] = held[0], inner(accel_a_m_s2, accel_b_m_s2)
            return out

        self.sample = late

    @classmethod
    def analytic_stage(cls, cfg):
        return [1.0], [1.0, 0.0]


@pytest.fixture(autouse=True)
def toy():
    register_path(LateDigital)
    yield
    unregister_path("toy_late")


_COMP = {"adcs.compensator_num": [1.0, -0.5], "adcs.compensator_den": [1.0, -0.25]}


@pytest.mark.parametrize("filt", ["none", "lp400"])
def test_unit_is_the_digital_path_at_unit_gain(filt):
    unit = path_strategy("digital")(CFG, gain=0.7, filter=filt)
    one = path_strategy("digital")(CFG, gain=1.0, filter=filt)
    unit.reset()
    one.reset()
    assert unit.unit_gain_is_exact() and one.unit_gain_is_exact()
    got = [unit.unit(a, b) for a, b in zip(A, B, strict=True)]
    want = [one.sample(a, b) for a, b in zip(A, B, strict=True)]
    assert_array_equal(got, want)


@pytest.mark.parametrize("filt", ["none", "lp400"])
def test_unit_free_commit_are_the_decoupled_path_at_unit_gain(filt):
    cfg = with_overrides(CFG, {"adcs.path": "decoupled"})
    unit = path_strategy("decoupled")(cfg, gain=0.7, filter=filt)
    one = path_strategy("decoupled")(cfg, gain=1.0, filter=filt)
    unit.reset()
    one.reset()
    assert unit.unit_gain_is_exact()
    got, want = [], []
    for k, (a, b) in enumerate(zip(A, B, strict=True)):
        i = 0.01 * np.sin(0.3 * k)
        assert unit.unit_free(a, b) == one.free(a, b)
        got.append(unit.unit_commit(i))
        want.append(one.commit(i))
    assert_array_equal(got, want)


def test_a_compensated_digital_path_keeps_its_own_sample():
    p = path_strategy("digital")(with_overrides(CFG, _COMP), gain=1.0, filter="lp400")
    p.reset()
    assert p.unit_gain_is_exact()


def test_a_path_that_rewrites_sample_is_not_unit_gain_exact():
    p = LateDigital(CFG, gain=1.0, filter="none")
    p.reset()
    assert not p.unit_gain_is_exact()
    # and it is not a relabelling: its output is the digital one a sample late
    d = path_strategy("digital")(CFG, gain=1.0, filter="none")
    d.reset()
    late = [p.sample(a, b) for a, b in zip(A, B, strict=True)]
    dig = [d.sample(a, b) for a, b in zip(A, B, strict=True)]
    assert late[0] == 0.0 and late[1:] == dig[:-1]


def test_the_adaptive_servo_refuses_it_naming_the_gain():
    cfg = with_overrides(CFG, {"adcs.path": "toy_late"})
    with pytest.raises(ScenarioError) as err:
        AdaptiveDriveServo(cfg, gain="opt").reset(target_tracks=0.0)
    assert err.value.option == "gain" and "'toy_late'" in str(err.value)
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.005)
    with pytest.raises(ScenarioError, match="adcs.path = 'toy_late'"):
        Simulator(cfg, scn, gain="adaptive").run()


def test_the_cli_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run.npz"
    code = main(["simulate", "--quiet", "--adcs-path", "toy_late", "--gain", "adaptive",
                 "--duration", "0.005", "--out", str(out), "vibration"])
    err = capsys.readouterr().err
    assert code == 2 and "gain = 'adaptive' is not allowed" in err
    assert not out.exists()
