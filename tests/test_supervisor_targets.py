"""The supervisor's fixes for issue 20's last track-following misses (docs/faults.md):
a 2x gain step on both sensors under 80 Hz vibration fades out slowly (no overshoot
beyond ADCS off) and kinks both readings by the same share of themselves (kink_both), a
gain step on one kinks it alone (kink_a, kink_b), a noise burst on both is seen in the
readings at once (jump_both)."""

from __future__ import annotations

import numpy as np
import pytest

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.random_vibration import random_vibration
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
SUP = with_overrides(CFG, {"adcs.supervisor": "on"})
START = 0.05


def _with(cfg, kind, sensor="both", **params):
    return with_overrides(cfg, {"sensor.faults": [{"sensor": sensor, "kind": kind,
                                                   "start_s": START, **params}]})


def _peak_after(res):
    t, pes = res.signals["time_s"], res.signals["pes_tracks"]
    return float(np.abs(pes[t >= START - 1e-12]).max())


@pytest.mark.parametrize("slow_s, within", [(3e-3, True), (5e-4, False)])
def test_an_overcompensating_feed_fades_out_without_overshoot(slow_s, within, monkeypatch):
    """2x on both: the feed is twice the right one, the PES mirrors ADCS off's; a 0.5 ms
    fade steps the loop (1.15x ADCS off's peak), the 3 ms default does not. The kink
    rule, which sees this step at once, is held off: the fade after rule 6 alone."""
    from adcs_mj.controllers.supervisor import AdcsSupervisor

    monkeypatch.setattr(AdcsSupervisor, "_kink_rule", lambda self, ra, rb, slack=0.0: 0)
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.12)
    faulty = with_overrides(_with(SUP, "gain_step"), {"adcs.supervisor_fade_out_slow_s":
                                                      slow_s})
    sup = Simulator(faulty, scn).run()
    off = Simulator(with_overrides(faulty, {"adcs.supervisor": "off"}), scn, gain=0.0).run()
    ev = sup.metrics["supervisor_events"]
    assert ev[0]["reason"] == "feed_correlation"
    fade = sup.signals["ctl_adcs_fade"]
    n_fade = int(np.sum((fade > 0.0) & (fade < 1.0)))
    assert n_fade == round(slow_s / CFG.servo.sample_period_s) - 1  # its raised cosine
    assert (_peak_after(sup) <= 1.1 * _peak_after(off)) is within


def test_a_noise_burst_on_both_is_seen_in_the_readings_at_once():
    scn = random_vibration("rv-enterprise", duration_s=0.1, discard_s=0.01)
    faulty = _with(SUP, "noise_burst")
    sup = Simulator(faulty, scn).run()
    off = Simulator(with_overrides(faulty, {"adcs.supervisor": "off"}), scn, gain=0.0).run()
    m = sup.metrics
    assert m["supervisor_events"][0]["reason"] == "jump_both"
    assert m["fault_detected_s"] - START <= 0.5e-3
    assert _peak_after(sup) <= 1.1 * _peak_after(off)


def _kinks(scale_a, scale_b, k0=400, n=500):
    """Rule 3's kink test on smooth 80 Hz readings whose sensitivities step at k0."""
    from adcs_mj.controllers.supervisor import REASONS, AdcsSupervisor

    sup = AdcsSupervisor(CFG)
    t = np.arange(n) * CFG.servo.sample_period_s
    g = 9.80665
    a, b = 0.05 * g * np.sin(2 * np.pi * 80 * t + 1.0), 0.25 * g * np.sin(2 * np.pi * 80 * t)
    a[k0:] *= scale_a
    b[k0:] *= scale_b
    return [(k, REASONS[c]) for k in range(n) if (c := sup._kink_rule(a[k], b[k]))]


def test_a_sensitivity_step_on_one_sensor_is_a_kink_at_its_sample():
    """The second difference of a smooth reading is (w T)^2 ~ 6e-4 of it; the step puts
    (k - 1) a(t_k0) = 0.042 g in it at once, beyond ten rms plus the 0.005 g floor."""
    assert _kinks(2.0, 1.0) == [(400, "kink_a")]
    assert _kinks(1.0, 2.0) == [(400, "kink_b")]


def test_a_step_on_both_kinks_both_by_the_same_share_of_their_readings():
    """2x on both: each second difference is (k - 1) / k = 1/2 of its new reading."""
    assert _kinks(2.0, 2.0) == [(400, "kink_both")]
    assert _kinks(3.0, 3.0) == [(400, "kink_both")]  # 2/3 of each


def test_a_knock_is_not_a_step_on_both():
    """A knock from rest kinks all of each reading (share 1); one in motion kinks the
    two by shares that differ (here 0.2 g on both over 80 Hz readings of 0.05/0.25 g)."""
    from adcs_mj.controllers.supervisor import REASONS, AdcsSupervisor

    g, n, k0 = 9.80665, 500, 400
    t = np.arange(n) * CFG.servo.sample_period_s
    for moving in (False, True):
        a = 0.05 * g * np.sin(2 * np.pi * 80 * t + 1.0) * moving
        b = 0.25 * g * np.sin(2 * np.pi * 80 * t) * moving
        a[k0:] += 0.2 * g
        b[k0:] += 0.3 * g
        sup = AdcsSupervisor(CFG)
        codes = [REASONS[c] for k in range(n) if (c := sup._kink_rule(a[k], b[k]))]
        assert "kink_both" not in codes


@pytest.mark.parametrize("scene, sensor", [("vibration", "a"), ("rv-enterprise", "b")])
def test_a_2x_gain_step_in_track_following_is_seen_at_once(scene, sensor):
    scn = (scenarios.vibration("x", 80.0, 0.5, duration_s=0.08) if scene == "vibration"
           else random_vibration("rv-enterprise", duration_s=0.08, discard_s=0.01))
    m = Simulator(_with(SUP, "gain_step", sensor=sensor), scn).run().metrics
    # a reading in its sensor's range: the step jumps it (rule 3), or kinks it
    assert m["supervisor_events"][0]["reason"] in (f"kink_{sensor}", f"jump_{sensor}")
    assert m["fault_detected_s"] - START <= 2e-3
