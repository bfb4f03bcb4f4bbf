"""The report's identification section (15): the MuJoCo round trip on the configured drive."""

from __future__ import annotations

import json

import pytest

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.studies.report import ANALYSES, build_report


def test_section_15_identifies_the_report_drive(tmp_path):
    """Quick report, section 15 only, on a drive whose mounts differ from the thesis
    drive's: the table's identified column equals the configured one within the issue's
    tolerances, and the figure is written."""
    assert ANALYSES[15][0] == "identify"
    cfg = with_overrides(DriveConfig(), {"hda.translation_freq_hz": 30.0,
                                         "hda.rotation_damping_ratio": 0.3,
                                         "hda.com_x_m": 2e-3})
    build_report(cfg, tmp_path, only=[15], quick=True, quiet=True)
    doc = json.loads((tmp_path / "results.json").read_text())
    sec = doc["sections"]["15"]
    res = sec["results"]
    assert res["pass"]
    assert res["configured"]["translation_freq_hz"] == 30.0
    assert res["fitted"]["translation_freq_hz"] == pytest.approx(30.0, rel=0.005)
    assert res["fitted"]["rotation_damping_ratio"] == pytest.approx(0.3, rel=0.03)
    assert res["fitted"]["com_x_m"] == pytest.approx(2e-3, abs=1e-4)
    rows = sec["tables"][0]["rows"]
    assert [r[0] for r in rows] == list(res["configured"]) and all(r[-1] == "ok" for r in rows)
    assert (tmp_path / sec["figures"][0]["file"]).stat().st_size > 10_000
    assert "## 15. " in (tmp_path / "index.md").read_text()


def test_section_15_skips_a_flexible_drive(tmp_path):
    cfg = with_overrides(DriveConfig(), {"hda.flexible.enabled": True})
    build_report(cfg, tmp_path, only=[15], quick=True, quiet=True)
    sec = json.loads((tmp_path / "results.json").read_text())["sections"]["15"]
    assert sec["results"] == {"skipped": "hda.flexible enabled"} and sec["figures"] == []
