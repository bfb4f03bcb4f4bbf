"""The studies package: the without/with-ADCS pair, single sources, messages in the CLI's
words, the package's entry points and the import graph."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import adcs_mj
from adcs_mj import constants
from adcs_mj.analytic import damping_matrix, mass_matrix, stiffness_matrix
from adcs_mj.analytic.hda import mount_matrices
from adcs_mj.cli import main
from adcs_mj.config import default_config
from adcs_mj.errors import OptionError, ScenarioError
from adcs_mj.simulation import scenarios
from adcs_mj.studies.pairs import AdcsPair, run_pair
from adcs_mj.studies.seek_stats import seek_mix, seek_stats

CFG = default_config()


def test_pair_is_the_same_run_at_zero_and_at_the_gain():
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=0.05)
    pair = run_pair(CFG, scn, gain="opt", filter="lp400")
    assert isinstance(pair, AdcsPair)
    without, with_adcs = pair
    assert without.gain == 0.0 and with_adcs.gain == pytest.approx(CFG.l_opt)
    assert without.filter == with_adcs.filter == "lp400"
    a, b = pair.metric("pes_rms_tracks")
    assert pair.improvement("pes_rms_tracks") == pytest.approx(a / b) and a > b


def test_pair_runner_is_called_once_per_run():
    calls = []

    def runner(scn, gain, filt):
        calls.append((gain, filt))
        return f"run at {gain}"

    pair = run_pair(CFG, scenarios.seek(10), gain=1e-4, runner=runner)
    assert calls == [(0.0, CFG.sensor.filter), (1e-4, CFG.sensor.filter)]
    assert list(pair) == ["run at 0.0", "run at 0.0001"]


def test_seek_stats_runs_pairs_and_names_parameters():
    out = seek_stats(CFG, [50, -80], gain="opt")
    assert out["lengths_tracks"] == [50, -80]
    assert len(out["settle_ms"]["without"]) == len(out["settle_ms"]["with"]) == 2
    with pytest.raises(ScenarioError, match=r"^lengths = 0 "):
        seek_stats(CFG, [0])
    with pytest.raises(ScenarioError, match=r"^mix = 0 "):
        seek_mix(0, 2000, 0)
    with pytest.raises(ScenarioError, match=r"^max_tracks = 0 "):
        seek_mix(3, 0, 0)


@pytest.mark.parametrize("argv, line", [
    # the library names the parameter; the command line names the flag the user typed
    (["seek-stats", "--mix", "0"], "--mix = 0 is not allowed"),
    (["seek-stats", "--max-tracks", "0"], "--max-tracks = 0 is not allowed"),
    (["bench", "--worlds", "0"], "--worlds = 0 is not allowed"),
    (["bench", "--batched-repeats", "0"], "--batched-repeats = 0 is not allowed"),
    (["render", "windup", "--out", "x.mp4", "--width", "321"], "--width = 321 is not allowed"),
    (["render", "windup", "--out", "x.mp4", "--fps", "0"], "--fps = 0.0 is not allowed"),
    (["reproduce", "--only", "99"], "--only = '99' is not allowed"),
    (["demo", "--tracks", "0"], "--tracks = 0.0 is not allowed"),
])
def test_cli_messages_name_the_flag(argv, line, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and line in err[0], err


def test_non_scenario_options_raise_option_error():
    from adcs_mj.scale.bench import run_bench
    from adcs_mj.scale.executors import make_executor
    from adcs_mj.studies.report import parse_only

    for call in (lambda: run_bench(CFG, worlds=0), lambda: make_executor("nope"),
                 lambda: make_executor(workers=0), lambda: parse_only("99")):
        with pytest.raises(OptionError) as info:
            call()
        assert not isinstance(info.value, ScenarioError)
        assert isinstance(info.value, ValueError) and not info.value.option.startswith("-")


def test_mount_matrices_are_the_one_source_of_m_b_k():
    h = CFG.hda
    M, B, K = mount_matrices(
        h, (h.translation_stiffness_n_per_m, h.rotation_stiffness_n_m_per_rad),
        (h.translation_damping_n_s_per_m, h.rotation_damping_n_m_s_per_rad))
    np.testing.assert_array_equal(M, mass_matrix(CFG))
    np.testing.assert_array_equal(B, damping_matrix(CFG))
    np.testing.assert_array_equal(K, stiffness_matrix(CFG))
    assert M[0, 2] == pytest.approx(-h.mass_kg * h.com_y_m)


def test_constants_are_the_ones_every_layer_uses():
    from adcs_mj.config import FILTER_CORNERS_HZ
    from adcs_mj.controllers import protocol
    from adcs_mj.physics import model, sensors

    assert FILTER_CORNERS_HZ is constants.FILTER_CORNERS_HZ
    assert scenarios.STANDARD_GRAVITY_M_S2 is constants.STANDARD_GRAVITY_M_S2
    assert sensors.STANDARD_GRAVITY_M_S2 is constants.STANDARD_GRAVITY_M_S2
    assert protocol.MODE_DETENT == constants.MODE_DETENT
    assert model.FRAME_MODES is constants.FRAME_MODES


def test_package_entry_points():
    assert adcs_mj.load_config is not None
    assert adcs_mj.Simulator.__name__ == "Simulator"
    assert adcs_mj.scenarios.seek is scenarios.seek
    from importlib.resources import files

    assert files("adcs_mj").joinpath("py.typed").is_file()
    from adcs_mj import viz

    assert set(viz.__all__) == {"gl", "plots", "report", "video"}


def test_import_graph():
    """viz does not import studies; scale.plots does not import scale.sweep."""
    code = ("import sys, adcs_mj.viz.plots, adcs_mj.viz.video, adcs_mj.viz.report, "
            "adcs_mj.scale.plots; "
            "print(sorted(m for m in sys.modules if m.startswith(('adcs_mj.studies', "
            "'adcs_mj.scale.sweep'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out
