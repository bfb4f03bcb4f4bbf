"""Frequency-domain figures: shaker FRFs, root loci, error surfaces, the flexible modes
and the actuator's open loop, with the analytic data behind them."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.colors import LogNorm
from scipy.optimize import brentq

from adcs_mj.config import DriveConfig, require_config

from .style import COLORS, _figure, _filter_label, _styled, finish

__all__ = ["actuator_open_loop_response", "actuator_margins", "error_surface", "adcs_path_gain",
           "plot_frf", "plot_root_locus", "plot_error_surface", "plot_flexible_modes",
           "plot_actuator_open_loop"]

_OUTPUT_LABELS = {
    "x_dd": ("HDA x acceleration", "(m/s$^2$)/(m/s$^2$)"),
    "y_dd": ("HDA y acceleration", "(m/s$^2$)/(m/s$^2$)"),
    "theta_dd": ("HDA angular acceleration", "(rad/s$^2$)/(m/s$^2$)"),
}
_INPUT_LABELS = {"xs_dd": "frame x acceleration", "ys_dd": "frame y acceleration",
                 "thetas_dd": "frame angular acceleration", "Fx": "force Fx on the HDA",
                 "Fy": "force Fy on the HDA", "tau": "torque on the HDA"}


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
    cfg = require_config("cfg", cfg)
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
    cfg = require_config("cfg", cfg)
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
    cfg = require_config("cfg", cfg)
    from adcs_mj.analytic import track_error_response

    return np.array([np.abs(track_error_response(cfg, float(g), filter, freqs_hz, input))
                     for g in np.atleast_1d(gains)])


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
    cfg = require_config("cfg", cfg)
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
    cfg = require_config("cfg", cfg)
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
                       mew=1.4, zorder=4, label=f"L = L_opt = {lopt:.4g} V/V")
                if pl is not None:
                    crit = pl[np.argsort(np.abs(pl.real))[:2]]
                    a.plot(crit.real, crit.imag, "*", color="#f1c40f", mec="k", ms=11,
                           zorder=5, label=f"stability limit L = {lim:.4g} V/V")
                a.axvline(0.0, color="0.3", lw=0.9)
                a.set_xlabel("Re(s), rad/s")
                a.set_ylabel("Im(s), rad/s")
            ax[1, c].set_xlim(zoom[0], zoom[1])
            ax[1, c].set_ylim(0.0, zoom[2])
            ratio = f" = {lim / lopt:.1f} L_opt" if math.isfinite(lim) else ""
            ax[0, c].set_title(f"{_filter_label(name)}, stability limit\nL = {lim:.4g} V/V{ratio}")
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
    cfg = require_config("cfg", cfg)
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
                      label=f"L_opt = {cfg.l_opt:.4g} V/V")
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
    cfg = require_config("cfg", cfg)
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
    rigid = require_config("rigid", rigid)
    flexible = require_config("flexible", flexible)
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
        b.set_ylabel("|ADCS path gain| at L_opt, A/A")
        b.set_title("Coil current -> accelerometers -> filter -> coil current")
        for ax_ in (a, b):
            for m in flex_modes:
                ax_.axvline(m.damped_freq_hz, color="0.8", lw=0.8, zorder=0)
            ax_.legend(loc="lower left" if ax_ is b else "upper right", fontsize=8)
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
    cfg = require_config("cfg", cfg)
    f = np.geomspace(75.0, 2000.0, 400) if freqs_hz is None else np.asarray(freqs_hz, float)
    plant, loop = actuator_open_loop_response(cfg, f)
    kp = cfg.servo.detent_gain
    m = dict(margins) if margins is not None else actuator_margins(cfg)
    fc, pm = m["crossover_hz"], m["phase_margin_deg"]
    with _styled():
        fig, ax = _figure(2, 1, size=(7.0, 5.6), sharex=True)
        ax[0, 0].loglog(f, np.abs(kp * plant), color=COLORS["without"],
                        label=f"without lead: K_p P(s), K_p = {kp:g} V/track")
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
