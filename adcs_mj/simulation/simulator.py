"""The simulator: MuJoCo physics at its timestep, the digital servo at its sample rate.

Per servo sample k (``t_k = k T``, ``T = N h``; see ``docs/timing.md``):

1. read the measurements at ``t_k`` -- track error from the arm hinge, arm velocity, and
   the two accelerometers (MuJoCo computed them inside the last step, i.e. at
   ``t_k - h``: the servo, like a real one, sees the acceleration just before the sample);
2. evaluate the disturbance and the controller;
3. hold the coil current, the frame drive and the hammer force (a finite-contact tap
   on the HDA) for N physics steps: ``mj_step(m, d, nstep=N)``. An ideal tap (contact 0)
   is a velocity jump applied just before step 2.

The per-sample loop is kept lean (local names, preallocated logs, no allocation)
because it is the hot path: its cost is measured by ``adcs-mj bench``.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.constants import MODE_DETENT, SATURATION_FRACTION
from adcs_mj.controllers.adcs import resolve_gain as _resolve_gain
from adcs_mj.errors import ScenarioError, SimulationDiverged
from adcs_mj.physics.plant import DrivePlant, hammer_direction
from adcs_mj.progress import Progress
from adcs_mj.simulation.results import SimulationResult, compute_metrics
from adcs_mj.simulation.scenarios import Scenario, frame_acceleration

__all__ = [
    "Simulator",
    "simulate",
    "resolve_gain",
    "OpenLoopController",
    "DIVERGENCE_PES_TRACKS",
    "CHECK_EVERY_SAMPLES",
    "run_config",
    "sample_count",
    "frame_drive_forces",
    "set_initial_state",
    "impulse_schedule",
    "impulse_sample",
    "hammer_forces",
    "divergence_limit_tracks",
    "likely_divergence_cause",
    "current_chatter",
    "assemble_signals",
]

#: A track error this many tracks beyond the seek length means the loop has lost the
#: track: unstable, or saturated by a disturbance it cannot hold (the coil current is
#: clipped, so an unstable loop shows as a bounded but huge oscillation, not as NaN).
DIVERGENCE_PES_TRACKS = 100.0
#: How many servo samples pass between two divergence checks.
CHECK_EVERY_SAMPLES = 200
_CHECK_EVERY = CHECK_EVERY_SAMPLES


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


# -- set-up shared with the batched engine (adcs_mj.scale.batch) ----------------------
def run_config(cfg: DriveConfig, scenario: Scenario) -> DriveConfig:
    """The configuration a run uses: an open-loop current may exceed the servo's limit.

    The bang-bang amplitude of :func:`~adcs_mj.simulation.scenarios.windup` is let
    through the actuator by raising ``servo.current_limit_a`` to it.
    """
    if scenario.open_loop is not None:
        need = scenario.open_loop.amp_a
        if need > cfg.servo.current_limit_a:
            return with_overrides(cfg, {"servo.current_limit_a": need})
    return cfg


def sample_count(cfg: DriveConfig, scenario: Scenario) -> int:
    """Number of servo samples of a run, ``round(duration * rate)``.

    Raises
    ------
    ScenarioError
        If the run is shorter than one servo period.
    """
    n = int(round(scenario.duration_s * cfg.servo.sample_rate_hz))
    if n < 1:
        raise ScenarioError("--duration", scenario.duration_s,
                            f"at least one servo period ({cfg.servo.sample_period_s:g} s)")
    return n


def frame_drive_forces(plant: DrivePlant, scenario: Scenario,
                       t_s: np.ndarray) -> np.ndarray | None:
    """Generalised force on the frame joints per sample, shape (n, 3); None if none moves.

    The force that gives the whole assembly (frame + HDA + arm) the commanded
    acceleration as a rigid body: the frame joints' diagonal of the mass matrix at the
    plant's current configuration (call after ``plant.reset()``).
    """
    if not scenario.frame_motion:
        return None
    acc = frame_acceleration(scenario, t_s)
    mujoco.mj_forward(plant.model, plant.data)
    full = np.zeros((plant.model.nv, plant.model.nv))
    mujoco.mj_fullM(plant.model, plant.data, full)
    dofs = list(plant.frame_dof_adr)
    return acc * np.diag(full)[dofs][None, :]


def set_initial_state(plant: DrivePlant, scenario: Scenario,
                      t_s: np.ndarray) -> np.ndarray | None:
    """Reset the plant for a run and return the frame drive (see :func:`frame_drive_forces`).

    The plant goes to its ``rest`` keyframe; a moving frame gets the initial velocity
    that makes a sine a pure sinusoid; ``mj_forward`` makes the sensors valid at t = 0.

    Parameters
    ----------
    plant : DrivePlant
    scenario : Scenario
    t_s : ndarray
        The run's servo sample times, s (for the frame drive).
    """
    plant.reset()
    drive = frame_drive_forces(plant, scenario, t_s)
    if scenario.frame_motion:
        v0 = sum(m.initial_velocity() for m in scenario.frame_motion)
        plant.data.qvel[list(plant.frame_dof_adr)] = v0
        mujoco.mj_forward(plant.model, plant.data)
    return drive


def impulse_sample(cfg: DriveConfig, scenario: Scenario, imp, n_samples: int) -> int:
    """The servo sample a hammer tap starts at: the first at or after its time.

    Raises
    ------
    ScenarioError
        If the tap falls outside the run.
    """
    k = int(math.ceil(imp.time_s / cfg.servo.sample_period_s - 1e-9))
    if not 0 <= k < n_samples:
        raise ScenarioError("impulse time", imp.time_s,
                            f"a time within the run (0 to {scenario.duration_s:g} s)")
    return k


def impulse_schedule(cfg: DriveConfig, scenario: Scenario, n_samples: int) -> dict[int, list]:
    """Ideal hammer impulses (contact 0) by the servo sample they are applied at.

    Finite-contact taps are forces instead: see :func:`hammer_forces`.

    Raises
    ------
    ScenarioError
        If an impulse falls outside the run.
    """
    out: dict[int, list] = {}
    for imp in scenario.impulses:
        k = impulse_sample(cfg, scenario, imp, n_samples)
        if imp.contact_s == 0.0:
            out.setdefault(k, []).append(imp)
    return out


def hammer_forces(cfg: DriveConfig, scenario: Scenario, n_samples: int) -> np.ndarray | None:
    """Controls of the hammer motors per sample, shape (n, 3); None if no finite-contact tap.

    Columns ``hammer_fx`` (N), ``hammer_fy`` (N), ``hammer_tz`` (N m): each tap's held
    half-sine (:meth:`~adcs_mj.simulation.scenarios.HDAImpulse.force_samples`) from its
    sample on, along :func:`~adcs_mj.physics.plant.hammer_direction`; taps add up.

    Raises
    ------
    ScenarioError
        If a contact is shorter than two servo periods (``--contact-ms``), or a tap or
        its contact does not fit in the run.
    """
    taps = [imp for imp in scenario.impulses if imp.contact_s != 0.0]
    if not taps:
        return None
    period = cfg.servo.sample_period_s
    out = np.zeros((n_samples, 3))
    for imp in taps:
        k = impulse_sample(cfg, scenario, imp, n_samples)
        f = imp.force_samples(period)
        if k + len(f) > n_samples:
            raise ScenarioError("--contact-ms", imp.contact_s * 1e3,
                                f"a contact that ends within the run (the tap at "
                                f"{k * period:g} s, run length {scenario.duration_s:g} s)")
        out[k:k + len(f)] += np.outer(f, hammer_direction(imp.axis, imp.at_m))
    return out


def divergence_limit_tracks(scenario: Scenario) -> float:
    """|PES| beyond which a run has lost the track (infinite open loop: the arm travels)."""
    if scenario.open_loop is not None:
        return math.inf
    return DIVERGENCE_PES_TRACKS + abs(float(scenario.target_tracks))


def assemble_signals(plant: DrivePlant, scenario: Scenario, t_s: np.ndarray,
                     qpos_log: np.ndarray, qvel_log: np.ndarray, sens_log: np.ndarray,
                     current_a: np.ndarray, mode: np.ndarray, drive: np.ndarray | None,
                     telemetry: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """The named signals of :class:`SimulationResult` from the raw per-sample logs.

    Parameters
    ----------
    plant : DrivePlant
        The plant the logs come from (its addresses name the columns).
    scenario : Scenario
    t_s : ndarray, shape (n,)
        Sample times, s.
    qpos_log, qvel_log, sens_log : ndarray
        ``qpos``, ``qvel`` and ``sensordata`` at every sample, shapes (n, nq), (n, nv),
        (n, nsensordata).
    current_a, mode : ndarray, shape (n,)
        Commanded coil current (A) and controller mode per sample.
    drive : ndarray or None
        Frame drive forces (only whether the frame was driven matters here).
    telemetry : dict, optional
        Controller telemetry by attribute name, recorded as ``ctl_<name>``.
    """
    ktpd = plant.cfg.servo.tracks_per_rad
    target = float(scenario.target_tracks)
    signals = _named_signals(plant, qpos_log, qvel_log, sens_log)
    signals = {"time_s": t_s.copy(),
               "pes_tracks": ktpd * qpos_log[:, plant.arm_qpos_adr] - target,
               "current_a": current_a, "mode": mode, **signals,
               **{f"ctl_{name}": log for name, log in (telemetry or {}).items()}}
    if drive is not None:
        signals["frame_accel_cmd"] = frame_acceleration(scenario, t_s)
    else:
        signals["frame_accel_cmd"] = np.zeros((len(t_s), 3))
    return signals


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
        cfg = run_config(cfg, scenario)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ScenarioError("--seed", seed, "an integer >= 0")
        self.cfg = cfg
        self.scenario = scenario
        self.gain = resolve_gain(cfg, gain)
        self.filter = filter
        self.seed = int(seed)
        self.quiet = quiet
        self.n_samples = sample_count(cfg, scenario)
        # finite-contact taps, checked before any work (contact length, fit in the run)
        self.hammer = hammer_forces(cfg, scenario, self.n_samples)
        # the hammer motors only when a tap needs them (they cost ~5-10 % per step)
        self.plant = DrivePlant(cfg, frame=scenario.frame, hammer=self.hammer is not None)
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
        return frame_drive_forces(self.plant, self.scenario, self.t_s)

    def _impulse_schedule(self) -> dict[int, list]:
        return impulse_schedule(self.cfg, self.scenario, self.n_samples)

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
        drive = set_initial_state(plant, scn, self.t_s)
        impulses = self._impulse_schedule()
        hammer = self.hammer
        ctl = self.controller
        ctl.reset(target_tracks=float(scn.target_tracks))

        m, d = plant.model, plant.data
        n, nstep = self.n_samples, cfg.steps_per_sample
        nq, nv, ns = m.nq, m.nv, m.nsensordata
        qpos, qvel = d.qpos, d.qvel
        # Memoryviews of MjData's buffers: indexing one yields a Python float (the
        # controller's arithmetic is 2-3x cheaper on floats than on numpy scalars) and
        # slice assignment copies a row without numpy's per-call overhead.
        qmv, vmv = memoryview(qpos), memoryview(qvel)
        smv, cmv = memoryview(d.sensordata), memoryview(d.ctrl)
        ia, iv = plant.arm_qpos_adr, plant.arm_dof_adr
        sa, sb = plant.accel_a_adr, plant.accel_b_adr
        ivcm = plant.vcm_ctrl_adr
        ktpd = cfg.servo.tracks_per_rad
        target = float(scn.target_tracks)
        update = ctl.update
        step = mujoco.mj_step

        # flat logs, one row per sample, written through memoryviews
        qpos_log, qvel_log, sens_log = np.empty(n * nq), np.empty(n * nv), np.empty(n * ns)
        qlog, vlog, slog = memoryview(qpos_log), memoryview(qvel_log), memoryview(sens_log)
        cur_log, mode_log = np.empty(n), np.empty(n)
        ilog, mlog = memoryview(cur_log), memoryview(mode_log)
        if drive is not None:
            f0, nf = plant.frame_ctrl_adr[0], len(plant.frame_ctrl_adr)
            if tuple(plant.frame_ctrl_adr) != tuple(range(f0, f0 + nf)):
                raise RuntimeError("the frame motors' controls must be contiguous")
            dlog = memoryview(np.ascontiguousarray(drive, dtype=float).reshape(-1))
            f1 = f0 + nf
        if hammer is not None:
            h0 = plant.hammer_ctrl_adr[0]
            if tuple(plant.hammer_ctrl_adr) != (h0, h0 + 1, h0 + 2):
                raise RuntimeError("the hammer motors' controls must be contiguous")
            hlog = memoryview(np.ascontiguousarray(hammer, dtype=float).reshape(-1))
            h1 = h0 + 3
        # optional controller telemetry (protocol: a tuple of attribute names)
        tele = [(name, np.empty(n)) for name in getattr(ctl, "telemetry", ())]
        tlog = [(name, memoryview(log)) for name, log in tele]
        progress = Progress(f"simulate {scn.name}", total=n, quiet=self.quiet, min_interval_s=1.0)
        limit = divergence_limit_tracks(scn)
        self._saturated = False
        k = 0
        while k < n:
            stop = min(n, k + _CHECK_EVERY)
            while k < stop:
                qlog[k * nq:(k + 1) * nq] = qmv
                vlog[k * nv:(k + 1) * nv] = vmv
                slog[k * ns:(k + 1) * ns] = smv
                if k in impulses:
                    for imp in impulses[k]:
                        plant.apply_hda_impulse(imp.amp, imp.axis, imp.at_m)
                i = update(ktpd * qmv[ia] - target, vmv[iv], smv[sa], smv[sb])
                cmv[ivcm] = i
                if drive is not None:
                    cmv[f0:f1] = dlog[k * nf:(k + 1) * nf]
                if hammer is not None:
                    cmv[h0:h1] = hlog[k * 3:k * 3 + 3]
                ilog[k] = i
                mlog[k] = ctl.mode
                for name, log in tlog:
                    log[k] = getattr(ctl, name)
                step(m, d, nstep)
                k += 1
            lo = max(0, stop - _CHECK_EVERY)
            # track following at the current limit: the actuator could not hold the track
            self._saturated = self._saturated or bool(np.any(
                (np.abs(cur_log[lo:stop]) >= SATURATION_FRACTION * cfg.servo.current_limit_a)
                & (mode_log[lo:stop] == MODE_DETENT)))
            self._check(qpos, qvel, ktpd, target, limit)
            chatter = current_chatter(cur_log[lo:stop], mode_log[lo:stop],
                                      cfg.servo.current_limit_a)
            if chatter is not None:
                raise SimulationDiverged(d.time, chatter + "; " + self._likely_cause())
            progress.advance(stop - progress.done)
        plant.check_warnings()
        signals = assemble_signals(plant, scn, self.t_s, qpos_log.reshape(n, nq),
                                   qvel_log.reshape(n, nv), sens_log.reshape(n, ns),
                                   cur_log, mode_log, drive, dict(tele))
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
        # the counters are a live view: test them before building the named list (~70 us)
        if self.plant.data.warning.number.any():
            warn = self.plant.warnings()
            raise SimulationDiverged(t, f"MuJoCo warned {warn}; " + self._likely_cause())

    def _likely_cause(self) -> str:
        return likely_divergence_cause(self.cfg, self.gain, self.filter,
                                       saturated=getattr(self, "_saturated", False))


#: Fraction of a check window's track-following samples in which the current flipping
#: sign at its limit means the loop is oscillating at the sample rate.
CHATTER_FRACTION = 0.25


def current_chatter(current_a: np.ndarray, mode: np.ndarray, limit_a: float) -> str | None:
    """Detect an unstable loop that the current limit keeps on track.

    A digital loop that goes unstable through a pole near z = -1 flips the coil current
    between its limits every sample; the clipped current moves the arm only hundredths
    of a track, so the track error alone never shows it.

    Parameters
    ----------
    current_a, mode : ndarray
        Commanded current (A) and controller mode over a window of samples.
    limit_a : float
        Current limit, A.

    Returns
    -------
    str or None
        A description of the chatter, or None if there is none.
    """
    if len(current_a) < 2:
        return None
    detent = mode[1:] == MODE_DETENT
    if not detent.any():
        return None
    at_limit = np.abs(current_a[1:]) >= SATURATION_FRACTION * limit_a
    flips = np.sign(current_a[1:]) != np.sign(current_a[:-1])
    frac = np.count_nonzero(detent & at_limit & flips) / np.count_nonzero(detent)
    if frac < CHATTER_FRACTION:
        return None
    return (f"the coil current flipped between its +-{limit_a:g} A limits in {frac:.0%} of "
            "the track-following samples (an oscillation at the sample rate)")


def likely_divergence_cause(cfg: DriveConfig, gain: float, filter, *,
                            saturated: bool = False) -> str:
    """Why a run probably diverged, in words for :class:`SimulationDiverged`.

    A gain above the digital loop's stability limit; else, if the current sat at its
    limit while track following, a disturbance larger than the actuator can hold;
    else the timestep or sample rate.
    """
    from adcs_mj.analytic import sampled_stability_limit

    try:
        # the digital loop's limit: unfiltered it is ~4x below the continuous one
        limit = sampled_stability_limit(cfg, filter)
    except Exception:  # noqa: BLE001 - the diagnosis must not hide the divergence
        limit = None
    if limit is not None and gain >= limit:
        return (f"the ADCS gain L = {gain:.4g} is above the digital loop's stability "
                f"limit {limit:.4g} for filter {filter!r} at "
                f"{cfg.servo.sample_rate_hz:g} Hz")
    if saturated:
        return (f"the servo saturated at its {cfg.servo.current_limit_a:g} A current limit "
                "while track following: the disturbance is larger than the actuator can "
                "hold (servo.current_limit_a)")
    return (f"the loop or integration is unstable at timestep "
            f"{cfg.simulation.timestep_s:g} s and sample rate "
            f"{cfg.servo.sample_rate_hz:g} Hz (try a smaller timestep or a lower gain)")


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
