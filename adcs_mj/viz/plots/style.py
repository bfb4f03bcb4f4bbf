"""What every figure of :mod:`adcs_mj.viz.plots` shares: style, colours, saving.

The style is applied with ``rc_context`` around drawing and saving (never globally), the
figures are :class:`matplotlib.figure.Figure` objects (no ``pyplot``), and a saved PNG
carries no software or date metadata, so the same figure gives the same bytes.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

from matplotlib import rc_context
from matplotlib.figure import Figure

__all__ = ["STYLE", "COLORS", "FILTER_LABELS", "save_figure", "finish"]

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


def _nonempty(name: str, items) -> list:
    """``items`` as a list, or an OptionError naming ``name`` when there is nothing to draw."""
    from adcs_mj.errors import OptionError

    out = list(items)
    if not out:
        raise OptionError(name, out, "at least one item to draw")
    return out


def _filter_label(name: str) -> str:
    return FILTER_LABELS.get(name, str(name))
