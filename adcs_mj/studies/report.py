"""The reproduction report's studies: every analysis of the source, regenerated.

Sections 1-9 are the source's chapter 5; section 10 adds the HDA's flexible modes
(``[hda.flexible]``, ``docs/flexible_modes.md``).

:func:`build_report` runs the ten analyses (or a chosen subset) on one configured
drive -- analytic computations and MuJoCo runs -- draws their figures with
:mod:`adcs_mj.viz.plots` and writes, into one directory (through
:func:`adcs_mj.viz.report.write_report`):

- ``index.md`` and a self-contained ``index.html`` -- one section per analysis;
- ``results.json`` -- every computed number, the configuration, seed and versions;
- the figures ``sNN_*.png``.

Regenerating some sections (``only=[5]``) into a directory that already holds a report
of the same configuration, seed and setting keeps the other sections: the index is
rebuilt from ``results.json``. Every file is written atomically.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from adcs_mj.analytic.discrete import sampled_stability_limit
from adcs_mj.config import DriveConfig, config_to_dict
from adcs_mj.constants import FILTER_NAMES, SATURATION_FRACTION, STANDARD_GRAVITY_M_S2
from adcs_mj.errors import OptionError
from adcs_mj.jsonio import strict_json, to_jsonable
from adcs_mj.progress import Progress
from adcs_mj.studies.pairs import AdcsPair, run_pair
from adcs_mj.studies.references import hda_impulse_analytic, windup_analytic
from adcs_mj.viz import plots
from adcs_mj.viz.report import format_cell, write_report

__all__ = [
    "ANALYSES",
    "ReportSettings",
    "build_report",
    "parse_only",
    "SEEK_15MS_TRACKS",
    "VIB_FREQ_HZ",
    "VIB_AMP_G",
    "HAMMER_IMPULSE_N_M_S",
]

#: The nine analyses of the source's chapter 5: number -> (key, title).
ANALYSES = {
    1: ("impact", "Impact tests: free decay of the HDA after a hammer tap"),
    2: ("windup", "HDA angle due to the idealised 14 ms seek current"),
    3: ("frf", "Shaker-table frequency responses, frame x acceleration, 10-200 Hz"),
    4: ("actuator", "Open-loop actuator frequency response, 75-2000 Hz"),
    5: ("error_surface", "Closed-loop track error versus ADCS gain and frequency"),
    6: ("root_locus", "Root locus: stability limit and poles at L = 0 and L = L_opt"),
    7: ("gain_error", "Improvement factor versus relative gain error, 0-50 %"),
    8: ("simulated", "Simulated track error: 15 ms seek and 80 Hz frame vibration"),
    9: ("drive_seeks", "Seeks on the rigidly bolted drive, seek mix and hammer impulse"),
    10: ("flexible_modes", "HDA flexible modes: digital stability limit and 80 Hz improvement"),
    11: ("sensor_chain", "The real accelerometer pair: ADCS improvement term by term"),
    12: ("compensators", "ADCS compensators compared: static, decoupled, designed, analog, "
                         "adaptive"),
    13: ("rack", "A rack of drives: an idle victim's PES and throughput against N and the cage"),
}

#: Seek length whose servo seek takes about 15 ms (arrival 14.9 ms on the thesis drive
#: with the shipped seek calibration; 1300 tracks arrive at 13.9 ms).
SEEK_15MS_TRACKS = 1500
#: Frame vibration of the simulated analyses: 80 Hz, x, amplitude in g.
VIB_FREQ_HZ = 80.0
VIB_AMP_G = 0.5
#: Hammer tap of analysis 9: a torque impulse on the HDA, N m s (the CLI's default).
HAMMER_IMPULSE_N_M_S = 1e-4


@dataclass(frozen=True)
class ReportSettings:
    """How much work the report does.

    Attributes
    ----------
    quick : bool
        Reduced setting (coarser grids, fewer MuJoCo runs, shorter vibration runs)
        for tests and previews; the numbers it reports are still exact for the
        points it computes.
    seed : int
        Seed of the seek mix and of every simulation.
    """

    quick: bool = False
    seed: int = 0

    @property
    def surface_gains(self) -> np.ndarray:
        """ADCS gains of the error surface, V/V (0 to 1e-3)."""
        return np.linspace(0.0, 1e-3, 21 if self.quick else 101)

    @property
    def surface_freqs_hz(self) -> np.ndarray:
        """Frequencies of the error surface, Hz (10-200)."""
        return np.linspace(10.0, 200.0, 20 if self.quick else 96)

    @property
    def frf_freqs_hz(self) -> np.ndarray:
        """Stepped-sine frequencies of the shaker FRFs, Hz (10-200)."""
        return np.linspace(10.0, 200.0, 8 if self.quick else 39)

    @property
    def table_freqs_hz(self) -> tuple:
        """Frequencies of the per-frequency tables, Hz."""
        return (10.0, 50.0, 100.0, 200.0) if self.quick else (10.0, 20.0, 50.0, 80.0, 100.0,
                                                               150.0, 200.0)

    @property
    def mujoco_vib_freqs_hz(self) -> tuple:
        """Frequencies of the MuJoCo vibration checks of the error surface, Hz."""
        return (VIB_FREQ_HZ,) if self.quick else (20.0, VIB_FREQ_HZ, 150.0)

    @property
    def vib_duration_s(self) -> float | None:
        """Length of the vibration runs (None: the scenario's default, 0.3 s at 80 Hz)."""
        return 0.2 if self.quick else None

    @property
    def gain_errors(self) -> np.ndarray:
        """Relative gain errors of the improvement curve."""
        return np.linspace(0.01, 0.5, 11 if self.quick else 50)

    @property
    def mujoco_gain_errors(self) -> tuple:
        """Gain errors checked in MuJoCo (80 Hz vibration)."""
        return (0.25,) if self.quick else (0.1, 0.25, 0.5)

    @property
    def root_locus_points(self) -> int:
        """Gains per root locus."""
        return 120 if self.quick else 400

    @property
    def seek_mix_size(self) -> int:
        """Seek lengths in the seek mix (the seek-stats default is 32)."""
        return 3 if self.quick else 32


def _stability_probe(ctx: _Context, gain: float, filter: str) -> dict:
    """Run MuJoCo track following after a small HDA tap at ``gain``: stable or not.

    Returns
    -------
    dict
        ``gain``, ``filter``, ``verdict`` (``"stable"``, ``"growing"``, ``"limit cycle"``:
        the coil current saturates, as a loop unstable at the sample rate does, or
        ``"diverged"``), ``growth`` (peak track error over the last third of the run /
        peak over the middle third; below 1 the error decays), ``diverged_at_s``.
    """
    from adcs_mj.errors import SimulationDiverged
    from adcs_mj.simulation import scenarios

    scn = scenarios.impulse("theta", HAMMER_IMPULSE_N_M_S, duration_s=0.15,
                              contact_ms=0.0)  # ideal: the probe must not saturate
    out = {"gain": gain, "filter": filter, "growth": None, "diverged_at_s": None}
    import warnings

    from adcs_mj.simulation.engine import LoopStabilityWarning

    try:
        with warnings.catch_warnings():
            # probing beyond the limit is the point: the report states the verdict itself
            warnings.simplefilter("ignore", LoopStabilityWarning)
            res = ctx.sim(("probe",), scn, gain=gain, filter=filter)
    except SimulationDiverged as exc:
        return {**out, "verdict": "diverged", "diverged_at_s": exc.time_s}
    pes = np.abs(res.signals["pes_tracks"])
    n = len(pes)
    growth = float(pes[2 * n // 3:].max() / pes[n // 3:2 * n // 3].max())
    limit_a = ctx.cfg.servo.current_limit_a
    saturated = np.abs(res.signals["current_a"]).max() >= SATURATION_FRACTION * limit_a
    verdict = "limit cycle" if saturated else ("growing" if growth >= 1.0 else "stable")
    return {**out, "verdict": verdict, "growth": growth}


def _poles_text(poles) -> str:
    """Poles as ``re +- j im`` (one entry per conjugate pair), rad/s."""
    items = []
    for p in poles:
        if p.imag < -1e-9:
            continue
        items.append(f"{p.real:.1f}" if abs(p.imag) <= 1e-9 else
                     f"{p.real:.1f} \u00b1 {p.imag:.1f}j")
    return "; ".join(items)


def _ratio(a, b):
    if a is None or b is None or b == 0:
        return None
    return float(a) / float(b)


# --------------------------------------------------------------------------------------
# the run context
# --------------------------------------------------------------------------------------
@dataclass
class _Context:
    cfg: DriveConfig
    out_dir: Path
    settings: ReportSettings
    quiet: bool
    command_base: str
    progress: Progress
    sims: dict = field(default_factory=dict)

    def figure(self, number: int, name: str, fig, caption: str) -> dict:
        fname = f"s{number:02d}_{name}.png"
        plots.save_figure(fig, self.out_dir / fname)
        return {"file": fname, "caption": caption}

    def sim(self, key: tuple, scenario, *, gain, filter="none"):
        """Run (or reuse) one MuJoCo simulation; ``key`` names it for the cache."""
        from adcs_mj.simulation.simulator import Simulator

        if not isinstance(gain, str) and float(gain) == 0.0:
            filter = "none"  # the filter has no effect at L = 0: one cached run serves all
        full = (key, gain if isinstance(gain, str) else float(gain), filter)
        if full not in self.sims:
            self.sims[full] = Simulator(self.cfg, scenario, gain=gain, filter=filter,
                                        seed=self.settings.seed).run()
        return self.sims[full]

    def pair(self, key: tuple, scenario, *, gain, filter="none") -> AdcsPair:
        """The scenario without and with ADCS (cached like :meth:`sim`)."""
        def runner(scn, g, f):
            return self.sim(key, scn, gain=g, filter=f)

        return run_pair(self.cfg, scenario, gain=gain, filter=filter, runner=runner)

    def vibration(self, freq_hz: float, gain, filter="none"):
        return self.sim(("vibration", freq_hz), self._vibration_scenario(freq_hz), gain=gain,
                        filter=filter)

    def vibration_pair(self, freq_hz: float, gain, filter="none") -> AdcsPair:
        return self.pair(("vibration", freq_hz), self._vibration_scenario(freq_hz), gain=gain,
                         filter=filter)

    def _vibration_scenario(self, freq_hz: float):
        from adcs_mj.simulation import scenarios

        return scenarios.vibration("x", freq_hz, VIB_AMP_G, duration_s=self.settings.vib_duration_s)

    def command(self, number: int) -> str:
        return f"{self.command_base} --only {number}"


def _section(ctx: _Context, number: int, *, text: str, figures, tables, results) -> dict:
    key, title = ANALYSES[number]
    return {"number": number, "key": key, "title": title, "text": text,
            "figures": figures, "tables": tables, "results": to_jsonable(results),
            "command": ctx.command(number)}


def _table(title: str, columns, rows, note: str = "") -> dict:
    return {"title": title, "columns": list(columns), "rows": to_jsonable(rows), "note": note}


# --------------------------------------------------------------------------------------
# the nine analyses
# --------------------------------------------------------------------------------------
def _impact_panel(test, title: str, model_fd: float, model_zeta: float) -> dict:
    scale, unit = {"m": (1e6, "\u00b5m"), "rad": (1e6, "\u00b5rad"),
                   "rad/s^2": (1.0, "rad/s$^2$")}.get(test.unit, (1.0, test.unit))
    return {"title": title, "time_s": test.time_s, "signal": test.signal * scale,
            "unit": f"{test.signal_name}, {unit}", "peak_times_s": test.peak_times_s,
            "peak_values": test.peak_values * scale,
            "used": (test.first_peak, test.first_peak + test.n_pairs),
            "fd_hz": test.fd_hz, "zeta": test.zeta, "fd_model_hz": model_fd,
            "zeta_model": model_zeta}


def _s1_impact(ctx: _Context) -> dict:
    from adcs_mj.analytic import hda_modes
    from adcs_mj.validation import identify_modes

    cfg = ctx.cfg
    ident = identify_modes(cfg)
    trans = sorted((m for m in hda_modes(cfg) if m.kind == "translation"),
                   key=lambda m: m.natural_freq_hz)
    panels, rows = [], []
    # The x-y coupling splits translation into a pair: x+y and x-y each pick one
    # (which one depends on the sign of the coupling: pair each test with the nearest).
    for test in ident.translation:
        mode = min(trans, key=lambda m, t=test: abs(m.damped_freq_hz - t.fd_hz))
        panels.append(_impact_panel(test, f"x tap {test.impulse:g} N s at the mount centre, "
                                    f"signal {test.signal_name}", mode.damped_freq_hz,
                                    mode.damping_ratio))
        rows.append([f"translation ({test.signal_name})", mode.damped_freq_hz, test.fd_hz,
                     mode.damping_ratio, test.zeta, None, None])
    rot = ident.rotation
    panels.append(_impact_panel(rot, f"torque tap {rot.impulse:g} N m s, signal: sensed "
                                "angular acceleration", ident.analytic_fd_rotation_hz,
                                ident.analytic_zeta_rotation))
    rows.append(["translation (pair average)", ident.analytic_fd_translation_hz,
                 ident.fd_translation_hz, ident.analytic_zeta_translation,
                 ident.zeta_translation, ident.config_translation_hz,
                 ident.config_zeta_translation])
    rows.append(["rotation", ident.analytic_fd_rotation_hz, ident.fd_rotation_hz,
                 ident.analytic_zeta_rotation, ident.zeta_rotation, ident.config_rotation_hz,
                 ident.config_zeta_rotation])
    figs = [ctx.figure(1, "impact_decay", plots.plot_impact_decay(panels),
                       "Free decay after hammer taps (MuJoCo, servo off, frame rigid) with the "
                       "peaks used for the damped frequency and the logarithmic decrement, "
                       "and the envelope of the identified damping.")]
    tables = [_table("Identified by impact tests (MuJoCo) vs the analytic mount model",
                     ["mode", "f_d analytic, Hz", "f_d MuJoCo (peaks), Hz", "\u03b6 analytic",
                      "\u03b6 MuJoCo (log decrement)", "f_d configured, Hz", "\u03b6 configured"],
                     rows,
                     "zeta = d / sqrt(4 pi^2 + d^2), d = ln(A1/A2) of successive peaks. The "
                     "configured values are each coordinate alone; the CoM offset couples "
                     "rotation with translation, so the coupled rotational mode of the same "
                     "matrices rings higher and more damped.")]
    text = ("Hammer taps on the HDA (servo off, frame rigid) and the free decays that follow, "
            "simulated in MuJoCo: damped frequency from the peak spacing, damping ratio from "
            "the logarithmic decrement, as the source identified its mounts; next to the "
            "analytic model's coupled modes and the configured per-coordinate values.")
    results = {"fd_translation_hz": ident.fd_translation_hz,
               "zeta_translation": ident.zeta_translation,
               "fd_rotation_hz": ident.fd_rotation_hz, "zeta_rotation": ident.zeta_rotation,
               "analytic": {"fd_translation_hz": ident.analytic_fd_translation_hz,
                            "zeta_translation": ident.analytic_zeta_translation,
                            "fd_rotation_hz": ident.analytic_fd_rotation_hz,
                            "zeta_rotation": ident.analytic_zeta_rotation},
               "rel_errors_vs_analytic": ident.rel_errors("analytic")}
    return _section(ctx, 1, text=text, figures=figs, tables=tables, results=results)


def _s2_windup(ctx: _Context) -> dict:
    from adcs_mj.simulation import scenarios

    cfg = ctx.cfg
    scn = scenarios.windup(14.0)
    res = ctx.sim(("windup", 14.0), scn, gain=0.0)
    t = res.signals["time_s"]
    torque = cfg.actuator.torque_constant_n_m_per_a * scn.open_loop.amp_a
    th_mj = res.signals["hda_theta_rad"] / torque
    th_an = windup_analytic(cfg, scn, t) / torque
    end = scn.open_loop.start_s + scn.open_loop.seek_s
    late = t >= end

    def stats(th):
        return {"peak_rad_per_n_m": float(np.max(np.abs(th))),
                "peak_during_seek_rad_per_n_m": float(np.max(np.abs(th[~late]))),
                "residual_peak_rad_per_n_m": float(np.max(np.abs(th[late])))}

    mj, an = stats(th_mj), stats(th_an)
    max_diff = float(np.max(np.abs(th_mj - th_an)) / an["peak_rad_per_n_m"])
    rows = [[label, an[k], mj[k], _ratio(mj[k] - an[k], an[k])] for label, k in (
        ("peak |theta| per unit torque, rad/(N m)", "peak_rad_per_n_m"),
        ("peak during the seek, rad/(N m)", "peak_during_seek_rad_per_n_m"),
        ("peak after the seek (residual ringing), rad/(N m)", "residual_peak_rad_per_n_m"))]
    tracks = cfg.servo.tracks_per_rad * torque * mj["residual_peak_rad_per_n_m"]
    figs = [ctx.figure(2, "windup", plots.plot_windup(res, analytic=(t, th_an)),
                       "HDA angle per unit motor torque after the idealised 14 ms bang-bang "
                       "current (MuJoCo, frame rigid), with the analytic mount model.")]
    tables = [_table("Wind-up per unit torque: analytic vs MuJoCo",
                     ["quantity", "analytic", "MuJoCo", "relative difference"], rows,
                     f"Largest difference over the run: {max_diff:.3g} of the analytic peak. "
                     f"With K_t = {cfg.actuator.torque_constant_n_m_per_a:g} N m/A and 1 A the "
                     f"residual ringing is {tracks:.3g} tracks of HDA rotation.")]
    text = ("The open-loop bang-bang current (accelerate 7 ms, decelerate 7 ms, unit amplitude) "
            "drives the arm; its reaction winds the HDA up on its mounts, which rings at its "
            "rotational mode after the seek. Plotted per unit torque (torque constant "
            "normalised to 1), as the source does.")
    return _section(ctx, 2, text=text, figures=figs, tables=tables,
                    results={"analytic": an, "mujoco": mj, "max_rel_diff": max_diff,
                             "residual_tracks_at_1A": tracks})


def _s3_frf(ctx: _Context) -> dict:
    from adcs_mj.analytic import hda_transfer_matrix
    from adcs_mj.validation import compare_modes, frame_frf

    cfg, st = ctx.cfg, ctx.settings
    res = frame_frf(cfg, st.frf_freqs_hz, axis="x")
    mujoco = {name: (res.freqs_hz, res.mujoco[:, k]) for k, name in enumerate(res.outputs)}
    fig = plots.plot_frf(cfg, mujoco=mujoco)
    f = np.linspace(10.0, 200.0, 1901)
    T = hda_transfer_matrix(cfg, f, outputs=res.outputs)[:, :, 0]
    rows, results = [], {}
    for k, name in enumerate(res.outputs):
        i = int(np.argmax(np.abs(T[:, k])))
        j = int(np.argmax(np.abs(res.mujoco[:, k])))
        rows.append([name, f[i], res.freqs_hz[j], float(np.abs(T[i, k])),
                     float(np.abs(res.mujoco[j, k])), float(res.max_error_db[k]),
                     float(res.max_error_deg[k])])
        results[name] = {"analytic_peak_hz": f[i], "mujoco_peak_hz_on_grid": res.freqs_hz[j],
                         "max_error_db": float(res.max_error_db[k]),
                         "max_error_deg": float(res.max_error_deg[k])}
    results["freqs_hz"] = res.freqs_hz
    results["mujoco"] = res.mujoco
    results["analytic"] = res.analytic
    modes = compare_modes(cfg)
    mrows = [[p.kind, p.dominant_dof, p.analytic_damped_hz, p.mujoco_damped_hz, p.analytic_zeta,
              p.mujoco_zeta, p.rel_error_hz] for p in modes.pairs]
    results["modes"] = [{"kind": p.kind, "analytic_damped_hz": p.analytic_damped_hz,
                         "mujoco_damped_hz": p.mujoco_damped_hz, "analytic_zeta": p.analytic_zeta,
                         "mujoco_zeta": p.mujoco_zeta} for p in modes.pairs]
    figs = [ctx.figure(3, "frf", fig, "Frame x acceleration to HDA x, y and angular "
                       "acceleration: analytic T (lines) and MuJoCo stepped sine (circles); "
                       "mount modes dotted.")]
    tables = [
        _table("Peaks and agreement over the stepped-sine points, analytic vs MuJoCo",
               ["output", "peak analytic, Hz", "peak MuJoCo (on the grid), Hz",
                "|T| at peak, analytic", "|T| at peak, MuJoCo", "max |error|, dB",
                "max |error|, deg"], rows,
               f"{len(res.freqs_hz)} stepped-sine frequencies (snapped to whole physics steps "
               "per period); units (m/s^2)/(m/s^2) for x, y and (rad/s^2)/(m/s^2) for the "
               "angular acceleration."),
        _table("Mount modes: analytic model vs MuJoCo linearised at rest",
               ["kind", "mostly", "damped analytic, Hz", "damped MuJoCo, Hz", "\u03b6 analytic",
                "\u03b6 MuJoCo", "natural freq. rel. error"], mrows),
    ]
    text = ("The frame on a shaker table driven by x acceleration from 10 to 200 Hz (servo "
            "off): the HDA's x, y and angular accelerations per unit frame acceleration. The "
            "peaks sit at the translational (~35 Hz) and rotational (~80 Hz) mount modes; "
            "the y and angular responses exist only through the x-y coupling and the CoM "
            "offset.")
    return _section(ctx, 3, text=text, figures=figs, tables=tables, results=results)


def _s4_actuator(ctx: _Context) -> dict:
    cfg = ctx.cfg
    m = plots.actuator_margins(cfg)
    figs = [ctx.figure(4, "actuator_open_loop", plots.plot_actuator_open_loop(cfg, margins=m),
                       "Open-loop actuator response 75-2000 Hz, detent gain alone and with "
                       "the lead compensator; crossover and phase margin marked.")]
    rows = [["crossover of K_p C_det P, Hz", m["crossover_hz"], "about 400"],
            ["phase margin, deg", m["phase_margin_deg"], "about 30"],
            ["crossover of K_p P alone (phase margin 0), Hz", m["plant_crossover_hz"], "-"]]
    tables = [_table("Detent position loop (analytic)", ["quantity", "computed", "source"],
                     rows)]
    text = ("From amplifier input to track error the actuator is a double integrator "
            "K_amp K_t K_tpd / (I_act s^2); the detent lead C_det(s) adds the phase that "
            "makes the ~400 Hz position loop stable.")
    return _section(ctx, 4, text=text, figures=figs, tables=tables, results=m)


def _s5_error_surface(ctx: _Context) -> dict:
    from adcs_mj.analytic import (
        improvement_at_lopt,
        optimal_gain_vs_frequency,
        sampled_track_error_response,
        track_error_response,
    )

    cfg, st = ctx.cfg, ctx.settings
    lopt = cfg.l_opt
    g, f = st.surface_gains, st.surface_freqs_hz
    surfaces = {name: plots.error_surface(cfg, name, g, f) for name in FILTER_NAMES}
    ctx.progress.log("  error surface done; optimal gains per frequency")
    tf = np.array(st.table_freqs_hz)
    lstar = {name: optimal_gain_vs_frequency(cfg, name, tf) for name in ("lp200", "lp400")}
    fig = plots.plot_error_surface(cfg, gains=g, freqs_hz=f, surfaces=surfaces,
                                   optimal_gains={k: (tf, v) for k, v in lstar.items()})
    figs = [ctx.figure(5, "error_surface", fig,
                       "|track error / frame x acceleration| over L (0 to 1e-3) and frequency "
                       "(10-200 Hz), log colour; L_opt dashed, the best static gain per "
                       "frequency as dots.")]
    impr = {name: improvement_at_lopt(cfg, name, tf) for name in FILTER_NAMES}
    rows = []
    for i, hz in enumerate(tf):
        rows.append([hz, impr["none"][i], impr["lp200"][i], impr["lp400"][i],
                     lstar["lp200"][i], lstar["lp400"][i]])
    tables = [_table("Analytic (continuous loop): improvement at L_opt and best static gain",
                     ["frequency, Hz", "improvement unfiltered", "improvement 200 Hz",
                      "improvement 400 Hz", "best L, 200 Hz", "best L, 400 Hz"], rows,
                     "Improvement = error at L = 0 / error at L = L_opt; '-' where the error "
                     "vanishes exactly (unfiltered).")]
    # MuJoCo checks: frame x vibration at a few frequencies, L = 0 and L_opt per filter.
    mrows, mres = [], []
    amp_si = VIB_AMP_G * STANDARD_GRAVITY_M_S2
    for hz in st.mujoco_vib_freqs_hz:
        for name, gain in (("none", 0.0), ("lp200", lopt), ("lp400", lopt)):
            filt = name if gain else "none"
            res = ctx.vibration(hz, gain, filt)
            mj = res.metrics["pes_amplitude_tracks"] / amp_si
            ca = float(np.abs(track_error_response(cfg, gain, filt, [hz]))[0])
            sa = float(np.abs(sampled_track_error_response(cfg, gain, filt, [hz]))[0])
            label = "L = 0" if not gain else f"L_opt, {plots.FILTER_LABELS[name]}"
            mrows.append([hz, label, ca, sa, mj, _ratio(mj - sa, sa)])
            mres.append({"freq_hz": hz, "gain": gain, "filter": filt, "continuous": ca,
                         "sampled": sa, "mujoco": mj})
        ctx.progress.log(f"  MuJoCo vibration checks at {hz:g} Hz done")
    tables.append(_table(
        "Track error per frame x acceleration, tracks per (m/s^2): analytic vs MuJoCo",
        ["frequency, Hz", "case", "analytic continuous", "analytic sampled (20 kHz)",
         "MuJoCo", "MuJoCo vs sampled"], mrows,
        f"MuJoCo: steady-state amplitude of the track error at the drive frequency, "
        f"{VIB_AMP_G:g} g frame x vibration, divided by the amplitude in m/s^2."))
    text = ("The closed detent loop with ADCS, track error per unit frame x acceleration, "
            "over the ADCS gain L and the vibration frequency. Unfiltered, L_opt cancels the "
            "error at every frequency; with the 200 Hz or 400 Hz anti-noise filter the "
            "cancellation is partial and the best static gain falls with frequency.")
    return _section(ctx, 5, text=text, figures=figs, tables=tables, results={
        "gains": g, "freqs_hz": f, "surfaces": surfaces,
        "improvement_at_lopt": {k: [[h, v] for h, v in zip(tf, impr[k], strict=True)]
                                for k in FILTER_NAMES},
        "optimal_gain": {k: [[h, v] for h, v in zip(tf, lstar[k], strict=True)]
                         for k in lstar},
        "mujoco_checks": mres})


def _s6_root_locus(ctx: _Context) -> dict:
    from adcs_mj.analytic import closed_loop_poles, stability_limit

    cfg = ctx.cfg
    lopt = cfg.l_opt
    limits = {name: stability_limit(cfg, name) for name in FILTER_NAMES}
    sampled = {name: sampled_stability_limit(cfg, name) for name in FILTER_NAMES}
    fig = plots.plot_root_locus(cfg, limits=limits, n_gains=ctx.settings.root_locus_points)
    figs = [ctx.figure(6, "root_locus", fig, "Closed-loop poles as L grows from 0 (colour), "
                       "unfiltered and with each filter; x at L = 0, o at L_opt, star at the "
                       "stability limit.")]
    rows, prow, results = [], [], {}
    for name in FILTER_NAMES:
        p0, p1 = closed_loop_poles(cfg, 0.0, name), closed_loop_poles(cfg, lopt, name)
        rows.append([plots.FILTER_LABELS[name], limits[name], _ratio(limits[name], lopt),
                     sampled[name], _ratio(sampled[name], lopt)])
        prow.append([plots.FILTER_LABELS[name], _poles_text(p0), _poles_text(p1)])
        results[name] = {"stability_limit": limits[name],
                         "stability_limit_over_L_opt": _ratio(limits[name], lopt),
                         "sampled_stability_limit": sampled[name],
                         "poles_L0": p0, "poles_Lopt": p1}
    probes = []
    for name in (("none",) if ctx.settings.quick else FILTER_NAMES):
        if not math.isfinite(sampled[name]):
            continue  # stable at every gain searched: nothing to bracket
        for factor in (0.9, 1.1):
            pr = _stability_probe(ctx, factor * sampled[name], name)
            probes.append([plots.FILTER_LABELS[name], factor, pr["gain"],
                           pr["verdict"] if pr["diverged_at_s"] is None else
                           f"diverged at {pr['diverged_at_s'] * 1e3:.1f} ms", pr["growth"]])
            results[name].setdefault("mujoco_probes", []).append(pr)
    tables = [
        _table("Stability limit of L: continuous analytic loop vs the digital loop MuJoCo runs",
               ["filter", "limit (continuous), V/V", "/ L_opt", "limit (digital 20 kHz), V/V",
                "/ L_opt"], rows,
               "Digital: the sampled loop of the simulator's timing contract (ZOH, "
               "accelerometers read at the sample with the previous current held, Tustin "
               "filters); largest |z| > 1 above the limit. Unfiltered, the reading's "
               "reaction to the held current destabilises the digital loop far below the "
               "continuous limit."),
        _table("MuJoCo check of the digital limit: track following after a small HDA tap",
               ["filter", "L / digital limit", "L, V/V", "MuJoCo", "error growth"], probes,
               "Error growth = peak |error| over the last third of a 150 ms run / peak over "
               "the middle third (below 1: decaying). 'limit cycle': the coil current "
               "saturates at its limit (an oscillation at the sample rate, bounded by the "
               "current limit); a run whose error exceeds 100 tracks stops as diverged."),
        _table("Closed-loop poles, rad/s (one entry per conjugate pair)",
               ["filter", "L = 0", "L = L_opt"], prow),
    ]
    text = ("The loop poles as the ADCS gain grows from zero; the stability margin is the "
            "limit over L_opt. In continuous time the loop stays stable up to "
            + ", ".join(f"{format_cell(_ratio(limits[k], lopt))} L_opt ({plots.FILTER_LABELS[k]})"
                        for k in FILTER_NAMES)
            + ". The digital loop the simulator runs (20 kHz) goes unstable at "
            + ", ".join(f"{format_cell(_ratio(sampled[k], lopt))} L_opt" for k in FILTER_NAMES)
            + " respectively: unfiltered, the sampled ADCS path's direct feedthrough puts a "
            "pole near z = -1 (an oscillation at the sample rate); MuJoCo runs at 0.9 and 1.1 "
            "times each digital limit bracket it.")
    return _section(ctx, 6, text=text, figures=figs, tables=tables, results=results)


def _s7_gain_error(ctx: _Context) -> dict:
    from adcs_mj.analytic import (
        DEFAULT_BAND_HZ,
        improvement_vs_gain_error,
        sampled_track_error_response,
        track_error_response,
    )

    cfg, st = ctx.cfg, ctx.settings
    lopt = cfg.l_opt
    e = st.gain_errors
    fac = improvement_vs_gain_error(cfg, e)
    table_e = np.round(np.arange(0.05, 0.501, 0.05), 2)
    table_f = improvement_vs_gain_error(cfg, table_e)
    hz = VIB_FREQ_HZ
    c0 = abs(track_error_response(cfg, 0.0, "none", [hz])[0])
    s0 = abs(sampled_track_error_response(cfg, 0.0, "none", [hz])[0])
    r0 = ctx.vibration(hz, 0.0)
    m0 = r0.metrics["pes_amplitude_tracks"]
    mrows, mpts = [], []
    for ee in st.mujoco_gain_errors:
        g = (1 + ee) * lopt
        ca = c0 / abs(track_error_response(cfg, g, "none", [hz])[0])
        sa = s0 / abs(sampled_track_error_response(cfg, g, "none", [hz])[0])
        mj = m0 / ctx.vibration(hz, g).metrics["pes_amplitude_tracks"]
        mrows.append([ee, ca, sa, mj, _ratio(mj - sa, sa)])
        mpts.append(mj)
    fig = plots.plot_gain_error(
        e, fac, points={f"MuJoCo, {hz:g} Hz frame x vibration": (st.mujoco_gain_errors, mpts)},
        measure=f"analytic: peak error over {DEFAULT_BAND_HZ[0]:g}-{DEFAULT_BAND_HZ[-1]:g} Hz")
    figs = [ctx.figure(7, "gain_error", fig, "Improvement factor (error without ADCS / error "
                       "with ADCS) at L = (1 + e) L_opt; the small-error law 1/|e| dotted.")]
    tables = [
        _table("Analytic (continuous, unfiltered): improvement vs gain error",
               ["gain error e", "improvement factor", "1 / e"],
               [[a, b, 1 / a] for a, b in zip(table_e, table_f, strict=True)],
               "Peak of |Xe / xs_dd| over 10-200 Hz at L = 0 divided by the same at "
               "L = (1 + e) L_opt."),
        _table(f"At {hz:g} Hz frame x vibration: analytic vs MuJoCo",
               ["gain error e", "analytic continuous", "analytic sampled (20 kHz)", "MuJoCo",
                "MuJoCo vs sampled"], mrows,
               "The digital loop's own residual at L_opt adds to the gain error's, so its "
               "factor sits below the continuous one."),
    ]
    text = ("A gain error e leaves a track error proportional to e: the improvement factor is "
            "about 1/|e| (10 at 10 %, 2 at 50 %), which is why the sensor's gain tolerance "
            "or a gain calibration matters in production.")
    return _section(ctx, 7, text=text, figures=figs, tables=tables, results={
        "errors": e, "factors": fac,
        "table": [[a, b] for a, b in zip(table_e, table_f, strict=True)],
        "mujoco_80hz": [{"e": r[0], "continuous": r[1], "sampled": r[2], "mujoco": r[3]}
                        for r in mrows]})


def _seek_rows(runs_by_label):
    rows = []
    for label, res in runs_by_label:
        m = res.metrics
        rows.append([label, m["arrival_ms"], m["settle_ms"], m["pes_peak_after_arrival_tracks"],
                     m["hda_theta_peak_rad"] * 1e6])
    return rows


_SEEK_COLUMNS = ["run", "arrival, ms", "settle (0.1 track), ms", "peak error after arrival, tracks",
                 "HDA angle peak, \u00b5rad"]


def _s8_simulated(ctx: _Context) -> dict:
    from adcs_mj.analytic import sampled_track_error_response, track_error_response
    from adcs_mj.simulation import scenarios

    cfg = ctx.cfg
    lopt = cfg.l_opt
    n = SEEK_15MS_TRACKS
    scn = scenarios.seek(n)
    runs = [*ctx.pair(("seek", n), scn, gain=lopt),
            ctx.sim(("seek", n), scn, gain=lopt, filter="lp400")]
    labels = ["without ADCS", "ADCS unfiltered", "ADCS 400 Hz filter"]
    fig = plots.plot_seeks([(f"{n}-track seek (about 15 ms)", *runs)])
    figs = [ctx.figure(8, "seek_15ms", fig, f"Track error near the target and coil current "
                       f"of a {n}-track seek (arrival about 15 ms), without ADCS, with ADCS "
                       "unfiltered and with the 400 Hz filter.")]
    seek_rows = _seek_rows(zip(labels, runs, strict=True))
    hz = VIB_FREQ_HZ
    amp_si = VIB_AMP_G * STANDARD_GRAVITY_M_S2
    v0, v1 = ctx.vibration_pair(hz, lopt, "lp400")
    vrows, vres = [], {}
    for label, res, g, filt in (("without ADCS", v0, 0.0, "none"),
                                ("ADCS 400 Hz filter", v1, lopt, "lp400")):
        ca = amp_si * abs(track_error_response(cfg, g, filt, [hz])[0])
        sa = amp_si * abs(sampled_track_error_response(cfg, g, filt, [hz])[0])
        mj = res.metrics["pes_amplitude_tracks"]
        vrows.append([label, ca, sa, mj, _ratio(mj - sa, sa)])
        vres[filt if g else "without"] = {"continuous_tracks": ca, "sampled_tracks": sa,
                                          "mujoco_tracks": mj}
    reduction = {"continuous": _ratio(vrows[0][1], vrows[1][1]),
                 "sampled": _ratio(vrows[0][2], vrows[1][2]),
                 "mujoco": _ratio(vrows[0][3], vrows[1][3])}
    vrows.append(["reduction factor", reduction["continuous"], reduction["sampled"],
                  reduction["mujoco"], None])
    figs.append(ctx.figure(8, "vibration_80hz", plots.plot_vibration(
        [v0, v1], analytic={"analytic amplitude without ADCS (sampled loop)": vrows[0][2],
                            "analytic amplitude with ADCS (sampled loop)": vrows[1][2]}),
        f"Steady-state track error under {hz:g} Hz, {VIB_AMP_G:g} g frame x vibration, "
        "without ADCS and with ADCS behind the 400 Hz filter."))
    tables = [
        _table(f"{n}-track seek (MuJoCo)", _SEEK_COLUMNS, seek_rows),
        _table(f"{hz:g} Hz frame x vibration, {VIB_AMP_G:g} g: track error amplitude, tracks",
               ["run", "analytic continuous", "analytic sampled (20 kHz)", "MuJoCo",
                "MuJoCo vs sampled"], vrows),
    ]
    text = ("The simulator runs the drive's digital servo (seek velocity loop, then detent) "
            "with the ADCS path, in MuJoCo. A seek of about 15 ms winds the HDA up; without "
            "ADCS the heads ring with it after arrival, with ADCS they settle at once. Under "
            "80 Hz frame vibration the 400 Hz filter leaves a residual the analytic loop "
            "predicts.")
    return _section(ctx, 8, text=text, figures=figs, tables=tables, results={
        "seek_tracks": n,
        "seek": {lab: r.metrics for lab, r in zip(labels, runs, strict=True)},
        "vibration_80hz": vres, "vibration_reduction": reduction})


def _s9_drive_seeks(ctx: _Context) -> dict:
    from adcs_mj.simulation import scenarios
    from adcs_mj.studies.seek_stats import seek_mix, seek_stats

    cfg, st = ctx.cfg, ctx.settings
    lopt = cfg.l_opt
    pairs, rows, seeks = [], [], {}
    for n in (400, 440, 1300):
        scn = scenarios.seek(n)
        a, b = ctx.pair(("seek", n), scn, gain=lopt)
        pairs.append((f"{n} tracks", a, b))
        rows += _seek_rows([(f"{n} tracks, without ADCS", a), (f"{n} tracks, with ADCS", b)])
        seeks[str(n)] = {"without": a.metrics, "with": b.metrics,
                         "settle_saved_ms": a.metrics["settle_ms"] - b.metrics["settle_ms"]}
    figs = [ctx.figure(9, "seeks", plots.plot_seeks(pairs),
                       "Seeks of 400, 440 and 1300 tracks, frame bolted rigidly: track error "
                       "near the target and motor current, without and with ADCS.")]
    ctx.progress.log("  seeks done; seek mix")
    lengths = seek_mix(st.seek_mix_size, 2000, st.seed)
    mix = seek_stats(cfg, lengths, gain=lopt, seed=st.seed)
    mix_rows = [["mean seek time (settle), ms", mix["mean_settle_ms"]["without"],
                 mix["mean_settle_ms"]["with"], mix["improvement_pct"]]]
    # hammer tap on the HDA, MuJoCo and the sampled analytic loop: a finite contact (the
    # accelerometers see the force) and, for contrast, the ideal impulse (they do not)
    contact_ms = scenarios.HAMMER_CONTACT_MS
    irows, ires, shown = [], {}, []
    for c in (contact_ms, 0.0):
        scn = scenarios.impulse("theta", HAMMER_IMPULSE_N_M_S, contact_ms=c)
        k0 = int(math.ceil(scn.impulses[0].time_s / cfg.servo.sample_period_s - 1e-9))
        what = f"{c:g} ms contact" if c else "ideal impulse"
        pair = []
        runs = ctx.pair(("impulse", c), scn, gain=lopt)
        for label, g, res in zip(("without ADCS", "with ADCS"), (0.0, lopt), runs, strict=True):
            an = hda_impulse_analytic(cfg, g, "none", HAMMER_IMPULSE_N_M_S, k0,
                                      len(res.signals["time_s"]), contact_s=c * 1e-3)
            pk_an, pk_mj = float(np.max(np.abs(an))), res.metrics["pes_peak_tracks"]
            rms_an, rms_mj = float(np.sqrt(np.mean(an ** 2))), res.metrics["pes_rms_tracks"]
            irows.append([f"{what}, {label}", pk_an, pk_mj, rms_an, rms_mj,
                          _ratio(pk_mj - pk_an, pk_an)])
            ires.setdefault(what, {})[label] = {
                "analytic_peak_tracks": pk_an, "mujoco_peak_tracks": pk_mj,
                "analytic_rms_tracks": rms_an, "mujoco_rms_tracks": rms_mj}
            pair.append((res, an))
        gain_rows = irows[-2:]
        factor = [_ratio(gain_rows[0][i], gain_rows[1][i]) for i in (1, 2, 3, 4)]
        irows.append([f"{what}, improvement factor", *factor,
                      _ratio(factor[1] - factor[0], factor[0])])
        ires[what]["improvement"] = {"analytic_peak": factor[0], "mujoco_peak": factor[1],
                                     "analytic_rms": factor[2], "mujoco_rms": factor[3]}
        if c:
            shown = pair
    ires["contact_ms"] = contact_ms
    fig = plots.plot_runs(
        [r for r, _ in shown], signals=("pes_tracks", "current_a"), t_ms=(0.0, 60.0),
        title=f"Track error after a {HAMMER_IMPULSE_N_M_S:g} N m s hammer tap on the HDA, "
              f"{contact_ms:g} ms contact (track following)")
    ax = fig.axes[0]
    for k, (res, an) in enumerate(shown):
        ax.plot(res.signals["time_s"] * 1e3, an, ls=(0, (2, 2)), color="k", lw=0.9,
                label="sampled analytic loop" if k == 0 else None)
    ax.legend(loc="upper right", fontsize="small")
    improved = ires[f"{contact_ms:g} ms contact"]["improvement"]
    ideal = ires["ideal impulse"]["improvement"]
    figs.append(ctx.figure(9, "hammer_impulse", fig,
        f"Track error and coil current after a torque tap on the HDA (a {contact_ms:g} ms "
        "half-sine contact) while track following, without and with ADCS: MuJoCo (solid) "
        "and the sampled analytic loop (dashed)."))
    tables = [
        _table("Seeks (MuJoCo, frame rigid)", _SEEK_COLUMNS, rows),
        _table(f"Seek mix: {len(lengths)} lengths uniform in 1-2000 tracks (seed {st.seed})",
               ["quantity", "without ADCS", "with ADCS", "improvement, %"], mix_rows,
               "Seek time = settle_ms (|error| stays below 0.1 track); "
               f"lengths: {', '.join(str(v) for v in lengths)}."),
        _table(f"Hammer tap {HAMMER_IMPULSE_N_M_S:g} N m s on the HDA: track error, tracks",
               ["run", "analytic peak", "MuJoCo peak", "analytic rms", "MuJoCo rms",
                "MuJoCo vs analytic (peak)"], irows,
               f"The tap is a half-sine torque of {contact_ms:g} ms (a hard-tipped hammer on "
               "the aluminium casting), held per servo period, with the impulse as applied "
               "exact; the accelerometers see it while it acts, so the ADCS makes the arm "
               "follow the HDA. Analytic: the sampled loop with the held torque as its "
               "internal input. For contrast, the ideal impulse (a velocity jump between two "
               "samples, adcs-mj simulate impulse --contact-ms 0) is never seen: there the "
               f"ADCS cannot help (improvement {ideal['mujoco_peak']:.3g}x in peak)."),
    ]
    text = ("The drive with its frame bolted to a rigid plate: seeks with the servo's velocity "
            "loop and detent, without and with ADCS; the average seek time over a seeded mix "
            "of seek lengths; and the track error after a hammer tap on the HDA: with a "
            f"{contact_ms:g} ms contact the ADCS reduces it {improved['mujoco_peak']:.3g}x in "
            f"peak and {improved['mujoco_rms']:.3g}x in rms (the analytic loop: "
            f"{improved['analytic_peak']:.3g}x, {improved['analytic_rms']:.3g}x); an ideal, "
            "unseen impulse it cannot reduce.")
    return _section(ctx, 9, text=text, figures=figs, tables=tables, results={
        "seeks": seeks, "seek_mix": mix, "impulse": ires})


def _pole_freq_hz(z, period_s: float) -> float:
    """Frequency of the largest-modulus pole ``z`` of a loop sampled at ``period_s``, Hz."""
    k = int(np.argmax(np.abs(z)))
    return float(abs(np.angle(z[k])) / (2.0 * np.pi * period_s))


def _s10_flexible_modes(ctx: _Context) -> dict:
    from adcs_mj.analytic import hda_modes, sampled_closed_loop_poles, sampled_track_error_response
    from adcs_mj.config import with_overrides
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator
    from adcs_mj.validation.modes import compare_modes

    rigid = ctx.cfg
    if rigid.hda.flexible.enabled:
        flex, rigid = rigid, with_overrides(rigid, {"hda.flexible.enabled": False})
    else:
        flex = with_overrides(rigid, {"hda.flexible.enabled": True})
    fx = flex.hda.flexible
    lopt, T = flex.l_opt, flex.servo.sample_period_s
    # modes: analytic against MuJoCo's linearisation
    mode_rows = []
    for pair in compare_modes(flex).pairs:
        mode_rows.append([pair.group, pair.kind, pair.mujoco_joint, pair.analytic_damped_hz,
                          pair.mujoco_damped_hz, pair.analytic_zeta, pair.mujoco_zeta])
    rot = next(m for m in hda_modes(flex) if m.group == "flexible" and m.kind == "rotation")
    f_rot = rot.damped_freq_hz
    # digital stability limits and the 80 Hz improvement, analytic (sampled loop)
    results, stab_rows, imp_rows = {"filters": {}}, [], []
    scn = scenarios.vibration("x", VIB_FREQ_HZ, VIB_AMP_G, duration_s=ctx.settings.vib_duration_s)
    base_run = Simulator(flex, scn, gain=0.0, filter="none", seed=ctx.settings.seed).run()
    for name in FILTER_NAMES:
        lim_r, lim_f = sampled_stability_limit(rigid, name), sampled_stability_limit(flex, name)
        f_unst = (_pole_freq_hz(sampled_closed_loop_poles(flex, lim_f * (1 + 1e-4), name), T)
                  if math.isfinite(lim_f) else None)
        imp = {}
        for label, c in (("rigid", rigid), ("flexible", flex)):
            e0 = abs(sampled_track_error_response(c, 0.0, name, [VIB_FREQ_HZ])[0])
            e1 = abs(sampled_track_error_response(c, c.l_opt, name, [VIB_FREQ_HZ])[0])
            imp[label] = _ratio(e0, e1)
        run = Simulator(flex, scn, gain=lopt, filter=name, seed=ctx.settings.seed).run()
        imp["mujoco_flexible"] = _ratio(base_run.metrics["pes_amplitude_tracks"],
                                        run.metrics["pes_amplitude_tracks"])
        path = plots.adcs_path_gain(flex, lopt, name, [VIB_FREQ_HZ, f_rot])
        stab_rows.append([plots.FILTER_LABELS[name], _ratio(lim_r, lopt), _ratio(lim_f, lopt),
                          f_unst, float(path[1])])
        imp_rows.append([plots.FILTER_LABELS[name], imp["rigid"], imp["flexible"],
                         imp["mujoco_flexible"]])
        results["filters"][name] = {
            "sampled_stability_limit_rigid": lim_r, "sampled_stability_limit_flexible": lim_f,
            "limit_over_L_opt_rigid": _ratio(lim_r, lopt),
            "limit_over_L_opt_flexible": _ratio(lim_f, lopt),
            "unstable_pole_hz_flexible": f_unst,
            "improvement_80hz_rigid": imp["rigid"], "improvement_80hz_flexible": imp["flexible"],
            "improvement_80hz_mujoco_flexible": imp["mujoco_flexible"],
            "adcs_path_gain_80hz": float(path[0]), "adcs_path_gain_rotational_mode": float(path[1]),
        }
    freqs = np.geomspace(10.0, 3000.0, 300 if ctx.settings.quick else 800)
    figs = [ctx.figure(10, "flexible_modes",
                       plots.plot_flexible_modes(rigid, flex, freqs),
                       "Left: frame x to the sensed HDA angular acceleration, servo off, rigid "
                       "and flexible HDA. Right: gain of the ADCS path alone at L_opt (coil "
                       "current -> accelerometers -> filter -> coil current); grey lines: "
                       "the flexible modes.")]
    fr = results["filters"]
    tables = [
        _table("HDA modes with the flexible modes: analytic and MuJoCo (linearised at rest)",
               ["group", "kind", "MuJoCo joint", "analytic fd, Hz", "MuJoCo fd, Hz",
                "analytic zeta", "MuJoCo zeta"], mode_rows,
               f"[hda.flexible]: carries = {fx.carries!r}, core {fx.mass_kg:g} kg, "
               f"{fx.inertia_kg_m2:g} kg m^2 at ({fx.com_x_m * 1e3:g}, {fx.com_y_m * 1e3:g}) "
               f"mm; configured {fx.rotation_freq_hz:g} Hz / {fx.rotation_damping_ratio:g} "
               f"(rotation), {fx.translation_freq_hz:g} Hz / "
               f"{fx.translation_damping_ratio:g} (translation, mean of the pair)."),
        _table("Digital (20 kHz) stability limit of L, and the ADCS path at the rotational mode",
               ["filter", "limit / L_opt, rigid", "limit / L_opt, flexible",
                "unstable pole at the limit, Hz", f"|ADCS path| at L_opt, {f_rot:.0f} Hz"],
               stab_rows,
               "sampled_stability_limit (the loop the simulator runs); the pole that leaves "
               "the unit circle just above the flexible limit, and the ADCS path's gain "
               "|amp L Q F G| at the rotational flexible mode."),
        _table(f"Improvement at {VIB_FREQ_HZ:g} Hz (frame x, L = L_opt): error without / with "
               "ADCS", ["filter", "rigid, sampled analytic", "flexible, sampled analytic",
                        "flexible, MuJoCo"], imp_rows,
               f"MuJoCo: pes_amplitude_tracks of a {VIB_AMP_G:g} g run at L = 0 over one at "
               "L_opt."),
    ]
    text = (
        f"The HDA split into a base on the mounts and a core on stiff springs "
        f"(docs/flexible_modes.md) has the source's modes: rotation {f_rot:.1f} Hz, "
        "translation pair around 1700 Hz, MuJoCo's linearisation agreeing with the "
        "analytic model. With them, the digital loop's unfiltered stability limit is "
        f"{format_cell(fr['none']['limit_over_L_opt_flexible'])} L_opt (rigid HDA: "
        f"{format_cell(fr['none']['limit_over_L_opt_rigid'])}); with the 200 / 400 Hz "
        f"low-passes {format_cell(fr['lp200']['limit_over_L_opt_flexible'])} / "
        f"{format_cell(fr['lp400']['limit_over_L_opt_flexible'])} L_opt. The 80 Hz "
        f"improvement is {format_cell(fr['none']['improvement_80hz_flexible'])}x unfiltered, "
        f"{format_cell(fr['lp200']['improvement_80hz_flexible'])}x and "
        f"{format_cell(fr['lp400']['improvement_80hz_flexible'])}x filtered (MuJoCo "
        + ", ".join(format_cell(fr[k]['improvement_80hz_mujoco_flexible']) for k in FILTER_NAMES)
        + "). Why the filters exist: the accelerometers see the flexible modes "
        "(the left panel's resonances), so the ADCS path feeds them back into the coil "
        "current; at L_opt its gain at the rotational mode is "
        f"{format_cell(fr['none']['adcs_path_gain_rotational_mode'])} unfiltered, and "
        f"{format_cell(fr['lp200']['adcs_path_gain_rotational_mode'])} / "
        f"{format_cell(fr['lp400']['adcs_path_gain_rotational_mode'])} through the 200 / "
        "400 Hz low-passes, which cut it (and the structural ringing the servo would "
        "otherwise drive) at the price of the improvement in the band. In this lumped model "
        "the filters' phase lag at the mode also lowers the stability limit: the unstable "
        "pole at each filtered limit is the rotational flexible mode (table).")
    return _section(ctx, 10, text=text, figures=figs, tables=tables, results=results)


def _s11_sensor_chain(ctx: _Context) -> dict:
    from adcs_mj.studies.sensor_chain import SPEC_TERMS, chain_improvements

    cases = (("x", 80.0),) if ctx.settings.quick else (
        ("x", 20.0), ("x", 80.0), ("x", 150.0), ("y", 80.0), ("random", "rv-enterprise"))
    res = chain_improvements(ctx.cfg, cases, seed=ctx.settings.seed, quiet=True)
    heads = [h if a == "random" else f"{a} {h:g} Hz" for a, h in res["cases"]]
    rows = [[name, *vals] for name, vals in res["rows"].items()]
    spec = "; ".join(f"{name}: " + ", ".join(f"{k} = {v:g}" for k, v in over.items())
                     for name, over in SPEC_TERMS.items())
    tables = [_table("ADCS improvement factor at L_opt (error at L = 0 / error at L_opt), "
                     f"{res['amp_g']:g} g frame vibration, MuJoCo",
                     ["accelerometer pair", *heads], rows,
                     "Each term at the sheet's value, alone, then all together; for "
                     "rv-enterprise random rotational vibration the ratio of PES sigmas. "
                     + spec)]
    ideal, every = res["rows"]["ideal"], res["rows"]["all together"]
    worst = min((v[0], k) for k, v in res["rows"].items())[1]
    text = (f"The ideal pair gives {ideal[0]:.3g}x at {heads[0]}; with every term of the "
            f"source's sheet on, {every[0]:.3g}x. The term that costs most there: {worst}. "
            "A mismatch leaks the HDA's linear acceleration into the angular estimate "
            "(delta a / s); the AC coupling's phase lead hurts at low frequency and, by "
            "offsetting the digital loop's lag, helps above; a converter over the full "
            "+-1000 g range resolves 0.03 g, coarse against the HDA's angular signal; a "
            "transverse sensitivity equal on both sensors cancels in the difference.")
    figs = [ctx.figure(11, "sensor_chain", plots.plot_chain_improvements(res),
                       "Improvement factor per accelerometer-pair configuration (log scale).")]
    return _section(ctx, 11, text=text, figures=figs, tables=tables, results=res)


def _s12_compensators(ctx: _Context) -> dict:
    from adcs_mj.studies.compare import compare_compensators

    res = compare_compensators(ctx.cfg, quick=ctx.settings.quick, seed=ctx.settings.seed)
    rows = [[name, *vals] for name, vals in res["rows"].items()]
    tables = [_table("Improvement factor (error at L = 0 / error with ADCS), margin, "
                     "sensitivity and seek settle per compensator",
                     ["compensator", *res["columns"]], rows,
                     "Frequencies: 0.5 g frame x vibration, sampled analytic loop; "
                     "rv-enterprise: ratio of predicted PES sigmas; margin: the digital "
                     "stability limit over the nominal gain; sensitivity: the 80 Hz factor "
                     f"with a {res['sensitivity_error']:.0%} sensor-gain error; settle: "
                     "MuJoCo (not in the quick setting, nor for a loop unstable at L_opt, "
                     "margin below 1, whose factors are then those of a loop that "
                     "diverges). The adaptive gain is MuJoCo's, "
                     "starting from that sensor error. The analog path: its hybrid loop "
                     "(continuous ADCS and 10 kHz current loop, digital servo).")]
    figs = [ctx.figure(12, "compensators", plots.plot_chain_improvements(
        {"cases": res["cases"], "rows": res["improvement_rows"]},
        title="ADCS compensators: predicted improvement against frequency"),
        "Predicted improvement factor per compensator and frequency (log scale).")]
    r = res["rows"]
    text = (f"Behind the 400 Hz filter the static gain gives {r['static L, lp400'][2]:.3g}x at "
            f"80 Hz; a designed C(z) gives {r['designed C(z), lp400'][2]:.3g}x and keeps "
            f"{r['designed C(z), lp400'][7]:.3g}x with a 10 % sensor error (static "
            f"unfiltered: {r['static L, none'][7]:.3g}x). The decoupled path raises the "
            f"unfiltered stability margin from {r['static L, none'][6]:.3g} to "
            f"{r['decoupled, none'][6]:.3g}; the analog path behind a 10 kHz current loop "
            f"gives {r['analog, 10 kHz amplifier, none'][2]:.3g}x at 80 Hz with a margin of "
            f"{r['analog, 10 kHz amplifier, none'][6]:.3g}; the self-calibrating gain recovers "
            f"{r['adaptive L (MuJoCo)'][2]:.3g}x from the same sensor error.")
    return _section(ctx, 12, text=text, figures=figs, tables=tables, results=res)


def _s13_rack(ctx: _Context) -> dict:
    from adcs_mj.studies.rack_study import rack_scaling

    res = rack_scaling(ctx.cfg, quick=ctx.settings.quick, seed=ctx.settings.seed)

    def row(label, p):
        w, a = p["without"], p["with"]
        return [label, w["victim_pes_sigma_tracks"], a["victim_pes_sigma_tracks"],
                _ratio(w["victim_pes_sigma_tracks"], a["victim_pes_sigma_tracks"]),
                w["seeks_completed"], a["seeks_completed"], w["seeks_requested"],
                w["cage_angacc_peak_rad_s2"], a["cage_angacc_peak_rad_s2"]]

    cols = ["", "victim PES sigma, L = 0 (tracks)", "victim PES sigma, L_opt (tracks)",
            "reduction", "seeks completed, L = 0", "seeks completed, L_opt",
            "seeks requested", "peak cage angular acc., L = 0 (rad/s^2)",
            "peak cage angular acc., L_opt (rad/s^2)"]
    note = (f"idle-victim: drive 0 track-follows, the others serve queued requests at "
            f"{res['seek_rate_hz']:g} Hz, 1-{res['max_tracks']} tracks, "
            f"{res['duration_s']:g} s, seed {res['seed']}; MuJoCo, one world per rack.")
    tables = [
        _table("Against the number of drives (default layout, cage 100 Hz translation, "
               "50 Hz rotation)", cols,
               [row(f"N = {p['drives']}", p) for p in res["by_drives"]], note),
        _table("Against the cage's stiffness (N = 4; the cage's rotation mount frequency "
               "with the drives held rigid)", cols,
               [row(f"{p['rotation_freq_hz']:g} Hz", p) for p in res["by_cage"]], note)]
    figs = [ctx.figure(13, "rack", plots.plot_rack_scaling(res),
                       "Idle victim's PES sigma (top) and seeks completed by the rack "
                       "(bottom) against N (left) and the cage's rotation mount frequency "
                       "(right), without and with ADCS.")]
    last = res["by_drives"][-1]
    w, a = last["without"], last["with"]
    stiff = res["by_cage"]
    sw = [p["without"]["victim_pes_sigma_tracks"] for p in stiff]
    sa = [p["with"]["victim_pes_sigma_tracks"] for p in stiff]
    text = (f"Drives in one cage disturb each other through it: a neighbour's seek torque "
            f"rocks the cage and the idle victim's HDA follows. Alone (N = 1) the victim is "
            f"exactly on track; at N = {last['drives']} its PES sigma is "
            f"{w['victim_pes_sigma_tracks']:.3g} tracks without ADCS and "
            f"{a['victim_pes_sigma_tracks']:.3g} with it, and the neighbours complete "
            f"{a['seeks_completed']} of their queued seeks instead of {w['seeks_completed']} "
            "(ADCS also removes the wind-up that stretches each seek's settling). Over "
            f"cage rotation mount frequencies of {stiff[0]['rotation_freq_hz']:g}-"
            f"{stiff[-1]['rotation_freq_hz']:g} Hz the victim's sigma without ADCS lies "
            f"between {min(sw):.3g} and {max(sw):.3g} tracks, with ADCS between "
            f"{min(sa):.3g} and {max(sa):.3g}. See docs/rack.md.")
    return _section(ctx, 13, text=text, figures=figs, tables=tables, results=res)


_RUNNERS = {1: _s1_impact, 2: _s2_windup, 3: _s3_frf, 4: _s4_actuator, 5: _s5_error_surface,
            6: _s6_root_locus, 7: _s7_gain_error, 8: _s8_simulated, 9: _s9_drive_seeks,
            10: _s10_flexible_modes, 11: _s11_sensor_chain, 12: _s12_compensators,
            13: _s13_rack}


# --------------------------------------------------------------------------------------
# entry point
# --------------------------------------------------------------------------------------
def parse_only(text: str | None) -> list[int]:
    """Parse ``"N[,M...]"`` into sorted analysis numbers (all of them for ``None``).

    Parameters
    ----------
    text : str or None
        Comma-separated analysis numbers (:data:`ANALYSES`).

    Returns
    -------
    list of int

    Raises
    ------
    OptionError
        Naming ``only`` and the allowed numbers.
    """
    if text is None:
        return sorted(ANALYSES)  # an empty --only '' is refused below: it ran everything
    try:
        nums = sorted({int(v) for v in str(text).split(",") if v.strip()})
    except ValueError:
        nums = []
    if not nums or any(n not in ANALYSES for n in nums):
        raise OptionError("only", text, f"comma-separated analysis numbers from 1 to "
                          f"{max(ANALYSES)}, e.g. 5 or 2,8")
    return nums


def _config_hash(cfg: DriveConfig) -> str:
    return hashlib.sha256(strict_json(config_to_dict(cfg), sort_keys=True).encode()).hexdigest()


def build_report(cfg: DriveConfig, out_dir: str | Path, *, only=None, quick: bool = False,
                 seed: int = 0, quiet: bool = False, config_path: str | None = None) -> dict:
    """Run the analyses and write the report into ``out_dir``.

    Parameters
    ----------
    cfg : DriveConfig
    out_dir : str or Path
        Created if missing.
    only : sequence of int, optional
        Analysis numbers to (re)generate (default all nine). Sections of an existing
        report in ``out_dir`` with the same configuration, seed and setting are kept.
    quick : bool
        The reduced setting (see :class:`ReportSettings`).
    seed : int
        Seed of the seek mix and the simulations.
    quiet : bool
        No progress on stderr.
    config_path : str, optional
        The ``--config`` file, recorded and repeated in the per-section commands.

    Returns
    -------
    dict
        The report (as in ``results.json``) plus ``"paths"``: the files written.
    """
    import adcs_mj
    from adcs_mj.provenance import machine_info, package_versions

    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise OptionError("seed", seed, "an integer >= 0")
    numbers = sorted(ANALYSES) if only is None else parse_only(",".join(str(n) for n in only))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    settings = ReportSettings(quick=bool(quick), seed=int(seed))
    base = f"adcs-mj reproduce --out {out_dir}"
    if config_path:
        base += f" --config {config_path}"
    if quick:
        base += " --quick"
    if seed:
        base += f" --seed {seed}"
    chash = _config_hash(cfg)
    sections: dict[str, dict] = {}
    previous = out_dir / "results.json"
    prog = Progress("reproduce", total=len(numbers), quiet=quiet, min_interval_s=0.0)
    if previous.exists() and len(numbers) < len(ANALYSES):
        try:
            old = json.loads(previous.read_text(encoding="utf-8"))
            if old.get("config_sha256") == chash and old.get("settings") == {
                    "quick": settings.quick, "seed": settings.seed}:
                sections = {k: v for k, v in old.get("sections", {}).items()
                            if int(k) not in numbers}
                prog.log(f"keeping sections {sorted(int(k) for k in sections)} of the "
                         f"existing report in {out_dir}")
        except (OSError, ValueError, AttributeError):
            sections = {}
    ctx = _Context(cfg, out_dir, settings, quiet, base, prog)
    t_all = time.perf_counter()
    for n in numbers:
        prog.log(f"section {n}/{max(ANALYSES)}: {ANALYSES[n][1]} ...")
        t0 = time.perf_counter()
        sec = _RUNNERS[n](ctx)
        sec["wall_time_s"] = time.perf_counter() - t0
        sections[str(n)] = sec
        prog.advance(note=f"section {n} in {sec['wall_time_s']:.1f} s")
    report = {
        "command": base + ("" if numbers == sorted(ANALYSES) else
                           f" --only {','.join(str(n) for n in numbers)}"),
        "settings": {"quick": settings.quick, "seed": settings.seed},
        "l_opt": cfg.l_opt,
        "config_path": config_path,
        "config_sha256": chash,
        "config": config_to_dict(cfg),
        "versions": {"adcs_mj": adcs_mj.__version__, **package_versions()},
        "machine": machine_info(),
        "wall_time_s": time.perf_counter() - t_all,
        "sections": {k: sections[k] for k in sorted(sections, key=int)},
    }
    report["paths"] = write_report(report, out_dir)
    return report
