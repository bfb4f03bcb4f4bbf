"""The detent loop with ADCS at the servo sample rate, exactly as the simulator runs it.

Follows the digital-servo timing contract (``docs/timing.md``): the continuous plant
(HDA + arm) is discretised with a zero-order hold at the physics step ``h`` and lifted
over the ``N`` sub-steps of one servo period ``T = N h`` with the coil current and the
disturbances held. The controller at sample ``k`` sees the track error at ``t_k`` and
the HDA angular acceleration the accelerometers read ``delta = sensor.delay_s`` earlier
(with the inputs then held: at ``delta = 0`` the previous sample's), filtered by the
Tustin discretisations (at ``T``) of the lead and of the sensor filter. With
``delta = q T + r h`` (``0 <= r < N``):

.. math::

    x_{k+1} = A_h^N x_k + \\sum_{i<N} A_h^i B_h w_k, \\qquad
    m_{k+1} = C_a \\Big(A_h^{N-r} x_k + \\sum_{i<N-r} A_h^i B_h w_k\\Big) + D_a w_k

with ``w_k = [d_k, u_k]``, ``m_k`` the reading taken in the period before sample k,
and ``q`` more samples of delay as a shift register; the controller uses
``m_{k-q}``. At ``delta = 0`` the reading is ``theta_hda_dd(t_k)``: no numerical
setting enters the loop, and as ``h -> 0`` at fixed ``T`` it converges (to the
ZOH-sampled continuous plant); as ``T`` shrinks it approaches the continuous loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy.linalg import expm
from scipy.signal import tf2ss

from adcs_mj import config_servo
from adcs_mj.adcs_paths import path_strategy
from adcs_mj.analytic.analyses import first_unstable_gain
from adcs_mj.analytic.hda import FRAME_STATE_SLICE
from adcs_mj.analytic.hybrid import HybridBuilder
from adcs_mj.analytic.loop import (
    LOOP_INPUTS,
    PLANT_OUTPUTS,
    _check_gain,
    coil_coupling,
    plant_matrices,
    resolve_filter,
    track_error_response,
)
from adcs_mj.analytic.response import check_freqs, freqresp
from adcs_mj.analytic.sampling import SAMPLED_OUTPUTS, _discrete_ss
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ScenarioError

__all__ = [
    "sampled_stability_limit", "SAMPLED_OUTPUTS", "SampledRun", "sampled_config",
    "sampled_closed_loop", "sampled_closed_loop_matrices", "sampled_closed_loop_poles",
    "sampled_track_error_response", "simulate_sampled_loop", "sampled_vs_continuous",
    "sampled_voltage_path",
]


def sampled_config(cfg: DriveConfig, *, sample_rate_hz: float | None = None,
                   timestep_s: float | None = None) -> DriveConfig:
    """The configuration with the servo rate and physics step replaced (validated).

    Parameters
    ----------
    cfg : DriveConfig
    sample_rate_hz : float, optional
        Servo sample rate, Hz. Given alone, the number of physics steps per sample
        ``N = cfg.steps_per_sample`` is kept and the timestep becomes ``1 / (N rate)``.
    timestep_s : float, optional
        Physics step h, s; must divide the servo period.

    Returns
    -------
    DriveConfig

    Raises
    ------
    ConfigError
        If the rate is below the configured minimum or h does not divide T.
    """
    over = {}
    if sample_rate_hz is not None:
        over["servo.sample_rate_hz"] = sample_rate_hz
        if timestep_s is None and isinstance(sample_rate_hz, (int, float)) \
                and not isinstance(sample_rate_hz, bool) and sample_rate_hz > 0:
            timestep_s = 1.0 / (cfg.steps_per_sample * sample_rate_hz)
    if timestep_s is not None:
        over["simulation.timestep_s"] = timestep_s
    return with_overrides(cfg, over) if over else cfg


def _zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = B.shape
    E = expm(np.block([[A, B], [np.zeros((m, n + m))]]) * h)
    return E[:n, :n], E[:n, n:]


def _compensator_ss(cfg: DriveConfig):
    """``C(z)`` of ``[adcs]`` (already in z) as ``A, B, C, D``; the identity without one."""
    from adcs_mj.controllers.adcs import compensator_coefficients

    coeffs = compensator_coefficients(cfg)
    if coeffs is None or len(coeffs[1]) == 1:
        d = 1.0 if coeffs is None else coeffs[0][0]
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[d]])
    A, B, C, D = tf2ss(*coeffs)
    n = A.shape[0]
    return A.reshape(n, n), B.reshape(n, 1), C.reshape(1, n), D.reshape(1, 1)


def _tf_ss(num, den):
    """A transfer function in z (descending powers) as single-input ``A, B, C, D``."""
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    if len(den) == 1:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[-1] / den[0]]])
    A, B, C, D = tf2ss(num, den)
    n = A.shape[0]
    return A.reshape(n, n), B.reshape(n, 1), C.reshape(1, n), D.reshape(1, 1)


def _sensor_chain_ss(cfg: DriveConfig):
    """The accelerometers' resonance then AC coupling at the servo rate, as ``A, B, C, D``.

    The same Tustin filters :class:`adcs_mj.physics.sensors.AccelerometerChannel` runs
    on each reading (identity when both are off), with the plug-in terms the drive sets
    that give a transfer (:meth:`adcs_mj.sensor_terms.SensorTerm.discrete_tf`): the
    ``"input"`` ones before the resonance, the ``"filter"`` ones after the AC coupling.
    """
    from adcs_mj.physics.sensors import _hp_coefficients, _resonance_coefficients
    from adcs_mj.sensor_terms import transfers

    se, T = cfg.sensor, cfg.servo.sample_period_s
    out = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[1.0]]))
    for tf in transfers(cfg, "input"):
        out = _series(out, _tf_ss(*tf))
    if se.resonance_hz > 0.0:
        b0, b1, b2, a1, a2 = _resonance_coefficients(se.resonance_hz,
                                                     se.resonance_damping_ratio, T)
        A, B, C, D = tf2ss([b0, b1, b2], [1.0, a1, a2])
        out = _series(out, (A, B.reshape(2, 1), C.reshape(1, 2), D.reshape(1, 1)))
    if se.discharge_time_s > 0.0:
        b0, b1, a1 = _hp_coefficients(se.discharge_time_s, T)
        A, B, C, D = tf2ss([b0, b1], [1.0, a1])
        out = _series(out, (A.reshape(1, 1), B.reshape(1, 1), C.reshape(1, 1), D.reshape(1, 1)))
    for tf in transfers(cfg, "filter"):
        out = _series(out, _tf_ss(*tf))
    return out


def _series(first, second):
    """``second(first(x))`` of two single-input single-output ``(A, B, C, D)``."""
    A1, B1, C1, D1 = first
    A2, B2, C2, D2 = second
    n1, n2 = A1.shape[0], A2.shape[0]
    A = np.block([[A1, np.zeros((n1, n2))], [B2 @ C1, A2]])
    return A, np.vstack([B1, B2 @ D1]), np.hstack([D2 @ C1, C2]), D2 @ D1


def _builder(cfg: DriveConfig, filter):
    """The sampled loop's builder for ``cfg``'s ADCS path: the analog path's hybrid loop
    (:class:`adcs_mj.analytic.hybrid.HybridBuilder`) or the digital paths' own."""
    if path_strategy(cfg.adcs.path).runs_in_amplifier:
        return HybridBuilder(cfg, filter)
    return _SampledBuilder(cfg, filter)


class _SampledBuilder:
    """The gain-independent pieces of the sampled loop (the digital ADCS paths)."""

    def __init__(self, cfg: DriveConfig, filter):
        path = path_strategy(cfg.adcs.path)
        if path.runs_in_amplifier:  # its loop is adcs_mj.analytic.hybrid's
            raise ScenarioError("adcs.path", cfg.adcs.path,
                                "'digital' or 'decoupled' (this analysis breaks or designs "
                                "the digital ADCS path; the analog path has none)")
        self.cfg = cfg
        self.filter = resolve_filter(cfg.sensor.filter if filter is None else filter,
                                     damping_ratio=cfg.sensor.filter_damping_ratio)
        h = cfg.simulation.timestep_s
        N = cfg.steps_per_sample
        self.T = N * h
        p = plant_matrices(cfg)
        self.plant = p
        Bw = np.hstack([p.Bd, p.Bu])                 # w = [d (6), u]
        Ad, Bdd = _zoh(p.A, Bw, h)
        n = p.A.shape[0]
        self.delay_periods, r = cfg.sensor_delay_split
        # Powers and partial sums over the sub-steps with w held: A^j, sum_{i<j} A^i B
        powers, sums = [np.eye(n)], [np.zeros_like(Bdd)]
        for _ in range(N):
            sums.append(Ad @ sums[-1] + Bdd)
            powers.append(Ad @ powers[-1])
        self.AT, self.BT = powers[N], sums[N]
        ia = PLANT_OUTPUTS.index("theta_hda_dd")
        Ca, Da = p.C[ia:ia + 1], np.hstack([p.Dd[ia:ia + 1], p.Du[ia:ia + 1]])
        # the reading taken N - r sub-steps into the period, inputs w_k held
        self.Cm = Ca @ powers[N - r]
        self.Dm = Ca @ sums[N - r] + Da
        config_servo.require_source(cfg, "the analytic detent loop")
        self.lead = _discrete_ss(cfg.servo.detent_lead_num, cfg.servo.detent_lead_den, self.T)
        filt = _discrete_ss(self.filter.num, self.filter.den, self.T)
        self.comp = _compensator_ss(cfg)
        stage = path.analytic_stage(cfg)  # a path's own stage after C(z), if any
        if stage is not None:
            self.comp = _series(self.comp, _tf_ss(*stage))
        nc = self.comp[0].shape[0]
        # the compensator runs after the filter: one series system, whose direct
        # feedthrough (the filter's times C's) the decoupled path's algebraic loop uses
        self.filt_only = filt
        self.filt = _series(filt, self.comp)
        self.chain = _sensor_chain_ss(cfg)
        nl, nf = self.lead[0].shape[0], self.filt[0].shape[0]
        nd = self.delay_periods
        self.decoupled = path.solves_algebraic_loop
        self.coupling = (coil_coupling(cfg) * (1.0 + cfg.adcs.coupling_error)
                         if self.decoupled else 0.0)
        self.states = p.states + ("theta_dd_meas",) + tuple(
            f"theta_dd_meas_delayed_{i + 1}" for i in range(nd)) + (
            ("current_prev",) if self.decoupled else ()) + tuple(
            f"sensor_chain_{i + 1}" for i in range(self.chain[0].shape[0])) + tuple(
            f"lead_{i + 1}" for i in range(nl)) + tuple(
            f"filt_{i + 1}" for i in range(nf - nc)) + tuple(f"comp_{i + 1}" for i in range(nc))

    def _z_parts(self):
        """The loop's state ``z`` without the controller: plant, readings, chain.

        ``z_k = [x_k, m_k, m_(k-1), ..., m_(k-q), (u_(k-1)), s_k]`` with ``s`` the
        accelerometer chain's resonance and AC coupling (``sensor.resonance_hz``,
        ``sensor.discharge_time_s``; run on each reading before the delay in the
        simulator -- linear and time-invariant, so here after it).
        Returns ``Az, Bzu, Bzd, Cy, nz, im``: ``z_(k+1) = Az z + Bzu u + Bzd d`` and
        ``Cy z = [theta_est_k, Xe_k]`` (the controller's inputs, without ``-c u_k``).
        """
        cfg, p = self.cfg, self.plant
        n = p.A.shape[0]
        nd, nu = self.delay_periods, 1 if self.decoupled else 0
        As, Bs, Cs, Ds = self.chain
        ns = As.shape[0]
        nz = n + 1 + nd + nu + ns
        im = n + nd                                  # the reading the controller uses
        iu, i_s = n + 1 + nd, n + 1 + nd + nu
        g_s = 1.0 + cfg.sensor.gain_error             # the sensor's sensitivity error
        # theta_est = (1 + e) chain(m_(k-q)) (+ c u_(k-1), the decoupled path's own share)
        Cy = np.zeros((2, nz))
        Cy[0, im] = g_s * Ds[0, 0]
        Cy[0, i_s:] = g_s * Cs[0]
        if nu:
            Cy[0, iu] = self.coupling
        Cy[1, :n] = p.C[PLANT_OUTPUTS.index("Xe")]
        Az = np.zeros((nz, nz))
        Az[:n, :n] = self.AT
        Az[n, :n] = self.Cm[0]
        for i in range(nd):                          # the delay line shifts by one sample
            Az[n + 1 + i, n + i] = 1.0
        Az[i_s:, i_s:] = As
        Az[i_s:, im] = Bs[:, 0]
        Bzu = np.vstack([self.BT[:, 6:], self.Dm[:, 6:], np.zeros((nd, 1)), np.ones((nu, 1)),
                         np.zeros((ns, 1))])
        Bzd = np.vstack([self.BT[:, :6], self.Dm[:, :6], np.zeros((nd + nu + ns, 6))])
        return Az, Bzu, Bzd, Cy, nz, im

    def _meas_row(self, nz: int, im: int) -> np.ndarray:
        """``theta_hda_dd_meas``: the chain's output for the reading the controller uses."""
        As, Bs, Cs, Ds = self.chain
        c = np.zeros(nz)
        c[im] = Ds[0, 0]
        c[nz - As.shape[0]:] = Cs[0]
        return c

    def _output_rows(self, outputs, nz, im, u_row, extra, *, u_feed=None):
        """Rows ``(C, D)`` over ``[z, controller]`` of the named outputs, ``u = u_row``.

        With ``u_feed`` (the current per volt added at the amplifier input), the rows
        of that input's feedthrough ``Dv`` instead.
        """
        p = self.plant
        n = p.A.shape[0]
        if u_feed is not None:
            rows_v = []
            for name in outputs:
                if name == "current":
                    rows_v.append([u_feed])
                elif name == "theta_hda_dd_meas":
                    rows_v.append([0.0])
                elif name in PLANT_OUTPUTS:
                    rows_v.append([p.Du[PLANT_OUTPUTS.index(name), 0] * u_feed])
                else:
                    raise ScenarioError("output", name, f"one of {list(SAMPLED_OUTPUTS)}")
            return rows_v
        rows_c, rows_d = [], []
        for name in outputs:
            if name == "current":
                rows_c.append(u_row)
                rows_d.append(np.zeros(6))
            elif name == "theta_hda_dd_meas":
                rows_c.append(np.concatenate([self._meas_row(nz, im), np.zeros(extra)]))
                rows_d.append(np.zeros(6))
            elif name in PLANT_OUTPUTS:
                i = PLANT_OUTPUTS.index(name)
                cz = np.concatenate([p.C[i], np.zeros(nz - n + extra)])
                rows_c.append(cz + p.Du[i, 0] * u_row)
                rows_d.append(p.Dd[i])
            else:
                raise ScenarioError("output", name, f"one of {list(SAMPLED_OUTPUTS)}")
        return rows_c, rows_d

    def matrices(self, gain: float, outputs=SAMPLED_OUTPUTS):
        return self._assemble(gain, outputs)[:4]

    def voltage_matrices(self, gain: float, outputs=("Xe",)):
        """``A, Bv, C, Dv`` from a voltage added at the amplifier input to ``outputs``.

        The loop is the one of :meth:`matrices` at ``gain``; the added voltage ``v_k``
        (V, held over sample k like the current it makes) enters where the servo and
        ADCS voltages do: ``u_k = beta (amp (u_servo + v_ADCS) + amp v_k)``, with the
        decoupled path's algebraic factor ``beta = 1 / (1 + amp b0 L Q c')`` (1 for the
        digital path). ``Bv`` and ``Dv`` are columns, shape ``(n, 1)`` and ``(m, 1)``.
        """
        A, _, C, _, Bv, Dv = self._assemble(gain, outputs)
        return A, Bv, C, Dv

    def _assemble(self, gain: float, outputs):
        cfg = self.cfg
        amp = cfg.actuator.amplifier_a_per_v
        kp = cfg.servo.detent_gain
        lq = gain * cfg.sensor.gain_v_per_rad_s2
        Al, Bl, Cl, Dl = self.lead
        Af, Bf, Cf, Df = self.filt
        nl, nf = Al.shape[0], Af.shape[0]
        # the decoupled path keeps the previous current as a state (docs/compensators.md)
        c_m = self.coupling
        Az, Bzu, Bzd, Cy, nz, im = self._z_parts()
        Ak = np.block([[Al, np.zeros((nl, nf))], [np.zeros((nf, nl)), Af]])
        Bk = np.block([[np.zeros((nl, 1)), Bl], [Bf, np.zeros((nf, 1))]])
        Bf_col = np.vstack([np.zeros((nl, 1)), Bf])  # where the filter's input enters
        Ck = amp * np.hstack([-kp * Cl, lq * Cf])
        Dk = amp * np.array([[lq * Df[0, 0], -kp * Dl[0, 0]]])
        # the sample's algebraic loop: the filter's input is theta_est - c u (c = 0 digital)
        beta = 1.0 / (1.0 + amp * lq * Df[0, 0] * c_m) if self.decoupled else 1.0
        Uz, Uk = beta * (Dk @ Cy), beta * Ck         # u_k = Uz z_k + Uk xk_k (current, A)
        Uv = np.array([[beta * amp]])                # an added amplifier-input voltage
        corr = c_m * Bf_col if self.decoupled else np.zeros_like(Bf_col)
        A = np.block([[Az + Bzu @ Uz, Bzu @ Uk],
                      [Bk @ Cy - corr @ Uz, Ak - corr @ Uk]])
        B = np.vstack([Bzd, np.zeros((nl + nf, 6))])
        Bv = np.vstack([Bzu @ Uv, -corr @ Uv])
        rows_c, rows_d = self._output_rows(outputs, nz, im, np.hstack([Uz, Uk])[0], nl + nf)
        rows_v = self._output_rows(outputs, nz, im, np.hstack([Uz, Uk])[0], nl + nf,
                                   u_feed=float(Uv[0, 0]))
        return (A, B, np.array(rows_c), np.array(rows_d), Bv,
                np.array(rows_v).reshape(len(rows_v), 1))

    def open_matrices(self, gain: float, *, compensator: bool = True):
        """The loop broken at the ADCS path's output (the volts summed into the amplifier).

        Inputs ``[d (6), w]``: the disturbances and the voltage ``w`` put in the
        path's place, ``i_k = amp (u_servo + w_k)``; outputs ``[Xe, v]``: the track
        error and the voltage the path computes (its filter input ``theta_est - c i_k``
        on the decoupled path). ``w = v`` closes the loop; ``-P_vw(z)`` is the loop gain.
        ``compensator=False`` breaks it before ``C(z)`` instead (``v`` = the filter's
        output scaled by ``L Q``), the place a design puts its ``C(z)``.
        """
        cfg = self.cfg
        amp = cfg.actuator.amplifier_a_per_v
        kp = cfg.servo.detent_gain
        lq = gain * cfg.sensor.gain_v_per_rad_s2
        Al, Bl, Cl, Dl = self.lead
        Af, Bf, Cf, Df = self.filt if compensator else self.filt_only
        nl, nf = Al.shape[0], Af.shape[0]
        c_m = self.coupling if self.decoupled else 0.0
        Az, Bzu, Bzd, Cy, nz, im = self._z_parts()
        Ak = np.block([[Al, np.zeros((nl, nf))], [np.zeros((nf, nl)), Af]])
        Bk = np.block([[np.zeros((nl, 1)), Bl], [Bf, np.zeros((nf, 1))]])
        Bf_col = np.vstack([np.zeros((nl, 1)), Bf])
        # i_k = Uz z + Uk xk + amp w: the position loop's volts and the injected ones
        Uz = -amp * kp * Dl[0, 0] * Cy[1:2]
        Uk = np.hstack([-amp * kp * Cl, np.zeros((1, nf))])
        A = np.block([[Az + Bzu @ Uz, Bzu @ Uk],
                      [Bk @ Cy - c_m * Bf_col @ Uz, Ak - c_m * Bf_col @ Uk]])
        Bw = np.vstack([amp * Bzu, -c_m * amp * Bf_col])
        B = np.hstack([np.vstack([Bzd, np.zeros((nl + nf, 6))]), Bw])
        # v = lq (Cf xf + Df e), e = theta_est - c i_k
        v_c = lq * np.hstack([Df[0, 0] * (Cy[0:1] - c_m * Uz),
                              -c_m * Df[0, 0] * Uk + np.hstack([np.zeros((1, nl)), Cf])])
        v_d = np.hstack([np.zeros((1, 6)), [[-lq * Df[0, 0] * c_m * amp]]])
        rows_c, rows_d = self._output_rows(("Xe",), nz, im, np.hstack([Uz, Uk])[0], nl + nf)
        C = np.vstack([rows_c[0], v_c[0]])
        D = np.vstack([np.concatenate([rows_d[0], [0.0]]), v_d[0]])
        return A, B, C, D

    def poles(self, gain: float) -> np.ndarray:
        A = self.matrices(gain, outputs=("Xe",))[0]
        keep = np.ones(A.shape[0], dtype=bool)
        keep[FRAME_STATE_SLICE] = False
        return np.linalg.eigvals(A[np.ix_(keep, keep)])


def sampled_closed_loop_matrices(cfg: DriveConfig, gain: float, filter="none", *,
                                 sample_rate_hz=None, timestep_s=None,
                                 outputs=SAMPLED_OUTPUTS):
    """``A, B, C, D`` and the sample period ``T`` of the sampled loop.

    Parameters
    ----------
    cfg, gain, filter, sample_rate_hz, timestep_s
        As for :func:`sampled_closed_loop`.
    outputs : sequence of str
        Names from :data:`SAMPLED_OUTPUTS`.

    Returns
    -------
    A, B, C, D : ndarray
    T : float
        Sample period, s.
    """
    cfg = sampled_config(cfg, sample_rate_hz=sample_rate_hz, timestep_s=timestep_s)
    b = _builder(cfg, filter)
    return (*b.matrices(_check_gain(gain), tuple(outputs)), b.T)


def sampled_closed_loop(cfg: DriveConfig, gain: float, filter="none", *,
                        sample_rate_hz: float | None = None,
                        timestep_s: float | None = None) -> control.StateSpace:
    """The digital detent loop with ADCS as a discrete-time ``control.StateSpace`` (dt = T).

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L, V per V of sensor output.
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`
        Discretised with Tustin at T, like the lead.
    sample_rate_hz : float, optional
        Servo rate, Hz (default ``cfg.servo.sample_rate_hz``); see :func:`sampled_config`.
    timestep_s : float, optional
        Physics step h, s (default ``cfg.simulation.timestep_s``).

    Returns
    -------
    control.StateSpace
        Inputs :data:`LOOP_INPUTS`, held over each sample (m/s^2, rad/s^2, N, N m);
        outputs :data:`SAMPLED_OUTPUTS` at the sample instants ``t_k`` (``Xe`` in
        tracks, ``current`` in A); states the 14 plant states, ``theta_dd_meas``, the
        lead's, the filter's and the compensator's (``adcs.compensator_num/_den``,
        after the filter).

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> sys = sampled_closed_loop(DriveConfig(), 0.0)
    >>> float(sys.dt)
    5e-05
    """
    cfg = sampled_config(cfg, sample_rate_hz=sample_rate_hz, timestep_s=timestep_s)
    b = _builder(cfg, filter)
    A, B, C, D = b.matrices(_check_gain(gain))
    return control.ss(A, B, C, D, b.T, inputs=list(LOOP_INPUTS), outputs=list(SAMPLED_OUTPUTS),
                      states=list(b.states), name=f"sampled_detent_adcs_{b.filter.label}")


def sampled_closed_loop_poles(cfg: DriveConfig, gain: float, filter="none", *,
                              sample_rate_hz=None, timestep_s=None) -> np.ndarray:
    """Poles ``z`` of the sampled loop, frame-kinematics states left out (they sit at z = 1).

    Returns
    -------
    ndarray of complex
        Sorted by modulus; the loop is stable when all ``|z| < 1``.
    """
    cfg = sampled_config(cfg, sample_rate_hz=sample_rate_hz, timestep_s=timestep_s)
    z = _builder(cfg, filter).poles(_check_gain(gain))
    return z[np.lexsort((z.imag, np.abs(z)))]


def sampled_voltage_path(cfg: DriveConfig, gain: float, filter="none", *,
                         outputs=("Xe",), drop_frame: bool = True):
    """The sampled loop from a voltage added at the amplifier input: ``A, Bv, C, Dv, T``.

    The secondary path of an adaptive ADCS gain: with ``v_ADCS = L r`` and a gain
    ``L + dL``, the track error changes by this path applied to ``dL r``
    (``controllers/adaptive.py``). The loop runs at ``gain`` (the decoupled path's
    algebraic factor ``1 / (1 + amp b0 L Q c')`` included); ``v_k`` is held over
    sample k, like the current it adds to.

    Parameters
    ----------
    cfg, gain, filter
        As for :func:`sampled_closed_loop`.
    outputs : sequence of str
        Names from :data:`SAMPLED_OUTPUTS` (``Xe`` in tracks, ``current`` in A).
    drop_frame : bool
        Leave out the frame-kinematics states (integrators of the frame acceleration
        that no voltage reaches), as :func:`sampled_closed_loop_poles` does.

    Returns
    -------
    A, Bv, C, Dv : ndarray
        ``Bv`` of shape ``(n, 1)`` (state per V), ``Dv`` ``(len(outputs), 1)``.
    T : float
        Sample period, s.
    """
    b = _builder(cfg, filter)
    A, Bv, C, Dv = b.voltage_matrices(_check_gain(gain), tuple(outputs))
    if drop_frame:
        keep = np.ones(A.shape[0], dtype=bool)
        keep[FRAME_STATE_SLICE] = False
        # the frame block is driven by the disturbance only: dropping it is exact here
        A, Bv, C = A[np.ix_(keep, keep)], Bv[keep], C[:, keep]
    return A, Bv, C, Dv, b.T


def sampled_track_error_response(cfg: DriveConfig, gain: float, filter, freqs_hz,
                                 input="xs_dd", *, output="Xe", sample_rate_hz=None,
                                 timestep_s=None) -> np.ndarray:
    """Frequency response of the sampled loop from one held disturbance to ``output``.

    Parameters
    ----------
    cfg, gain, filter, sample_rate_hz, timestep_s
        As for :func:`sampled_closed_loop`.
    freqs_hz : array_like of float
        Frequencies > 0, Hz (below Nyquist for a meaningful answer).
    input : str
        One of :data:`LOOP_INPUTS`.
    output : str
        One of :data:`SAMPLED_OUTPUTS`.

    Returns
    -------
    ndarray of complex, shape (n_freqs,)
        ``C (zI - A)^-1 B + D`` at ``z = exp(j w T)``: the steady-state ratio of the
        sampled output to a sampled sinusoidal input (held between samples).
    """
    if input not in LOOP_INPUTS:
        raise ScenarioError("input", input, f"one of {list(LOOP_INPUTS)}")
    freqs = check_freqs(freqs_hz)
    A, B, C, D, T = sampled_closed_loop_matrices(cfg, gain, filter, sample_rate_hz=sample_rate_hz,
                                                 timestep_s=timestep_s, outputs=(output,))
    j = LOOP_INPUTS.index(input)
    z = np.exp(2j * np.pi * freqs * T)
    return freqresp(A, B[:, j:j + 1], C, D[:, j:j + 1], z)[:, 0, 0]


@dataclass(frozen=True)
class SampledRun:
    """Outputs of :func:`simulate_sampled_loop` at the sample instants.

    Attributes
    ----------
    time_s : ndarray
        ``t_k = k T``, s.
    sample_period_s : float
        T, s.
    outputs : dict of str to ndarray
        Every name of :data:`SAMPLED_OUTPUTS`: ``Xe`` (tracks), ``current`` (A),
        ``theta_hda_dd`` and ``theta_hda_dd_meas`` (rad/s^2), angles (rad), ``x_dd``,
        ``y_dd`` (m/s^2).
    """

    time_s: np.ndarray
    sample_period_s: float
    outputs: dict

    @property
    def xe_tracks(self) -> np.ndarray:
        """Track position error at the samples, tracks."""
        return self.outputs["Xe"]

    @property
    def current_a(self) -> np.ndarray:
        """Coil current commanded at the samples, A."""
        return self.outputs["current"]


def simulate_sampled_loop(cfg: DriveConfig, gain: float, filter, disturbance_samples, *,
                          sample_rate_hz=None, timestep_s=None) -> SampledRun:
    """Run the sampled loop from rest on held disturbance samples.

    Parameters
    ----------
    cfg, gain, filter, sample_rate_hz, timestep_s
        As for :func:`sampled_closed_loop`.
    disturbance_samples : array_like, shape (n, 6), or mapping
        ``d_k`` per sample in the order of :data:`LOOP_INPUTS`, or
        ``{"xs_dd": array (n,), ...}`` (missing inputs are zero). Units: m/s^2, rad/s^2,
        N, N m. Sample ``k`` is held over ``[t_k, t_k + T)``.

    Returns
    -------
    SampledRun
    """
    if isinstance(disturbance_samples, dict):
        unknown = set(disturbance_samples) - set(LOOP_INPUTS)
        if unknown:
            raise ScenarioError("disturbance_samples", sorted(unknown),
                                f"input names from {list(LOOP_INPUTS)}")
        lengths = {len(np.atleast_1d(v)) for v in disturbance_samples.values()}
        if len(lengths) != 1:
            raise ScenarioError("disturbance_samples", sorted(lengths),
                                "arrays of one common length")
        n = lengths.pop()
        d = np.zeros((n, 6))
        for name, v in disturbance_samples.items():
            d[:, LOOP_INPUTS.index(name)] = np.asarray(v, dtype=float)
    else:
        d = np.asarray(disturbance_samples, dtype=float)
        if d.ndim != 2 or d.shape[1] != 6:
            raise ScenarioError("disturbance_samples", d.shape,
                                "an array of shape (n_samples, 6) or a dict of input arrays")
    if not np.all(np.isfinite(d)):
        raise ScenarioError("disturbance_samples", "non-finite values", "finite numbers")
    A, B, C, D, T = sampled_closed_loop_matrices(cfg, gain, filter, sample_rate_hz=sample_rate_hz,
                                                 timestep_s=timestep_s)
    x = np.zeros(A.shape[0])
    y = np.empty((len(d), C.shape[0]))
    for k, dk in enumerate(d):
        y[k] = C @ x + D @ dk
        x = A @ x + B @ dk
    if not math.isfinite(float(np.abs(y).max(initial=0.0))):
        raise ScenarioError("gain", gain, "a gain at which the sampled loop stays bounded")
    return SampledRun(np.arange(len(d)) * T, T,
                      {name: y[:, i] for i, name in enumerate(SAMPLED_OUTPUTS)})


def sampled_vs_continuous(cfg: DriveConfig, gain: float, filter, freqs_hz, sample_rates_hz, *,
                          timestep: str = "fixed_n", input="xs_dd") -> np.ndarray:
    """How far the sampled track-error response is from the continuous one, per rate.

    Parameters
    ----------
    cfg : DriveConfig
    gain : float
        ADCS gain L.
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`
    freqs_hz : array_like of float
        Disturbance frequencies, Hz.
    sample_rates_hz : array_like of float
        Servo rates to compare, Hz.
    timestep : {"fixed_n", "T"}
        ``"fixed_n"``: h = T / N with ``N = cfg.steps_per_sample``; ``"T"``: h = T.
    input : str
        Disturbance input.

    Returns
    -------
    ndarray, shape (n_rates, n_freqs)
        ``|Xe_sampled - Xe_continuous| / |Xe_continuous(L = 0)|`` (dimensionless;
        normalised by the uncompensated error so that it stays meaningful at ``L_opt``,
        where the continuous error vanishes). It falls about as ``T``.
    """
    if timestep not in ("fixed_n", "T"):
        raise ScenarioError("timestep", timestep, "'fixed_n' or 'T'")
    freqs = check_freqs(freqs_hz)
    cont = track_error_response(cfg, gain, filter, freqs, input)
    ref = np.abs(track_error_response(cfg, 0.0, filter, freqs, input))
    out = []
    for rate in np.atleast_1d(np.asarray(sample_rates_hz, dtype=float)):
        h = 1.0 / rate if timestep == "T" else None
        samp = sampled_track_error_response(cfg, gain, filter, freqs, input,
                                            sample_rate_hz=float(rate), timestep_s=h)
        out.append(np.abs(samp - cont) / ref)
    return np.array(out)


def sampled_stability_limit(cfg: DriveConfig, filter, *, rtol: float = 1e-5,
                            max_factor: float = 200.0) -> float:
    """The smallest gain L at which the digital loop (servo rate) has a pole with ``|z| > 1``.

    Parameters
    ----------
    cfg : DriveConfig
    filter : str
    rtol : float
        Relative width of the final bracket.
    max_factor : float
        Search up to ``max_factor * L_opt``.

    Returns
    -------
    float
        V/V; ``inf`` if stable up to ``max_factor * L_opt``.

    Notes
    -----
    A geometric scan (ratio 1.1) from ``0.5 L_opt`` finds the first unstable gain of
    :func:`adcs_mj.analytic.sampled_closed_loop_poles`, then bisection.
    """
    def unstable(g):
        return bool(np.abs(sampled_closed_loop_poles(cfg, g, filter)).max() > 1.0)

    return first_unstable_gain(unstable, 0.5 * cfg.l_opt, max_factor * cfg.l_opt,
                               ratio=1.1, rtol=rtol)
