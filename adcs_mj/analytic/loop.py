"""The detent-mode closed loop with ADCS, in continuous time.

The plant is the 12-state HDA of :mod:`adcs_mj.analytic.hda` plus the rigid, balanced
arm (state: its angle ``phi`` relative to the HDA); the controller is the detent lead on the track
error and the ADCS path on the (optionally low-pass filtered) HDA angular
acceleration:

.. math::

    I_{act} \\ddot\\theta_{act} = \\tau_m, \\qquad \\tau_m = K_t K_{amp} u, \\qquad
    X_e = K_{tpd} (\\theta_{act} - \\theta_{hda}),

    u = L Q (1 + e_Q) F(s) \\ddot\\theta_{hda} - K_{p,det} C_{det}(s) X_e,

and the HDA feels ``-tau_m`` on top of the disturbance torque ``tau``. Without a
filter the ADCS path is an algebraic loop (``theta_hda_dd`` depends on ``tau_m``
through the HDA's feedthrough ``(M^-1)_33``); it is solved exactly in state space.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from numbers import Real

import control
import numpy as np
from scipy import signal

from adcs_mj import config_sections, config_servo
from adcs_mj.analytic.hda import (
    FRAME_STATE_SLICE,
    HDA_INPUTS,
    HDA_OUTPUTS,
    HDA_STATES,
    hda_matrices,
)
from adcs_mj.analytic.response import check_freqs, freqresp
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.filter_value import FILTER_NAMES, Filter

__all__ = [
    "coil_coupling",
    "LOOP_INPUTS",
    "LOOP_OUTPUTS",
    "PLANT_OUTPUTS",
    "LoopPlant",
    "plant_matrices",
    "SensorFilter",
    "resolve_filter",
    "sensor_filter",
    "closed_loop",
    "closed_loop_matrices",
    "track_error_response",
]

#: Disturbance inputs of the closed loop (those of the HDA model).
LOOP_INPUTS = HDA_INPUTS
#: Outputs of the closed loop: track error (tracks), coil current (A), HDA angular
#: acceleration (rad/s^2), HDA and arm absolute angles (rad), HDA accelerations (m/s^2).
LOOP_OUTPUTS = ("Xe", "current", "theta_hda_dd", "theta_hda", "theta_act", "x_dd", "y_dd")

#: Outputs of :func:`plant_matrices`, in order; the first two feed the controller.
PLANT_OUTPUTS = ("theta_hda_dd", "Xe", "theta_hda", "theta_act", "x_dd", "y_dd")


@dataclass(frozen=True)
class SensorFilter:
    """A SISO sensor filter ``F(s)`` in both forms the loops need.

    Attributes
    ----------
    label : str
        ``"none"``, ``"lp200"``, ``"lp400"``, ``"lp<corner>hz"`` or ``"user"``.
    num, den : tuple of float
        ``F(s) = num(s)/den(s)``, descending powers of s (rad/s).
    A, B, C, D : ndarray
        A continuous state-space realisation (``A`` is 0x0 for ``"none"``).
    """

    label: str
    num: tuple
    den: tuple
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @property
    def nstates(self) -> int:
        """Number of filter states."""
        return self.A.shape[0]


def _lowpass(corner_hz: float, zeta: float, label: str) -> SensorFilter:
    wc = 2.0 * math.pi * corner_hz
    # States [y, dy/dt / wc]: both of the input's scale, better balanced than the
    # companion form.
    A = np.array([[0.0, wc], [-wc, -2.0 * zeta * wc]])
    B = np.array([[0.0], [wc]])
    C = np.array([[1.0, 0.0]])
    D = np.zeros((1, 1))
    return SensorFilter(label, (wc * wc,), (1.0, 2.0 * zeta * wc, wc * wc), A, B, C, D)


def resolve_filter(filter, *, damping_ratio: float = 0.7) -> SensorFilter:
    """Turn a filter specification into a :class:`SensorFilter`.

    Parameters
    ----------
    filter : str, float, control.StateSpace or control.TransferFunction
        ``"none"`` (unity), ``"lp200"`` / ``"lp400"`` (two-pole low-pass at 200 / 400 Hz),
        a corner frequency in Hz (> 0) for the same two-pole low-pass, or a continuous
        SISO system given by the user (used as is; unity DC gain is advised).
    damping_ratio : float
        Damping ratio ``zeta`` of the two-pole low-pass
        ``wc^2 / (s^2 + 2 zeta wc s + wc^2)``; ``cfg.sensor.filter_damping_ratio``.

    Returns
    -------
    SensorFilter

    Raises
    ------
    ScenarioError
        Naming ``filter`` and what is allowed.
    """
    if isinstance(filter, SensorFilter):
        return filter
    if isinstance(filter, (str, Real)) and not isinstance(filter, bool):
        f = Filter.resolve(None, filter, continuous=True)
        if f.corners is None:
            z1 = np.zeros((0, 0))
            return SensorFilter("none", (1.0,), (1.0,), z1, np.zeros((0, 1)), np.zeros((1, 0)),
                                np.ones((1, 1)))
        return _lowpass(f.corners, damping_ratio,
                        filter if f.kind == "name" else f"lp{f.corners:g}hz")
    if isinstance(filter, (control.StateSpace, control.TransferFunction)):
        if filter.ninputs != 1 or filter.noutputs != 1 or not filter.isctime():
            raise ScenarioError("filter", filter, "a continuous-time SISO system")
        if isinstance(filter, control.TransferFunction):
            num = np.trim_zeros(np.asarray(filter.num[0][0], dtype=float), "f")
            den = np.trim_zeros(np.asarray(filter.den[0][0], dtype=float), "f")
            if num.size == 0:
                num = np.zeros(1)
            if len(num) > len(den):
                raise ScenarioError("filter", filter, "a proper transfer function")
            A, B, C, D = signal.tf2ss(num, den)
        else:
            A, B, C, D = (np.asarray(x, dtype=float) for x in (filter.A, filter.B, filter.C,
                                                                  filter.D))
            num, den = signal.ss2tf(A, B, C, D) if A.size else (D[0], np.ones(1))
            num = np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f")
            num = num if num.size else np.zeros(1)
        A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C, D))
        n = A.shape[0] if A.size else 0
        A, B, C = A.reshape(n, n), B.reshape(n, 1), C.reshape(1, n)
        return SensorFilter("user", tuple(map(float, num)), tuple(map(float, den)), A, B, C,
                            D.reshape(1, 1))
    raise ScenarioError("filter", filter, f"one of {list(FILTER_NAMES)}, a corner frequency "
                        "in Hz, or a continuous SISO control.StateSpace/TransferFunction")


def sensor_filter(filter, *, damping_ratio: float = 0.7) -> control.StateSpace:
    """The sensor filter as a named SISO ``control.StateSpace``.

    Parameters
    ----------
    filter : str, float, control.StateSpace or control.TransferFunction
        See :func:`resolve_filter`.
    damping_ratio : float
        Damping ratio of the named two-pole low-passes (0.7 in the source).

    Returns
    -------
    control.StateSpace
        Input ``theta_dd_meas`` (rad/s^2), output ``theta_dd_filt`` (rad/s^2).

    Examples
    --------
    >>> import numpy as np
    >>> F = sensor_filter("lp200")
    >>> round(abs(complex(F(2j * np.pi * 200.0))), 12)  # |F| = 1 / (2 zeta) at the corner
    0.714285714286
    """
    f = resolve_filter(filter, damping_ratio=damping_ratio)
    return control.ss(f.A, f.B, f.C, f.D, inputs=["theta_dd_meas"], outputs=["theta_dd_filt"],
                      states=[f"filt_{i + 1}" for i in range(f.nstates)],
                      name=f"sensor_filter_{f.label}")


@dataclass(frozen=True)
class LoopPlant:
    """HDA + arm with the coil current as input (see :func:`plant_matrices`).

    Attributes
    ----------
    A, Bd, Bu : ndarray
        Dynamics, disturbance input map (6 columns, :data:`LOOP_INPUTS`), coil-current
        input map (1 column, A).
    C, Dd, Du : ndarray
        Output map and feedthroughs for :data:`PLANT_OUTPUTS`.
    states : tuple of str
        State names.
    sensed_is_reference : bool
        The accelerometers sit on the body the arm hinges on (always for the rigid
        HDA): then ``L = L_opt`` cancels the disturbance exactly and the loop builder
        writes that cancellation without rounding residue.
    """

    A: np.ndarray
    Bd: np.ndarray
    Bu: np.ndarray
    C: np.ndarray
    Dd: np.ndarray
    Du: np.ndarray
    states: tuple
    sensed_is_reference: bool = True


def plant_matrices(cfg: DriveConfig) -> LoopPlant:
    """HDA (12 states) plus arm (``phi``, ``phi_d``) with the coil current as input.

    The arm's state is its angle relative to the HDA, ``phi = theta_act - theta_hda``
    (the hinge angle the simulator reads; ``Xe = K_tpd phi``), so the track error is a
    state, not a difference of two large absolute angles:

    .. math:: \\ddot\\phi = K_t i / I_{act} - \\ddot\\theta_{hda}

    Parameters
    ----------
    cfg : DriveConfig

    Returns
    -------
    LoopPlant
        ``A`` (14, 14); ``Bd`` (14, 6) for the disturbances; ``Bu`` (14, 1) for the coil
        current (A); ``C``, ``Dd``, ``Du`` for the outputs ``theta_hda_dd`` (rad/s^2),
        ``Xe`` (tracks), ``theta_hda``, ``theta_act`` (rad), ``x_dd``, ``y_dd`` (m/s^2).
        With ``hda.flexible`` enabled: 20 states (the 18 of the flexible HDA, then
        ``phi``, ``phi_d``; see :func:`_flexible_plant`).
    """
    config_sections.refuse_sections(cfg, "the analytic loop")  # issue 18's: not modelled
    if cfg.hda.flexible.enabled:
        return _flexible_plant(cfg)
    Ah, Bh, Ch, Dh = hda_matrices(cfg)
    kt = cfg.actuator.torque_constant_n_m_per_a
    iact = cfg.actuator.inertia_kg_m2
    ktpd = cfg.servo.tracks_per_rad
    tau = HDA_INPUTS.index("tau")
    row = {name: HDA_OUTPUTS.index(name) for name in ("theta_dd", "x_dd", "y_dd")}
    th = HDA_STATES.index("theta")
    c_thdd, d_thdd = Ch[row["theta_dd"]], Dh[row["theta_dd"]]
    A = np.zeros((14, 14))
    A[:12, :12] = Ah
    A[12, 13] = 1.0
    A[13, :12] = -c_thdd
    Bd = np.vstack([Bh, np.zeros((1, 6)), -d_thdd[None, :]])
    # The motor torque K_t i drives the arm; its reaction -K_t i acts on the HDA.
    Bu = np.concatenate([-kt * Bh[:, tau], [0.0, kt / iact + kt * d_thdd[tau]]])[:, None]
    C = np.zeros((len(PLANT_OUTPUTS), 14))
    Dd = np.zeros((len(PLANT_OUTPUTS), 6))
    Du = np.zeros((len(PLANT_OUTPUTS), 1))
    for name, src in (("theta_hda_dd", "theta_dd"), ("x_dd", "x_dd"), ("y_dd", "y_dd")):
        i = PLANT_OUTPUTS.index(name)
        C[i, :12] = Ch[row[src]]
        Dd[i] = Dh[row[src]]
        Du[i, 0] = -kt * Dh[row[src], tau]
    C[PLANT_OUTPUTS.index("Xe"), 12] = ktpd
    C[PLANT_OUTPUTS.index("theta_hda"), th] = 1.0
    C[PLANT_OUTPUTS.index("theta_act"), [th, 12]] = 1.0
    return LoopPlant(A, Bd, Bu, C, Dd, Du, HDA_STATES + ("phi", "phi_d"))


@functools.lru_cache(maxsize=1024)
def coil_coupling(cfg: DriveConfig) -> float:
    """How much HDA angular acceleration one ampere of coil current makes, rad/s^2 per A.

    The reaction ``-K_t i`` on the HDA through its inverse mass matrix: ``-D`` of the
    plant from the coil current to ``theta_hda_dd`` (the feedthrough that makes the
    unfiltered ADCS path an algebraic loop, and the digital one a parasitic loop).
    Positive: a positive current decelerates the HDA.

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> round(coil_coupling(DriveConfig()), 3)
    320.186
    """
    p = plant_matrices(cfg)
    return float(-p.Du[PLANT_OUTPUTS.index("theta_hda_dd"), 0])


def _flexible_plant(cfg: DriveConfig) -> LoopPlant:
    """:func:`plant_matrices` for the flexible HDA (``hda.flexible.enabled``).

    The arm hinges on the core or the base (``hda.flexible.carries``), so the motor's
    reaction ``-K_t i`` acts on that body and ``phi_dd = K_t i / I_act - theta_dd`` of
    that body; ``theta_hda_dd`` is the angular acceleration of the body the
    accelerometers sit on (the other one). ``theta_hda`` is the base's angle,
    ``theta_act = theta_arm_body + phi`` the arm's absolute angle; ``x_dd``, ``y_dd`` the
    base's at the mount centre.
    """
    from adcs_mj.analytic.hda import _flexible_system, hda_output_names, hda_state_names

    Ah, Bh, Ch, Dh = _flexible_system(cfg)
    names = hda_output_names(cfg)
    on_core = cfg.hda.flexible.carries == "arm"
    arm_row = names.index("core_theta_dd" if on_core else "theta_dd")
    sens_row = names.index("theta_dd" if on_core else "core_theta_dd")
    tau = 6 if on_core else HDA_INPUTS.index("tau")   # column 6: torque on the core
    kt = cfg.actuator.torque_constant_n_m_per_a
    iact = cfg.actuator.inertia_kg_m2
    n = Ah.shape[0]
    ip = n                                             # phi; phi_d = ip + 1
    A = np.zeros((n + 2, n + 2))
    A[:n, :n] = Ah
    A[ip, ip + 1] = 1.0
    A[ip + 1, :n] = -Ch[arm_row]
    Bd = np.vstack([Bh[:, :6], np.zeros((1, 6)), -Dh[arm_row, :6][None, :]])
    Bu = np.concatenate([-kt * Bh[:, tau], [0.0, kt / iact + kt * Dh[arm_row, tau]]])[:, None]
    C = np.zeros((len(PLANT_OUTPUTS), n + 2))
    Dd = np.zeros((len(PLANT_OUTPUTS), 6))
    Du = np.zeros((len(PLANT_OUTPUTS), 1))
    for name, row in (("theta_hda_dd", sens_row), ("x_dd", names.index("x_dd")),
                      ("y_dd", names.index("y_dd"))):
        i = PLANT_OUTPUTS.index(name)
        C[i, :n] = Ch[row]
        Dd[i] = Dh[row, :6]
        Du[i, 0] = -kt * Dh[row, tau]
    states = hda_state_names(cfg)
    th = states.index("theta")
    C[PLANT_OUTPUTS.index("Xe"), ip] = cfg.servo.tracks_per_rad
    C[PLANT_OUTPUTS.index("theta_hda"), th] = 1.0
    C[PLANT_OUTPUTS.index("theta_act"), [th, ip]] = 1.0
    if on_core:
        C[PLANT_OUTPUTS.index("theta_act"), states.index("flex_theta")] = 1.0
    return LoopPlant(A, Bd, Bu, C, Dd, Du, states + ("phi", "phi_d"),
                     sensed_is_reference=False)


def _lead_ss(cfg: DriveConfig):
    A, B, C, D = signal.tf2ss(cfg.servo.detent_lead_num, cfg.servo.detent_lead_den)
    n = A.shape[0] if A.size else 0
    return (np.reshape(A, (n, n)), np.reshape(B, (n, 1)), np.reshape(C, (1, n)),
            np.reshape(D, (1, 1)))


def _check_gain(gain) -> float:
    if isinstance(gain, bool) or not isinstance(gain, Real) or not math.isfinite(gain):
        raise ScenarioError("gain", gain, "a finite real number (V per V of sensor output)")
    return float(gain)


def _close(plant: LoopPlant, Ak, Bk, Ck, Dk, out_rows):
    """Close ``u = Ck xk + Dk y`` around the plant (``y`` = its first two outputs).

    Returns ``A, B, C, D`` of the loop with the outputs ``out_rows`` (plant output names
    or ``"current"``, the coil current ``u`` itself).
    """
    Cp, Ddp, Dup = plant.C[:2], plant.Dd[:2], plant.Du[:2]
    delta = 1.0 - (Dk @ Dup)[0, 0]
    if abs(delta) < 1e-9:
        raise ScenarioError("gain", None, "a gain for which the ADCS algebraic loop is well "
                            f"posed (1 - L Q K_t K_amp (M^-1)_33 = {delta:.3g} ~ 0)")
    Ux = (Dk @ Cp) / delta
    Uk = Ck / delta
    Ud = (Dk @ Ddp) / delta
    A = np.block([[plant.A + plant.Bu @ Ux, plant.Bu @ Uk],
                  [Bk @ (Cp + Dup @ Ux), Ak + Bk @ Dup @ Uk]])
    B = np.vstack([plant.Bd + plant.Bu @ Ud, Bk @ (Ddp + Dup @ Ud)])
    rows_c, rows_d = [], []
    for name in out_rows:
        if name == "current":
            rows_c.append(np.hstack([Ux, Uk])[0])
            rows_d.append(Ud[0])
            continue
        i = PLANT_OUTPUTS.index(name)
        rows_c.append(np.concatenate([plant.C[i] + plant.Du[i] @ Ux, (plant.Du[i:i + 1] @ Uk)[0]]))
        rows_d.append(plant.Dd[i] + (plant.Du[i:i + 1] @ Ud)[0])
    C = np.array(rows_c).reshape(len(out_rows), -1)
    D = np.array(rows_d).reshape(len(out_rows), -1)
    return A, B, C, D


class _LoopBuilder:
    """Pieces of the continuous loop that do not depend on the gain, built once."""

    def __init__(self, cfg: DriveConfig, filter):
        self.cfg = cfg
        self.filter = resolve_filter(cfg.sensor.filter if filter is None else filter,
                                     damping_ratio=cfg.sensor.filter_damping_ratio)
        self.plant = plant_matrices(cfg)
        config_servo.require_source(cfg, "the analytic detent loop")
        self.lead = _lead_ss(cfg)
        nl, nf = self.lead[0].shape[0], self.filter.nstates
        self.states = self.plant.states + tuple(f"lead_{i + 1}" for i in range(nl)) + tuple(
            f"filt_{i + 1}" for i in range(nf))
        Al, Bl, _, _ = self.lead
        f = self.filter
        self.Ak = np.block([[Al, np.zeros((nl, nf))], [np.zeros((nf, nl)), f.A]])
        # Controller inputs y = [theta_hda_dd, Xe]: the lead sees Xe, the filter theta_dd.
        self.Bk = np.block([[np.zeros((nl, 1)), Bl], [f.B, np.zeros((nf, 1))]])

    def matrices(self, gain: float, outputs=LOOP_OUTPUTS):
        cfg = self.cfg
        amp = cfg.actuator.amplifier_a_per_v
        kp = cfg.servo.detent_gain
        lq = gain * cfg.sensor.gain_v_per_rad_s2 * (1.0 + cfg.sensor.gain_error)
        _, _, Cl, Dl = self.lead
        f = self.filter
        Ck = amp * np.hstack([-kp * Cl, lq * f.C])
        Dk = amp * np.array([[lq * f.D[0, 0], -kp * Dl[0, 0]]])
        A, B, C, D = _close(self.plant, self.Ak, self.Bk, Ck, Dk, outputs)
        # The arm-relative acceleration depends on the HDA's motion through
        # (lambda F_inf - 1) / Delta, lambda = L Q (1 + e) K_t K_amp / I_act, F_inf = F(inf).
        # _close forms it as -1 + (...) / Delta, leaving an eps-sized residue where the
        # cancellation at L_opt is exact; rewrite it with lambda - 1 taken from L - L_opt
        # so that L = cfg.l_opt cancels exactly in floating point too.
        p, df = self.plant, f.D[0, 0]
        if not p.sensed_is_reference:
            return A, B, C, D  # no exact cancellation to restore
        iphi = p.states.index("phi_d")
        delta = 1.0 - (Dk @ p.Du[:2])[0, 0]
        lam_m1 = (gain - cfg.l_opt) / cfg.l_opt * (1.0 + cfg.sensor.gain_error) \
            + cfg.sensor.gain_error
        coef = (lam_m1 * df + (df - 1.0)) / delta
        A[iphi, :12] = coef * -p.A[iphi, :12]
        B[iphi, :] = coef * -p.Bd[iphi, :]
        return A, B, C, D

    def poles(self, gain: float) -> np.ndarray:
        A = self.matrices(gain, outputs=("Xe",))[0]
        keep = np.ones(A.shape[0], dtype=bool)
        keep[FRAME_STATE_SLICE] = False
        return np.linalg.eigvals(A[np.ix_(keep, keep)])


def closed_loop_matrices(cfg: DriveConfig, gain: float, filter="none", *,
                         outputs=LOOP_OUTPUTS):
    """``A, B, C, D`` of the continuous detent loop with ADCS (see :func:`closed_loop`).

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L, V per V of sensor output.
    filter : see :func:`resolve_filter`; ``None`` means ``cfg.sensor.filter``.
    outputs : sequence of str
        Names from :data:`LOOP_OUTPUTS`.

    Returns
    -------
    A, B, C, D : ndarray
    """
    for name in outputs:
        if name not in LOOP_OUTPUTS:
            raise ScenarioError("output", name, f"one of {list(LOOP_OUTPUTS)}")
    return _LoopBuilder(cfg, filter).matrices(_check_gain(gain), tuple(outputs))


def closed_loop(cfg: DriveConfig, gain: float, filter="none") -> control.StateSpace:
    """The detent-mode closed loop with ADCS gain ``L`` as a named ``control.StateSpace``.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (``cfg.sensor.gain_error`` scales the real sensor gain).
    gain : float
        ADCS gain L, V per V of sensor output; ``cfg.l_opt`` cancels every disturbance.
    filter : str, float, control system or None
        Sensor filter, see :func:`resolve_filter`; ``None`` means ``cfg.sensor.filter``.

    Returns
    -------
    control.StateSpace
        Inputs :data:`LOOP_INPUTS` (frame accelerations m/s^2, rad/s^2; forces N and
        torque N m on the HDA); outputs :data:`LOOP_OUTPUTS`; states the 12 HDA states,
        ``phi``, ``phi_d`` (arm angle relative to the HDA, rad, rad/s), the lead's and the
        filter's.

    Raises
    ------
    ScenarioError
        For a bad filter or gain, or a gain at which the algebraic loop is singular.

    Notes
    -----
    The six frame states are integrators of the exogenous frame acceleration; they are
    uncontrollable from the coil current and add six poles at ``s = 0`` that belong to
    the disturbance, not to the loop (see
    :func:`adcs_mj.analytic.analyses.closed_loop_poles`).

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> cfg = DriveConfig()
    >>> sys = closed_loop(cfg, cfg.l_opt)
    >>> sys.ninputs, sys.output_labels[0], sys.nstates
    (6, 'Xe', 15)
    """
    b = _LoopBuilder(cfg, filter)
    A, B, C, D = b.matrices(_check_gain(gain))
    return control.ss(A, B, C, D, inputs=list(LOOP_INPUTS), outputs=list(LOOP_OUTPUTS),
                      states=list(b.states), name=f"detent_adcs_{b.filter.label}")


def track_error_response(cfg: DriveConfig, gain: float, filter, freqs_hz, input="xs_dd", *,
                         output="Xe") -> np.ndarray:
    """Complex frequency response of the closed loop from one disturbance to ``output``.

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L.
    filter : see :func:`resolve_filter`
    freqs_hz : array_like of float
        Frequencies > 0, Hz.
    input : str
        One of :data:`LOOP_INPUTS`.
    output : str
        One of :data:`LOOP_OUTPUTS`; default the track error.

    Returns
    -------
    ndarray of complex, shape (n_freqs,)
        E.g. tracks per (m/s^2) of frame x acceleration for the default arguments.
    """
    if input not in LOOP_INPUTS:
        raise ScenarioError("input", input, f"one of {list(LOOP_INPUTS)}")
    freqs = check_freqs(freqs_hz)
    A, B, C, D = closed_loop_matrices(cfg, gain, filter, outputs=(output,))
    j = LOOP_INPUTS.index(input)
    return freqresp(A, B[:, j:j + 1], C, D[:, j:j + 1], 2j * np.pi * freqs)[:, 0, 0]
