"""The analog ADCS path's hybrid loop: continuous ADCS and current loop, digital servo.

``adcs.path = "analog"`` (``docs/compensators.md``): the HDA angular acceleration the
accelerometer pair measures, ``theta_m = (1 + e) theta_hda_dd``, passes the sensor
filter ``F(s)`` realised in analog and is summed into the current amplifier
continuously; the position loop (detent lead, Tustin at T) stays digital and its
current command ``s_k`` is held over each servo period (ZOH). The amplifier's current
loop is first order with bandwidth ``w_b = 2 pi actuator.current_loop_bandwidth_hz``:

.. math::

    i_{cmd}(t) = s_k + K_{amp} L Q\\, F(s)[\\theta_m](t), \\qquad
    \\dot i = w_b (i_{cmd} - i) \\quad (w_b = \\infty:\\ i = i_{cmd})

With the ideal amplifier (``w_b = inf``) the measured acceleration depends on the
current it commands (``theta_hda_dd = ... - c i``, ``c`` =
:func:`adcs_mj.analytic.loop.coil_coupling`): the algebraic loop is solved exactly,
``i = (s + g F_inf (1 + e) theta_free + g C_f x_f) / (1 + g F_inf (1 + e) c)`` with
``g = K_amp L Q``, as the continuous loop does (``1 / (1 - L G)``).

The continuous inner loop (plant, analog filter, current) is discretised with a
zero-order hold at the servo period T on its inputs ``s_k`` and the disturbances
``d_k`` (the simulator holds the frame drive over each sample as well), and the
digital servo closes around it at the sample instants. No physics step enters: the
simulator (:mod:`adcs_mj.simulation.analog`) converges to this loop as ``h -> 0``.
"""

from __future__ import annotations

import math

import numpy as np

from adcs_mj import config_servo
from adcs_mj.analytic.hda import FRAME_STATE_SLICE
from adcs_mj.analytic.loop import PLANT_OUTPUTS, plant_matrices, resolve_filter
from adcs_mj.analytic.sampling import SAMPLED_OUTPUTS, _discrete_ss
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError

__all__ = ["HybridBuilder", "analog_inner_loop", "analog_config", "digital_config",
           "ANALOG_OFF_FIELDS"]

#: Sensor fields of the sampled accelerometer channel, which the analog path does not
#: have (``adcs_mj.config`` refuses them with it); :func:`analog_config` sets them to 0.
ANALOG_OFF_FIELDS = ("delay_s", "adc_bits", "noise_rms_g", "noise_density_g_rthz", "range_g",
                     "resonance_hz", "discharge_time_s", "gain_error_a", "gain_error_b",
                     "transverse_sensitivity")


def analog_config(cfg: DriveConfig, bandwidth_hz: float | None = None) -> DriveConfig:
    """``cfg`` with the analog ADCS path (an analysis's variant of a drive).

    Parameters
    ----------
    cfg : DriveConfig
    bandwidth_hz : float, optional
        ``actuator.current_loop_bandwidth_hz`` (default: ``cfg``'s).

    Returns
    -------
    DriveConfig
        ``adcs.path = "analog"``, the sampled channel's terms (:data:`ANALOG_OFF_FIELDS`)
        and ``C(z)`` off, the sensor's gain error and filter kept.
    """
    from adcs_mj.config import with_overrides

    over = {f"sensor.{name}": 0.0 for name in ANALOG_OFF_FIELDS}
    over.update({"adcs.path": "analog", "adcs.coupling_error": 0.0,
                 "adcs.compensator_num": [1.0], "adcs.compensator_den": [1.0]})
    if bandwidth_hz is not None:
        over["actuator.current_loop_bandwidth_hz"] = float(bandwidth_hz)
    return with_overrides(cfg, over)


def digital_config(cfg: DriveConfig, path: str = "digital", **overrides) -> DriveConfig:
    """``cfg`` with a digital ADCS path (``"digital"`` or ``"decoupled"``): the ideal
    current source those paths assume, whatever ``cfg``'s current loop."""
    from adcs_mj.config import with_overrides

    return with_overrides(cfg, {"adcs.path": path,
                                "actuator.current_loop_bandwidth_hz": math.inf, **overrides})


def analog_inner_loop(cfg: DriveConfig, gain: float, filter=None):
    """The continuous plant with the analog ADCS path and current loop closed.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (``actuator.current_loop_bandwidth_hz``, ``sensor.gain_error``).
    gain : float
        ADCS gain L, V per V of sensor output.
    filter : see :func:`adcs_mj.analytic.loop.resolve_filter`
        The sensor filter, realised as a continuous filter (default ``cfg.sensor.filter``).

    Returns
    -------
    A, Bs, Bd : ndarray
        ``d xi / dt = A xi + Bs s + Bd d`` with ``xi = [x (plant), x_f (filter),
        (i: the coil current, finite bandwidth only)]``, ``s`` the servo's current
        command (A) and ``d`` the disturbances (:data:`~adcs_mj.analytic.loop.LOOP_INPUTS`).
    Ri, Rs, Rd : ndarray
        The coil current ``i = Ri xi + Rs s + Rd d``, A (row, (1, 1), (1, 6)).
    plant : LoopPlant
    sensor_filter : SensorFilter
    """
    f = resolve_filter(cfg.sensor.filter if filter is None else filter,
                       damping_ratio=cfg.sensor.filter_damping_ratio)
    p = plant_matrices(cfg)
    n, nf = p.A.shape[0], f.nstates
    ia = PLANT_OUTPUTS.index("theta_hda_dd")
    g_s = 1.0 + cfg.sensor.gain_error
    # the measured acceleration theta_m = g_s (Ca x + Dda d + Dua i)
    Ca, Dda, Dua = g_s * p.C[ia], g_s * p.Dd[ia], g_s * p.Du[ia, 0]
    g = cfg.actuator.amplifier_a_per_v * gain * cfg.sensor.gain_v_per_rad_s2
    df = f.D[0, 0]
    wb = 2.0 * math.pi * cfg.actuator.current_loop_bandwidth_hz
    finite = math.isfinite(wb)
    nx = n + nf + (1 if finite else 0)
    # i_cmd = s + g (Cf xf + df theta_m), as rows over xi, s, d (before i is substituted)
    if finite:
        Ri = np.zeros((1, nx))
        Ri[0, -1] = 1.0
        Rs, Rd = np.zeros((1, 1)), np.zeros((1, 6))
    else:
        # the algebraic loop i = i_cmd(i), solved exactly
        delta = 1.0 - g * df * Dua
        if abs(delta) < 1e-12:
            raise ScenarioError("gain", gain, "a gain for which the analog ADCS algebraic "
                                f"loop is well posed (1 + g F(inf) c = {delta:.3g} ~ 0)")
        Ri = np.zeros((1, nx))
        Ri[0, :n] = g * df * Ca / delta
        Ri[0, n:n + nf] = g * f.C[0] / delta
        Rs = np.array([[1.0 / delta]])
        Rd = (g * df * Dda / delta)[None, :]
    A = np.zeros((nx, nx))
    Bs = np.zeros((nx, 1))
    Bd = np.zeros((nx, 6))
    # plant: x' = A x + Bd d + Bu i
    A[:n, :n] = p.A
    A[:n] += p.Bu @ Ri
    Bs[:n] += p.Bu @ Rs
    Bd[:n] = p.Bd + p.Bu @ Rd
    # the measured acceleration with i substituted: theta_m = Mx xi + Ms s + Md d
    Mx = np.zeros(nx)
    Mx[:n] = Ca
    Mx += Dua * Ri[0]
    Ms, Md = Dua * Rs[0, 0], Dda + Dua * Rd[0]
    if nf:
        A[n:n + nf, n:n + nf] += f.A
        A[n:n + nf] += np.outer(f.B[:, 0], Mx)
        Bs[n:n + nf, 0] += f.B[:, 0] * Ms
        Bd[n:n + nf] += np.outer(f.B[:, 0], Md)
    if finite:
        # i' = wb (s + g (Cf xf + df theta_m) - i)
        row = np.zeros(nx)
        row[n:n + nf] = g * f.C[0]
        row += g * df * Mx
        row[-1] -= 1.0
        A[-1] = wb * row
        Bs[-1, 0] = wb * (1.0 + g * df * Ms)
        Bd[-1] = wb * g * df * Md
    return A, Bs, Bd, Ri, Rs, Rd, p, f


def _zoh(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    from scipy.linalg import expm

    n, m = B.shape
    E = expm(np.block([[A, B], [np.zeros((m, n + m))]]) * T)
    return E[:n, :n], E[:n, n:]


class HybridBuilder:
    """The analog path's sampled loop, with :class:`~adcs_mj.analytic.discrete._SampledBuilder`'s
    interface (``matrices``, ``poles``, ``T``, ``states``, ``filter``).

    State ``[xi, lead]``: the inner loop's (plant, analog filter, coil current) at the
    sample instants and the digital lead's. Inputs the disturbances ``d_k`` held over
    each sample.
    """

    def __init__(self, cfg: DriveConfig, filter):
        self.cfg = cfg
        self.filter = resolve_filter(cfg.sensor.filter if filter is None else filter,
                                     damping_ratio=cfg.sensor.filter_damping_ratio)
        self.T = cfg.servo.sample_period_s
        config_servo.require_source(cfg, "the analytic detent loop")
        self.lead = _discrete_ss(cfg.servo.detent_lead_num, cfg.servo.detent_lead_den, self.T)
        p = plant_matrices(cfg)
        nl = self.lead[0].shape[0]
        finite = math.isfinite(cfg.actuator.current_loop_bandwidth_hz)
        self.states = p.states + tuple(f"filt_{i + 1}" for i in range(self.filter.nstates)) + (
            ("coil_current",) if finite else ()) + tuple(f"lead_{i + 1}" for i in range(nl))

    def _assemble(self, gain: float, outputs):
        cfg = self.cfg
        A, Bs, Bd, Ri, Rs, Rd, p, _ = analog_inner_loop(cfg, gain, self.filter)
        nx, n = A.shape[0], p.A.shape[0]
        Phi, Gam = _zoh(A, np.hstack([Bs, Bd]), self.T)
        Gs, Gd = Gam[:, :1], Gam[:, 1:]
        Al, Bl, Cl, Dl = self.lead
        nl = Al.shape[0]
        amp, kp = cfg.actuator.amplifier_a_per_v, cfg.servo.detent_gain
        cxe = np.zeros((1, nx))
        cxe[0, :n] = p.C[PLANT_OUTPUTS.index("Xe")]
        # the servo's current command at t_k: s_k = -amp kp lead(Xe_k)
        Sx = -amp * kp * np.hstack([Dl[0, 0] * cxe, Cl])
        Acl = np.block([[Phi, np.zeros((nx, nl))], [Bl @ cxe, Al]])
        Acl += np.vstack([Gs, np.zeros((nl, 1))]) @ Sx
        Bcl = np.vstack([Gd, np.zeros((nl, 6))])
        # outputs at t_k, the sample's command s_k applied
        Ii = np.hstack([Ri, np.zeros((1, nl))]) + Rs @ Sx      # coil current
        Id = Rd
        ia = PLANT_OUTPUTS.index("theta_hda_dd")
        g_s = 1.0 + cfg.sensor.gain_error
        rows_c, rows_d = [], []
        for name in outputs:
            if name == "current":
                rows_c.append(Ii[0])
                rows_d.append(Id[0])
                continue
            key = "theta_hda_dd" if name == "theta_hda_dd_meas" else name
            if key not in PLANT_OUTPUTS:
                raise ScenarioError("output", name, f"one of {list(SAMPLED_OUTPUTS)}")
            i = PLANT_OUTPUTS.index(key)
            c = np.concatenate([p.C[i], np.zeros(nx - n + nl)]) + p.Du[i, 0] * Ii[0]
            d = p.Dd[i] + p.Du[i, 0] * Id[0]
            if name == "theta_hda_dd_meas":
                assert i == ia
                c, d = g_s * c, g_s * d
            rows_c.append(c)
            rows_d.append(d)
        return Acl, Bcl, np.array(rows_c), np.array(rows_d)

    def matrices(self, gain: float, outputs=None):
        """``A, B, C, D`` of the sampled hybrid loop at gain L (inputs ``d_k``)."""
        return self._assemble(gain, SAMPLED_OUTPUTS if outputs is None else outputs)

    def poles(self, gain: float) -> np.ndarray:
        """Poles ``z``, the frame-kinematics states (at z = 1) left out."""
        A = self.matrices(gain, outputs=("Xe",))[0]
        keep = np.ones(A.shape[0], dtype=bool)
        keep[FRAME_STATE_SLICE] = False
        return np.linalg.eigvals(A[np.ix_(keep, keep)])

    def voltage_matrices(self, gain: float, outputs=("Xe",)):
        raise ScenarioError("adcs.path", "analog", "'digital' or 'decoupled' (a voltage "
                            "added at the digital amplifier input, the adaptive gain's "
                            "secondary path, is modelled for the digital paths only)")
