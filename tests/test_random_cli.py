"""`adcs-mj simulate random` end to end: the JSON keys, the spectrum in the npz, the
seed, the profile/psd choice, sweeps with a seed per world, and analyze's prediction."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from adcs_mj.cli import main
from adcs_mj.scale.sweep import metric_columns

KEYS = ("pes_sigma_tracks", "pes_3sigma_tracks", "pes_peak_tracks", "input_rms",
        "offtrack_fraction", "discard_s")


def _run(argv):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(argv)
    return status, buf.getvalue()


def test_simulate_random_reports_its_keys_and_saves_the_spectrum(tmp_path):
    out = tmp_path / "r.npz"
    status, text = _run(["simulate", "random", "--profile", "rv-enterprise", "--duration",
                         "0.4", "--seed", "3", "--gain", "0", "--json", "--quiet",
                         "--out", str(out)])
    assert status == 0
    rec = json.loads(text)
    for k in KEYS:
        assert k in rec, k
    assert rec["discard_s"] == 0.1 and rec["pes_3sigma_tracks"] == 3 * rec["pes_sigma_tracks"]
    assert 10.0 < rec["input_rms"] < 15.0  # 12.5 rad/s^2 rms, a 0.4 s record
    z = np.load(out)
    f, p = z["pes_psd_freq_hz"], z["pes_psd_tracks2_per_hz"]
    assert f.shape == p.shape and f[0] == 0 and np.all(p >= 0)
    # Parseval: the spectrum integrates to the variance it was estimated from (Welch)
    df = f[1] - f[0]
    assert np.isclose(p.sum() * df, rec["pes_sigma_tracks"] ** 2, rtol=0.1)
    again = json.loads(_run(["simulate", "random", "--profile", "rv-enterprise", "--duration",
                             "0.4", "--seed", "3", "--gain", "0", "--json", "--quiet"])[1])
    other = json.loads(_run(["simulate", "random", "--profile", "rv-enterprise", "--duration",
                             "0.4", "--seed", "4", "--gain", "0", "--json", "--quiet"])[1])
    assert again["pes_sigma_tracks"] == rec["pes_sigma_tracks"], "same seed, same run"
    assert other["pes_sigma_tracks"] != rec["pes_sigma_tracks"], "the seed draws the sequence"


@pytest.mark.parametrize("argv,match", [
    (["--profile", "rv-enterprise", "--psd", "20:0.1,1500:0.1", "--duration", "0.2"], "--psd"),
    (["--profile", "rv-enterprise"], "--duration"),
    (["--psd", "20:0.1,10:0.1", "--duration", "0.2"], "--psd"),
    (["--profile", "nope", "--duration", "0.2"], "--profile"),
])
def test_bad_random_inputs_exit_2_naming_the_option(argv, match, capsys):
    try:
        status = main(["simulate", "random", *argv, "--quiet"])
    except SystemExit as exc:  # argparse's own refusals
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err


def test_a_sweep_of_random_vibration_draws_one_sequence_per_world(tmp_path):
    out = tmp_path / "sw"
    status, text = _run(["sweep", "--scenario", "random", "--grid", "gain=0", "--mc", "3",
                         "--set", "duration=0.2", "--out", str(out), "--quiet", "--json"])
    assert status == 0 and json.loads(text)["ok"] == 3
    table = np.load(out / "table.npz")
    sig = table["pes_sigma_tracks"]
    assert len(set(sig.tolist())) == 3, "every world its own seed, its own sequence"
    assert "pes_sigma_tracks" in metric_columns("random")
    assert "input_axis" not in metric_columns("random")


def test_analyze_predicts_both_profiles():
    status, text = _run(["analyze", "--json", "--quiet"])
    rv = json.loads(text)["random_vibration"]
    assert set(rv) == {"rv-enterprise", "btx"}
    for r in rv.values():
        assert r["L0"]["sigma_tracks"] > 30 * r["Lopt"]["sigma_tracks"]
        assert 0 < r["L0"]["relative_standard_error"] < 0.1
