"""One comparison of the ADCS compensators: static gains, the decoupled path, a designed
C(z), the analog path (behind a 10 kHz current loop) and the self-calibrating gain, side
by side.

For each variant: the predicted improvement (track error at L = 0 over that with ADCS)
at 20-300 Hz frame x vibration and under ``rv-enterprise`` random rotational vibration
(sampled analytic loop; the analog path's hybrid loop), the digital stability margin
(limit / nominal gain), the 80 Hz improvement with a 10 % sensor-gain error, and the
400-track seek's settle time (MuJoCo; ``None`` for a loop unstable at ``L_opt``).
The adaptive gain has no closed form: its row is MuJoCo's, at 80 Hz. A drive whose
configuration carries a ``C(z)`` gets its own row, "configured C(z)"; the other rows
are their compensators without it.
"""

from __future__ import annotations

import numpy as np

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.controllers.paths.analog import ANALOG_BANDWIDTH_HZ  # noqa: F401 (defined there)

__all__ = ["COMPARE_FREQS_HZ", "compare_compensators"]

#: Frame-vibration frequencies of the comparison, Hz.
COMPARE_FREQS_HZ = (20.0, 40.0, 80.0, 150.0, 300.0)
#: The sensor-gain error of the sensitivity column.
SENSITIVITY_ERROR = 0.10
#: No C(z): the static gain (the rows other than a designed or configured C(z)).
_NO_CZ = {"adcs.compensator_num": [1.0], "adcs.compensator_den": [1.0]}


def _variants(cfg: DriveConfig) -> dict[str, DriveConfig]:
    """The rows: each registered ADCS path's (its ``comparison_rows``, in the registry's
    order), then the drive's own C(z) when it has one."""
    from adcs_mj.analytic.hybrid import digital_config
    from adcs_mj.controllers.paths import path_names, path_strategy

    # every row is its compensator on the drive: a C(z) of cfg's is not under the others
    base = digital_config(cfg, **_NO_CZ)
    out: dict[str, DriveConfig] = {}
    for name in path_names():
        out.update(path_strategy(name).comparison_rows(base))
    if cfg.adcs.has_compensator:  # the drive's own C(z), on its own path and filter
        out[f"configured C(z), {cfg.sensor.filter}"] = digital_config(cfg, path=cfg.adcs.path)
    return out


def compare_compensators(cfg: DriveConfig, *, quick: bool = False, seed: int = 0) -> dict:
    """The comparison table (see the module docstring).

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    quick : bool
        Skip the MuJoCo seeks (their column is then ``None``) and shorten the adaptive run.
    seed : int
        Seed of the MuJoCo runs.

    Returns
    -------
    dict
        ``{"columns": [...], "rows": {variant: [values]}, "cases": [...],
        "improvement_rows": {variant: [factor per frequency]}}``.
    """
    from adcs_mj.analytic import sampled_stability_limit
    from adcs_mj.analytic.design import predicted_improvement
    from adcs_mj.analytic.random_vibration import pes_sigma_prediction
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.random_vibration import PROFILES
    from adcs_mj.simulation.results import steady_amplitude
    from adcs_mj.simulation.simulator import Simulator

    freqs = np.array(COMPARE_FREQS_HZ)
    prof = PROFILES["rv-enterprise"]
    columns = [f"{f:g} Hz" for f in freqs] + [
        "rv-enterprise", "stability margin (limit / L)",
        f"80 Hz with a {SENSITIVITY_ERROR:.0%} sensor error", "400-track settle, ms"]
    rows, impr_rows = {}, {}
    for name, c in _variants(cfg).items():
        filt = c.sensor.filter
        impr = predicted_improvement(c, freqs)
        rv = (pes_sigma_prediction(c, 0.0, filt, prof).sigma_tracks
              / pes_sigma_prediction(c, c.l_opt, filt, prof).sigma_tracks)
        margin = sampled_stability_limit(c, filt) / c.l_opt
        sens = float(predicted_improvement(
            with_overrides(c, {"sensor.gain_error": SENSITIVITY_ERROR}), [80.0])[0])
        settle = None
        if not quick and margin > 1.0:  # a loop unstable at L_opt has no settle to time
            settle = Simulator(c, scenarios.seek(400), gain="opt", seed=seed).run() \
                .metrics["settle_ms"]
        rows[name] = [*map(float, impr), float(rv), float(margin), sens, settle]
        impr_rows[name] = [float(x) for x in impr]
    # the self-calibrating gain, from the sensitivity column's error (MuJoCo, 80 Hz)
    from adcs_mj.analytic.hybrid import digital_config

    err = digital_config(cfg, **{"sensor.gain_error": SENSITIVITY_ERROR,
                                 "sensor.filter": "none", **_NO_CZ})
    duration = 0.4 if quick else 0.6
    scn = scenarios.vibration("x", 80.0, 0.5, duration_s=duration)
    amps = []
    for gain in (0.0, "adaptive"):
        sig = Simulator(err, scn, gain=gain, seed=seed).run().signals
        keep = sig["time_s"] >= duration - 0.1
        amps.append(steady_amplitude(sig["time_s"][keep], sig["pes_tracks"][keep], 80.0))
    adaptive = amps[0] / amps[1]
    rows["adaptive L (MuJoCo)"] = [None, None, adaptive, None, None, None, None, adaptive, None]
    # the IEEJ 2022 benchmark drive's column (its one ADCS path: static L, unfiltered)
    from adcs_mj.studies.ieej_2022 import IEEJ_COLUMN, ieej_rv_reduction

    ieej = ieej_rv_reduction()
    columns.append(IEEJ_COLUMN)
    for name, values in rows.items():
        values.append(ieej.get(name))
    return {"columns": columns, "rows": rows, "improvement_rows": impr_rows,
            "cases": [["x", float(f)] for f in freqs],
            "sensitivity_error": SENSITIVITY_ERROR}
