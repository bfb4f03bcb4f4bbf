"""The ADCS gain is read in one place (``Gain.resolve``); the five entry points that
resolved it each their own way are calls to it and give what they gave before."""

from __future__ import annotations

import numpy as np
import pytest

from adcs_mj.config import default_config, with_overrides
from adcs_mj.controllers import AdcsPath, Gain, resolve_gain
from adcs_mj.errors import ScenarioError
from adcs_mj.scale.spec import resolve_row_gain
from adcs_mj.simulation.engine import is_adaptive
from adcs_mj.simulation.engine import resolve_gain as engine_gain
from adcs_mj.simulation.rack import rack_gain

CFG = default_config()
OTHER = with_overrides(CFG, {"actuator.torque_constant_n_m_per_a": 0.6})


@pytest.mark.parametrize("given, value, kind", [
    ("opt", CFG.l_opt, "opt"),
    (0, 0.0, "number"),
    (2.5e-4, 2.5e-4, "number"),
])
def test_the_forms_and_their_values(given, value, kind):
    g = Gain.resolve(CFG, given)
    assert (g.value, g.kind, g.given) == (value, kind, given)
    # every consumer reads the same number
    assert resolve_gain(CFG, given) == engine_gain(CFG, given) == rack_gain(CFG, given) == value
    assert AdcsPath(CFG, gain=given).gain == value


def test_text_adaptive_and_nominal_only_where_asked():
    assert Gain.resolve(CFG, "4e-4", text=True).value == 4e-4
    a = Gain.resolve(CFG, "adaptive", adaptive=True)
    assert a.adaptive and a.value == CFG.l_opt and is_adaptive("adaptive") and is_adaptive(a)
    assert engine_gain(CFG, "adaptive") == CFG.l_opt
    n = Gain.resolve(OTHER, "nominal", nominal_cfg=CFG)
    assert n.kind == "nominal" and n.value == CFG.l_opt != OTHER.l_opt
    assert resolve_row_gain("nominal", OTHER, CFG) == CFG.l_opt
    assert resolve_row_gain("opt", OTHER, CFG) == OTHER.l_opt
    assert resolve_row_gain(3e-4, OTHER, CFG) == 3e-4
    assert resolve_row_gain("adaptive", OTHER, CFG) == "adaptive"  # the engine adapts it
    for given in ("4e-4", "adaptive", "nominal"):
        with pytest.raises(ScenarioError, match=f"gain = '{given}'"):
            Gain.resolve(CFG, given)
    with pytest.raises(ScenarioError, match="'adaptive' is for one drive"):
        rack_gain(CFG, "adaptive")


def test_per_world_and_an_already_resolved_gain():
    g = Gain.resolve(CFG, [0.0, 1e-4])
    np.testing.assert_array_equal(g.value, [0.0, 1e-4])
    assert Gain.resolve(CFG, g) is g  # resolved once: passed on as it is
    assert AdcsPath(CFG, gain=Gain.resolve(CFG, "opt")).gain == CFG.l_opt


@pytest.mark.parametrize("given", [-1.0, float("nan"), True, "x", [[1e-4]], []])
def test_bad_gains_name_the_parameter_and_what_is_allowed(given):
    with pytest.raises(ScenarioError, match=r"gain = .*'opt', a finite number >= 0"):
        Gain.resolve(CFG, given)
