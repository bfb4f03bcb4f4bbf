"""The simulator: MuJoCo physics at its timestep, the digital servo at its sample rate.

Per servo sample k (``t_k = k T``, ``T = N h``; see ``docs/timing.md``):

1. read the measurements at ``t_k`` -- track error from the arm hinge, arm velocity, and
   the two accelerometers (MuJoCo computed them inside the last step, i.e. at
   ``t_k - h``: the servo, like a real one, sees the acceleration just before the sample);
2. evaluate the disturbance and the controller;
3. hold the coil current and the frame drive for N physics steps:
   ``mj_step(m, d, nstep=N)``.

The per-sample loop is kept lean (local names, preallocated logs, no allocation)
because it is the hot path: its cost is measured by ``adcs-mj bench``.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.controllers.adcs import resolve_gain as _resolve_gain
from adcs_mj.errors import ScenarioError, SimulationDiverged
from adcs_mj.physics.plant import DrivePlant
from adcs_mj.progress import Progress
from adcs_mj.simulation.results import SimulationResult, compute_metrics
from adcs_mj.simulation.scenarios import Scenario, frame_acceleration

__all__ = ["Simulator", "simulate", "resolve_gain", "OpenLoopController", "DIVERGENCE_PES_TRACKS"]

#: A track error this many tracks beyond the seek length means the loop has lost the
#: track: unstable, or saturated by a disturbance it cannot hold (the coil current is
#: clipped, so an unstable loop shows as a bounded but huge oscillation, not as NaN).
DIVERGENCE_PES_TRACKS = 100.0
#: How many servo samples pass between two divergence checks.
_CHECK_EVERY = 200


def resolve_gain(cfg: DriveConfig, gain) -> float:
    """The ADCS gain L as a number: ``"opt"`` is the drive's ``L_opt``, ``0`` turns ADCS off.

    Accepts the command line's strings too (``"0.0004"``).

    Raises
    ------
    ScenarioError
        If ``gain`` is neither ``"opt"`` nor a finite number >= 0.
    """
    if isinstance(gain, str) and gain != "opt":
        try:
            gain = float(gain)
        except ValueError:
            raise ScenarioError("--gain", gain, "'opt', 0 or a finite number >= 0") from None
    return _resolve_gain(cfg, gain)


class OpenLoopController:
    """Plays a prescribed coil current (the idealised bang-bang seek): no feedback.

    Parameters
    ----------
    current_a : ndarray
        Current for every servo sample, A.
    """

    def __init__(self, current_a: np.ndarray):
        self._current = np.asarray(current_a, dtype=float)
        self._k = 0
        self.mode = -1.0

    def reset(self, *, target_tracks=0.0, n_worlds=None) -> None:
        """Restart the sequence."""
        self._k = 0

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        """The next sample's current, A."""
        i = self._current[self._k]
        self._k += 1
        return float(i)


def _default_controller(cfg: DriveConfig, gain: float, filter: str, seed: int):
    from adcs_mj.controllers.servo import DriveServo

    return DriveServo(cfg, gain=gain, filter=filter, seed=seed)


class Simulator:
    """One drive, one scenario, one controller.

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    scenario : Scenario
        What happens to it.
    gain : float or "opt"
        ADCS gain L (ignored when a ``controller`` is given, except for the record).
    filter : str
        ADCS sensor filter: ``"none"``, ``"lp200"``, ``"lp400"``.
    seed : int
        Seed of every random stream.
    controller : object, optional
        Anything following :class:`adcs_mj.controllers.protocol.Controller`;
        default the drive's servo with ADCS.
    quiet : bool
        No progress on stderr.

    Examples
    --------
    >>> from adcs_mj.config import default_config
    >>> from adcs_mj.simulation import scenarios
    >>> res = Simulator(default_config(), scenarios.seek(400), gain="opt").run()
    >>> res.metrics["arrival_ms"] < 10
    True
    """

    def __init__(self, cfg: DriveConfig, scenario: Scenario, *, gain="opt", filter: str = "none",
                 seed: int = 0, controller=None, quiet: bool = True):
        if scenario.open_loop is not None:
            # let the bang-bang amplitude through the actuator's current limit
            need = scenario.open_loop.amp_a
            if need > cfg.servo.current_limit_a:
                cfg = with_overrides(cfg, {"servo.current_limit_a": need})
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ScenarioError("--seed", seed, "an integer >= 0")
        self.cfg = cfg
        self.scenario = scenario
        self.gain = resolve_gain(cfg, gain)
        self.filter = filter
        self.seed = int(seed)
        self.quiet = quiet
        self.n_samples = int(round(scenario.duration_s * cfg.servo.sample_rate_hz))
        if self.n_samples < 1:
            raise ScenarioError("--duration", scenario.duration_s,
                                f"at least one servo period ({cfg.servo.sample_period_s:g} s)")
        self.plant = DrivePlant(cfg, frame=scenario.frame)
        self.t_s = np.arange(self.n_samples) * cfg.servo.sample_period_s
        if scenario.open_loop is not None:
            self.controller = OpenLoopController(scenario.open_loop.current(self.t_s))
        elif controller is not None:
            self.controller = controller
        else:
            self.controller = _default_controller(cfg, self.gain, filter, self.seed)

    # -- set-up -----------------------------------------------------------------
    def _frame_drive(self) -> np.ndarray | None:
        """Generalised force on the frame joints per sample (n, 3), or None if none moves."""
        if not self.scenario.frame_motion:
            return None
        acc = frame_acceleration(self.scenario, self.t_s)
        # The force that gives the whole assembly (frame + HDA + arm) the commanded
        # acceleration as a rigid body: the frame joints' diagonal of the mass matrix.
        plant = self.plant
        mujoco.mj_forward(plant.model, plant.data)
        full = np.zeros((plant.model.nv, plant.model.nv))
        mujoco.mj_fullM(plant.model, plant.data, full)
        dofs = list(plant.frame_dof_adr)
        return acc * np.diag(full)[dofs][None, :]

    def _impulse_schedule(self) -> dict[int, list]:
        period = self.cfg.servo.sample_period_s
        out: dict[int, list] = {}
        for imp in self.scenario.impulses:
            k = int(math.ceil(imp.time_s / period - 1e-9))
            if not 0 <= k < self.n_samples:
                raise ScenarioError("impulse time", imp.time_s,
                                    f"a time within the run (0 to {self.scenario.duration_s:g} s)")
            out.setdefault(k, []).append(imp)
        return out

    # -- the run ----------------------------------------------------------------
    def run(self) -> SimulationResult:
        """Simulate the scenario and return the recorded signals with their metrics.

        Raises
        ------
        SimulationDiverged
            If the state becomes non-finite or the track error grows without bound, or
            MuJoCo reports a numerical warning.
        """
        wall0 = time.perf_counter()
        plant, cfg, scn = self.plant, self.cfg, self.scenario
        plant.reset()
        drive = self._frame_drive()
        if scn.frame_motion:
            v0 = sum(m.initial_velocity() for m in scn.frame_motion)
            plant.data.qvel[list(plant.frame_dof_adr)] = v0
            mujoco.mj_forward(plant.model, plant.data)
        impulses = self._impulse_schedule()
        ctl = self.controller
        ctl.reset(target_tracks=float(scn.target_tracks))

        m, d = plant.model, plant.data
        n, nstep = self.n_samples, cfg.steps_per_sample
        qpos, qvel, sens, ctrl = d.qpos, d.qvel, d.sensordata, d.ctrl
        # .item() reads Python floats: the controller's arithmetic is 2-3x cheaper on them
        qpos_at, qvel_at, sens_at = qpos.item, qvel.item, sens.item
        ia, iv = plant.arm_qpos_adr, plant.arm_dof_adr
        sa, sb = plant.accel_a_adr, plant.accel_b_adr
        ivcm = plant.vcm_ctrl_adr
        ifr = _as_index(plant.frame_ctrl_adr)
        ktpd = cfg.servo.tracks_per_rad
        target = float(scn.target_tracks)
        update = ctl.update
        step = mujoco.mj_step

        qpos_log = np.empty((n, m.nq))
        qvel_log = np.empty((n, m.nv))
        sens_log = np.empty((n, m.nsensordata))
        cur_log = np.empty(n)
        mode_log = np.empty(n)
        # optional controller telemetry (protocol: a tuple of attribute names)
        tele = [(name, np.empty(n)) for name in getattr(ctl, "telemetry", ())]
        progress = Progress(f"simulate {scn.name}", total=n, quiet=self.quiet, min_interval_s=1.0)
        # open loop, the arm is free to travel: only non-finite states count as divergence
        limit = math.inf if scn.open_loop is not None else DIVERGENCE_PES_TRACKS + abs(target)
        k = 0
        while k < n:
            stop = min(n, k + _CHECK_EVERY)
            while k < stop:
                qpos_log[k] = qpos
                qvel_log[k] = qvel
                sens_log[k] = sens
                if k in impulses:
                    for imp in impulses[k]:
                        plant.apply_hda_impulse(imp.amp, imp.axis, imp.at_m)
                i = update(ktpd * qpos_at(ia) - target, qvel_at(iv), sens_at(sa), sens_at(sb))
                ctrl[ivcm] = i
                if drive is not None:
                    ctrl[ifr] = drive[k]
                cur_log[k] = i
                mode_log[k] = ctl.mode
                for name, log in tele:
                    log[k] = getattr(ctl, name)
                step(m, d, nstep)
                k += 1
            self._check(qpos, qvel, ktpd, target, limit)
            progress.advance(stop - progress.done)
        plant.check_warnings()
        signals = _named_signals(plant, qpos_log, qvel_log, sens_log)
        signals = {"time_s": self.t_s.copy(),
                   "pes_tracks": ktpd * qpos_log[:, ia] - target,
                   "current_a": cur_log, "mode": mode_log, **signals,
                   **{f"ctl_{name}": log for name, log in tele}}
        if drive is not None:
            signals["frame_accel_cmd"] = frame_acceleration(scn, self.t_s)
        else:
            signals["frame_accel_cmd"] = np.zeros((n, 3))
        metrics = compute_metrics(signals, scn)
        return SimulationResult(cfg, scn, self.gain, self.filter, self.seed, signals, metrics,
                                wall_time_s=time.perf_counter() - wall0,
                                controller_name=type(ctl).__name__)

    def _check(self, qpos, qvel, ktpd, target, limit) -> None:
        t = self.plant.data.time
        if not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel))):
            raise SimulationDiverged(t, "the state became non-finite; " + self._likely_cause())
        pes = abs(ktpd * qpos[self.plant.arm_qpos_adr] - target)
        if pes > limit:
            raise SimulationDiverged(
                t, f"the track error reached {pes:.3g} tracks; " + self._likely_cause())
        warn = self.plant.warnings()
        if warn:
            raise SimulationDiverged(t, f"MuJoCo warned {warn}; " + self._likely_cause())

    def _likely_cause(self) -> str:
        from adcs_mj.analytic import stability_limit

        try:
            limit = stability_limit(self.cfg, self.filter)
        except Exception:  # noqa: BLE001 - the diagnosis must not hide the divergence
            limit = None
        if limit is not None and self.gain >= limit:
            return (f"the ADCS gain L = {self.gain:.4g} is above the closed loop's stability "
                    f"limit {limit:.4g} for filter {self.filter!r}")
        return (f"the loop or integration is unstable at timestep "
                f"{self.cfg.simulation.timestep_s:g} s and sample rate "
                f"{self.cfg.servo.sample_rate_hz:g} Hz (try a smaller timestep or a lower gain)")


def _as_index(adrs):
    """A slice for contiguous addresses (cheap to assign to), else a list."""
    adrs = list(adrs)
    if adrs and adrs == list(range(adrs[0], adrs[0] + len(adrs))):
        return slice(adrs[0], adrs[0] + len(adrs))
    return adrs


def _named_signals(plant: DrivePlant, qpos: np.ndarray, qvel: np.ndarray,
                   sens: np.ndarray) -> dict[str, np.ndarray]:
    """Named signals from the raw per-sample logs of qpos, qvel and sensordata."""
    n = len(qpos)
    hx, hy, ht = plant.hda_qpos_adr
    out = {
        "hda_x_m": qpos[:, hx].copy(),
        "hda_y_m": qpos[:, hy].copy(),
        "hda_theta_rad": qpos[:, ht].copy(),
        "arm_angle_rad": qpos[:, plant.arm_qpos_adr].copy(),
        "arm_velocity_rad_s": qvel[:, plant.arm_dof_adr].copy(),
        "accel_a_m_s2": sens[:, plant.accel_a_adr].copy(),
        "accel_b_m_s2": sens[:, plant.accel_b_adr].copy(),
    }
    out["hda_theta_dd_sensed_rad_s2"] = (out["accel_a_m_s2"] - out["accel_b_m_s2"]) \
        / plant.separation_m
    if plant.frame_qpos_adr:
        fq = list(plant.frame_qpos_adr)
        out["frame_x_m"], out["frame_y_m"], out["frame_theta_rad"] = qpos[:, fq].T.copy()
    else:
        out["frame_x_m"] = out["frame_y_m"] = out["frame_theta_rad"] = np.zeros(n)
    a, w = plant.frame_acc_adr, plant.frame_angacc_adr
    out["frame_accel_sensed"] = np.column_stack([sens[:, a], sens[:, a + 1], sens[:, w + 2]])
    out["qpos"] = qpos
    return out


def simulate(cfg: DriveConfig, scenario: Scenario, **kwargs) -> SimulationResult:
    """Shorthand for ``Simulator(cfg, scenario, **kwargs).run()``."""
    return Simulator(cfg, scenario, **kwargs).run()
