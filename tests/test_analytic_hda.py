"""The 12-state HDA model against closed forms derived here from M, B and K alone."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from adcs_mj.analytic import (
    HDA_INPUTS,
    HDA_OUTPUTS,
    HDA_STATES,
    hda_modes,
    hda_state_space,
    hda_tf_row3,
    hda_transfer_matrix,
)
from adcs_mj.config import DriveConfig, with_overrides

DECOUPLED = {"hda.com_x_m": 0.0, "hda.com_y_m": 0.0, "hda.stiffness_coupling": 0.0,
             "hda.damping_coupling": 0.0}
TEST_HZ = np.array([1.0, 12.5, 33.0, 75.0, 140.0, 500.0, 2000.0])


def _mbk_independent(cfg):
    """M, B, K written out from docs/model.md, independently of adcs_mj.analytic.hda."""
    h = cfg.hda
    m, inertia = h.mass_kg, h.inertia_kg_m2
    wt = 2 * math.pi * h.translation_freq_hz
    wr = 2 * math.pi * h.rotation_freq_hz
    if h.frequency_convention == "natural":
        wt /= math.sqrt(1 - h.translation_damping_ratio**2)
        wr /= math.sqrt(1 - h.rotation_damping_ratio**2)
    b, br = 2 * h.translation_damping_ratio * wt * m, 2 * h.rotation_damping_ratio * wr * inertia
    k, kr = wt**2 * m, wr**2 * inertia
    cb, ck = h.damping_coupling, h.stiffness_coupling
    M = np.array([[m, 0, -m * h.com_y_m], [0, m, m * h.com_x_m],
                  [-m * h.com_y_m, m * h.com_x_m, inertia]])
    B = np.array([[b, -cb * b, 0], [-cb * b, b, 0], [0, 0, br]])
    K = np.array([[k, -ck * k, 0], [-ck * k, k, 0], [0, 0, kr]])
    return M, B, K


def _t_reference(cfg, f_hz):
    """T at f: frame part (-w^2 M + jwB + K)^-1 (jwB + K), force part -w^2 (...)^-1."""
    M, B, K = _mbk_independent(cfg)
    w = 2 * math.pi * f_hz
    P = -(w**2) * M + 1j * w * B + K
    return np.hstack([np.linalg.solve(P, 1j * w * B + K), -(w**2) * np.linalg.solve(P, np.eye(3))])


def test_thesis_matrices_match_the_quoted_numbers():
    M, B, K = _mbk_independent(DriveConfig())
    # docs/model.md quotes b, b_r, k, k_r and m r numerically.
    assert_allclose([B[0, 0], B[2, 2], K[0, 0], K[2, 2], -M[0, 2]],
                    [223.43, 0.19810, 1.2284e5, 207.41, 1.27e-2], rtol=2e-4,
                    err_msg="mount numbers of docs/model.md")


def test_named_signals_and_shapes():
    sys = hda_state_space(DriveConfig())
    assert sys.state_labels == list(HDA_STATES)
    assert sys.input_labels == ["xs_dd", "ys_dd", "thetas_dd", "Fx", "Fy", "tau"]
    assert sys.output_labels[:3] == ["x_dd", "y_dd", "theta_dd"]
    assert sys.output_labels == list(HDA_OUTPUTS)
    assert sys.isctime()


@pytest.mark.parametrize("overrides", [{}, DECOUPLED, {"hda.com_y_m": 0.0},
                                       {"hda.com_x_m": 3e-3, "hda.stiffness_coupling": -0.2,
                                        "hda.frequency_convention": "natural"}],
                         ids=["thesis", "decoupled", "com_x_only", "natural"])
def test_transfer_matrix_equals_mbk_closed_form(overrides):
    cfg = with_overrides(DriveConfig(), overrides)
    T = hda_transfer_matrix(cfg, TEST_HZ)
    assert T.shape == (len(TEST_HZ), 3, 6)
    for k, f in enumerate(TEST_HZ):
        ref = _t_reference(cfg, f)
        scale = np.abs(ref).max(axis=0, keepdims=True)  # per input column
        assert_allclose(T[k] / scale, ref / scale, rtol=0, atol=1e-10,
                        err_msg=f"T at {f} Hz ({overrides})")


def test_position_outputs_are_acceleration_over_minus_w2():
    cfg = DriveConfig()
    acc = hda_transfer_matrix(cfg, TEST_HZ)
    pos = hda_transfer_matrix(cfg, TEST_HZ, outputs=("x", "y", "theta"))
    w2 = (2 * np.pi * TEST_HZ) ** 2
    # Forces: X = Xdd / (-w^2); frame inputs: absolute X = T Xs_dd / (-w^2) as well.
    ref = acc / -w2[:, None, None]
    # Per-column scale: at 1 Hz the absolute positions carry the frame's 1/w^2, so small
    # cross terms are differences of large numbers.
    scale = np.abs(ref).max(axis=1, keepdims=True)
    assert_allclose(pos / scale, ref / scale, rtol=0, atol=1e-9, err_msg="X = Xdd / (jw)^2")
    rel = hda_transfer_matrix(cfg, TEST_HZ, outputs=("x_rel", "y_rel", "theta_rel"))
    frame = np.zeros((len(TEST_HZ), 3, 6), dtype=complex)
    frame[:, :, :3] = np.eye(3) / -w2[:, None, None]
    assert_allclose(rel, pos - frame, rtol=1e-9, atol=1e-18, err_msg="X_rel = X - Xs")


def test_transfer_matrix_rejects_bad_frequencies_and_outputs():
    for bad in ([0.0, 10.0], [-1.0], [np.nan], []):
        with pytest.raises(ValueError, match="freqs_hz"):
            hda_transfer_matrix(DriveConfig(), bad)
    with pytest.raises(ValueError, match="outputs: 'z_dd'"):
        hda_transfer_matrix(DriveConfig(), [10.0], outputs=("z_dd",))


@pytest.mark.parametrize("convention", ["damped", "natural"])
def test_decoupled_modes_are_single_dof_closed_forms(convention):
    cfg = with_overrides(DriveConfig(), {**DECOUPLED, "hda.frequency_convention": convention,
                                         "hda.translation_damping_ratio": 0.3})
    M, B, K = _mbk_independent(cfg)
    modes = hda_modes(cfg)
    by_dof = {}
    for md in modes:
        by_dof.setdefault(md.dominant_dof if md.dominant_dof == "theta" else "xy", []).append(md)
    assert len(by_dof["xy"]) == 2 and len(by_dof["theta"]) == 1
    for key, i in (("xy", 0), ("theta", 2)):
        wn = math.sqrt(K[i, i] / M[i, i])
        zeta = B[i, i] / (2 * math.sqrt(K[i, i] * M[i, i]))
        for md in by_dof[key]:
            assert_allclose(md.natural_freq_hz, wn / (2 * math.pi), rtol=1e-10,
                            err_msg=f"{key} natural frequency, {convention}")
            assert_allclose(md.damping_ratio, zeta, rtol=1e-10, err_msg=f"{key} damping ratio")
            assert_allclose(md.damped_freq_hz, wn * math.sqrt(1 - zeta**2) / (2 * math.pi),
                            rtol=1e-10, err_msg=f"{key} damped frequency")
            assert max(md.participation.values()) > 0.5 - 1e-12
    configured = {"xy": cfg.hda.translation_freq_hz, "theta": cfg.hda.rotation_freq_hz}
    zetas = {"xy": 0.3, "theta": cfg.hda.rotation_damping_ratio}
    for key, mds in by_dof.items():
        for md in mds:
            if convention == "natural":
                # The corrected convention: the configured frequency is the damped one.
                assert_allclose(md.damped_freq_hz, configured[key], rtol=1e-10,
                                err_msg=f"natural convention, {key}")
            else:
                # The source's: the configured frequency is used as w_n.
                assert_allclose(md.natural_freq_hz, configured[key], rtol=1e-10)
                assert_allclose(md.damped_freq_hz,
                                configured[key] * math.sqrt(1 - zetas[key] ** 2), rtol=1e-10)


def test_thesis_modes_sorted_and_rotation_identified():
    modes = hda_modes(DriveConfig())
    f = [m.natural_freq_hz for m in modes]
    assert f == sorted(f)
    assert [m.kind for m in modes] == ["translation", "translation", "rotation"]
    # Mass coupling moves the rotational mode above the configured 75 Hz, not far.
    assert 75.0 < modes[2].natural_freq_hz < 90.0
    for m in modes:
        assert_allclose(sum(m.participation.values()), 1.0, rtol=1e-12)


@pytest.mark.parametrize("overrides", [{}, DECOUPLED, {"hda.com_y_m": 0.0},
                                       {"hda.com_x_m": 2e-3, "hda.com_y_m": 7e-3,
                                        "hda.damping_coupling": 0.2}],
                         ids=["thesis", "decoupled", "com_x_only", "asymmetric"])
def test_row3_rational_functions_equal_t_row3_in_lowest_terms(overrides):
    cfg = with_overrides(DriveConfig(), overrides)
    tfs = hda_tf_row3(cfg)
    assert list(tfs) == ["T31", "T32", "T33", "T34", "T35", "T36"]
    T = hda_transfer_matrix(cfg, TEST_HZ)
    s = 2j * np.pi * TEST_HZ
    for j, (name, tf) in enumerate(tfs.items()):
        ref = T[:, 2, j]
        scale = max(np.abs(T[:, 2, j]).max(), 1e-300)
        assert_allclose(tf(s) / scale, ref / scale, rtol=0, atol=1e-9,
                        err_msg=f"{name} vs T row 3 ({overrides})")
        assert tf.den[0] == 1.0, f"{name}: monic denominator"
        assert len(tf.num) <= len(tf.den), f"{name}: proper"
        if not np.any(tf.num):
            continue
        assert not (tf.num[-1] == 0.0 and tf.den[-1] == 0.0), f"{name}: common factor s"
        # No denominator root is (numerically) a numerator root.
        w0 = abs(tf.den[-1]) ** (1.0 / (len(tf.den) - 1))
        for r in np.roots(tf.den):
            rel = abs(np.polyval(tf.num, r)) / np.polyval(np.abs(tf.num), abs(r))
            assert rel > 1e-6, f"{name}: pole {r} cancels a zero (|r|/w0 = {abs(r) / w0:.3g})"


def test_row3_degrees_reflect_the_decoupled_structure():
    tfs = hda_tf_row3(with_overrides(DriveConfig(), DECOUPLED))
    # theta alone: T33 = (b_r s + k_r)/(I s^2 + b_r s + k_r), T36 = s^2 / (I s^2 + ...).
    M, B, K = _mbk_independent(with_overrides(DriveConfig(), DECOUPLED))
    inertia, br, kr = M[2, 2], B[2, 2], K[2, 2]
    assert_allclose(tfs["T33"].num, [br / inertia, kr / inertia], rtol=1e-12)
    assert_allclose(tfs["T33"].den, [1.0, br / inertia, kr / inertia], rtol=1e-12)
    assert_allclose(tfs["T36"].num, [1.0 / inertia, 0.0, 0.0], rtol=1e-12)
    for name in ("T31", "T32", "T34", "T35"):
        assert tfs[name].num.tolist() == [0.0] and tfs[name].den.tolist() == [1.0], name
    # Thesis drive: theta couples with x + y only, so x - y cancels (degree 4, not 6).
    thesis = hda_tf_row3(DriveConfig())
    assert all(len(tf.den) == 5 for tf in thesis.values())
    assert HDA_INPUTS[5] == "tau"
