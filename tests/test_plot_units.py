"""Units on every figure the package draws: each axis label names its unit, and each
legend entry that gives a quantity's value gives its unit (``L = 4.2e-4 V/V``, not
``L = 4.2e-4``).

Every plot function is drawn with small inputs and its matplotlib artists are read
back: the x/y labels of every visible axes (colour bars included) and every legend
text. The check is a vocabulary of the units the package uses, so a label that loses
its unit, or a new figure without one, fails here; a plot function added to
:mod:`adcs_mj.viz.plots` without a case below fails too.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from matplotlib.figure import Figure

from adcs_mj.analytic import improvement_vs_gain_error
from adcs_mj.config import DriveConfig, load_config
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator
from adcs_mj.viz import plots

CFG = DriveConfig()

#: Units (and unit-like words: a factor "x", a count "drives") the figures may name.
UNITS = (
    r"Hz", r"k?Hz", r"ms", r"s", r"tracks?", r"A", r"V/V", r"V/track", r"A/A", r"deg", r"°",
    r"µrad", r"\u00b5rad", r"mrad", r"rad", r"rad/s", r"N m", r"m/A", r"g", r"dB", r"x", r"%",
    r"nm", r"per unit", r"pole pairs", r"drives", r"count", r"m/s\$\^2\$", r"rad/s\$\^2\$",
    r"\(m/s\$\^2\$\)/\(m/s\$\^2\$\)", r"\(rad/s\$\^2\$\)/\(m/s\$\^2\$\)",
    r"tracks per \(m/s\$\^2\$\)", r"nm/sqrt\(Hz\)", r"10\$\^\{-3\}\$ V/V",
    r"mrad per N m", r"rad/s\^2",
)
_UNIT = "(?:" + "|".join(sorted(UNITS, key=len, reverse=True)) + ")"
#: An axis label: ``quantity, UNIT...`` or a unit in parentheses or brackets.
_AXIS_UNIT = re.compile(rf"(?:,\s*{_UNIT}(?!\w))"
                        rf"|(?:[(\[][^()\[\]]*?(?<!\w){_UNIT}(?!\w)[^()\[\]]*[)\]])")
#: Dimensionless quantities: their values carry no unit.
DIMENSIONLESS = ("coherence", "\u03b6", "zeta")
#: A value in a legend: a number standing alone (not part of a name like lp200 or L_opt).
_NUMBER = re.compile(r"(?<![\w.$^{}])[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?![\w.])")
_AFTER = re.compile(rf"\s*{_UNIT}(?![\w])")


def axis_label_problems(label: str) -> list[str]:
    """Why an axis label lacks a unit (empty: it names one)."""
    if not label.strip():
        return []
    return [] if _AXIS_UNIT.search(label) else [f"axis label {label!r} names no unit"]


def legend_problems(text: str) -> list[str]:
    """Values in a legend entry without their unit.

    A number followed by a unit passes (``settled 1.23 ms``, ``1x``); zero, which is zero
    in every unit (``L = 0``), a count (``case 3``, ``N = 4``), a dimensionless
    quantity (``coherence < 0.9``) and a number inside a formula (``1 / |e|``) carry none.
    """
    out = []
    for m in _NUMBER.finditer(text):
        before, after = text[:m.start()], text[m.end():]
        if float(m.group()) == 0.0 or re.search(r"(case|N =)\s*$", before) \
                or re.search(rf"(?:{'|'.join(DIMENSIONLESS)})\s*[<>=]*\s*$", before) \
                or re.match(r"\s*/", after):
            continue
        if not _AFTER.match(after):
            out.append(f"legend {text!r}: {m.group()} has no unit")
    return out


def figure_problems(fig: Figure) -> list[str]:
    """Every axis label and legend text of ``fig`` without its unit."""
    problems = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        problems += axis_label_problems(ax.get_xlabel()) + axis_label_problems(ax.get_ylabel())
        legend = ax.get_legend()
        for t in legend.get_texts() if legend is not None else ():
            problems += legend_problems(t.get_text())
    return problems


# -- the checker itself, against hand-made labels ------------------------------------
@pytest.mark.parametrize("label,ok", [
    ("frequency, Hz", True), ("time (ms)", True), ("|S| [dB]", True),
    ("ADCS gain L, 10$^{-3}$ V/V", True), ("phase, deg", True),
    ("|ADCS path gain| at L_opt", False), ("frequency", False), ("track error", False),
    ("gain, per cent", False), ("track error (with ADCS)", False), ("PES (tracks)", True),
])
def test_axis_check_knows_a_unit(label, ok):
    assert (axis_label_problems(label) == []) is ok, label


@pytest.mark.parametrize("text,ok", [
    ("with ADCS, L = 0.000421 V/V", True), ("with ADCS, L = 0.000421", False),
    ("L = 0", True), ("crossover 402 Hz", True), ("1x (no improvement)", True),
    ("case 3", True), ("1 / |e|", True), ("flexible, 200 Hz low-pass", True),
    ("stability limit L = 0.0031", False), ("K_p = 0.21", False),
    ("x 80 Hz", True), ("coherence < 0.9", True), ("amplitude 0.43 tracks", True),
    ("without ADCS (L = 0)", True),
])
def test_legend_check_knows_a_unit(text, ok):
    assert (legend_problems(text) == []) is ok, text


# -- every figure the package draws ---------------------------------------------------
@pytest.fixture(scope="module")
def runs():
    seek = [Simulator(CFG, scenarios.seek(200), gain=g).run() for g in (0.0, "opt")]
    vib = [Simulator(CFG, scenarios.vibration("x", 80.0, 0.5, duration_s=0.06), gain=g,
                     filter="lp400" if g else "none").run() for g in (0.0, CFG.l_opt)]
    wind = Simulator(CFG, scenarios.windup(14.0, duration_s=0.02), gain=0.0).run()
    return {"seek": seek, "vib": vib, "windup": wind}


def _rack_points(sigmas, seeks):
    return [{"without": {"victim_pes_sigma_tracks": s, "seeks_completed": n},
             "with": {"victim_pes_sigma_tracks": s / 5, "seeks_completed": n}}
            for s, n in zip(sigmas, seeks, strict=True)]


def _cases(runs):
    e = np.linspace(0.05, 0.5, 6)
    t = np.linspace(0.0, 0.1, 300)
    f = np.geomspace(20.0, 2000.0, 40)
    flexible = load_config("models/flexible_hda.toml")
    return {
        "plot_frf": lambda: plots.plot_frf(
            CFG, np.linspace(10, 200, 40), mujoco={"x_dd": ([30.0], [2.0 + 0j])}),
        "plot_root_locus": lambda: plots.plot_root_locus(CFG, n_gains=20),
        "plot_error_surface": lambda: plots.plot_error_surface(
            CFG, gains=np.linspace(0, 1e-3, 5), freqs_hz=np.linspace(10, 200, 5),
            optimal_gains={"none": ([50.0], [CFG.l_opt])}),
        "plot_gain_error": lambda: plots.plot_gain_error(
            e, [*improvement_vs_gain_error(CFG, e)[:-1], None], points={"MuJoCo": ([0.25], [3.9])}),
        "plot_flexible_modes": lambda: plots.plot_flexible_modes(CFG, flexible, f),
        "plot_runs": lambda: plots.plot_runs(runs["seek"], band_tracks=0.1),
        "plot_seeks": lambda: plots.plot_seeks([("200 tracks", *runs["seek"])]),
        "plot_vibration": lambda: plots.plot_vibration(
            runs["vib"], window_ms=20.0, analytic={"analytic amplitude, tracks": 0.4}),
        "plot_windup": lambda: plots.plot_windup(runs["windup"], analytic=(t, 1e-3 * t)),
        "plot_impact_decay": lambda: plots.plot_impact_decay([{
            "title": "tap", "time_s": t, "signal": np.exp(-20 * t) * np.sin(500 * t),
            "unit": "HDA angular acceleration, rad/s$^2$", "peak_times_s": [0.003, 0.016],
            "peak_values": [0.9, 0.7], "used": (0, 1), "fd_hz": 80.0, "zeta": 0.04,
            "fd_model_hz": 80.0, "zeta_model": 0.04}]),
        "plot_actuator_open_loop": lambda: plots.plot_actuator_open_loop(CFG),
        "plot_chain_improvements": lambda: plots.plot_chain_improvements(
            {"cases": [["x", 80.0], ["random", "bench PSD"]],
             "rows": {"ideal": [25.0, float("inf")], "all terms": [0.8, 3.0]}}),
        "plot_rack_scaling": lambda: plots.plot_rack_scaling({
            "drives": [1, 2, 4], "cage_rotation_hz": [50.0, 100.0], "seek_rate_hz": 100.0,
            "max_tracks": 1000, "duration_s": 0.1,
            "by_drives": _rack_points([0.0, 0.1, 0.2], [3, 3, 3]),
            "by_cage": _rack_points([0.1, 0.2], [3, 4])}),
    }


def _other_cases():
    from adcs_mj.benchmarks.ieej_2022.plots import benchmark_figure
    from adcs_mj.identify.measurements import MeasuredFRF
    from adcs_mj.identify.plots import plot_actuator_fit, plot_mount_fit
    from adcs_mj.studies.report.s16_faults import plot_fault_multiples

    f = np.geomspace(20.0, 500.0, 30)
    h = 1.0 / (1.0 - (f / 100.0) ** 2 + 0.1j * f / 100.0)
    m = MeasuredFRF(axis="x", freqs_hz=f, outputs=("hda_x_dd", "hda_theta_dd"),
                    response=np.stack([h, 2 * h], axis=1), coherence=np.full((30, 2), 0.5))
    diagram = [{"freq_hz": 100.0, "order": k, "stable": k > 2} for k in range(1, 6)]
    tt = np.linspace(0.0, 0.02, 50)
    spectra = {"freq_hz": f, **{k: 1e-9 * np.ones_like(f) for k in ("total", "rv", "fan", "rro")}}
    results = {1: {"spectra": spectra, "sensitivity": {"freq_hz": f, "S": np.abs(h)}}}
    record = {"cases": [{"case": 1, "stable": True, "three_sigma_percent_track": 4.0,
                         "rv_only_three_sigma_percent_track": 3.0, "pzt_stroke_max_nm": 9.0}],
              "published": [], "engine": "python", "adcs": "off", "controller": "c.npz"}
    return {
        "identify.plot_mount_fit": lambda: plot_mount_fit([m], [m.response * 1.01]),
        "identify.plot_actuator_fit": lambda: plot_actuator_fit(f, 1e-6 * h, 1e-6 * h, diagram),
        "ieej_2022.benchmark_figure": lambda: benchmark_figure(results, record),
        "s16.plot_fault_multiples": lambda: plot_fault_multiples({
            "time_s": tt, "start_s": 0.01,
            "kinds": {"stuck": {"off": np.sin(tt), "adcs": None, "supervised": np.cos(tt)}}}),
    }


_CASE_NAMES = {"plot_frf", "plot_root_locus", "plot_error_surface", "plot_gain_error",
               "plot_flexible_modes", "plot_runs", "plot_seeks", "plot_vibration",
               "plot_windup", "plot_impact_decay", "plot_actuator_open_loop",
               "plot_chain_improvements", "plot_rack_scaling"}


def test_every_viz_plot_function_has_a_case():
    """A plot function added to adcs_mj.viz.plots is checked here too."""
    assert {n for n in plots.__all__ if n.startswith("plot_")} == _CASE_NAMES
    assert set(_cases({"seek": [], "vib": [], "windup": None})) == _CASE_NAMES


@pytest.mark.parametrize("name", sorted(_CASE_NAMES))
def test_viz_figure_names_its_units(name, runs):
    fig = _cases(runs)[name]()
    problems = figure_problems(fig)
    assert problems == [], "; ".join(problems)


@pytest.mark.parametrize("name", ["identify.plot_mount_fit", "identify.plot_actuator_fit",
                                  "ieej_2022.benchmark_figure", "s16.plot_fault_multiples"])
def test_other_figure_names_its_units(name):
    fig = _other_cases()[name]()
    try:
        problems = figure_problems(fig)
        assert problems == [], "; ".join(problems)
    finally:
        if not isinstance(fig, Figure) or fig.canvas.manager is not None:
            import matplotlib.pyplot as plt

            plt.close(fig)
