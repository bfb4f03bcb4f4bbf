"""Figures that summarise a study: improvement factor against gain error, per
accelerometer-chain configuration, and the rack's scaling with N and cage stiffness."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .style import COLORS, _figure, _nonempty, _styled, finish, save_figure

__all__ = ["plot_gain_error", "plot_chain_improvements", "plot_rack_scaling"]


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
    e = np.asarray(_nonempty("errors", errors), float)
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
            ("by_drives", result["drives"], "drives in the rack N, count"),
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
        axes[1, col].set_ylabel("seeks completed by all drives, count")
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
