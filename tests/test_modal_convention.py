"""hda.frequency_convention = "modal": mounts tuned so the coupled HDA has the measured modes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adcs_mj.analytic import hda_modes, mass_matrix, stiffness_matrix
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ConfigError

BASE = DriveConfig()


def _modal(**hda):
    over = {"hda.frequency_convention": "modal", **{f"hda.{k}": v for k, v in hda.items()}}
    return with_overrides(BASE, over)


def _measured(cfg):
    modes = hda_modes(cfg)
    rot = max(modes, key=lambda m: m.participation["theta"])
    trans = [m for m in modes if m is not rot]
    return (np.mean([m.damped_freq_hz for m in trans]),
            np.mean([m.damping_ratio for m in trans]), rot.damped_freq_hz, rot.damping_ratio)


def test_default_convention_misses_the_measured_rotation_mode():
    # the source's per-axis matrices: the coupled rotational mode rings well above 75 Hz
    _, _, f_rot, z_rot = _measured(BASE)
    assert f_rot > 1.04 * 75.0 and z_rot > 1.1 * 0.225


def test_modal_convention_hits_the_configured_modes_exactly():
    cfg = _modal()
    np.testing.assert_allclose(_measured(cfg), [35.0, 0.20, 75.0, 0.225], rtol=1e-9)
    # the coupling structure is kept: off-diagonals are still -c k
    k = stiffness_matrix(cfg)
    assert k[0, 1] == pytest.approx(-cfg.hda.stiffness_coupling * k[0, 0], rel=1e-15)
    np.testing.assert_array_equal(mass_matrix(cfg), mass_matrix(BASE))


# Drives like the thesis drive: CoM within 6 mm, damping ratios 0.1-0.3, rotation at
# least 1.6x above translation (the thesis: 2.1x). Close modes repel through the mass
# coupling, so some targets near each other have no such mounts at all.
@settings(max_examples=15, deadline=None)
@given(ft=st.floats(20.0, 50.0), ratio=st.floats(1.6, 3.5), zt=st.floats(0.1, 0.3),
       zr=st.floats(0.1, 0.3), cx=st.floats(-6e-3, 6e-3), cy=st.floats(-6e-3, 6e-3))
def test_modal_convention_for_drawn_drives(ft, ratio, zt, zr, cx, cy):
    fr = ratio * ft
    cfg = _modal(translation_freq_hz=ft, rotation_freq_hz=fr, translation_damping_ratio=zt,
                 rotation_damping_ratio=zr, com_x_m=cx, com_y_m=cy)
    np.testing.assert_allclose(_measured(cfg), [ft, zt, fr, zr], rtol=1e-8)


def test_modal_convention_reaches_mujoco_and_the_hammer_test():
    """A simulated hammer test, analysed as the thesis did, finds the configured modes."""
    from adcs_mj.validation import identify_modes

    ident = identify_modes(_modal())
    for got, want, tol in ((ident.fd_translation_hz, 35.0, 0.01),
                           (ident.zeta_translation, 0.20, 0.02),
                           (ident.fd_rotation_hz, 75.0, 0.01),
                           (ident.zeta_rotation, 0.225, 0.02)):
        assert got == pytest.approx(want, rel=tol)
    # the default drive's hammer test finds the per-axis model's 79 Hz rotation instead
    assert identify_modes(BASE).fd_rotation_hz > 78.0


def test_impossible_modes_are_a_config_error():
    # near-critical damping with a large CoM offset: no underdamped set of modes of
    # this M has these values, so the solve must fail at load time, naming the field
    with pytest.raises(ConfigError, match="frequency_convention"):
        _modal(translation_damping_ratio=0.98, rotation_damping_ratio=0.98,
               com_x_m=-0.015, com_y_m=0.015, inertia_kg_m2=1.2e-3)
