"""The decoupled ADCS path: its digital stability limit against the continuous loop's and
the closed-form digital one, MuJoCo against the sampled analytic loop with the same
path, robustness to the coupling coefficient, and one drive against a batch."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from adcs_mj.analytic import sampled_stability_limit, stability_limit
from adcs_mj.analytic.discrete import sampled_track_error_response, simulate_sampled_loop
from adcs_mj.analytic.hda import mass_matrix
from adcs_mj.analytic.loop import coil_coupling
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ConfigError, SimulationDiverged
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

CFG = DriveConfig()
DEC = with_overrides(CFG, {"adcs.path": "decoupled"})
LOPT = CFG.l_opt


def test_coil_coupling_is_k_t_times_the_inverse_mass_matrix():
    minv = np.linalg.inv(mass_matrix(CFG))
    assert_allclose(coil_coupling(CFG), CFG.actuator.torque_constant_n_m_per_a * minv[2, 2],
                    rtol=1e-12)


def test_decoupled_limit_approaches_the_continuous_one():
    dig = sampled_stability_limit(CFG, "none") / LOPT
    dec = sampled_stability_limit(DEC, "none") / LOPT
    cont = stability_limit(CFG, "none") / LOPT
    assert dec >= 25.0, "target: at least 25 L_opt"
    assert abs(dec - cont) / cont < 0.05, (dec, cont)
    assert dec > 3.5 * dig
    # the filters already break the parasitic loop: decoupling keeps their limits
    for f in ("lp200", "lp400"):
        assert_allclose(sampled_stability_limit(DEC, f), stability_limit(CFG, f), rtol=0.03)


def test_an_unknown_coupling_falls_back_to_the_digital_limit():
    """With the coefficient's error near -1 the path removes nothing: the digital loop."""
    dig = sampled_stability_limit(CFG, "none")
    near = sampled_stability_limit(with_overrides(DEC, {"adcs.coupling_error": -0.999}), "none")
    assert_allclose(near, dig, rtol=0.01)
    # and the limit falls monotonically as the coefficient is underestimated
    lims = [sampled_stability_limit(with_overrides(DEC, {"adcs.coupling_error": e}), "none")
            for e in (-0.5, -0.7, -0.9)]
    assert lims[0] > lims[1] > lims[2] > dig


@pytest.mark.parametrize("gain_factor,filt", [(1.0, "none"), (1.0, "lp400"), (15.0, "none")])
def test_mujoco_matches_the_sampled_loop_with_the_decoupled_path(gain_factor, filt):
    gain = gain_factor * LOPT  # 15 L_opt: beyond the digital path's limit of 8.3
    scn = scenarios.vibration("x", 80.0, 1.0, duration_s=0.08)
    res = Simulator(DEC, scn, gain=gain, filter=filt).run().signals
    ana = simulate_sampled_loop(DEC, gain, filt, {"xs_dd": res["frame_accel_cmd"][:, 0]})
    scale = np.abs(ana.xe_tracks).max()
    assert np.abs(ana.xe_tracks - res["pes_tracks"]).max() < 0.01 * scale
    assert_allclose(res["current_a"], ana.current_a, rtol=0,
                    atol=0.01 * np.abs(ana.current_a).max())


def test_beyond_the_digital_limit_only_the_decoupled_path_holds():
    gain = 15.0 * LOPT
    with pytest.raises(SimulationDiverged):
        Simulator(CFG, scenarios.vibration("x", 80.0, 0.5, duration_s=0.05), gain=gain,
                  filter="none").run()
    res = Simulator(DEC, scenarios.vibration("x", 80.0, 0.5), gain=gain, filter="none").run()
    # stable: its steady error is the sampled loop's response (15x over-compensated)
    h = abs(sampled_track_error_response(DEC, gain, "none", [80.0])[0]) * 0.5 * 9.80665
    assert_allclose(res.metrics["pes_peak_tracks"], h, rtol=0.02)


def test_decoupled_batch_equals_single_runs_with_per_drive_couplings():
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.02)
    other = with_overrides(DEC, {"actuator.inertia_kg_m2": 1.03 * CFG.actuator.inertia_kg_m2,
                                 "adcs.coupling_error": 0.1})
    worlds = [World(DEC, scn, gain="opt", filter="lp400"), World(other, scn, gain=10 * LOPT),
              World(DEC, scenarios.seek(400, duration_s=0.02), gain="opt")]
    batch = BatchSimulator(worlds, threads=2).run()
    for w, res in zip(worlds, batch.results, strict=True):
        one = Simulator(w.cfg, w.scenario, gain=w.gain, filter=w.filter).run()
        for name in ("pes_tracks", "current_a", "ctl_adcs_v"):
            assert_array_equal(res.signals[name], one.signals[name], err_msg=name)


def test_bad_path_and_coupling_error_are_refused():
    with pytest.raises(ConfigError, match=r"adcs\.path = 'analogue'"):
        with_overrides(CFG, {"adcs.path": "analogue"})
    with pytest.raises(ConfigError, match=r"adcs\.coupling_error = -1\.0"):
        with_overrides(CFG, {"adcs.coupling_error": -1.0})
