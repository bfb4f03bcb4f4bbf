"""Measured against fitted responses, in the project's figure style (matplotlib Agg)."""

from __future__ import annotations

import numpy as np

from adcs_mj.identify.measurements import LOW_COHERENCE, MeasuredFRF
from adcs_mj.viz.plots import COLORS, _figure, _styled, save_figure

__all__ = ["plot_mount_fit", "plot_actuator_fit"]

_LABELS = {"hda_x_dd": "HDA x, (m/s$^2$)", "hda_y_dd": "HDA y, (m/s$^2$)",
           "hda_theta_dd": "HDA $\\ddot\\theta$, (rad/s$^2$)"}
#: The reference's unit per driven axis.
_PER = {"x": "/(m/s$^2$)", "y": "/(m/s$^2$)", "theta": "/(rad/s$^2$)"}


def _phase(h, unwrap):
    return np.degrees(np.unwrap(np.angle(h)) if unwrap else np.angle(h))


def _pair(ax_mag, ax_ph, f, meas, fit, low, label_meas, label_fit, unwrap=False):
    ax_mag.loglog(f, np.abs(meas), ".", ms=2.5, color=COLORS["mujoco"], label=label_meas)
    ax_mag.loglog(f, np.abs(fit), "-", color=COLORS["analytic"], label=label_fit)
    ph_fit = _phase(fit, unwrap)
    # unwrapped: the measured phase on the fitted curve's branch
    ph_meas = ph_fit + np.degrees(np.angle(meas / fit)) if unwrap else _phase(meas, False)
    ax_ph.semilogx(f, ph_meas, ".", ms=2.5, color=COLORS["mujoco"])
    ax_ph.semilogx(f, ph_fit, "-", color=COLORS["analytic"])
    if low is not None and np.any(low):
        ax_mag.loglog(f[low], np.abs(meas[low]), "x", ms=5, color=COLORS["marker"],
                      label=f"coherence < {LOW_COHERENCE:g}")
        ax_ph.semilogx(f[low], ph_meas[low], "x", ms=5, color=COLORS["marker"])
    if not unwrap:
        ax_ph.set_ylim(-185, 185)
        ax_ph.set_yticks([-180, -90, 0, 90, 180])


def plot_mount_fit(measurements: list[MeasuredFRF], fitted: list[np.ndarray], out=None):
    """Magnitude and phase per test and output: measured points, fitted curve.

    Parameters
    ----------
    measurements : list of MeasuredFRF
    fitted : list of ndarray
        The fitted model's response at each test's frequencies, same shapes.
    out : path, optional
        Save as PNG (atomically) and return the path.

    Returns
    -------
    matplotlib.figure.Figure or Path
    """
    ncol = max(len(m.outputs) for m in measurements)
    nrow = 2 * len(measurements)
    with _styled():
        fig, axes = _figure(nrow, ncol, size=(3.7 * ncol + 0.6, 2.3 * nrow + 0.6))
        for i, (m, fit) in enumerate(zip(measurements, fitted, strict=True)):
            for j in range(ncol):
                a_mag, a_ph = axes[2 * i, j], axes[2 * i + 1, j]
                if j >= len(m.outputs):
                    a_mag.set_visible(False)
                    a_ph.set_visible(False)
                    continue
                low = None if m.coherence is None else m.coherence[:, j] < LOW_COHERENCE
                _pair(a_mag, a_ph, m.freqs_hz, m.response[:, j], fit[:, j], low,
                      "measured", "fitted model")
                a_mag.set_title(f"frame {m.axis} to {m.outputs[j]}")
                a_mag.set_ylabel(_LABELS[m.outputs[j]] + _PER[m.axis])
                a_ph.set_ylabel("phase, deg")
                a_ph.set_xlabel("frequency, Hz")
        axes[0, 0].legend(loc="best")
        fig.suptitle("adcs-mj identify: shaker tests, measured and fitted")
    return fig if out is None else save_figure(fig, out)


def plot_actuator_fit(freqs_hz, measured, fitted, diagram=None, out=None):
    """The actuator's head position per coil current: measured points and the modal fit.

    Parameters
    ----------
    freqs_hz : ndarray
    measured, fitted : ndarray of complex
        m per A.
    diagram : list of dict, optional
        The stabilisation diagram (:func:`adcs_mj.identify.actuator.stabilisation`):
        drawn below, the model order against each in-band pole's frequency.
    out : path, optional

    Returns
    -------
    matplotlib.figure.Figure or Path
    """
    rows = 3 if diagram else 2
    with _styled():
        fig, axes = _figure(rows, 1, size=(7.5, 2.6 * rows + 0.4), sharex="col")
        _pair(axes[0, 0], axes[1, 0], freqs_hz, measured, fitted, None, "measured",
              "fitted modal table", unwrap=True)
        axes[0, 0].set_ylabel("head position, m/A")
        axes[1, 0].set_ylabel("phase (unwrapped), deg")
        axes[0, 0].legend(loc="best")
        axes[0, 0].set_title("adcs-mj identify: actuator frequency response and modal fit")
        if diagram:
            ax = axes[2, 0]
            for stable, mk, col, lab in ((False, ".", "#999999", "pole"),
                                         (True, "o", COLORS["with"], "stable pole")):
                pts = [(d["freq_hz"], d["order"]) for d in diagram if d["stable"] == stable]
                if pts:
                    x, y = zip(*pts, strict=True)
                    ax.semilogx(x, y, mk, ms=4 if stable else 3, color=col, ls="none",
                                mfc="none" if stable else col, label=lab)
            ax.set_ylabel("model order, pole pairs")
            ax.legend(loc="lower left")
            ax.set_title("stabilisation diagram (vector fitting)")
        axes[-1, 0].set_xlabel("frequency, Hz")
    return fig if out is None else save_figure(fig, out)
