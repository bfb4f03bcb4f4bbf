"""Figures of the analyses of ``docs/analyses.md``, headless (matplotlib Agg).

Every ``plot_*`` function takes a configuration and/or computed data, draws one figure
in the project's style (labelled axes with units, a title, a legend) and returns the
:class:`matplotlib.figure.Figure`, or, given ``out=PATH``, saves it atomically as PNG
and returns the path. Figures are built with :class:`matplotlib.figure.Figure` directly,
never through ``pyplot``: no global state, no display, no GUI back-end.

The analytic curves come from :mod:`adcs_mj.analytic`; MuJoCo points and time series
from the simulator (:class:`~adcs_mj.simulation.results.SimulationResult`) or the
validation package, passed in as data.

Examples
--------
>>> from adcs_mj.config import DriveConfig
>>> fig = plot_actuator_open_loop(DriveConfig())
>>> [ax.get_ylabel() for ax in fig.axes][:2]
['magnitude |G(j\u03c9)|, V/V', 'phase, deg']
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from matplotlib import rc_context
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from scipy.optimize import brentq

from adcs_mj.config import DriveConfig

__all__ = [
    "STYLE",
    "COLORS",
    "FILTER_LABELS",
    "save_figure",
    "finish",
    "actuator_open_loop_response",
    "actuator_margins",
    "error_surface",
    "plot_frf",
    "plot_root_locus",
    "plot_error_surface",
    "plot_gain_error",
    "adcs_path_gain",
    "plot_flexible_modes",
    "plot_runs",
    "plot_seeks",
    "plot_vibration",
    "plot_windup",
    "plot_impact_decay",
    "plot_actuator_open_loop",
]

#: Matplotlib settings shared by every figure (applied with ``rc_context``).
STYLE = {
    "figure.dpi": 100,
    "savefig.dpi": 110,
    "font.size": 9.5,
    "axes.titlesize": 10.5,
    "axes.labelsize": 9.5,
    "legend.fontsize": 8.5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "lines.linewidth": 1.4,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "image.cmap": "viridis",
}

#: Colours by role: runs without and with ADCS, analytic curves, MuJoCo points, filters.
COLORS = {
    "without": "#c0392b",
    "with": "#1f5fa8",
    "analytic": "#222222",
    "mujoco": "#e67e22",
    "marker": "#c0392b",
    "none": "#1f5fa8",
    "lp200": "#2e8b57",
    "lp400": "#8e44ad",
}

#: Readable names of the sensor filters.
FILTER_LABELS = {"none": "unfiltered", "lp200": "200 Hz low-pass", "lp400": "400 Hz low-pass"}

_OUTPUT_LABELS = {
    "x_dd": ("HDA x acceleration", "(m/s$^2$)/(m/s$^2$)"),
    "y_dd": ("HDA y acceleration", "(m/s$^2$)/(m/s$^2$)"),
    "theta_dd": ("HDA angular acceleration", "(rad/s$^2$)/(m/s$^2$)"),
}
_INPUT_LABELS = {"xs_dd": "frame x acceleration", "ys_dd": "frame y acceleration",
                 "thetas_dd": "frame angular acceleration", "Fx": "force Fx on the HDA",
                 "Fy": "force Fy on the HDA", "tau": "torque on the HDA"}


@contextmanager
def _styled():
    with rc_context(STYLE):
        yield


def _figure(nrows=1, ncols=1, *, size=(7.5, 4.5), **kw):
    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` as PNG atomically (temporary name, then rename).

    Parameters
    ----------
    fig : Figure
    path : str or Path
        Target file; its directory is created if needed.

    Returns
    -------
    Path
    """
    from adcs_mj.simulation.results import atomic_write

    def write(tmp):
        with _styled():
            # No software/date metadata: the same figure gives the same bytes.
            fig.savefig(tmp, format="png", metadata={"Software": None})
        os.chmod(tmp, 0o644)  # figures are for reading (mkstemp makes 0600)

    return atomic_write(path, write)


def finish(fig: Figure, out: str | Path | None):
    """Return ``fig``, or save it to ``out`` and return the path."""
    return fig if out is None else save_figure(fig, out)


def _filter_label(name: str) -> str:
    return FILTER_LABELS.get(name, str(name))


# --------------------------------------------------------------------------------------
# analytic data behind the figures
# --------------------------------------------------------------------------------------
def actuator_open_loop_response(cfg: DriveConfig, freqs_hz) -> tuple[np.ndarray, np.ndarray]:
    """Open-loop actuator frequency responses without and with the detent lead.

    Parameters
    ----------
    cfg : DriveConfig
    freqs_hz : array_like of float
        Frequencies > 0, Hz.

    Returns
    -------
    plant, loop : ndarray of complex
        ``P(jw) = K_amp K_t K_tpd / (I_act (jw)^2)`` (tracks per V of amplifier input)
        and ``P(jw) K_p,det C_det(jw)`` (dimensionless loop gain).
    """
    from adcs_mj.analytic import check_freqs

    f = check_freqs(freqs_hz)
    s = 2j * np.pi * f
    a, sv = cfg.actuator, cfg.servo
    plant = a.amplifier_a_per_v * a.torque_constant_n_m_per_a * sv.tracks_per_rad \
        / (a.inertia_kg_m2 * s**2)
    lead = np.polyval(sv.detent_lead_num, s) / np.polyval(sv.detent_lead_den, s)
    return plant, plant * sv.detent_gain * lead


def actuator_margins(cfg: DriveConfig) -> dict:
    """Crossover frequency and phase margin of the detent position loop (no ADCS).

    Parameters
    ----------
    cfg : DriveConfig

    Returns
    -------
    dict
        ``crossover_hz`` (where ``|P K_p C_det| = 1``), ``phase_margin_deg``
        (180 deg + phase there), ``plant_crossover_hz`` (where ``|P| K_p,det = 1``:
        the double integrator with the detent gain alone, whose phase margin is 0).

    Notes
    -----
    The loop gain of a double integrator with a lead falls monotonically over the
    band, so the crossover is the single root of ``log|L| = 0`` bracketed in
    1 Hz - 100 kHz (solved with ``scipy.optimize.brentq``).
    """
    def logmag(f, lead=True):
        plant, loop = actuator_open_loop_response(cfg, [f])
        g = loop[0] if lead else plant[0] * cfg.servo.detent_gain
        return math.log(abs(g))

    fc = brentq(logmag, 1.0, 1e5, xtol=1e-10, rtol=1e-12)
    fp = brentq(lambda f: logmag(f, lead=False), 1.0, 1e5, xtol=1e-10, rtol=1e-12)
    loop = actuator_open_loop_response(cfg, [fc])[1][0]
    return {"crossover_hz": float(fc),
            "phase_margin_deg": float(180.0 + np.degrees(np.angle(loop))),
            "plant_crossover_hz": float(fp)}


def error_surface(cfg: DriveConfig, filter, gains, freqs_hz, *, input="xs_dd") -> np.ndarray:
    """Track error per unit disturbance over a grid of ADCS gains and frequencies.

    Parameters
    ----------
    cfg : DriveConfig
    filter : str
        Sensor filter (see :func:`adcs_mj.analytic.resolve_filter`).
    gains : array_like of float
        ADCS gains L, V/V.
    freqs_hz : array_like of float
        Disturbance frequencies > 0, Hz.
    input : str
        Disturbance input (default frame x acceleration).

    Returns
    -------
    ndarray of float, shape (len(gains), len(freqs_hz))
        ``|Xe / input|``, tracks per (m/s^2) for the default input, of the
        continuous loop (:func:`adcs_mj.analytic.track_error_response`).
    """
    from adcs_mj.analytic import track_error_response

    return np.array([np.abs(track_error_response(cfg, float(g), filter, freqs_hz, input))
                     for g in np.atleast_1d(gains)])


# --------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------
def plot_frf(cfg: DriveConfig, freqs_hz=None, *, mujoco: Mapping | None = None,
             input: str = "xs_dd", outputs: Sequence[str] = ("x_dd", "y_dd", "theta_dd"),
             out=None):
    """Shaker-table FRFs: analytic curves of ``T`` with MuJoCo points over them.

    Parameters
    ----------
    cfg : DriveConfig
    freqs_hz : array_like of float, optional
        Frequencies of the analytic curves, Hz (default 10-200 Hz, 400 points).
    mujoco : mapping, optional
        ``{output: (freqs_hz, complex_response)}`` measured in MuJoCo (stepped sine),
        same units as the analytic curve.
    input : str
        Input of ``T`` (default frame x acceleration).
    outputs : sequence of str
        HDA outputs, one column each (``x_dd``, ``y_dd``, ``theta_dd``).
    out : path, optional
        Save there and return the path.

    Returns
    -------
    Figure or Path
        Magnitude (log) on top, phase (deg) below; the mount modes' damped
        frequencies as dotted lines.
    """
    from adcs_mj.analytic import hda_modes, hda_transfer_matrix

    f = np.linspace(10.0, 200.0, 400) if freqs_hz is None else np.asarray(freqs_hz, float)
    T = hda_transfer_matrix(cfg, f, outputs=tuple(outputs))
    from adcs_mj.analytic import HDA_INPUTS

    j = HDA_INPUTS.index(input)
    modes = [m.damped_freq_hz for m in hda_modes(cfg)]
    with _styled():
        fig, ax = _figure(2, len(outputs), size=(3.4 * len(outputs), 5.2), sharex=True)
        for c, name in enumerate(outputs):
            what, unit = _OUTPUT_LABELS.get(name, (name, ""))
            h = T[:, c, j]
            ax[0, c].semilogy(f, np.abs(h), color=COLORS["analytic"], label="analytic T")
            ax[1, c].plot(f, np.degrees(np.unwrap(np.angle(h))), color=COLORS["analytic"],
                          label="analytic T")
            if mujoco and name in mujoco:
                fm, hm = (np.asarray(v) for v in mujoco[name])
                ax[0, c].semilogy(fm, np.abs(hm), "o", ms=4, mfc="none",
                                  color=COLORS["mujoco"], label="MuJoCo (stepped sine)")
                # put the measured phase on the same branch as the analytic curve
                ref = np.interp(fm, f, np.unwrap(np.angle(h)))
                ph = np.angle(hm)
                ph = ph + 2 * np.pi * np.round((ref - ph) / (2 * np.pi))
                ax[1, c].plot(fm, np.degrees(ph), "o", ms=4, mfc="none",
                              color=COLORS["mujoco"], label="MuJoCo (stepped sine)")
            for fmode in modes:
                for r in (0, 1):
                    ax[r, c].axvline(fmode, color="0.5", ls=":", lw=0.9)
            ax[0, c].set_title(f"{_INPUT_LABELS.get(input, input)}\n\u2192 {what}")
            ax[0, c].set_ylabel(f"|T|, {unit}")
            ax[1, c].set_ylabel("phase, deg")
            ax[1, c].set_xlabel("frequency, Hz")
        ax[0, 0].plot([], [], color="0.5", ls=":", lw=0.9, label="mount modes (damped)")
        ax[0, 0].legend(loc="best")
        fig.suptitle("Shaker-table frequency responses of the HDA on its mounts")
        return finish(fig, out)


def plot_root_locus(cfg: DriveConfig, filters: Sequence[str] = ("none", "lp200", "lp400"), *,
                    gains=None, limits: Mapping | None = None, n_gains: int = 400,
                    zoom: tuple[float, float, float] = (-700.0, 150.0, 1100.0), out=None):
    """Root loci of the detent loop as the ADCS gain L grows from 0, one column per filter.

    Parameters
    ----------
    cfg : DriveConfig
    filters : sequence of str
        Sensor filters.
    gains : array_like of float, optional
        Gains to trace (default: 0 and ``n_gains`` geometric steps from
        ``1e-2 L_opt`` to 1.3 x the stability limit).
    limits : mapping, optional
        ``{filter: stability_limit}`` already computed (else computed here).
    n_gains : int
        Points of the default gain grid.
    zoom : (re_min, re_max, im_max)
        Window of the lower row around the imaginary-axis crossing, rad/s.
    out : path, optional

    Returns
    -------
    Figure or Path
        Top row the whole locus, bottom row zoomed on the crossing; poles at
        ``L = 0`` (x), ``L = L_opt`` (o) and at the stability limit (star).
    """
    from adcs_mj.analytic import closed_loop_poles, root_locus, stability_limit

    lopt = cfg.l_opt
    with _styled():
        fig, ax = _figure(2, len(filters), size=(3.6 * len(filters), 6.6))
        for c, name in enumerate(filters):
            lim = (limits or {}).get(name)
            if lim is None:
                lim = stability_limit(cfg, name)
            top = 1.3 * lim if math.isfinite(lim) else 100.0 * lopt
            g = (np.concatenate([[0.0], lopt * np.geomspace(1e-2, top / lopt, n_gains)])
                 if gains is None else np.asarray(gains, float))
            poles = root_locus(cfg, name, g)
            gg = np.repeat(g[:, None], poles.shape[1], axis=1)
            norm = LogNorm(vmin=max(g[g > 0].min(), 1e-12), vmax=g.max())
            p0 = closed_loop_poles(cfg, 0.0, name)
            p1 = closed_loop_poles(cfg, lopt, name)
            pl = closed_loop_poles(cfg, lim, name) if math.isfinite(lim) else None
            for r in (0, 1):
                a = ax[r, c]
                pos = gg > 0
                sc = a.scatter(poles.real[pos], poles.imag[pos], c=gg[pos], s=3, norm=norm,
                               cmap="viridis", lw=0, zorder=2)
                a.plot(p0.real, p0.imag, "x", color="k", ms=7, mew=1.6, zorder=3,
                       label="L = 0")
                a.plot(p1.real, p1.imag, "o", mfc="none", color=COLORS["marker"], ms=7,
                       mew=1.4, zorder=4, label=f"L = L_opt = {lopt:.4g}")
                if pl is not None:
                    crit = pl[np.argsort(np.abs(pl.real))[:2]]
                    a.plot(crit.real, crit.imag, "*", color="#f1c40f", mec="k", ms=11,
                           zorder=5, label=f"stability limit L = {lim:.4g}")
                a.axvline(0.0, color="0.3", lw=0.9)
                a.set_xlabel("Re(s), rad/s")
                a.set_ylabel("Im(s), rad/s")
            ax[1, c].set_xlim(zoom[0], zoom[1])
            ax[1, c].set_ylim(0.0, zoom[2])
            ratio = f" = {lim / lopt:.1f} L_opt" if math.isfinite(lim) else ""
            ax[0, c].set_title(f"{_filter_label(name)}\nstability limit L = {lim:.4g}{ratio}")
            ax[1, c].set_title("zoom on the crossing")
            fig.colorbar(sc, ax=ax[:, c], location="bottom", shrink=0.8, pad=0.02,
                         label="ADCS gain L, V/V")
        ax[0, 0].legend(loc="upper left", fontsize=7.5)
        fig.suptitle("Root locus of the detent loop with ADCS as L grows from 0")
        return finish(fig, out)


def plot_error_surface(cfg: DriveConfig, filters: Sequence[str] = ("none", "lp200", "lp400"), *,
                       gains=None, freqs_hz=None, surfaces: Mapping | None = None,
                       optimal_gains: Mapping | None = None, floor_ratio: float = 1e-5,
                       out=None):
    """Track error versus ADCS gain and frequency as heat maps (log colour), per filter.

    Parameters
    ----------
    cfg : DriveConfig
    filters : sequence of str
    gains : array_like of float, optional
        Gains L, V/V (default 0 to 1e-3 in 101 steps).
    freqs_hz : array_like of float, optional
        Frame x vibration frequencies, Hz (default 10-200 Hz at 2 Hz).
    surfaces : mapping, optional
        ``{filter: array (len(gains), len(freqs))}`` from :func:`error_surface`.
    optimal_gains : mapping, optional
        ``{filter: (freqs_hz, L_star)}`` to overlay as the best gain per frequency.
    floor_ratio : float
        Errors below this fraction of the largest value are drawn at that floor (the
        unfiltered loop cancels exactly at ``L_opt``, which a log scale cannot show).
    out : path, optional

    Returns
    -------
    Figure or Path
    """
    g = np.linspace(0.0, 1e-3, 101) if gains is None else np.asarray(gains, float)
    f = np.arange(10.0, 201.0, 2.0) if freqs_hz is None else np.asarray(freqs_hz, float)
    data = {name: (np.asarray(surfaces[name]) if surfaces and name in surfaces
                   else error_surface(cfg, name, g, f)) for name in filters}
    vmax = max(float(d.max()) for d in data.values())
    vmin = vmax * floor_ratio
    norm = LogNorm(vmin=vmin, vmax=vmax)
    with _styled():
        fig, ax = _figure(1, len(filters), size=(3.7 * len(filters), 4.0), sharey=True)
        for c, name in enumerate(filters):
            a = ax[0, c]
            im = a.pcolormesh(f, g * 1e3, np.clip(data[name], vmin, None), norm=norm,
                              shading="nearest", cmap="viridis", rasterized=True)
            a.axhline(cfg.l_opt * 1e3, color="w", ls="--", lw=1.2,
                      label=f"L_opt = {cfg.l_opt:.4g}")
            if optimal_gains and name in optimal_gains:
                fo, lo = (np.asarray(v, float) for v in optimal_gains[name])
                a.plot(fo, lo * 1e3, "o", ms=3, color=COLORS["mujoco"],
                       label="best static L per frequency")
            a.set_title(_filter_label(name))
            a.set_xlabel("frame x vibration frequency, Hz")
            a.set_ylim(g[0] * 1e3, g[-1] * 1e3)
            a.grid(False)
            a.legend(loc="upper right", fontsize=7.5, framealpha=0.8)
        ax[0, 0].set_ylabel("ADCS gain L, 10$^{-3}$ V/V")
        fig.colorbar(im, ax=ax[0, :], shrink=0.9,
                     label="|track error / frame x accel.|, tracks per (m/s$^2$)")
        fig.suptitle("Track error surface: closed loop over ADCS gain and disturbance frequency")
        return finish(fig, out)


def plot_gain_error(errors, factors, *, reference: bool = True, points: Mapping | None = None,
                    measure: str = "", out=None):
    """Improvement factor against the relative gain error ``e`` (``L = (1 + e) L_opt``).

    Parameters
    ----------
    errors : array_like of float
        Relative gain errors (fractions, e.g. 0.05 ... 0.5).
    factors : array_like of float
        Improvement factors (error without ADCS / error with ADCS); ``inf``/``None``
        (exact cancellation) is not drawn.
    reference : bool
        Draw the small-error law ``1 / |e|``.
    points : mapping, optional
        More series ``{label: (errors, factors)}``, e.g. MuJoCo runs at one frequency.
    measure : str
        What the factor measures, for the caption line under the title.
    out : path, optional

    Returns
    -------
    Figure or Path
    """
    e = np.asarray(errors, float)
    fac = np.array([np.nan if v is None else float(v) for v in factors])
    fac[~np.isfinite(fac)] = np.nan
    with _styled():
        fig, ax = _figure(size=(6.4, 4.2))
        a = ax[0, 0]
        a.semilogy(100 * e, fac, "-", color=COLORS["analytic"], marker=".",
                   label="analytic, continuous loop")
        if reference:
            ee = np.linspace(max(e[e > 0].min(), 0.01), e.max(), 200)
            a.semilogy(100 * ee, 1.0 / ee, ":", color="0.45", label="1 / |e|")
        markers = iter(("o", "s", "^", "D", "v"))
        colors = iter((COLORS["mujoco"], COLORS["lp200"], COLORS["lp400"], COLORS["with"]))
        for label, (pe, pf) in (points or {}).items():
            pf = np.array([np.nan if v is None else float(v) for v in pf])
            a.semilogy(100 * np.asarray(pe, float), pf, next(markers), mfc="none", ms=7,
                       color=next(colors), label=label)
        unbounded = ~np.isfinite(np.array([np.inf if v is None else float(v)
                                           for v in factors]))
        if unbounded.any():  # drawn at the top edge, not silently lost off the log axis
            top = a.get_ylim()[1]
            a.plot(100 * e[unbounded], np.full(int(unbounded.sum()), top), "^",
                   color=COLORS["analytic"], clip_on=False, ms=8,
                   label="unbounded (exact cancellation), at the top edge")
            a.set_ylim(top=top)
        a.set_xlabel("relative gain error e, %   (L = (1 + e) L_opt)")
        a.set_ylabel("improvement factor, x (error without / with ADCS)")
        a.set_title("Improvement versus gain error (unfiltered ADCS)"
                    + (f"\n{measure}" if measure else ""))
        a.set_xlim(0, 100 * e.max() * 1.02)
        a.legend(loc="upper right")
        return finish(fig, out)


def adcs_path_gain(cfg: DriveConfig, gain: float, filter, freqs_hz) -> np.ndarray:
    """Gain of the ADCS path alone: coil current -> sensed acceleration -> filter -> current.

    ``|amp L Q (1 + e) F(j w) G(j w)|`` with ``G`` the plant's transfer from coil current
    to the accelerometers' angular acceleration (position loop open). Rigid HDA: the
    flat ``L / L_opt * I_act (M^-1)_33`` above the mount modes; with flexible modes it
    peaks at them. Dimensionless.

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L, V/V.
    filter : str
        Sensor filter (see :func:`adcs_mj.analytic.resolve_filter`).
    freqs_hz : array_like of float

    Returns
    -------
    ndarray of float, shape (n,)
    """
    from adcs_mj.analytic import PLANT_OUTPUTS, freqresp, plant_matrices, resolve_filter

    p = plant_matrices(cfg)
    i = PLANT_OUTPUTS.index("theta_hda_dd")
    s = 2j * np.pi * np.asarray(freqs_hz, float)
    g = freqresp(p.A, p.Bu, p.C[i:i + 1], p.Du[i:i + 1], s)[:, 0, 0]
    f = resolve_filter(filter, damping_ratio=cfg.sensor.filter_damping_ratio)
    fs = np.polyval(f.num, s) / np.polyval(f.den, s)
    lq = gain * cfg.sensor.gain_v_per_rad_s2 * (1.0 + cfg.sensor.gain_error)
    return np.abs(cfg.actuator.amplifier_a_per_v * lq * fs * g)


def plot_flexible_modes(rigid: DriveConfig, flexible: DriveConfig, freqs_hz, *,
                        filters: Sequence[str] = ("none", "lp200", "lp400"), out=None):
    """The flexible modes in the accelerometer signal and in the ADCS path.

    Left: frame x acceleration to the sensed HDA angular acceleration (servo off),
    rigid and flexible HDA. Right: :func:`adcs_path_gain` at ``L_opt`` for each
    filter, flexible HDA (the rigid, unfiltered one dotted).

    Parameters
    ----------
    rigid, flexible : DriveConfig
        The drive without and with ``hda.flexible``.
    freqs_hz : array_like of float
    filters : sequence of str
    out : path, optional

    Returns
    -------
    Figure or Path
    """
    from adcs_mj.analytic import hda_modes, hda_transfer_matrix

    f = np.asarray(freqs_hz, float)
    sens = "theta_dd" if flexible.hda.flexible.carries == "arm" else "core_theta_dd"
    t_rigid = np.abs(hda_transfer_matrix(rigid, f, outputs=("theta_dd",))[:, 0, 0])
    t_flex = np.abs(hda_transfer_matrix(flexible, f, outputs=(sens,))[:, 0, 0])
    flex_modes = [m for m in hda_modes(flexible) if m.group == "flexible"]
    with _styled():
        fig, ax = _figure(1, 2, size=(11.0, 4.2))
        a = ax[0, 0]
        a.loglog(f, t_rigid, ":", color="0.4", label="rigid HDA")
        a.loglog(f, t_flex, "-", color=COLORS["analytic"], label="flexible HDA")
        a.set_xlabel("frequency, Hz")
        a.set_ylabel("|sensed angular acc. / frame x acc.|, (rad/s$^2$)/(m/s$^2$)")
        a.set_title("Accelerometer signal, servo off")
        b = ax[0, 1]
        b.loglog(f, adcs_path_gain(rigid, rigid.l_opt, "none", f), ":", color="0.4",
                 label="rigid HDA, unfiltered")
        for name in filters:
            b.loglog(f, adcs_path_gain(flexible, flexible.l_opt, name, f), "-",
                     color=COLORS.get(name, None), label=f"flexible, {_filter_label(name)}")
        b.axhline(1.0, color="0.6", lw=0.8)
        b.set_xlabel("frequency, Hz")
        b.set_ylabel("|ADCS path gain| at L_opt")
        b.set_title("Coil current -> accelerometers -> filter -> coil current")
        for ax_ in (a, b):
            for m in flex_modes:
                ax_.axvline(m.damped_freq_hz, color="0.8", lw=0.8, zorder=0)
            ax_.legend(loc="lower left" if ax_ is b else "upper right", fontsize=8)
        return finish(fig, out)


def _result_label(res) -> str:
    if res.gain == 0:
        return "without ADCS"
    lab = f"with ADCS, L = {res.gain:.4g}"
    if res.filter != "none":
        lab += f", {_filter_label(res.filter)}"
    return lab


def _result_color(res, k: int) -> str:
    if res.gain == 0:
        return COLORS["without"]
    return COLORS.get(res.filter, COLORS["with"]) if k else COLORS["with"]


def plot_runs(runs: Sequence, *, labels: Sequence[str] | None = None,
              signals: Sequence[str] = ("pes_tracks", "current_a"), t_ms: tuple | None = None,
              ylims: Mapping | None = None, band_tracks: float | None = None,
              title: str = "", out=None):
    """Time series of several simulations on shared axes, one row per signal.

    Parameters
    ----------
    runs : sequence of SimulationResult
    labels : sequence of str, optional
        Legend labels (default: with/without ADCS, gain and filter).
    signals : sequence of str
        Signal names of the results: ``pes_tracks`` (tracks), ``current_a`` (A),
        ``hda_theta_rad`` (rad) ...
    t_ms : (t0, t1), optional
        Time window, ms.
    ylims : mapping, optional
        ``{signal: (lo, hi)}``.
    band_tracks : float, optional
        Draw a +- band on the track-error row (the settle band).
    title : str
    out : path, optional

    Returns
    -------
    Figure or Path
    """
    names = {"pes_tracks": "track error, tracks", "current_a": "coil current, A",
             "hda_theta_rad": "HDA angle, \u00b5rad", "frame_accel_cmd": "frame accel., m/s$^2$"}
    scale = {"hda_theta_rad": 1e6}
    labels = list(labels) if labels is not None else [_result_label(r) for r in runs]
    with _styled():
        fig, ax = _figure(len(signals), 1, size=(7.5, 2.3 * len(signals) + 0.6), sharex=True)
        for r, sig in enumerate(signals):
            a = ax[r, 0]
            for k, (res, lab) in enumerate(zip(runs, labels, strict=True)):
                t = res.signals["time_s"] * 1e3
                y = np.asarray(res.signals[sig])
                if y.ndim == 2:
                    y = y[:, 0]
                a.plot(t, y * scale.get(sig, 1.0), color=_result_color(res, k), label=lab,
                       lw=1.1)
            if sig == "pes_tracks" and band_tracks:
                a.axhspan(-band_tracks, band_tracks, color="0.6", alpha=0.25, lw=0,
                          label=f"\u00b1{band_tracks:g} track settle band")
            if ylims and sig in ylims:
                a.set_ylim(*ylims[sig])
            a.set_ylabel(names.get(sig, sig))
        if t_ms is not None:
            ax[0, 0].set_xlim(*t_ms)
        ax[-1, 0].set_xlabel("time, ms")
        ax[0, 0].legend(loc="best")
        ax[0, 0].set_title(title)
        return finish(fig, out)


def plot_seeks(pairs: Sequence, *, band_tracks: float = 0.1, error_window_tracks: float = 2.0,
               out=None):
    """Seeks without and with ADCS: track error near the target and coil current.

    Parameters
    ----------
    pairs : sequence of (str, SimulationResult, SimulationResult)
        ``(title, without, with)`` per seek (one column each).
    band_tracks : float
        Settle band drawn on the error, tracks.
    error_window_tracks : float
        The error axis spans +- this many tracks (the approach itself is off scale).
    out : path, optional

    Returns
    -------
    Figure or Path
        Row 1: track error (tracks) with the settle band and the settle times; row 2:
        coil current (A).
    """
    with _styled():
        fig, ax = _figure(2, len(pairs), size=(max(3.7 * len(pairs), 7.0), 5.4), sharex="col")
        for c, (title, *runs) in enumerate(pairs):
            for k, res in enumerate(runs):
                t = res.signals["time_s"] * 1e3
                settle = res.metrics.get("settle_ms")
                lab = _result_label(res) + ("" if settle is None else
                                            f" (settled {settle:.2f} ms)")
                col = _result_color(res, k)
                ax[0, c].plot(t, res.signals["pes_tracks"], color=col, lw=1.1, label=lab)
                ax[1, c].plot(t, res.signals["current_a"], color=col, lw=1.1, label=lab)
                if settle is not None:
                    ax[0, c].axvline(settle, color=col, ls="--", lw=0.9)
            ax[0, c].axhspan(-band_tracks, band_tracks, color="0.6", alpha=0.25, lw=0)
            ax[0, c].set_ylim(-error_window_tracks, error_window_tracks)
            ax[0, c].set_title(title)
            ax[0, c].legend(loc="upper right", fontsize=7)
            ax[1, c].set_xlabel("time, ms")
        ax[0, 0].set_ylabel("track error, tracks")
        ax[1, 0].set_ylabel("coil current, A")
        fig.suptitle(f"Seeks, frame bolted rigidly: track error near the target "
                     f"(\u00b1{band_tracks:g} track band) and coil current")
        return finish(fig, out)


def plot_vibration(runs: Sequence, *, window_ms: float = 50.0, analytic: Mapping | None = None,
                   out=None):
    """Steady-state track error under sinusoidal frame vibration, without and with ADCS.

    Parameters
    ----------
    runs : sequence of SimulationResult
        Vibration runs (same scenario), e.g. L = 0 and L = L_opt.
    window_ms : float
        Show the last ``window_ms`` of the runs (steady state), ms.
    analytic : mapping, optional
        ``{label: amplitude_tracks}`` drawn as dashed +- envelopes.
    out : path, optional

    Returns
    -------
    Figure or Path
    """
    with _styled():
        fig, ax = _figure(2, 1, size=(7.5, 5.0), sharex=True)
        t_end = max(r.signals["time_s"][-1] for r in runs) * 1e3
        for k, res in enumerate(runs):
            t = res.signals["time_s"] * 1e3
            amp = res.metrics.get("pes_amplitude_tracks")
            lab = _result_label(res) + ("" if amp is None else f": amplitude {amp:.3g} tracks")
            ax[0, 0].plot(t, res.signals["pes_tracks"], color=_result_color(res, k), label=lab)
        for i, (lab, amp) in enumerate((analytic or {}).items()):
            for sgn in (1, -1):
                ax[0, 0].axhline(sgn * amp, color="0.3", ls=("--", ":", "-.")[i % 3], lw=0.9,
                                 label=lab if sgn > 0 else None)
        res = runs[0]
        t = res.signals["time_s"] * 1e3
        ax[1, 0].plot(t, res.signals["frame_accel_cmd"][:, 0], color="0.3")
        ax[1, 0].set_ylabel("frame x accel., m/s$^2$")
        ax[0, 0].set_ylabel("track error, tracks")
        ax[1, 0].set_xlabel("time, ms")
        ax[0, 0].set_xlim(t_end - window_ms, t_end)
        # head room for the legend above the steady-state swing
        top = max(float(np.max(np.abs(r.signals["pes_tracks"][
            r.signals["time_s"] * 1e3 >= t_end - window_ms]))) for r in runs)
        top = max([top, *(analytic or {}).values()])
        ax[0, 0].set_ylim(-1.15 * top, 2.3 * top)
        ax[0, 0].legend(loc="upper right", fontsize=7.5, ncols=1)
        opts = res.scenario.options
        ax[0, 0].set_title(f"Track error during {opts.get('freq_hz', '?'):g} Hz frame "
                           f"{opts.get('axis', 'x')} vibration, {opts.get('amp', '?'):g} g "
                           "(steady state)")
        return finish(fig, out)


def plot_windup(res, *, analytic: tuple | None = None, out=None):
    """HDA angle after the idealised bang-bang seek current, per unit torque.

    Parameters
    ----------
    res : SimulationResult
        A ``windup`` scenario run (open-loop current, frame rigid).
    analytic : (time_s, theta_rad_per_n_m), optional
        The analytic model's response to the same torque, per unit torque.
    out : path, optional

    Returns
    -------
    Figure or Path
        Top: HDA angle divided by the peak motor torque ``K_t I`` (rad per N m, i.e.
        the response with the torque constant normalised to 1, as the source plots
        it); bottom: the normalised torque on the arm (the HDA feels its reaction).
    """
    ol = res.scenario.open_loop
    torque = res.config.actuator.torque_constant_n_m_per_a * ol.amp_a
    t = res.signals["time_s"] * 1e3
    with _styled():
        fig, ax = _figure(2, 1, size=(7.5, 5.0), sharex=True,
                          gridspec_kw={"height_ratios": [3, 1]})
        ax[0, 0].plot(t, res.signals["hda_theta_rad"] / torque * 1e3, color=COLORS["with"],
                      label="MuJoCo")
        if analytic is not None:
            ta, tha = analytic
            ax[0, 0].plot(np.asarray(ta) * 1e3, np.asarray(tha) * 1e3, "--",
                          color=COLORS["analytic"], lw=1.1, label="analytic model")
        for x in (ol.start_s, ol.start_s + ol.seek_s / 2, ol.start_s + ol.seek_s):
            ax[0, 0].axvline(x * 1e3, color="0.6", ls=":", lw=0.9)
        ax[0, 0].set_ylabel("HDA angle per unit torque,\nmrad per N m")
        ax[0, 0].legend(loc="upper right")
        ax[0, 0].set_title(f"HDA wind-up after the idealised {ol.seek_s * 1e3:g} ms bang-bang "
                           "seek current\n(torque constant normalised to 1, frame rigid)")
        ax[1, 0].step(t, res.signals["current_a"] / ol.amp_a, where="post", color="0.3")
        ax[1, 0].set_ylabel("torque on arm,\nper unit")
        ax[1, 0].set_xlabel("time, ms")
        return finish(fig, out)


def plot_impact_decay(decays: Sequence[Mapping], *, out=None):
    """Free decay after hammer taps with the identified frequency and damping.

    Parameters
    ----------
    decays : sequence of mapping
        One panel each, with keys ``title``, ``time_s`` (s from the tap), ``signal``,
        ``unit`` (its axis label), ``peak_times_s`` and ``peak_values`` (every positive
        peak found), ``used`` (``(first, last)`` indices of the peaks the estimate
        used), ``fd_hz`` and ``zeta`` (identified damped frequency, Hz, and damping
        ratio) and optionally ``fd_model_hz``, ``zeta_model`` (the model's values).
        The exponential envelope through the first used peak with the identified
        ``zeta`` and ``fd_hz`` is drawn dashed.
    out : path, optional

    Returns
    -------
    Figure or Path
    """
    with _styled():
        fig, ax = _figure(len(decays), 1, size=(7.5, 2.6 * len(decays) + 0.5))
        for r, d in enumerate(decays):
            a = ax[r, 0]
            t = np.asarray(d["time_s"])
            y = np.asarray(d["signal"])
            a.plot(t * 1e3, y, color=COLORS["with"], lw=1.0, label="MuJoCo free decay")
            tp = np.asarray(d.get("peak_times_s", []), float)
            ap = np.asarray(d.get("peak_values", []), float)
            first, last = d.get("used", (0, len(tp) - 1))
            if tp.size:
                a.plot(tp * 1e3, ap, "o", mfc="none", color="0.55", ms=5, label="peaks")
                a.plot(tp[first:last + 1] * 1e3, ap[first:last + 1], "o", color=COLORS["mujoco"],
                       ms=6, label="peaks used (log decrement)")
            fd, zeta = d.get("fd_hz"), d.get("zeta")
            if tp.size and fd is not None and zeta is not None:
                sigma = 2 * np.pi * fd * zeta / math.sqrt(1.0 - zeta * zeta)
                te = t[t >= tp[first]]
                env = ap[first] * np.exp(-sigma * (te - tp[first]))
                a.plot(te * 1e3, env, "--", color="0.3", lw=0.9,
                       label="envelope, identified \u03b6")
            parts = []
            if fd is not None:
                parts.append(f"identified f_d = {fd:.2f} Hz, \u03b6 = {zeta:.3f}")
            if d.get("fd_model_hz") is not None:
                parts.append(f"model {d['fd_model_hz']:.2f} Hz, \u03b6 = {d['zeta_model']:.3f}")
            a.set_title(d.get("title", "") + ("\n" + "; ".join(parts) if parts else ""))
            a.set_ylabel(d.get("unit", "response"))
            a.legend(loc="upper right", fontsize=7.5)
        ax[-1, 0].set_xlabel("time after the tap, ms")
        return finish(fig, out)


def plot_actuator_open_loop(cfg: DriveConfig, freqs_hz=None, *, margins: Mapping | None = None,
                            out=None):
    """Open-loop actuator frequency response 75-2000 Hz, without and with the detent lead.

    Parameters
    ----------
    cfg : DriveConfig
    freqs_hz : array_like of float, optional
        Default 75-2000 Hz, 400 log-spaced points.
    margins : mapping, optional
        :func:`actuator_margins` already computed.
    out : path, optional

    Returns
    -------
    Figure or Path
        Magnitude (log-log) and phase of ``K_p,det P(jw)`` (gain only) and
        ``K_p,det C_det(jw) P(jw)`` with the crossover and phase margin marked.
    """
    f = np.geomspace(75.0, 2000.0, 400) if freqs_hz is None else np.asarray(freqs_hz, float)
    plant, loop = actuator_open_loop_response(cfg, f)
    kp = cfg.servo.detent_gain
    m = dict(margins) if margins is not None else actuator_margins(cfg)
    fc, pm = m["crossover_hz"], m["phase_margin_deg"]
    with _styled():
        fig, ax = _figure(2, 1, size=(7.0, 5.6), sharex=True)
        ax[0, 0].loglog(f, np.abs(kp * plant), color=COLORS["without"],
                        label=f"without lead: K_p P(s), K_p = {kp:g}")
        ax[0, 0].loglog(f, np.abs(loop), color=COLORS["with"],
                        label="with lead: K_p C_det(s) P(s)")
        ax[0, 0].axhline(1.0, color="0.4", lw=0.9)
        ax[0, 0].axvline(fc, color="0.4", ls="--", lw=0.9)
        ax[0, 0].plot([fc], [1.0], "o", color=COLORS["marker"], ms=6,
                      label=f"crossover {fc:.0f} Hz")
        ax[0, 0].set_ylabel("magnitude |G(j\u03c9)|, V/V")
        ax[0, 0].legend(loc="upper right")
        ax[0, 0].set_title("Open-loop actuator response: P(s) = K_amp K_t K_tpd / (I_act s$^2$)")
        ax[1, 0].semilogx(f, np.degrees(np.angle(kp * plant)) % -360, color=COLORS["without"],
                          label="without lead")
        ax[1, 0].semilogx(f, np.degrees(np.angle(loop)), color=COLORS["with"], label="with lead")
        ax[1, 0].axhline(-180.0, color="0.4", lw=0.9)
        ax[1, 0].axvline(fc, color="0.4", ls="--", lw=0.9)
        ax[1, 0].annotate("", xy=(fc, -180.0), xytext=(fc, -180.0 + pm),
                          arrowprops={"arrowstyle": "<->", "color": COLORS["marker"]})
        ax[1, 0].text(fc * 1.05, -180.0 + pm / 2, f"phase margin {pm:.1f}\u00b0",
                      color=COLORS["marker"], va="center")
        ax[1, 0].set_ylabel("phase, deg")
        ax[1, 0].set_xlabel("frequency, Hz")
        ax[1, 0].set_ylim(-200, -100)
        ax[1, 0].legend(loc="lower right")
        return finish(fig, out)


def plot_chain_improvements(result: Mapping, *, title: str | None = None, out=None):
    """ADCS improvement factor per accelerometer-chain configuration and vibration case.

    Parameters
    ----------
    result : mapping
        ``{"cases": [[axis, hz], ...], "rows": {name: [factor per case]}}``, as
        :func:`adcs_mj.studies.sensor_chain.chain_improvements` returns.
    title : str, optional
        The figure's title.
    out : path, optional
        Save the figure there (PNG).

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(result["rows"])
    cases = [h if a == "random" else f"{a} {h:g} Hz" for a, h in result["cases"]]
    vals = np.array([result["rows"][k] for k in names])
    fig, axes = _figure(size=(9.0, 4.2))
    ax = axes[0, 0]
    width = 0.8 / max(1, len(cases))
    y = np.arange(len(names))
    vals = np.array(vals, dtype=float)
    finite = np.isfinite(vals) & (vals > 0)
    top = float(np.max(vals[finite])) if finite.any() else 10.0
    low = float(np.min(vals[finite])) if finite.any() else 1.0
    for j, case in enumerate(cases):
        yj = y + (j - 0.5 * (len(cases) - 1)) * width
        v = np.where(finite[:, j], vals[:, j], top * 2.0)  # unbounded: drawn to the edge
        # bars from 1x (no improvement), not from the axis' edge: a factor below 1 points
        # left of the reference line, and 25x looks 25 times longer than 1x on the log axis
        bars = ax.barh(yj, v - 1.0, left=1.0, height=width, label=case)
        for k in np.flatnonzero(~finite[:, j]):  # no point silently lost off the log axis
            bars[k].set_hatch("//")
            ax.text(top * 2.0, yj[k], " unbounded", va="center", fontsize=7)
    ax.axvline(1.0, color="0.2", lw=1.0, label="1x (no improvement)")
    ax.set_yticks(y, names)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlim(min(low, 1.0) / 1.5, max(top, 1.0) * (4.0 if (~finite).any() else 1.5))
    ax.set_xlabel("improvement factor at L_opt, x (error at L = 0 / error at L_opt; "
                  "bars from 1x)")
    ax.set_title(title or "ADCS with a real accelerometer pair: each term of the sheet alone, "
                 "then all")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(True, axis="x", which="both", alpha=0.3)
    if out is not None:
        save_figure(fig, out)
    return fig


def plot_rack_scaling(result: Mapping, *, out=None):
    """The rack study: victim PES sigma and seeks completed against N and cage stiffness.

    Parameters
    ----------
    result : mapping
        :func:`adcs_mj.studies.rack_study.rack_scaling`'s result.
    out : path, optional
        Save the figure there (PNG).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = _figure(2, 2, size=(9.0, 6.0))
    for col, (key, xs, xlabel) in enumerate((
            ("by_drives", result["drives"], "drives in the rack, N"),
            ("by_cage", result["cage_rotation_hz"],
             "cage rotation mount frequency, Hz (N = 4)"))):
        pts = result[key]
        for name, style in (("without", "o-"), ("with", "s-")):
            label = "without ADCS (L = 0)" if name == "without" else "with ADCS (L = L_opt)"
            sig = [p[name]["victim_pes_sigma_tracks"] for p in pts]
            # a victim alone (N = 1) is exactly on track: no point on a log axis
            keep = [(x, s) for x, s in zip(xs, sig, strict=True) if s]
            if keep:
                axes[0, col].plot(*zip(*keep, strict=True), style, label=label)
            axes[1, col].plot(xs, [p[name]["seeks_completed"] for p in pts], style,
                              label=label)
        axes[0, col].set_yscale("log")
        axes[0, col].set_ylabel("idle victim's PES sigma, tracks")
        axes[1, col].set_ylabel("seeks completed, all drives")
        axes[1, col].set_xlabel(xlabel)
        for r in (0, 1):
            axes[r, col].set_xscale("log", base=2)
            axes[r, col].set_xticks(xs, [f"{x:g}" for x in xs])
            axes[r, col].minorticks_off()
            axes[r, col].grid(True, alpha=0.3)
        axes[0, col].legend(fontsize=8)
    fig.suptitle(f"A rack of drives: idle victim and queued neighbours "
                 f"({result['seek_rate_hz']:g} Hz of seeks up to {result['max_tracks']} "
                 f"tracks, {result['duration_s']:g} s)")
    if out is not None:
        save_figure(fig, out)
    return fig
