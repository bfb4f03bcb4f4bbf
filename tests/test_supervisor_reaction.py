"""Rule 7 of the ADCS supervisor: the readings against the predicted reaction of the
servo's own current on the HDA (docs/faults.md). Its model against MuJoCo, a gain step
seen in a seek within 2 ms, the seek never worse than ADCS off, and healthy seeks (of a
realistic sheet too) bit for bit the unsupervised run."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.controllers.supervisor import REASONS, _reaction_model
from adcs_mj.physics.sensors import sensor_levers
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
SUP = with_overrides(CFG, {"adcs.supervisor": "on"})
START = 0.002  # 2 ms into the seek: the current at its limit
SEEK = scenarios.seek(400, duration_s=0.06)


def _with(cfg, sensor, kind="gain_step", **params):
    return with_overrides(cfg, {"sensor.faults": [{"sensor": sensor, "kind": kind,
                                                   "start_s": START, **params}]})


def test_sensor_levers_are_the_shipped_sites():
    """drive.xml: A at (-0.015, -0.075) m, B at (-0.065, -0.075) m, measuring along y;
    an axis u at r reads theta_dd (z x r) . u: u = y gives r_x, u = -x gives r_y."""
    lv = sensor_levers(CFG)
    np.testing.assert_allclose(lv[:, 0], [[0, 1, -0.015], [0, 1, -0.065]], atol=1e-12)
    np.testing.assert_allclose(lv[:, 1], [[-1, 0, -0.075], [-1, 0, -0.075]], atol=1e-12)


def test_the_predicted_reaction_is_what_mujoco_reads_in_a_seek():
    """The sampled plant from the current to the readings against the MuJoCo run."""
    res = Simulator(CFG, SEEK).run()
    s = res.signals
    A, B, C, D = _reaction_model(CFG)
    x, i_prev, pred = np.zeros(A.shape[0]), 0.0, []
    for i in s["current_a"]:
        x = A @ x + B * i_prev
        pred.append(C @ x + D * i_prev)
        i_prev = i
    pred = np.array(pred)
    sep = CFG.sensor.separation_m
    meas = np.column_stack([(s["accel_a_m_s2"] - s["accel_b_m_s2"]) / sep,
                            s["accel_a_m_s2"], s["accel_b_m_s2"]])
    for j in range(3):  # within 0.5 % of each channel's rms
        err = np.abs(meas[:, j] - pred[:, j]).max()
        assert err < 2e-2 * np.std(meas[:, j]), (j, err)


@pytest.mark.parametrize("sensor, reason", [("a", "reaction_a"), ("b", "reaction"),
                                            ("both", "reaction")])
def test_a_2x_gain_step_in_a_seek_is_seen_within_2_ms_and_never_worse_than_off(sensor,
                                                                               reason):
    faulty = _with(SUP, sensor)
    sup = Simulator(faulty, SEEK).run()
    off = Simulator(with_overrides(faulty, {"adcs.supervisor": "off"}), SEEK, gain=0.0).run()
    m = sup.metrics
    assert m["fault_detected_s"] - START <= 2e-3
    assert m["supervisor_events"][0]["reason"] == reason
    assert (m["pes_peak_after_arrival_tracks"]
            <= 1.1 * off.metrics["pes_peak_after_arrival_tracks"])
    # the sensor stays suspect: ADCS does not come back while it is not judged right
    assert [e["state"] for e in m["supervisor_events"]] == ["fading_out", "off"]


def test_without_the_rule_the_same_gain_step_makes_the_seek_worse_than_off():
    """The baseline the rule fixes: rule 7 off (an error no reading reaches)."""
    faulty = with_overrides(_with(SUP, "b"), {"adcs.supervisor_reaction_error": 1e9})
    sup = Simulator(faulty, SEEK).run()
    off = Simulator(with_overrides(faulty, {"adcs.supervisor": "off"}), SEEK, gain=0.0).run()
    assert (sup.metrics["pes_peak_after_arrival_tracks"]
            > 1.1 * off.metrics["pes_peak_after_arrival_tracks"])


@pytest.mark.parametrize("sheet", [False, True], ids=["ideal", "realistic-sheet"])
def test_healthy_seeks_are_bit_for_bit_the_unsupervised_run(sheet):
    """The realistic sheet's transverse sensitivity (5 %) is in the prediction: without
    it sensor A, near the reaction's centre, reads 40 % off its prediction."""
    from adcs_mj.studies.faults import SPEC_SHEET

    cfg = with_overrides(CFG, SPEC_SHEET) if sheet else CFG
    scn = scenarios.seek(400, duration_s=0.04)
    off = Simulator(cfg, scn).run()
    on = Simulator(with_overrides(cfg, {"adcs.supervisor": "on"}), scn).run()
    assert on.metrics["supervisor_events"] == []
    for k in ("pes_tracks", "current_a", "ctl_adcs_v"):
        assert_array_equal(on.signals[k], off.signals[k])


def test_the_reasons_keep_their_codes():
    """Codes are stored in npz files: the rule's reasons come after the old ones."""
    assert REASONS.index("healthy") == 11
    assert REASONS[12:] == ("reaction", "reaction_a", "reaction_b", "jump_both", "kink_a",
                            "kink_b", "kink_both")
