"""Time-series figures of simulation results: runs, seeks, vibration, wind-up and the
free decay after a tap."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .style import COLORS, _figure, _filter_label, _nonempty, _styled, finish

__all__ = ["plot_runs", "plot_seeks", "plot_vibration", "plot_windup", "plot_impact_decay"]


def _result_label(res) -> str:
    if res.gain == 0:
        return "without ADCS"
    lab = f"with ADCS, L = {res.gain:.4g} V/V"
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
    runs = _nonempty("runs", runs)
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
    pairs = _nonempty("pairs", pairs)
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
    runs = _nonempty("runs", runs)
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
    decays = _nonempty("decays", decays)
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
