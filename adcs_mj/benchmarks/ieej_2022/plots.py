"""The benchmark's figure: head-position spectra per disturbance, sensitivity, case table."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_benchmark", "benchmark_figure"]


def plot_benchmark(results: dict, record: dict, path: Path) -> Path:
    """Write the benchmark's figure (:func:`benchmark_figure`) as a PNG, atomically."""
    import matplotlib.pyplot as plt

    from adcs_mj.simulation.results import atomic_write

    fig = benchmark_figure(results, record)
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)
    return path


def benchmark_figure(results: dict, record: dict):
    """The head-position spectrum per disturbance, the sensitivity, the case table.

    Parameters
    ----------
    results : dict
        ``{case: score_task result}`` with ``spectra`` and ``sensitivity``; the spectra
        of the record's worst case are drawn.
    record : dict
        The run's record (its ``cases``, ``published``, ``worst_case``, ...).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stable = {s["case"]: s for s in record["cases"] if s["stable"]}
    worst = max(stable.values(), key=lambda s: s["three_sigma_percent_track"])["case"] \
        if stable else None
    fig, axes = plt.subplots(1, 3, figsize=(17, 5.2),
                             gridspec_kw={"width_ratios": [1.2, 1.0, 1.0]})
    ax = axes[0]
    if worst is not None:
        sp = results[worst]["spectra"]
        for key, label in (("total", "all disturbances"), ("rv", "rotational vibration"),
                           ("fan", "fan vibration"), ("rro", "run-out")):
            ax.loglog(sp["freq_hz"], np.asarray(sp[key]) * 1e9, label=label,
                      lw=1.4 if key == "total" else 0.9)
        ax.set_xlim(10, sp["freq_hz"][-1])
        ax.legend(fontsize=8)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("head position ASD [nm/sqrt(Hz)]")
    ax.set_title(f"head position per disturbance, case {worst} (worst stable)")
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[1]
    for case, res in results.items():
        if case not in stable:
            continue
        s = res["sensitivity"]
        ax.semilogx(s["freq_hz"], 20 * np.log10(np.asarray(s["S"])), lw=0.9,
                    label=f"case {case}")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|S| [dB]")
    ax.set_title("sensitivity function e / d_RRO (servo samples)")
    ax.grid(True, which="both", alpha=0.3)
    if stable:
        ax.legend(fontsize=7, ncol=3)
    ax = axes[2]
    ax.axis("off")
    published = {p["case"]: p for p in record.get("published", [])}
    rows = []
    def num(value, digits):
        return "-" if value is None else f"{value:.{digits}f}"

    for s in record["cases"]:
        p = published.get(s["case"])
        rows.append([s["case"], num(s["three_sigma_percent_track"], 3),
                     num(p["three_sigma_percent_track"] if p else None, 2),
                     num(s["rv_only_three_sigma_percent_track"], 3),
                     num(s["pzt_stroke_max_nm"], 2),
                     num(p["pzt_stroke_max_nm"] if p else None, 2),
                     "yes" if s["stable"] else "NO"])
    table = ax.table(cellText=rows, colLabels=["case", "3σ %Tp", "published", "RV only",
                                               "|y_pzt| nm", "published", "stable"],
                     loc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.scale(1.0, 1.3)
    ax.set_title(f"engine {record['engine']}, ADCS {record['adcs']}, "
                 f"controller {Path(record['controller']).name}")
    fig.tight_layout()
    return fig
