"""What a rack run records: the configuration, seed and versions beside its numbers (as
``simulate`` does), the same numbers for the same seed, and the gain it really ran."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adcs_mj.cli import main
from adcs_mj.config import config_to_dict, load_config
from adcs_mj.errors import ScenarioError
from adcs_mj.physics.rack import RackConfig
from adcs_mj.provenance import package_versions
from adcs_mj.simulation.rack import run_rack

CFG = load_config()
RUN = ["rack", "--drives", "2", "--duration", "0.01", "--seek-rate", "300", "--no-alone",
       "--seed", "5", "--json", "--quiet"]


def _rack(argv, capsys) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_json_and_npz_record_config_seed_and_versions(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rec = _rack(RUN + ["--out", "a.npz"], capsys)
    assert rec["config"] == json.loads(json.dumps(config_to_dict(CFG)))
    assert rec["versions"] == package_versions() and rec["seed"] == 5
    assert rec["gain"] == "opt" and rec["gain_L"] == pytest.approx(CFG.l_opt)
    assert rec["filter"] == CFG.sensor.filter and rec["write_fault_tracks"] == 0.15
    with np.load("a.npz") as z:
        meta = json.loads(str(z["metadata"]))
        assert "d1_pes_tracks" in z.files
    assert meta == rec  # the file says what made it, as simulate's .npz does


def test_same_seed_same_numbers_bit_for_bit(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    a = _rack(RUN + ["--out", "a.npz"], capsys)
    b = _rack(RUN + ["--out", "b.npz"], capsys)
    assert a.pop("out") == "a.npz" and b.pop("out") == "b.npz"
    assert json.dumps(a) == json.dumps(b)
    with np.load("a.npz") as za, np.load("b.npz") as zb:
        for k in za.files:
            if k != "metadata":
                assert np.array_equal(za[k], zb[k]), k


def test_adaptive_gain_is_refused_not_run_as_l_opt(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # the engine ran L_opt unadapted and the record said "gain adaptive"
    for argv in (["rack", "--gain", "adaptive"],
                 ["render", "rack", "--gain", "adaptive", "--out", "never.mp4"]):
        assert main(argv + ["--duration", "0.01", "--quiet"]) == 2
        err = capsys.readouterr().err
        assert "--gain = 'adaptive' is not allowed" in err and "static ADCS gain" in err
    with pytest.raises(ScenarioError, match="adaptive"):
        run_rack(CFG, RackConfig(drives=1), duration_s=0.001, gain="adaptive")


def test_the_record_holds_the_whole_rack(tmp_path, capsys, monkeypatch):
    # a [rack] file's cage mass and mounts were not recorded: the run was not reproducible
    from adcs_mj.physics.rack import load_rack, rack_from_dict

    monkeypatch.chdir(tmp_path)
    (tmp_path / "r.toml").write_text("[rack]\ndrives = 2\ncage_mass_kg = 7.5\n"
                                     "rotation_freq_hz = 80.0\nrotation_damping_ratio = 0.1\n")
    rec = _rack(RUN + ["--config", "r.toml"], capsys)
    assert rack_from_dict(rec["rack"]) == load_rack("r.toml")[1]
    assert rec["rack"]["cage_mass_kg"] == 7.5 and rec["rack"]["rotation_freq_hz"] == 80.0


def test_reproduce_help_offers_every_section(capsys):
    # it said 1-10 while --only 13 (the rack) is accepted
    from adcs_mj.studies.report import ANALYSES

    with pytest.raises(SystemExit):
        main(["reproduce", "--help"])
    assert f"(1-{max(ANALYSES)})" in " ".join(capsys.readouterr().out.split())
