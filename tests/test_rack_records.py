"""What a rack run records: the gain it really ran."""

from __future__ import annotations

import pytest

from adcs_mj.cli import main
from adcs_mj.config import load_config
from adcs_mj.errors import ScenarioError
from adcs_mj.physics.rack import RackConfig
from adcs_mj.simulation.rack import run_rack

CFG = load_config()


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
