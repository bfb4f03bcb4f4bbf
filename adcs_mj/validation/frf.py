"""Stepped-sine frequency responses of the MuJoCo drive: the shaker-table test, simulated.

The supporting frame is ``mounted`` and pushed sinusoidally along one axis, one
frequency at a time, with the coil current held at zero (servo off: open loop). The
input reference is the frame acceleration *as sensed* (``frame_acc``/``frame_angacc``
at the mount centre: the frame's real motion, reaction of the mounts included); the
outputs are the HDA's absolute (inertial) accelerations at the mount centre,
``x_dd``, ``y_dd`` (m/s^2) and ``theta_dd`` (rad/s^2), read by two sensors added to the
model for this test (``framelinacc``/``frameangacc`` on the site ``hda_centre``). The
joints ``hda_*`` are relative to the frame, so their ``qacc`` would miss the frame's own
acceleration; the world-frame sensors do not.

Each frequency is snapped to a whole number ``P`` of physics steps per period, the run
starts from the periodic steady state of MuJoCo's own one-step linearisation (so no
mount transient has to decay: the slowest mode's time constant is about 23 ms), and the
fundamental is taken by a DFT over whole periods. The comparison is with the analytic
``T`` (:func:`adcs_mj.analytic.hda_transfer_matrix`) at the same frequencies.

Open loop, the servo is not needed: the whole run is one :func:`mujoco.rollout.rollout`
call per frequency with the frame force of every physics step precomputed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from adcs_mj.analytic import hda_transfer_matrix
from adcs_mj.analytic.response import check_freqs
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.physics.model import build_spec
from adcs_mj.physics.plant import DrivePlant, linearize

__all__ = [
    "FRF_AXES",
    "FRF_INPUTS",
    "FRF_OUTPUTS",
    "DEFAULT_FRF_FREQS_HZ",
    "START_MODES",
    "FRFResult",
    "snap_frequencies",
    "frame_frf",
]

#: Frame axes that can be driven.
FRF_AXES = ("x", "y", "theta")
#: Input name of each axis (the names of :data:`adcs_mj.analytic.HDA_INPUTS`).
FRF_INPUTS = {"x": "xs_dd", "y": "ys_dd", "theta": "thetas_dd"}
#: Outputs, in the order of every response array: HDA absolute accelerations.
FRF_OUTPUTS = ("x_dd", "y_dd", "theta_dd")
#: Default frequencies: 18 points, logarithmic from 10 to 500 Hz.
DEFAULT_FRF_FREQS_HZ = tuple(float(f) for f in np.geomspace(10.0, 500.0, 18))
#: Outputs added with ``hda.flexible`` enabled: the core's angular acceleration
#: (rad/s^2, sensor on the site ``hda_core_centre``) and the open-loop track error
#: ``K_tpd phi`` (tracks; coil current 0).
FLEX_FRF_OUTPUTS = ("core_theta_dd", "Xe")
#: Frequencies with ``hda.flexible`` enabled: 24 points, logarithmic from 10 to 2500 Hz,
#: plus the flexible modes' neighbourhood (500-600 and 1600-1800 Hz).
FLEX_FRF_FREQS_HZ = tuple(sorted(float(f) for f in np.concatenate([
    np.geomspace(10.0, 2500.0, 24), [520.0, 540.0, 560.0, 1650.0, 1700.0, 1750.0]])))
#: ``"steady"``: start on the periodic steady state; ``"rest"``: start from the keyframe.
START_MODES = ("steady", "rest")

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


@dataclass(frozen=True)
class FRFResult:
    """Stepped-sine frequency response of the MuJoCo drive next to the analytic one.

    Attributes
    ----------
    freqs_hz : ndarray, shape (n,)
        Drive frequencies actually used (snapped, see :func:`snap_frequencies`), Hz.
    input : str
        ``"xs_dd"``, ``"ys_dd"`` or ``"thetas_dd"``.
    outputs : tuple of str
        :data:`FRF_OUTPUTS`, the order of the second axis of the response arrays.
    mujoco : ndarray of complex, shape (n, 3)
        Measured response, output per sensed input: (m/s^2)/(m/s^2) or (rad/s^2)/(m/s^2)
        for a translational input, (m/s^2)/(rad/s^2) or (rad/s^2)/(rad/s^2) for theta.
    analytic : ndarray of complex, shape (n, 3)
        The analytic ``T`` at ``freqs_hz``, same units.
    input_amplitude : ndarray, shape (n,)
        Amplitude of the sensed frame acceleration, m/s^2 or rad/s^2.
    steady_change : ndarray, shape (n, 3)
        ``|H_last - H_first| / |H_first|`` between the first and the last period of
        the window: zero in a true steady state (a start transient would show here).
    steps_per_period : ndarray of int, shape (n,)
        Physics steps per drive period.
    timestep_s : float
        Physics step h, s.
    n_periods : int
        Whole periods in each fit window.
    start : str
        One of :data:`START_MODES`.
    settle_s : float
        Requested simulated time before the window, s (each frequency rounds it up
        to whole periods).
    """

    freqs_hz: np.ndarray
    input: str
    outputs: tuple
    mujoco: np.ndarray
    analytic: np.ndarray
    input_amplitude: np.ndarray
    steady_change: np.ndarray
    steps_per_period: np.ndarray
    timestep_s: float
    n_periods: int
    start: str
    settle_s: float

    @property
    def error_db(self) -> np.ndarray:
        """``20 log10(|H_mujoco| / |T|)`` per frequency and output, dB; shape (n, 3)."""
        return 20.0 * np.log10(np.abs(self.mujoco) / np.abs(self.analytic))

    @property
    def error_deg(self) -> np.ndarray:
        """Phase of ``H_mujoco / T`` in (-180, 180] per frequency and output, degrees."""
        return np.degrees(np.angle(self.mujoco / self.analytic))

    @property
    def max_error_db(self) -> np.ndarray:
        """Largest ``|error_db|`` over frequency for each output, dB; shape (3,)."""
        return np.max(np.abs(self.error_db), axis=0)

    @property
    def max_error_deg(self) -> np.ndarray:
        """Largest ``|error_deg|`` over frequency for each output, degrees; shape (3,)."""
        return np.max(np.abs(self.error_deg), axis=0)


def snap_frequencies(freqs_hz, timestep_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Move each frequency to the nearest one whose period is a whole number of steps.

    Parameters
    ----------
    freqs_hz : array_like of float
        Requested frequencies, Hz, > 0 and at most a quarter of the step rate.
    timestep_s : float
        Physics step h, s.

    Returns
    -------
    freqs_hz : ndarray
        ``1 / (P h)``, Hz. The shift is at most ``1 / (2 P)`` relative (0.25 % at
        500 Hz with h = 10 us).
    steps_per_period : ndarray of int
        ``P``.

    Raises
    ------
    ValueError
        If a frequency is not finite and > 0 or leaves fewer than 4 steps per period.
    """
    freqs = check_freqs(freqs_hz)
    steps = np.rint(1.0 / (freqs * timestep_s)).astype(np.int64)
    if np.any(steps < 4):
        bad = float(freqs[np.argmin(steps)])
        raise ValueError(f"freqs_hz: {bad:g} Hz leaves fewer than 4 physics steps per period "
                         f"at h = {timestep_s:g} s; expected at most {0.25 / timestep_s:g} Hz")
    return 1.0 / (steps * timestep_s), steps


def _frf_model(cfg: DriveConfig) -> mujoco.MjModel:
    """The mounted drive plus world-frame acceleration sensors at the HDA mount centre."""
    spec = build_spec(cfg, frame="mounted", scene=False)
    site = mujoco.mjtObj.mjOBJ_SITE
    spec.add_sensor(name="hda_linacc", type=mujoco.mjtSensor.mjSENS_FRAMELINACC,
                    objtype=site, objname="hda_centre")
    spec.add_sensor(name="hda_angacc", type=mujoco.mjtSensor.mjSENS_FRAMEANGACC,
                    objtype=site, objname="hda_centre")
    if cfg.hda.flexible.enabled:
        spec.add_sensor(name="core_angacc", type=mujoco.mjtSensor.mjSENS_FRAMEANGACC,
                        objtype=site, objname="hda_core_centre")
    return spec.compile()


def _sensor_adr(model: mujoco.MjModel, name: str) -> int:
    return int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)])


def frame_frf(cfg: DriveConfig, freqs_hz=DEFAULT_FRF_FREQS_HZ, *, axis: str = "x",
              amp_si: float = 1.0, n_periods: int = 2, start: str = "steady",
              settle_s: float = 0.0, analytic_cfg: DriveConfig | None = None) -> FRFResult:
    """Stepped-sine FRF from frame acceleration on ``axis`` to the HDA's accelerations.

    Parameters
    ----------
    cfg : DriveConfig
        The drive simulated in MuJoCo (frame mounted, coil current 0).
    freqs_hz : array_like of float
        Frequencies, Hz (snapped, see :func:`snap_frequencies`).
    axis : {"x", "y", "theta"}
        Driven frame axis.
    amp_si : float
        Commanded frame acceleration amplitude, m/s^2 (x, y) or rad/s^2 (theta). The
        frame is pushed with ``M_jj * a`` (``M_jj`` the frame joint's diagonal of the
        mass matrix: the whole assembly as a rigid body); the response is linear, so
        the amplitude only has to keep the motion small.
    n_periods : int
        Whole periods in the fit window (>= 2, so the first and last can be compared).
    start : {"steady", "rest"}
        ``"steady"``: start on the periodic steady state of the discrete-time
        linearisation (:func:`adcs_mj.physics.plant.linearize`) for this drive
        sequence, so the window can begin at once. ``"rest"``: start from the keyframe
        and let the transient decay for ``settle_s``.
    settle_s : float
        Simulated time before the fit window, s (rounded up to whole periods).
    analytic_cfg : DriveConfig, optional
        Drive of the analytic reference (default ``cfg``; another one to show that a
        mismatch is detected).

    Returns
    -------
    FRFResult

    Raises
    ------
    ScenarioError
        If ``axis``, ``start``, ``amp_si``, ``n_periods`` or ``settle_s`` is invalid.

    Notes
    -----
    The frame force is held for each physics step (``ctrl`` is piecewise constant),
    and MuJoCo evaluates the sensors at the start of the step, so the sensed input
    ``u_k`` is the value held over ``[t_k, t_k + h)``. The fundamental of that staircase
    is the samples' phasor times

    .. math::

        \\operatorname{sinc}(\\omega h / 2)\\, e^{-j \\omega h / 2},

    a half-step delay (0.9 degrees at 500 Hz with h = 10 us). The outputs have no
    direct feedthrough from the frame force (the HDA's inertial acceleration comes from
    the mount forces alone), so the response is ``Y / (U sinc e^{-j w h/2})``.
    """
    if axis not in FRF_AXES:
        raise ScenarioError("axis", axis, f"one of {list(FRF_AXES)}")
    if start not in START_MODES:
        raise ScenarioError("start", start, f"one of {list(START_MODES)}")
    if not (isinstance(amp_si, (int, float)) and math.isfinite(amp_si) and amp_si > 0):
        raise ScenarioError("amp_si", amp_si, "a finite frame acceleration > 0")
    if isinstance(n_periods, bool) or not isinstance(n_periods, (int, np.integer)) \
            or n_periods < 2:
        raise ScenarioError("n_periods", n_periods, "an integer >= 2")
    if not (isinstance(settle_s, (int, float)) and math.isfinite(settle_s) and settle_s >= 0):
        raise ScenarioError("settle_s", settle_s, "a finite time >= 0 s")

    model = _frf_model(cfg)
    plant = DrivePlant.from_model(model, cfg)
    h = float(model.opt.timestep)
    freqs, steps = snap_frequencies(freqs_hz, h)
    j_axis = FRF_AXES.index(axis)
    dof = plant.frame_dof_adr[j_axis]
    ctrl_j = plant.frame_ctrl_adr[j_axis]
    full_m = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, plant.data, full_m)
    force_amp = float(full_m[dof, dof]) * amp_si

    lin = linearize(plant) if start == "steady" else None
    data = mujoco.MjData(model)
    nstate = mujoco.mj_stateSize(model, _STATE)
    if axis == "theta":
        in_adr = plant.frame_angacc_adr + 2
    else:
        in_adr = plant.frame_acc_adr + j_axis
    lin_adr, ang_adr = _sensor_adr(model, "hda_linacc"), _sensor_adr(model, "hda_angacc")
    out_adr = [lin_adr, lin_adr + 1, ang_adr + 2]
    flexible = cfg.hda.flexible.enabled
    outputs = FRF_OUTPUTS + (FLEX_FRF_OUTPUTS if flexible else ())
    scale = np.ones(len(outputs))
    if flexible:
        out_adr += [_sensor_adr(model, "core_angacc") + 2, plant.arm_angle_sensor_adr]
        scale[-1] = cfg.servo.tracks_per_rad
    nout = len(outputs)

    resp = np.empty((len(freqs), nout), complex)
    amp_in = np.empty(len(freqs))
    change = np.empty((len(freqs), nout))
    for i, (f, p) in enumerate(zip(freqs, steps, strict=True)):
        w = 2.0 * np.pi * f
        n_settle = int(math.ceil(settle_s / (p * h) - 1e-9)) * p
        n = n_settle + n_periods * p
        k = np.arange(n)
        mujoco.mj_resetDataKeyframe(model, data, plant.rest_key_id)
        if lin is not None:
            # x_{k+1} = A x_k + B u_k with u_k = Re(U e^{j w k h}), U = -j F (a sine):
            # the periodic solution is x_k = Re(X e^{j w k h}), X = (e^{j w h} I - A)^-1 B U.
            u = np.zeros(model.nu, complex)
            u[ctrl_j] = -1j * force_amp
            x = np.linalg.solve(np.exp(1j * w * h) * np.eye(lin.A.shape[0]) - lin.A, lin.B @ u)
            data.qpos[:] = plant.data.qpos + x.real[:model.nv]
            data.qvel[:] = x.real[model.nv:]
        state0 = np.empty(nstate)
        mujoco.mj_getState(model, data, state0, _STATE)
        ctrl = np.zeros((1, n, model.nu))
        ctrl[0, :, ctrl_j] = force_amp * np.sin(w * k * h)
        _, sens = rollout.rollout(model, data, state0[None], ctrl)
        sens = sens[0, n_settle:]
        kw = np.arange(n_periods * p)
        basis = np.exp(-1j * w * kw * h) * (2.0 / len(kw))
        # Phasors relative to t = n_settle h: only ratios are used.
        U = sens[:, in_adr] @ basis
        Y = sens[:, out_adr].T @ basis
        zoh = np.sinc(w * h / (2.0 * np.pi)) * np.exp(-0.5j * w * h)
        resp[i] = scale * Y / (U * zoh)
        amp_in[i] = abs(U)
        # first and last period, each referred to its own start
        b1 = basis[:p] * n_periods
        first = (sens[:p, out_adr].T @ b1) / (sens[:p, in_adr] @ b1)
        last = (sens[-p:, out_adr].T @ b1) / (sens[-p:, in_adr] @ b1)
        change[i] = np.abs(last - first) / np.abs(first)

    ref = cfg if analytic_cfg is None else analytic_cfg
    col = ("xs_dd", "ys_dd", "thetas_dd").index(FRF_INPUTS[axis])
    acc = outputs[:4] if flexible else outputs
    analytic = hda_transfer_matrix(ref, freqs, outputs=acc)[:, :, col]
    if flexible:
        # open loop (coil current 0): the track error of the HDA + arm plant
        from adcs_mj.analytic import PLANT_OUTPUTS, freqresp, plant_matrices

        pm = plant_matrices(ref)
        ixe = PLANT_OUTPUTS.index("Xe")
        xe = freqresp(pm.A, pm.Bd[:, col:col + 1], pm.C[ixe:ixe + 1],
                      pm.Dd[ixe:ixe + 1, col:col + 1], 2j * np.pi * freqs)[:, 0, 0]
        analytic = np.column_stack([analytic, xe])
    return FRFResult(freqs_hz=freqs, input=FRF_INPUTS[axis], outputs=outputs,
                     mujoco=resp, analytic=analytic, input_amplitude=amp_in,
                     steady_change=change, steps_per_period=steps, timestep_s=h,
                     n_periods=int(n_periods), start=start, settle_s=float(settle_s))
