"""Numbers in the docs say what they are, and come from the code (issue 21, class 8)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from adcs_mj.config import default_config

ROOT = Path(__file__).resolve().parents[1]


def _agrees(shown: str, value: float) -> bool:
    """``value`` rounded to the significant digits ``shown`` has is ``shown``."""
    mant = shown.lower().split("e")[0].replace(".", "").lstrip("0")
    digits = max(1, len(mant))
    return float(f"{value:.{digits}g}") == float(shown)


def test_model_md_mount_coefficients_are_the_codes():
    text = (ROOT / "docs" / "model.md").read_text()
    m = re.search(r"With the default, b = ([0-9.e+-]+) N s/m, b_r = ([0-9.e+-]+) N m s/rad, "
                  r"k = ([0-9.e+-]+) N/m and\s+k_r = ([0-9.e+-]+) N m/rad", text)
    assert m, "docs/model.md quotes the default mount coefficients"
    h = default_config().hda
    for shown, value in zip(m.groups(), (h.translation_damping_n_s_per_m,
                                         h.rotation_damping_n_m_s_per_rad,
                                         h.translation_stiffness_n_per_m,
                                         h.rotation_stiffness_n_m_per_rad), strict=True):
        assert _agrees(shown, value), f"docs/model.md says {shown}, the model uses {value}"


def test_controllers_readme_states_when_the_accelerometers_are_read():
    text = (ROOT / "controllers" / "README.md").read_text()
    assert "one\n  physics step before the sample" not in text
    assert "physics step before the sample" not in text.replace("\n  ", " ")
    assert "*at* `t_k`" in text


def test_rack_frf_peak_is_the_true_peak_not_the_grid_maximum():
    # brute force: |H| on a fine grid around the reported peak never exceeds it, and
    # the 40-point grid's maximum is reported under its own name
    from adcs_mj.validation.rack import VALIDATION_RACK, rack_frf_check

    cfg = default_config()
    out = rack_frf_check(VALIDATION_RACK, cfg)
    peak, at = out["peak_tracks_per_a"], out["peak_hz"]
    assert out["grid_max_tracks_per_a"] == float(np.max(np.abs(out["mujoco"])))
    fine = rack_frf_check(VALIDATION_RACK, cfg,
                          freqs_hz=np.linspace(at * 0.9, at * 1.1, 801))
    dense = np.abs(fine["mujoco"])
    assert dense.max() <= peak * (1 + 1e-9)
    assert peak - dense.max() < 1e-4 * peak  # found to the fine grid's resolution
    wide = rack_frf_check(VALIDATION_RACK, cfg, freqs_hz=np.geomspace(10, 1000, 3000))
    assert np.abs(wide["mujoco"]).max() <= peak * (1 + 1e-9)  # no higher peak elsewhere
