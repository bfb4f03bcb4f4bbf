"""``adcs-mj identify --actuator-frf``: the benchmark drive's VCM table found back (issue 19)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from adcs_mj.cli import main
from adcs_mj.identify.actuator import fit_actuator, modal_response

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BENCH = Path(__file__).resolve().parents[1] / "models" / "ieej_2022.toml"
#: The benchmark's gain constant: kappa_i = residue_i / KP.
KP = 3.7976e7


def bench_modes() -> list[dict]:
    with open(BENCH, "rb") as fh:
        return tomllib.load(fh)["actuator"]["modes"]


def noisy_vcm(n=1000, seed=0, noise=0.01):
    f = np.geomspace(100.0, 50_000.0, n)
    P = modal_response(bench_modes(), f)
    rng = np.random.default_rng(seed)
    e = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / np.sqrt(2)
    return f, P * (1 + noise * e)


def check_big_modes(rows):
    """Every benchmark mode with |kappa| >= 0.5 (nine) within 0.5 % and 20 %."""
    big = [m for m in bench_modes() if m["freq_hz"] > 0 and abs(m["residue"] / KP) >= 0.5]
    assert len(big) == 9
    for m in big:
        got = min(rows[1:], key=lambda r: abs(r["freq_hz"] - m["freq_hz"]))
        assert abs(got["freq_hz"] / m["freq_hz"] - 1) <= 0.005, (m, got)
        assert abs(got["damping_ratio"] / m["damping_ratio"] - 1) <= 0.20, (m, got)


def test_modal_response_is_the_benchmark_form():
    """P(s) = sum r / (s^2 + 2 zeta w s + w^2), rigid row 1/s^2: at 100 Hz the rigid
    body dominates, P ~ -r0 / w^2 with a phase near 180 degrees."""
    rows = bench_modes()
    P = modal_response(rows, [100.0])[0]
    w = 2 * np.pi * 100.0
    rigid = -rows[0]["residue"] / w**2
    flex = sum(r["residue"] / (-w**2 + 2j * r["damping_ratio"] * 2 * np.pi * r["freq_hz"] * w
                               + (2 * np.pi * r["freq_hz"]) ** 2) for r in rows[1:])
    assert P == pytest.approx(rigid + flex, rel=1e-12)


def test_auto_finds_the_benchmark_vcm_modes():
    f, P = noisy_vcm(600)
    fit = fit_actuator(f, P, "auto", max_modes=20)
    check_big_modes(fit.modes)
    # the stabilisation criterion keeps all 15 resonances and no noise-fitting pole
    assert fit.n_modes == 15
    assert fit.modes[0]["freq_hz"] == 0 and fit.modes[0]["damping_ratio"] == 0
    assert fit.modes[0]["residue"] == pytest.approx(KP, rel=0.01)
    assert 0.007 < fit.nrmse < 0.013  # the 1 % noise, no more
    assert any(d["stable"] for d in fit.stabilisation)
    assert any(not d["stable"] for d in fit.stabilisation)  # noise poles were rejected


def test_cli_writes_the_modal_table(tmp_path, capsys):
    f, P = noisy_vcm(600, seed=3)
    src = tmp_path / "vcm.csv"
    np.savetxt(src, np.column_stack([f, P.real, P.imag]), delimiter=",",
               header="freq_hz,head_position_re,head_position_im",
               comments="# a measured VCM response\n", fmt="%.12g")
    out = tmp_path / "ACTUATOR.toml"
    rc = main(["identify", "--quiet", "--json", "--actuator-frf", str(src), "--modes", "15",
               "--out", str(out), "--plot", str(tmp_path / "act.png")])
    rec = json.loads(capsys.readouterr().out)
    assert rc == 0 and rec["n_modes"] == 15 and rec["stabilisation"] is None
    with open(out, "rb") as fh:
        data = tomllib.load(fh)
    assert list(data) == ["actuator"] and list(data["actuator"]) == ["modes"]
    rows = data["actuator"]["modes"]
    assert len(rows) == 16 and all(set(r) == {"freq_hz", "damping_ratio", "residue"}
                                   for r in rows)
    check_big_modes(rows)
    assert (tmp_path / "act.png").stat().st_size > 10_000


@pytest.mark.parametrize("content, args, needle", [
    ("freq_hz,head_position_re\n100,1\n", [], "a column head_position_im"),
    ("freq_hz,head_position_re,head_position_im,x\n100,1,0,1\n", [], "column"),
    ("freq_hz,head_position_re,head_position_im\n200,1,0\n100,1,0\n", [],
     "strictly increasing"),
    ("freq_hz,head_position_re,head_position_im\n100,1,0\n200,1,0\n", ["--modes", "two"],
     "--modes"),
    ("freq_hz,head_position_re,head_position_im\n100,1,0\n200,1,0\n", ["--modes", "0"],
     "--modes"),
    ("freq_hz,head_position_re,head_position_im\n100,1,0\n200,1,0\n",
     ["--shaker", "x=a.csv"], "given alone"),
    ("freq_hz,head_position_re,head_position_im\n100,1,0\n200,1,0\n",
     ["--max-modes", "1"], "--max-modes"),
    ("freq_hz,head_position_re,head_position_im\n" + "".join(
        f"{100 + 10 * k},{(-1) ** k},{(k % 3) - 1}\n" for k in range(60)), ["--modes", "2"],
     "a response the modal model fits"),
    ("freq_hz,head_position_re,head_position_im\n" + "".join(
        f"{100 + 10 * k},1,0\n" for k in range(5)), [], "at least 8 frequencies"),
    ("freq_hz,head_position_re,head_position_im\n" + "".join(
        f"{100 + 10 * k},1,0\n" for k in range(20)), ["--modes", "6"], "at most 5"),
    ("freq_hz,head_position_re,head_position_im\n" + "".join(
        f"{100 + 10 * k},{k % 2},0\n" for k in range(20)), [], "non-zero head position"),
])
def test_bad_actuator_inputs(tmp_path, capsys, content, args, needle):
    src = tmp_path / "bad.csv"
    src.write_text(content)
    rc = main(["identify", "--quiet", "--actuator-frf", str(src), *args, "--out",
               str(tmp_path / "new" / "A.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "new").exists()
