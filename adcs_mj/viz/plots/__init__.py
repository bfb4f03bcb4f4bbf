"""Figures of the analyses of ``docs/analyses.md``, headless (matplotlib Agg).

Every ``plot_*`` function takes a configuration and/or computed data, draws one figure
in the project's style (labelled axes with units, a title, a legend) and returns the
:class:`matplotlib.figure.Figure`, or, given ``out=PATH``, saves it atomically as PNG
and returns the path. Figures are built with :class:`matplotlib.figure.Figure` directly,
never through ``pyplot``: no global state, no display, no GUI back-end.

The figures live by concept, and this module re-exports them all (``adcs_mj.viz.plots``
is the import path users and the report use):

- :mod:`~adcs_mj.viz.plots.style` -- the style, colours, filter names, saving;
- :mod:`~adcs_mj.viz.plots.frequency` -- shaker FRFs, root loci, error surfaces, the
  flexible modes, the actuator's open loop, and the analytic data behind them;
- :mod:`~adcs_mj.viz.plots.time_series` -- runs, seeks, vibration, wind-up, tap decay;
- :mod:`~adcs_mj.viz.plots.summaries` -- a study's summary: improvement factor against
  gain error and per sensor chain, the rack's scaling.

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

from .frequency import (
    actuator_margins,
    actuator_open_loop_response,
    adcs_path_gain,
    error_surface,
    plot_actuator_open_loop,
    plot_error_surface,
    plot_flexible_modes,
    plot_frf,
    plot_root_locus,
)
from .style import (
    COLORS,
    FILTER_LABELS,
    STYLE,
    _figure,  # noqa: F401 (old import path of the figures' helpers)
    _filter_label,  # noqa: F401 (old import path of the figures' helpers)
    _styled,  # noqa: F401 (old import path of the figures' helpers)
    finish,
    save_figure,
)
from .summaries import plot_chain_improvements, plot_gain_error, plot_rack_scaling
from .time_series import plot_impact_decay, plot_runs, plot_seeks, plot_vibration, plot_windup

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
    "plot_chain_improvements",
    "plot_rack_scaling",
]
