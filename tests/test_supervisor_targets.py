"""The supervisor's fixes for issue 20's last track-following misses (docs/faults.md):
a 2x gain step on both sensors under 80 Hz vibration fades out slowly (no overshoot
beyond ADCS off), a noise burst on both is seen in the readings at once (jump_both)."""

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
def test_an_overcompensating_feed_fades_out_without_overshoot(slow_s, within):
    """2x on both: the feed is twice the right one, the PES mirrors ADCS off's; a 0.5 ms
    fade steps the loop (1.15x ADCS off's peak), the 3 ms default does not."""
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
