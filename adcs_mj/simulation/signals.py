"""The named signals of a run's world, and an adaptive run's metrics.

What :class:`~adcs_mj.simulation.engine.Engine` returns per world is built here from
its logs (see :class:`~adcs_mj.simulation.results.SimulationResult` for the names).
"""

from __future__ import annotations

import numpy as np

from adcs_mj.physics.model import snubber_sensor_adr
from adcs_mj.physics.sensors import angular_acceleration
from adcs_mj.simulation.results import compute_metrics
from adcs_mj.simulation.scenarios import frame_acceleration
from adcs_mj.simulation.stepper import pes_tracks

__all__ = ["SIGNAL_SETS", "METRIC_SIGNALS", "RunSignals", "adaptive_metrics"]

#: What a run records: ``"all"`` (every signal) or ``"metrics"`` (only what
#: :func:`~adcs_mj.simulation.results.compute_metrics` needs).
SIGNAL_SETS = ("all", "metrics")
#: The signals kept with ``signals="metrics"``.
METRIC_SIGNALS = ("time_s", "pes_tracks", "current_a", "mode", "hda_theta_rad")


class RunSignals:
    """The engine's signal assembly (a mixin of :class:`~adcs_mj.simulation.engine.Engine`)."""

    # -- signals ------------------------------------------------------------------
    def _signals(self, j, p, qlog, vlog, slog, alog, blog, cur_log, mode_log, tele):
        """The named signals of world j (see :class:`SimulationResult`)."""
        plant = p.plant
        scn = p.world.scenario
        ktpd = p.cfg.servo.tracks_per_rad
        target = float(scn.target_tracks) if self._tlog is None else self._tlog[:, j].copy()
        q = qlog[:, j]
        out = {"time_s": p.t_s.copy(),
               "pes_tracks": pes_tracks(ktpd, q[:, plant.arm_qpos_adr], target),
               "current_a": cur_log[:, j].copy(), "mode": mode_log[:, j].copy(),
               "hda_theta_rad": q[:, plant.hda_qpos_adr[2]].copy()}
        if self._tlog is not None:
            out["target_tracks"] = target
        if self.signals != "all":
            return out
        v, s = vlog[:, j], slog[:, j]
        hx, hy, _ = plant.hda_qpos_adr
        out.update({
            "hda_x_m": q[:, hx].copy(),
            "hda_y_m": q[:, hy].copy(),
            "arm_angle_rad": q[:, plant.arm_qpos_adr].copy(),
            "arm_velocity_rad_s": v[:, plant.arm_dof_adr].copy(),
            # what the servo saw (delay, gain error, noise), and MuJoCo's own readings
            "accel_a_m_s2": alog[:, j].copy(),
            "accel_b_m_s2": blog[:, j].copy(),
            "accel_a_true_m_s2": s[:, plant.accel_a_adr].copy(),
            "accel_b_true_m_s2": s[:, plant.accel_b_adr].copy(),
            # across each sensing axis, in the plane (what a transverse sensitivity reads)
            "accel_a_perp_m_s2": s[:, plant.accel_a_adr + 1].copy(),
            "accel_b_perp_m_s2": s[:, plant.accel_b_adr + 1].copy(),
        })
        out["hda_theta_dd_sensed_rad_s2"] = angular_acceleration(
            out["accel_a_m_s2"], out["accel_b_m_s2"], plant.separation_m)
        n = len(q)
        if plant.frame_qpos_adr:
            fq = list(plant.frame_qpos_adr)
            out["frame_x_m"], out["frame_y_m"], out["frame_theta_rad"] = q[:, fq].T.copy()
        else:
            out["frame_x_m"] = out["frame_y_m"] = out["frame_theta_rad"] = np.zeros(n)
        a, w = plant.frame_acc_adr, plant.frame_angacc_adr
        out["frame_accel_sensed"] = np.column_stack([s[:, a], s[:, a + 1], s[:, w + 2]])
        snub = snubber_sensor_adr(plant.model)
        if snub is not None:  # the stops' forces (N, N, N m), for the shock metrics
            out["snubber_force"] = s[:, snub].copy()
        out["qpos"] = q.copy()
        own = getattr(self.stepper, "world_signals", None)
        if own is not None:  # a stepper's own signals (the analog path's coil current)
            out.update(own(j))
        for name, log in tele:
            out[f"ctl_{name}"] = log[:, j].copy()
        out["frame_accel_cmd"] = (frame_acceleration(scn, p.t_s) if p.drive is not None
                                  else np.zeros((n, 3)))
        return out



def adaptive_metrics(p, signals: dict, gain_trace: np.ndarray) -> dict:
    """An adaptive run's metrics: the steady ones over its last
    :data:`~adcs_mj.controllers.adaptive.STEADY_WINDOW_S`, then the gain's."""
    from dataclasses import replace

    from adcs_mj.controllers.adaptive import STEADY_WINDOW_S, adaptation_metrics

    scn = p.world.scenario
    if scn.steady_from_s is not None:
        last = max(scn.steady_from_s, scn.duration_s - STEADY_WINDOW_S)
        scn = replace(scn, steady_from_s=last)
    out = compute_metrics(signals, scn)
    out.update(adaptation_metrics(p.t_s, gain_trace, p.cfg, p.gain))
    return out

