"""Cross-validation of MuJoCo against the analytic model (adcs_mj.validation, `adcs-mj validate`).

References: the analytic model (modes, T, the sampled loop), closed forms for uncoupled
mounts (w = 2 pi f, zeta as configured, damped frequency f sqrt(1 - zeta^2)), and a
synthetic damped sinusoid for the peak processing.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from adcs_mj.analytic import hda_modes, hda_transfer_matrix
from adcs_mj.cli import main
from adcs_mj.cli import validate as cli_validate
from adcs_mj.config import default_config, with_overrides
from adcs_mj.errors import ScenarioError
from adcs_mj.physics.plant import DrivePlant
from adcs_mj.validation import (
    DEFAULT_CASES,
    DEFAULT_FRF_FREQS_HZ,
    TOLERANCES,
    compare_closed_loop,
    compare_modes,
    decay_estimate,
    find_peaks,
    frame_frf,
    identify_modes,
    impact_test,
    snap_frequencies,
    validate,
)

CFG = default_config()
#: Mounts without any coupling: every mode is one coordinate, in closed form.
UNCOUPLED = with_overrides(CFG, {"hda.com_x_m": 0.0, "hda.com_y_m": 0.0,
                                 "hda.stiffness_coupling": 0.0, "hda.damping_coupling": 0.0})


def _stiffer_rotation(cfg, factor=1.05):
    """The same drive with k_r * factor and b_r unchanged (b_r = 2 zeta w I)."""
    h = cfg.hda
    r = math.sqrt(factor)
    return with_overrides(cfg, {"hda.rotation_freq_hz": h.rotation_freq_hz * r,
                                "hda.rotation_damping_ratio": h.rotation_damping_ratio / r})


# --------------------------------------------------------------------------- modes
def test_modes_match_the_analytic_model():
    res = compare_modes(CFG)
    assert (res.n_analytic, res.n_mujoco) == (3, 3)
    assert [p.kind for p in res.pairs] == ["translation", "translation", "rotation"]
    for p in res.pairs:
        assert abs(p.rel_error_hz) <= TOLERANCES.mode_freq_rel, p
        assert abs(p.rel_error_zeta) <= TOLERANCES.mode_zeta_rel, p
        # measured: ~1e-11; the linearisation is the exact one-step map
        assert abs(p.rel_error_hz) < 1e-8 and abs(p.rel_error_zeta) < 1e-8, p
    assert res.passed(TOLERANCES.mode_freq_rel, TOLERANCES.mode_zeta_rel)


def test_uncoupled_modes_are_the_configured_ones():
    """No CoM offset, no x-y coupling: w_n = 2 pi f ("damped" convention), zeta as set."""
    res = compare_modes(UNCOUPLED)
    h = UNCOUPLED.hda
    want_hz = [h.translation_freq_hz] * 2 + [h.rotation_freq_hz]
    want_zeta = [h.translation_damping_ratio] * 2 + [h.rotation_damping_ratio]
    assert_allclose([p.mujoco_hz for p in res.pairs], want_hz, rtol=1e-8)
    assert_allclose([p.mujoco_zeta for p in res.pairs], want_zeta, rtol=1e-8)
    assert_allclose([p.mujoco_damped_hz for p in res.pairs],
                    np.array(want_hz) * np.sqrt(1 - np.array(want_zeta) ** 2), rtol=1e-8)


def test_a_mismatched_drive_fails_the_mode_check():
    """MuJoCo from the thesis drive, analytic from one with a 5 % stiffer rotation mount."""
    stiff = _stiffer_rotation(CFG)
    assert_allclose(stiff.hda.rotation_stiffness_n_m_per_rad,
                    1.05 * CFG.hda.rotation_stiffness_n_m_per_rad, rtol=1e-12)
    assert_allclose(stiff.hda.rotation_damping_n_m_s_per_rad,
                    CFG.hda.rotation_damping_n_m_s_per_rad, rtol=1e-12)
    res = compare_modes(CFG, analytic_cfg=stiff)
    rot = res.pairs[-1]
    assert rot.kind == "rotation"
    # the coupled rotational mode moves by about half of 5 %: far outside 0.5 %
    assert -0.03 < rot.rel_error_hz < -0.015, rot
    assert not res.passed(TOLERANCES.mode_freq_rel, TOLERANCES.mode_zeta_rel)


# --------------------------------------------------------------------------- FRF
@pytest.fixture(scope="module", params=["x", "y", "theta"])
def frf(request):
    return frame_frf(CFG, axis=request.param)


def test_frf_matches_the_analytic_transfer_matrix(frf):
    assert frf.freqs_hz[0] == pytest.approx(10.0, rel=1e-3)
    assert frf.freqs_hz[-1] == pytest.approx(500.0, rel=1e-3)
    assert len(frf.freqs_hz) == len(DEFAULT_FRF_FREQS_HZ)
    col = ("xs_dd", "ys_dd", "thetas_dd").index(frf.input)
    assert_allclose(frf.analytic, hda_transfer_matrix(CFG, frf.freqs_hz)[:, :, col],
                    rtol=1e-14)
    for i, out in enumerate(frf.outputs):
        assert frf.max_error_db[i] <= TOLERANCES.frf_db, (frf.input, out)
        assert frf.max_error_deg[i] <= TOLERANCES.frf_deg, (frf.input, out)
        # measured: <= 0.0033 dB and 0.0045 deg; allow an order of magnitude
        assert frf.max_error_db[i] < 0.03 and frf.max_error_deg[i] < 0.05, (frf.input, out)
    # the start on the periodic steady state leaves no transient worth the name
    assert np.max(frf.steady_change) < 1e-3
    # the frame is an acceleration source: sensed amplitude = commanded within the mass ratio
    assert_allclose(frf.input_amplitude, 1.0, rtol=1e-3)


def test_frf_from_steady_state_equals_frf_after_the_transient_decays():
    freqs = [33.0, 80.0]
    steady = frame_frf(CFG, freqs)
    # 0.3 s = 13 time constants of the slowest mode (23 ms)
    rest = frame_frf(CFG, freqs, start="rest", settle_s=0.3)
    assert_allclose(rest.mujoco, steady.mujoco, rtol=2e-4)
    assert_array_equal(rest.freqs_hz, steady.freqs_hz)


def test_frf_is_deterministic():
    a, b = frame_frf(CFG, [50.0, 200.0]), frame_frf(CFG, [50.0, 200.0])
    assert_array_equal(a.mujoco, b.mujoco)


def test_snapped_frequencies_have_whole_periods():
    h = CFG.simulation.timestep_s
    freqs, steps = snap_frequencies(DEFAULT_FRF_FREQS_HZ, h)
    assert_allclose(freqs * steps * h, 1.0, rtol=1e-12)
    assert np.all(np.abs(freqs / np.array(DEFAULT_FRF_FREQS_HZ) - 1) <= 0.5 / steps + 1e-12)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"axis": "z"}, ScenarioError, "axis = 'z'"),
    ({"start": "cold"}, ScenarioError, "start = 'cold'"),
    ({"amp_si": -1.0}, ScenarioError, "amp_si = -1.0"),
    ({"n_periods": 1}, ScenarioError, "n_periods = 1"),
    ({"settle_s": -0.1}, ScenarioError, "settle_s = -0.1"),
    ({"freqs_hz": [0.0]}, ValueError, "freq"),
    ({"freqs_hz": [30000.0]}, ValueError, "fewer than 4 physics steps"),
])
def test_frf_bad_arguments(kwargs, error, match):
    kwargs = {"freqs_hz": [100.0], **kwargs}
    with pytest.raises(error, match=match):
        frame_frf(CFG, **kwargs)


# --------------------------------------------------------------------------- closed loop
def test_closed_loop_matches_the_sampled_analytic_loop():
    res = compare_closed_loop(CFG, DEFAULT_CASES)
    assert {c.case.gain for c in res} == {"0", "opt"}
    assert {c.case.axis for c in res} >= {"x", "theta"}
    for c in res:
        assert not c.saturated, c.case.name
        assert c.rel_error <= TOLERANCES.closed_loop_rel, (c.case.name, c.rel_error)
        # measured: <= 6.3e-5
        assert c.rel_error < 5e-4, (c.case.name, c.rel_error)
        if c.case.gain == "opt":
            assert c.continuous_tracks == 0.0, c.case.name  # exact cancellation
            assert c.mujoco_tracks > 0.0  # what sampling leaves
        else:
            assert_allclose(c.continuous_tracks, c.analytic_tracks, rtol=0.01,
                            err_msg=c.case.name)
    # ADCS at L_opt must cut the error by well over an order of magnitude at every case
    by = {(c.case.axis, c.case.freq_hz, c.case.gain): c.mujoco_tracks for c in res}
    for (axis, f, g), v in by.items():
        if g == "0":
            assert by[(axis, f, "opt")] < v / 20, (axis, f)


# --------------------------------------------------------------------------- identification
def test_peak_processing_on_a_damped_sinusoid():
    t = np.arange(0.0, 0.5, 1e-5)
    fd, zeta = 40.0, 0.15
    sigma = zeta / math.sqrt(1 - zeta**2) * 2 * math.pi * fd
    tp, ap = find_peaks(t, 3.0 * np.exp(-sigma * t) * np.cos(2 * math.pi * fd * t + 0.3))
    got_fd, got_zeta = decay_estimate(tp, ap, first_peak=1, n_pairs=3)
    assert_allclose(got_fd, fd, rtol=1e-7)
    assert_allclose(got_zeta, zeta, rtol=1e-7)
    assert_allclose(np.diff(tp), 1 / fd, rtol=1e-6)


@pytest.fixture(scope="module")
def identified():
    return identify_modes(CFG)


def test_identification_recovers_the_analytic_modes(identified):
    res = identified
    for k, e in res.rel_errors("analytic").items():
        assert abs(e) <= TOLERANCES.identification_rel, (k, e)
    # measured: 3e-4, -1e-4, 5e-4, 5.4e-3
    assert abs(res.rel_errors("analytic")["fd_translation"]) < 2e-3
    assert abs(res.rel_errors("analytic")["fd_rotation"]) < 2e-3
    assert abs(res.rel_errors("analytic")["zeta_rotation"]) < 1.5e-2
    modes = hda_modes(CFG)
    assert_allclose(res.analytic_fd_translation_hz,
                    np.mean([m.damped_freq_hz for m in modes[:2]]), rtol=1e-12)
    # the x-y pair separately: x - y is a pure mode (no rotation in it)
    plus, minus = res.translation
    assert (plus.signal_name, minus.signal_name) == ("x+y", "x-y")
    assert_allclose(minus.fd_hz, modes[1].damped_freq_hz, rtol=1e-6)
    assert_allclose(minus.zeta, modes[1].damping_ratio, rtol=1e-6)
    assert_allclose(plus.fd_hz, modes[0].damped_freq_hz, rtol=5e-3)
    # the configured translation is met within 5 %; the configured rotation is not
    # (the CoM offset's mass coupling moves the coupled mode to 79.3 Hz, zeta 0.255)
    cfg_err = res.rel_errors("configuration")
    assert abs(cfg_err["fd_translation"]) < 0.05 and abs(cfg_err["zeta_translation"]) < 0.05
    assert cfg_err["fd_rotation"] > 0.05 and cfg_err["zeta_rotation"] > 0.1


def test_identification_record_keeps_the_decay_and_its_peaks(identified):
    res = identified
    for test in res.translation + (res.rotation,):
        assert test.time_s.shape == test.signal.shape
        assert_allclose(np.diff(test.time_s), CFG.simulation.timestep_s, rtol=1e-9)
        assert len(test.peak_times_s) == len(test.peak_values) >= test.first_peak + 2
        # each peak lies on the signal: at most a sample away, value within the local curvature
        idx = np.rint(test.peak_times_s / CFG.simulation.timestep_s).astype(int)
        assert_allclose(test.signal[idx], test.peak_values, rtol=1e-4, err_msg=test.signal_name)
        assert np.all(np.diff(test.peak_values) < 0), test.signal_name


@pytest.mark.parametrize("convention", ["damped", "natural"])
def test_identification_of_uncoupled_mounts_gives_the_closed_form(convention):
    cfg = with_overrides(UNCOUPLED, {"hda.frequency_convention": convention})
    res = identify_modes(cfg)
    h = cfg.hda
    zt, zr = h.translation_damping_ratio, h.rotation_damping_ratio
    shrink = (lambda z: math.sqrt(1 - z * z)) if convention == "damped" else (lambda z: 1.0)
    assert_allclose(res.fd_translation_hz, h.translation_freq_hz * shrink(zt), rtol=1e-6)
    assert_allclose(res.fd_rotation_hz, h.rotation_freq_hz * shrink(zr), rtol=1e-6)
    assert_allclose(res.zeta_translation, zt, rtol=1e-6)
    assert_allclose(res.zeta_rotation, zr, rtol=1e-6)
    assert res.passed(TOLERANCES.identification_rel, "configuration")


@pytest.mark.parametrize("frame, signal, error, match", [
    ("rigid", "z", ScenarioError, "signal_name = 'z'"),
    ("mounted", "x", ScenarioError, "frame = 'mounted'"),
])
def test_impact_test_bad_arguments(frame, signal, error, match):
    plant = DrivePlant(CFG, frame=frame, scene=False)
    with pytest.raises(error, match=match):
        impact_test(plant, "x", 0.01, signal)


def test_decay_estimate_needs_enough_peaks():
    with pytest.raises(ValueError, match="peaks 1..3 requested, 2 found"):
        decay_estimate(np.array([0.0, 0.1]), np.array([1.0, 0.5]), first_peak=1, n_pairs=2)


# --------------------------------------------------------------------------- report and CLI
CONTRACT = {
    "modes": {"analytic_hz", "mujoco_hz", "analytic_zeta", "mujoco_zeta"},
    "frf": {"input", "output", "max_error_db", "max_error_deg"},
    "closed_loop": {"case", "analytic_tracks", "mujoco_tracks", "rel_error"},
    "identification": {"zeta_translation", "zeta_rotation", "fd_translation_hz",
                       "fd_rotation_hz"},
}


def _strict(text: str):
    def no_constant(name):
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=no_constant)


def test_validate_json_quick_has_every_contract_key_and_passes(capsys):
    assert main(["validate", "--json", "--quick", "--quiet"]) == 0
    out, err = capsys.readouterr()
    doc = _strict(out)
    assert err == ""
    assert set(doc) >= set(CONTRACT) | {"pass", "tolerances", "checks"}
    for key in ("modes", "frf", "closed_loop"):
        assert doc[key], key
        for row in doc[key]:
            assert set(row) >= CONTRACT[key] | {"pass"}, (key, row)
            assert row["pass"] is True, (key, row)
    assert set(doc["identification"]) >= CONTRACT["identification"] | {"pass"}
    assert doc["pass"] is True and doc["quick"] is True
    assert doc["checks"] == {"modes": True, "frf": True, "closed_loop": True,
                             "identification": True, "rack": True}
    # the rack: 3 drives offset and turned, one mode per cage and HDA DOF, each against
    # the analytic N-drive model; the coil-to-neighbour FRF over 10-1000 Hz
    rack = doc["rack"]
    assert rack["rack"]["drives"] == 3 and rack["rack"]["cage"] == "compliant"
    assert len(rack["modes"]) == 3 + 3 * 3
    assert all(m["pass"] and m["freq_error"] < 0.005 and m["zeta_error"] < 0.005
               for m in rack["modes"])
    assert rack["frf"]["freqs_hz"] == [10.0, 1000.0] and rack["frf"]["pass"] is True
    assert rack["frf"]["max_db_error"] < 0.5 and rack["frf"]["max_deg_error"] < 3.0
    assert doc["tolerances"]["frf_db"] == 0.5 and doc["tolerances"]["mode_freq_rel"] == 0.005
    # quick still covers every check type: all three FRF outputs over 10-500 Hz, both gains
    assert {r["output"] for r in doc["frf"]} == {"x_dd", "y_dd", "theta_dd"}
    assert all(r["freqs_hz"][0] <= 10.01 and r["freqs_hz"][-1] >= 499.0 for r in doc["frf"])
    assert {r["gain"] for r in doc["closed_loop"]} == {0.0, CFG.l_opt}
    assert {r["axis"] for r in doc["closed_loop"]} == {"x", "theta"}
    text = cli_validate.summary(doc)
    assert "PASS" in text and "FAIL" not in text


def test_validate_fails_against_a_mismatched_drive():
    res = validate(CFG, quick=True, analytic_cfg=_stiffer_rotation(CFG))
    assert res["pass"] is False
    assert res["checks"]["modes"] is False
    # measured: rotational mode -2.3 %; the theta-axis closed-loop cases are off by 5 %
    assert res["checks"]["closed_loop"] is False
    # the rack's analytic reference is the mismatched drive too: its HDA modes miss by
    # 2.3 % (as the drive's alone), the coil-to-neighbour FRF by 1.25 dB / 14.6 deg
    assert res["checks"]["rack"] is False and res["rack"]["modes_pass"] is False
    assert max(m["freq_error"] for m in res["rack"]["modes"]) == pytest.approx(0.0233, abs=1e-3)
    assert res["rack"]["frf"]["max_db_error"] > 1.0 and res["rack"]["frf"]["pass"] is False
    assert cli_validate.exit_status(res) == 1
    assert "FAIL" in cli_validate.summary(res)
