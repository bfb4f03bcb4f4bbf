"""Plots of adcs_mj.viz.plots: files with real pixel content, and the numbers behind them
against independent computations (python-control margins, the gain-error law)."""

from __future__ import annotations

import control
import numpy as np
import pytest
from matplotlib.figure import Figure
from numpy.testing import assert_allclose
from PIL import Image

from adcs_mj.analytic import closed_loop_poles, improvement_vs_gain_error
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator
from adcs_mj.viz import plots

CFG = DriveConfig()


@pytest.fixture(scope="module")
def runs():
    """Short MuJoCo runs shared by the time-series plots."""
    seek = [Simulator(CFG, scenarios.seek(400), gain=g).run() for g in (0.0, "opt")]
    vib = [Simulator(CFG, scenarios.vibration("x", 80.0, 0.5, duration_s=0.12), gain=g,
                     filter="lp400" if g else "none").run() for g in (0.0, CFG.l_opt)]
    wind = Simulator(CFG, scenarios.windup(14.0, duration_s=0.03), gain=0.0).run()
    return {"seek": seek, "vib": vib, "windup": wind}


def assert_rich_png(path, *, min_colours=40, min_std=20.0):
    """A PNG of real content: opens, is not one flat colour, has many distinct colours."""
    assert path.exists() and path.stat().st_size > 5000, f"{path} missing or tiny"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    img = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    assert img.shape[0] >= 300 and img.shape[1] >= 400, f"{path}: {img.shape}"
    ink = np.mean(np.any(img < 200, axis=2))
    assert 0.01 < ink < 0.9, f"{path}: {ink:.3f} of the pixels are drawn"
    assert img.std() > min_std, f"{path}: pixel std {img.std():.1f}"
    colours = len(np.unique(img.reshape(-1, 3), axis=0))
    assert colours >= min_colours, f"{path}: only {colours} colours"


def _cases(runs, tmp):
    e = np.linspace(0.05, 0.5, 10)
    return {
        "frf": lambda out: plots.plot_frf(
            CFG, mujoco={"x_dd": ([30.0, 60.0], [2.0 + 0j, 0.5 - 0.1j])}, out=out),
        "root_locus": lambda out: plots.plot_root_locus(CFG, n_gains=60, out=out),
        "error_surface": lambda out: plots.plot_error_surface(
            CFG, gains=np.linspace(0, 1e-3, 11), freqs_hz=np.linspace(10, 200, 12), out=out),
        "gain_error": lambda out: plots.plot_gain_error(
            e, improvement_vs_gain_error(CFG, e), points={"pts": ([0.25], [3.9])}, out=out),
        "seeks": lambda out: plots.plot_seeks([("400 tracks", *runs["seek"])], out=out),
        "runs": lambda out: plots.plot_runs(runs["seek"], band_tracks=0.1, t_ms=(5, 30),
                                            ylims={"pes_tracks": (-2, 2)}, out=out),
        "vibration": lambda out: plots.plot_vibration(runs["vib"], analytic={"a": 0.43},
                                                      out=out),
        "windup": lambda out: plots.plot_windup(runs["windup"], out=out),
        "impact": lambda out: plots.plot_impact_decay([{
            "title": "t", "time_s": np.linspace(0, 0.1, 500),
            "signal": np.exp(-20 * np.linspace(0, 0.1, 500)) * np.sin(
                2 * np.pi * 80 * np.linspace(0, 0.1, 500)),
            "unit": "rad/s^2", "peak_times_s": [0.003, 0.0155], "peak_values": [0.94, 0.73],
            "used": (0, 1), "fd_hz": 80.0, "zeta": 0.04, "fd_model_hz": 80.0,
            "zeta_model": 0.04}], out=out),
        "actuator": lambda out: plots.plot_actuator_open_loop(CFG, out=out),
    }


@pytest.mark.parametrize("name", ["frf", "root_locus", "error_surface", "gain_error", "seeks",
                                  "runs", "vibration", "windup", "impact", "actuator"])
def test_plot_writes_png_with_content(name, runs, tmp_path):
    out = tmp_path / f"{name}.png"
    path = _cases(runs, tmp_path)[name](out)
    assert path == out
    assert_rich_png(out)


def test_plot_returns_figure_without_out(runs):
    fig = plots.plot_windup(runs["windup"])
    assert isinstance(fig, Figure)
    labels = [a.get_ylabel() for a in fig.axes] + [a.get_xlabel() for a in fig.axes]
    assert any("per unit torque" in s for s in labels), labels
    assert any("ms" in s for s in labels), labels


def test_save_is_deterministic(tmp_path):
    a = plots.plot_actuator_open_loop(CFG, out=tmp_path / "a.png")
    b = plots.plot_actuator_open_loop(CFG, out=tmp_path / "b.png")
    assert a.read_bytes() == b.read_bytes()


def test_figures_change_with_data(runs, tmp_path):
    """A different drive draws a different picture (the plot is of the data)."""
    stiff = with_overrides(CFG, {"hda.rotation_freq_hz": 120.0})
    a = np.asarray(Image.open(plots.plot_frf(CFG, out=tmp_path / "a.png")), float)
    b = np.asarray(Image.open(plots.plot_frf(stiff, out=tmp_path / "b.png")), float)
    assert a.shape == b.shape
    assert np.mean(np.any(a != b, axis=2)) > 0.005


def test_actuator_margins_match_python_control():
    """Crossover and phase margin against control.margin on the same loop, built as a TF."""
    a, sv = CFG.actuator, CFG.servo
    plant = control.tf([a.amplifier_a_per_v * a.torque_constant_n_m_per_a * sv.tracks_per_rad],
                       [a.inertia_kg_m2, 0.0, 0.0])
    loop = plant * sv.detent_gain * control.tf(list(sv.detent_lead_num), list(sv.detent_lead_den))
    _, pm, _, wcp = control.margin(loop)
    m = plots.actuator_margins(CFG)
    assert_allclose(m["crossover_hz"], wcp / (2 * np.pi), rtol=1e-6, err_msg="crossover")
    assert_allclose(m["phase_margin_deg"], pm, atol=1e-4, err_msg="phase margin")
    # the source's "about 400 Hz and about 30 degrees"
    assert 380 < m["crossover_hz"] < 420 and 28 < m["phase_margin_deg"] < 36, m
    kp_only = np.sqrt(sv.detent_gain * a.torque_constant_n_m_per_a * sv.tracks_per_rad
                      / a.inertia_kg_m2) / (2 * np.pi)
    assert_allclose(m["plant_crossover_hz"], kp_only, rtol=1e-8, err_msg="K_p P crossover")


def test_actuator_response_is_double_integrator():
    f = np.array([100.0, 1000.0])
    plant, loop = plots.actuator_open_loop_response(CFG, f)
    assert_allclose(np.abs(plant[0] / plant[1]), 100.0, rtol=1e-12, err_msg="-40 dB/decade")
    assert_allclose(np.abs(np.angle(plant)), np.pi * np.ones(2), atol=1e-12,
                    err_msg="phase -180 deg")


def test_error_surface_is_linear_in_the_gain_error():
    """Unfiltered the residual is driven by (L - L_opt): equal on both sides, doubling with it."""
    lopt = CFG.l_opt
    d = 0.05 * lopt
    f = [20.0, 80.0, 150.0]
    e = plots.error_surface(CFG, "none", [lopt - d, lopt, lopt + d, lopt + 2 * d], f)
    assert np.all(e[1] < 1e-12 * e[0]), e[1]
    assert_allclose(e[2], e[0], rtol=0.15, err_msg="symmetric to first order")
    assert_allclose(e[3] / e[2], 2.0, rtol=0.1, err_msg="proportional to the gain error")


def test_root_locus_marks_the_poles(tmp_path):
    """The figure's L = 0 markers are the analytic poles at L = 0 (data, not decoration)."""
    fig = plots.plot_root_locus(CFG, filters=("none",), n_gains=30)
    ax = fig.axes[0]
    marker = [ln for ln in ax.get_lines() if ln.get_label() == "L = 0"][0]
    p0 = closed_loop_poles(CFG, 0.0, "none")
    assert_allclose(np.sort(marker.get_xdata()), np.sort(p0.real), rtol=1e-12)
