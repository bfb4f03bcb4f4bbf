"""The configuration, the sweep spec and the bench ask a path's class, not its name.

Two paths are registered in this file alone: ``toy_amp``, the analog path under another
name (``runs_in_amplifier = True``), and ``toy_sampled``, the digital path under another
name (``runs_in_amplifier = False``). The independent reference is the built-in path
each copies: every rule that used to compare ``adcs.path`` with ``"analog"`` must treat
``toy_amp`` exactly as ``"analog"`` (the same error, on the same field) and
``toy_sampled`` exactly as ``"digital"``.
"""

from __future__ import annotations

import pytest

from adcs_mj.analytic.hybrid import analog_config
from adcs_mj.config import config_to_dict, default_config, with_overrides
from adcs_mj.controllers.paths import (
    AnalogPath,
    DigitalPath,
    register_path,
    unregister_path,
)
from adcs_mj.errors import ConfigError, OptionError, ScenarioError
from adcs_mj.scale.bench import run_bench
from adcs_mj.scale.spec import SweepSpec, parse_set, plan_rows, validate_rows

CFG = default_config()


class ToyAmp(AnalogPath):
    """The analog path under another name."""

    __slots__ = ()
    name = "toy_amp"


class ToySampled(DigitalPath):
    """The digital path under another name."""

    __slots__ = ()
    name = "toy_sampled"


TWIN = {"toy_amp": "analog", "toy_sampled": "digital"}


@pytest.fixture(autouse=True)
def toys():
    register_path(ToyAmp)
    register_path(ToySampled)
    yield
    unregister_path("toy_amp")
    unregister_path("toy_sampled")


def _outcome(fn):
    """``("ok", None)`` or the error's type and the field/option it names."""
    try:
        fn()
    except (ConfigError, ScenarioError, OptionError) as exc:
        return type(exc).__name__, getattr(exc, "field", getattr(exc, "option", None))
    return "ok", None


_FAULT = [{"kind": "stuck", "sensor": "a", "start_s": 0.01}]

#: Configurations (overrides of the analog-ready drive) on which the analog-only rules
#: decide: a finite current loop, a sampled channel's delay, a fault.
CASES = [
    {},
    {"actuator.current_loop_bandwidth_hz": float("inf")},
    {"sensor.delay_s": CFG.simulation.timestep_s,
     "actuator.current_loop_bandwidth_hz": float("inf")},
    {"sensor.faults": _FAULT, "actuator.current_loop_bandwidth_hz": float("inf")},
]


@pytest.mark.parametrize("over", CASES)
@pytest.mark.parametrize("toy", sorted(TWIN))
def test_config_checks_follow_the_flag(toy, over):
    base = analog_config(CFG, 5000.0)

    def make(path):
        return lambda: with_overrides(base, {"adcs.path": path, **over})

    assert _outcome(make(toy)) == _outcome(make(TWIN[toy]))


def test_the_cases_decide_both_ways():
    # the reference outcomes differ between the two kinds, so the test above can fail
    base = analog_config(CFG, 5000.0)
    got = {p: [_outcome(lambda p=p, o=o: with_overrides(base, {"adcs.path": p, **o}))
               for o in CASES] for p in ("analog", "digital")}
    assert got["analog"][0] == ("ok", None)
    assert got["digital"][0] == ("ConfigError", "actuator.current_loop_bandwidth_hz")
    assert got["analog"][2] == ("ConfigError", "sensor.delay_s")
    assert got["digital"][2] == ("ok", None)
    assert got["analog"][3] == ("ConfigError", "sensor.faults")


@pytest.mark.parametrize("toy", sorted(TWIN))
def test_sweep_spec_refuses_the_adaptive_gain_as_its_twin(toy):
    def check(path):
        cfg = with_overrides(analog_config(CFG), {"adcs.path": path,
                                                  "actuator.current_loop_bandwidth_hz":
                                                  float("inf")})
        fixed = dict([parse_set("duration=0.02", "vibration"),
                      parse_set("gain=adaptive", "vibration")])
        spec = SweepSpec("vibration", config_to_dict(cfg), fixed=fixed, seed=1)
        return lambda: validate_rows(spec, plan_rows(spec))

    want = _outcome(check(TWIN[toy]))
    assert _outcome(check(toy)) == want
    assert want == (("ScenarioError", "gain") if toy == "toy_amp" else ("ok", None))


@pytest.mark.parametrize("toy", sorted(TWIN))
def test_bench_refuses_an_amplifier_path_before_any_work(toy):
    # repeats=0 is refused right after the path's check: reaching it shows the path passed
    cfg = with_overrides(analog_config(CFG), {"adcs.path": toy,
                                              "actuator.current_loop_bandwidth_hz":
                                              float("inf")})
    twin = with_overrides(cfg, {"adcs.path": TWIN[toy]})
    got = _outcome(lambda: run_bench(cfg, repeats=0))
    assert got == _outcome(lambda: run_bench(twin, repeats=0))
    assert got == (("ScenarioError", "adcs.path") if toy == "toy_amp"
                   else ("OptionError", "repeats"))
