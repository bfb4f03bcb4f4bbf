"""Plots of a sweep's table (matplotlib, Agg back-end: no display needed).

- ``improvement.png``: distribution of the improvement factor (error without ADCS /
  error with ADCS) over the drives, on a log axis, with the yield thresholds marked;
- ``error_vs_FACTOR.png``: the error with ADCS (and without, where simulated) against
  each swept or varied factor, on a log axis.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from adcs_mj.constants import YIELD_THRESHOLDS

__all__ = ["sweep_plots"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", name)


def sweep_plots(out_dir, spec, table: dict) -> list[Path]:
    """Draw the sweep's plots into ``out_dir``; returns the files written.

    Parameters
    ----------
    out_dir : str or Path
    spec : SweepSpec
        What was swept (factors, metric, whether a reference without ADCS was run).
    table : dict of ndarray
        The sweep's table (as in ``table.npz``).

    Returns
    -------
    list of Path
        ``improvement.png`` (with a reference) and one ``error_vs_FACTOR.png`` per factor.
    """
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    ok = table["status"] == "ok"
    title = spec.label or spec.scenario
    unit = "rad" if spec.metric.endswith("_rad") else "tracks"

    if spec.reference:
        imp = table["improvement"][ok]
        finite = imp[np.isfinite(imp) & (imp > 0)]
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        if finite.size:
            lo, hi = np.log10(finite.min()), np.log10(finite.max())
            if hi - lo < 0.05:
                lo, hi = lo - 0.05, hi + 0.05
            ax.hist(finite, bins=np.logspace(lo, hi, 41), color="tab:blue", alpha=0.8)
            ax.set_xscale("log")
            for t in YIELD_THRESHOLDS:
                if finite.min() / 3 <= t <= finite.max() * 3:
                    share = np.mean(imp >= t)
                    ax.axvline(t, color="tab:red" if t == 5.0 else "0.5", lw=1,
                               ls="-" if t == 5.0 else ":")
                    ax.text(t, ax.get_ylim()[1] * 0.95, f" {t:g}x: {100 * share:.1f} %",
                            rotation=90, va="top", fontsize=8)
        ax.set_xlabel(f"improvement factor ({spec.metric} without / with ADCS)")
        ax.set_ylabel("drives")
        ax.set_title(f"{title}: {int(ok.sum())} drives")
        fig.tight_layout()
        path = out / "improvement.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)

    grid_only = not spec.vary
    for f in spec.factors:
        x = table[f]
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        words = x.dtype.kind in "US"
        if words:
            labels = list(dict.fromkeys(x.tolist()))
            pos = np.array([labels.index(v) for v in x.tolist()], dtype=float)
            ax.set_xticks(range(len(labels)), labels)
        else:
            pos = x.astype(float)
        series = [("error", "with ADCS", "tab:blue")]
        if spec.reference:
            series.append(("error_without", "without ADCS", "tab:orange"))
        for col, label, color in series:
            y = table[col]
            keep = ok & np.isfinite(y) & (y > 0)
            if grid_only and not words:
                order = np.argsort(pos[keep], kind="stable")
                ax.plot(pos[keep][order], y[keep][order], "o-", ms=3, color=color,
                        label=label, lw=0.8)
            else:
                ax.plot(pos[keep], y[keep], "o", ms=2.5, alpha=0.5, color=color,
                        label=label)
        ax.set_yscale("log")
        ax.set_xlabel(f)
        ax.set_ylabel(f"{spec.metric} ({unit})")
        ax.set_title(f"{title}: error versus {f}")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = out / f"error_vs_{_safe(f)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files
