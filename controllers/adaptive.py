"""Self-calibrating ADCS gain (``--gain adaptive``): filtered-x normalised LMS on L.

The ADCS voltage is ``v_k = L_k r_k`` with ``r_k`` the unit-gain ADCS voltage
(``r = F[Q theta_meas]``, digital path; ``r = F[Q (theta_est - c' i_k)]``, decoupled
path; :meth:`AdcsPath.unit`). Around a gain ``L`` the track error is linear in the gain
error: a gain ``L + dL`` adds ``H_sec[dL r]`` to it, with ``H_sec`` the *secondary
path*, the closed detent loop from a voltage added at the amplifier input to the
track error (:func:`adcs_mj.analytic.sampled_voltage_path`, exact for the sampled loop
MuJoCo runs, the decoupled path's algebraic factor included). So

.. math::

    e_k \\approx (L - L^*)\\, x_k / L_0 + e_{res,k}, \\qquad
    x_k = H_{sec}[L_0 r]_k \\ (\\text{tracks})

and the normalised LMS step on ``e^2`` is, per servo sample ``T``,

.. math::

    P_k = P_{k-1} + \\lambda (x_k^2 - P_{k-1}), \\qquad
    L_{k+1} = \\mathrm{clip}\\Big(L_k - \\mu L_0 \\frac{e_k x_k}{\\varepsilon + P_k},
    \\; 0,\\; L_{max}\\Big)

with ``mu = T / tau_L`` (the gain error decays as ``exp(-t / tau_L)``, whatever the
vibration's level), ``lambda = T / tau_P``, ``eps`` a floor on the excitation (tracks^2)
and ``L_max = max_gain_factor * L_opt``. The update is frozen (``L`` held) while the
servo seeks, while the current is clipped at its limit, and for ``hold_s`` after
either (the secondary path is the detent loop's, and linear; the power estimate needs
``~2 tau_P`` to be meaningful). ``H_sec`` is evaluated at the initial gain ``L_0``
with the nominal (error-free) sensor: the controller does not know the sensitivity
error it calibrates. It is realised by balanced truncation (Hankel singular values
above ``reduction_rtol`` of the largest) in modal form (real 1x1 and 2x2 blocks), so
the per-sample cost is a handful of multiplications; see ``docs/adaptive.md``.

Scalar and batched: :class:`AdaptiveDriveServo` runs floats (one drive) or ``(N,)``
arrays (the batched engine) through the same operations in the same order, so world i
of a batch equals its single run bit for bit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np
from scipy.linalg import solve_discrete_lyapunov

from adcs_mj.adcs_paths import path_strategy
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import ScenarioError

from .servo import DriveServo

__all__ = [
    "AdaptationSettings",
    "SecondaryPath",
    "secondary_path",
    "AdaptiveDriveServo",
    "sensor_sensitivity",
    "adaptation_metrics",
    "SETTLE_BAND",
    "STEADY_WINDOW_S",
]

#: The effective gain ``L (1 + e)`` has settled once it stays within this fraction of L_opt.
SETTLE_BAND = 0.02
#: An adaptive run's steady-state metrics are taken over its last this many seconds.
STEADY_WINDOW_S = 0.1


@dataclass(frozen=True)
class AdaptationSettings:
    """Step size, bound and freeze rules of the adaptive gain.

    Attributes
    ----------
    time_constant_s : float
        ``tau_L``, s: ``mu = T / tau_L``; the normalised step makes the gain error
        decay as ``exp(-t / tau_L)`` (for an exact secondary path). 40 ms: from 30 %
        to 2 % in ``ln 15 tau_L`` = 0.11 s, slow enough that the gain's ripple at twice
        an 80 Hz vibration stays below 3 % of the remaining error.
    power_time_constant_s : float
        ``tau_P``, s, of the running power ``P`` of the filtered regressor.
    hold_s : float
        Freeze after a seek (the switch to detent) or a clipped current, and from the
        start of a run, s (``2 tau_P``: the power estimate at 86 % of its value).
    max_gain_factor : float
        ``L_max / L_opt``. 4: the effective gain ``L (1 + e)`` stays below the
        unfiltered digital loop's stability limit (8.28 L_opt) for any sensitivity
        error below +100 %; the other paths' limits are higher (decoupled 33.7,
        lp200/lp400 44-50).
    eps_tracks2 : float
        ``eps``, tracks^2: below this excitation power (the PES the nominal ADCS
        voltage would make, squared) the step shrinks, so that sensor noise alone
        barely moves the gain.
    reduction_rtol : float
        Hankel singular values of ``H_sec`` below this fraction of the largest are
        truncated.
    """

    time_constant_s: float = 0.04
    power_time_constant_s: float = 0.02
    hold_s: float = 0.04
    max_gain_factor: float = 4.0
    eps_tracks2: float = 1e-5
    reduction_rtol: float = 1e-6

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ScenarioError(f.name, v, "a finite number")
            if f.name == "hold_s" and v < 0 or f.name != "hold_s" and v <= 0:
                raise ScenarioError(f.name, v, "a number >= 0" if f.name == "hold_s"
                                    else "a number > 0")


# -- the secondary path ---------------------------------------------------------------------
def _psd_factor(w: np.ndarray) -> np.ndarray:
    """``F`` with ``W = F F^T`` for a symmetric positive semi-definite ``W`` (round-off
    negatives clipped), also when ``W`` is singular (uncontrollable states)."""
    vals, vecs = np.linalg.eigh(0.5 * (w + w.T))
    return vecs * np.sqrt(np.clip(vals, 0.0, None))


def _balanced_truncation(A, B, C, rtol):
    """Square-root balanced truncation of a stable discrete system: ``Ar, Br, Cr, hsv``."""
    wc = solve_discrete_lyapunov(A, B @ B.T)
    wo = solve_discrete_lyapunov(A.T, C.T @ C)
    fc, fo = _psd_factor(wc), _psd_factor(wo)
    u, hsv, vt = np.linalg.svd(fo.T @ fc)
    r = int(np.count_nonzero(hsv > rtol * hsv[0]))
    s = np.diag(hsv[:r] ** -0.5)
    right = fc @ vt[:r].T @ s
    left = s @ u[:, :r].T @ fo.T
    return left @ A @ right, left @ B, C @ right, hsv


class SecondaryPath:
    """``H_sec`` realised as parallel real modes: 1x1 and 2x2 blocks, strictly proper.

    Parameters
    ----------
    A, B, C : ndarray
        A stable discrete system from one input to one output (shapes ``(n, n)``,
        ``(n, 1)``, ``(1, n)``), with no direct feedthrough.
    rtol : float
        Balanced truncation tolerance (relative Hankel singular value).

    Attributes
    ----------
    order : int
        States kept.
    hankel_singular_values : ndarray
        Of the full system, descending.
    real : tuple of (a, b, c)
        First-order modes ``s' = a s + b r``, output ``c s``.
    pairs : tuple of (sigma, omega, b1, b2, c1, c2)
        Second-order modes with poles ``sigma +- j omega``:
        ``s1' = sigma s1 + omega s2 + b1 r``, ``s2' = -omega s1 + sigma s2 + b2 r``,
        output ``c1 s1 + c2 s2``.
    """

    def __init__(self, A, B, C, rtol: float = 1e-6):
        ar, br, cr, hsv = _balanced_truncation(np.asarray(A, float), np.asarray(B, float),
                                               np.asarray(C, float), rtol)
        self.hankel_singular_values = hsv
        self.order = ar.shape[0]
        lam, vec = np.linalg.eig(ar)
        cols, real, pairs = [], [], []
        for j in np.argsort(-np.abs(lam), kind="stable"):
            z, v = lam[j], vec[:, j]
            if abs(z.imag) <= 1e-12 * max(1.0, abs(z)):
                cols.append(("r", z.real, [v.real]))
            elif z.imag > 0:
                cols.append(("c", z, [v.real, v.imag]))
        basis = np.column_stack([c for _, _, vs in cols for c in vs])
        binv = np.linalg.solve(basis, br)[:, 0]
        cv = (cr @ basis)[0]
        i = 0
        for kind, z, _ in cols:
            if kind == "r":
                real.append((float(z), float(binv[i]), float(cv[i])))
                i += 1
            else:
                # A [vr vi] = [vr vi] [[sigma, omega], [-omega, sigma]]: the block the
                # coordinates (s1, s2) advance with
                pairs.append((float(z.real), float(z.imag), float(binv[i]), float(binv[i + 1]),
                              float(cv[i]), float(cv[i + 1])))
                i += 2
        self.real, self.pairs = tuple(real), tuple(pairs)
        if i != self.order:
            raise ValueError("secondary path: a defective (repeated) mode")

    def matrices(self):
        """``A, B, C`` of the modal realisation (for analysis and tests)."""
        n = self.order
        A, B, C = np.zeros((n, n)), np.zeros((n, 1)), np.zeros((1, n))
        i = 0
        for a, b, c in self.real:
            A[i, i], B[i, 0], C[0, i] = a, b, c
            i += 1
        for sg, om, b1, b2, c1, c2 in self.pairs:
            A[i:i + 2, i:i + 2] = [[sg, om], [-om, sg]]
            B[i:i + 2, 0] = b1, b2
            C[0, i:i + 2] = c1, c2
            i += 2
        return A, B, C

    def response(self, z) -> np.ndarray:
        """``C (zI - A)^-1 B`` at the points ``z`` (complex array)."""
        A, B, C = self.matrices()
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        eye = np.eye(self.order)
        return np.array([(C @ np.linalg.solve(zk * eye - A, B))[0, 0] for zk in z])


def _nominal(cfg: DriveConfig) -> DriveConfig:
    """The drive as its controller believes it: no sensitivity errors (it calibrates them)."""
    s = cfg.sensor
    if s.gain_error == 0 and s.gain_error_a == 0 and s.gain_error_b == 0:
        return cfg
    return with_overrides(cfg, {"sensor.gain_error": 0.0, "sensor.gain_error_a": 0.0,
                                "sensor.gain_error_b": 0.0})


@functools.lru_cache(maxsize=256)
def _secondary_path_cached(cfg: DriveConfig, gain: float, corner_hz, rtol: float):
    from adcs_mj.analytic import sampled_voltage_path

    A, Bv, C, Dv, _ = sampled_voltage_path(cfg, gain, "none" if corner_hz is None
                                           else float(corner_hz))
    if abs(float(Dv[0, 0])) > 0.0:
        raise ValueError("secondary path with feedthrough: the track error at t_k "
                         "cannot depend on the voltage applied after it")
    if np.abs(np.linalg.eigvals(A)).max() >= 1.0:
        raise ScenarioError("gain", gain, "an initial ADCS gain at which the detent loop is "
                            "stable (the secondary path is that loop)")
    return SecondaryPath(A, Bv, C, rtol)


def secondary_path(cfg: DriveConfig, gain: float, corner_hz=None, *,
                   rtol: float = 1e-6) -> SecondaryPath:
    """``H_sec`` of a drive, from a voltage at the amplifier input to the track error.

    Parameters
    ----------
    cfg : DriveConfig
        The drive; its sensitivity errors are left out (the controller's belief).
    gain : float
        ADCS gain the loop runs at, V/V (the adaptation's initial gain).
    corner_hz : float or None
        The ADCS sensor low-pass corner, Hz (``None``: unfiltered).
    rtol : float
        Balanced truncation tolerance.

    Returns
    -------
    SecondaryPath
        Tracks per V, at the sample instants.
    """
    return _secondary_path_cached(_nominal(cfg), float(gain), corner_hz, float(rtol))


def sensor_sensitivity(cfg: DriveConfig) -> float:
    """The factor the accelerometer pair's sensitivity errors put on theta_dd, ``(1+e)(1+e_m)``.

    ``e_m = (e_a + e_b) / 2`` is the pair's mean own error (their difference leaks the
    linear acceleration instead, see ``docs/sensors.md``).
    """
    s = cfg.sensor
    return (1.0 + s.gain_error) * (1.0 + 0.5 * (s.gain_error_a + s.gain_error_b))


def adaptation_metrics(time_s, gain_trace, cfg: DriveConfig, initial_gain: float) -> dict:
    """The JSON keys of an adaptive run.

    Parameters
    ----------
    time_s, gain_trace : ndarray
        Sample times (s) and the gain L the controller applied at each (V/V).
    cfg : DriveConfig
        The drive (``L_opt`` and the sensor's sensitivity errors).
    initial_gain : float
        L at the start, V/V.

    Returns
    -------
    dict
        ``adcs_gain_initial``, ``adcs_gain_final`` (V/V, the units of ``--gain``),
        ``adcs_gain_optimum`` (``L_opt / ((1+e)(1+e_m))``: the L that makes the
        effective gain ``L_opt``) and ``adaptation_settle_s`` (the first time after
        which ``|L (1+e)(1+e_m) / L_opt - 1| <=`` :data:`SETTLE_BAND` holds to the end;
        ``None`` if it does not hold at the end).
    """
    g = np.asarray(gain_trace, dtype=float)
    t = np.asarray(time_s, dtype=float)
    sens = sensor_sensitivity(cfg)
    lopt = cfg.l_opt
    with np.errstate(invalid="ignore"):
        off = np.flatnonzero(~(np.abs(g * sens / lopt - 1.0) <= SETTLE_BAND))
    if off.size == 0:
        settle = 0.0
    elif off[-1] + 1 < len(t):
        settle = float(t[off[-1] + 1])
    else:
        settle = None
    return {"adcs_gain_initial": float(initial_gain), "adcs_gain_final": float(g[-1]),
            "adcs_gain_optimum": lopt / sens, "adaptation_settle_s": settle}


# -- the servo ------------------------------------------------------------------------------
class AdaptiveDriveServo(DriveServo):
    """:class:`DriveServo` whose ADCS gain calibrates itself (module docstring).

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    gain : "opt", float or sequence
        The initial gain ``L_0`` (default ``"opt"``: the nominal ``L_opt``, wrong by the
        sensor's ``1 + e``); one per world for a batch.
    filter, profile, start
        As for :class:`DriveServo`.
    settings : AdaptationSettings, optional
        Step size, bound, freeze rules.

    Attributes
    ----------
    adcs_gain : float or ndarray
        The gain L applied at the latest sample, V/V (telemetry ``ctl_adcs_gain``).
    initial_gain : float or ndarray
        ``L_0``, V/V.
    max_gain : float or ndarray
        ``L_max``, V/V.
    secondary : SecondaryPath or tuple of SecondaryPath
        ``H_sec`` (one per world in a batch).
    settings : AdaptationSettings
    """

    telemetry = DriveServo.telemetry + ("adcs_gain",)

    __slots__ = ("settings", "secondary", "initial_gain", "max_gain", "adcs_gain",
                 "_cfgs", "_L", "_P", "_hold", "_hold_n", "_mu", "_lam", "_eps", "_lmax",
                 "_reals", "_pairs", "_sr", "_sp", "_kdec")

    def __init__(self, cfg: DriveConfig, *, gain="opt", filter=None, profile: str = "ptos",
                 start: str = "seek", settings: AdaptationSettings | None = None):
        if path_strategy(cfg.adcs.path).runs_in_amplifier:
            raise ScenarioError("gain", "adaptive", "'opt' or a number with adcs.path = "
                                f"{cfg.adcs.path!r} (the self-calibrating gain adapts a "
                                "digital path)")
        self.secondary = None
        self.settings = AdaptationSettings() if settings is None else settings
        super().__init__(cfg, gain=gain, filter=filter, profile=profile, start=start)

    @classmethod
    def for_worlds(cls, cfgs, *, gain, filter=None, profile: str = "ptos",
                   start: str = "seek", settings: AdaptationSettings | None = None):
        """One batched adaptive servo for N drives (see :meth:`DriveServo.for_worlds`).

        Each world's secondary path is its own drive's; they must have the same modal
        structure (drives that differ only in their sensitivity errors share one).
        """
        cfgs = list(cfgs)
        servo = super().for_worlds(cfgs, gain=gain, filter=filter, profile=profile,
                                   start=start)
        if settings is not None:
            servo.settings = settings
        servo._build(cfgs)
        servo.reset(target_tracks=0.0, n_worlds=len(cfgs))
        return servo

    def _build(self, cfgs) -> None:
        """Secondary path(s), step constants and bound, per world when batched."""
        st, adcs = self.settings, self.adcs
        corners = (adcs.corner_hz if isinstance(adcs.corner_hz, list)
                   else [adcs.corner_hz] * len(cfgs))
        gains = np.broadcast_to(np.asarray(adcs.gain, dtype=float), (len(cfgs),))
        paths = [secondary_path(c, g, f, rtol=st.reduction_rtol)
                 for c, g, f in zip(cfgs, gains, corners, strict=True)]
        shape = {(len(p.real), len(p.pairs)) for p in paths}
        if len(shape) != 1:
            raise ScenarioError("cfgs", [c.name if hasattr(c, "name") else "drive" for c in cfgs],
                                "drives whose secondary paths have the same modal structure "
                                f"(got {sorted(shape)}; simulate them in separate batches)")
        self._cfgs = cfgs
        period = cfgs[0].servo.sample_period_s
        self._mu = period / st.time_constant_s
        self._lam = period / st.power_time_constant_s
        self._eps = st.eps_tracks2
        self._hold_n = int(round(st.hold_s / period))
        if self.adcs._per_world is None:
            g0 = float(gains[0])
            p = paths[0]
            self.secondary = p
            self.initial_gain = g0
            self._lmax = st.max_gain_factor * cfgs[0].l_opt
            # L_0 folded into the modes' inputs: x = H_sec[L_0 r], tracks
            self._reals = tuple((a, g0 * b, c) for a, b, c in p.real)
            self._pairs = tuple((s, w, g0 * b1, g0 * b2, c1, c2)
                                for s, w, b1, b2, c1, c2 in p.pairs)
            self._mu = self._mu * g0
        else:
            g0 = np.array(gains)
            self.secondary = tuple(paths)
            self.initial_gain = g0
            self._lmax = np.array([st.max_gain_factor * c.l_opt for c in cfgs])

            def col(rows, j):
                return np.array([r[j] for r in rows])

            self._reals = tuple(
                (col(m, 0), g0 * col(m, 1), col(m, 2))
                for m in zip(*(p.real for p in paths), strict=True))
            self._pairs = tuple(
                (col(m, 0), col(m, 1), g0 * col(m, 2), g0 * col(m, 3), col(m, 4), col(m, 5))
                for m in zip(*(p.pairs for p in paths), strict=True))
            self._mu = self._mu * g0
        self.max_gain = self._lmax

    # -- protocol ---------------------------------------------------------------
    def reset(self, *, target_tracks, n_worlds=None) -> None:
        """Start a run: as :meth:`DriveServo.reset`, with L back at ``L_0`` and held
        for ``hold_s`` (the power estimate starts at zero)."""
        super().reset(target_tracks=target_tracks, n_worlds=n_worlds)
        if not self.adcs.unit_gain_is_exact():  # it adapts the unit-gain output, not sample
            raise ScenarioError("gain", "adaptive", "'opt' or a number with adcs.path = "
                                f"{self.cfg.adcs.path!r} (the self-calibrating gain adapts "
                                "the unit-gain output of a path that keeps AdcsPath's own "
                                "sample, free and commit; docs/adaptive.md)")
        n = self.n_worlds
        if self.secondary is None or (n is not None) != isinstance(self.secondary, tuple):
            self._build([self.cfg] * (1 if n is None else n))
        ad = self.adcs
        zero = 0.0 if n is None else np.zeros(n)
        self._L = self.initial_gain if n is None else np.array(self.initial_gain, dtype=float)
        self.adcs_gain = self._L
        self._P = zero
        self._hold = float(self._hold_n) if n is None else np.full(n, float(self._hold_n))
        self._sr = [zero] * len(self._reals)
        self._sp = [zero] * (2 * len(self._pairs))
        # decoupled: i = amp (u + L r_free) / (1 + kdec L), kdec = amp b0 Q c'
        b0 = 1.0 if ad.filter_b is None else ad._b0
        self._kdec = self._amp * b0 * ad._q * ad._c

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        """Coil current for the coming servo period, A (module docstring)."""
        if self._batched:
            return self._update_adaptive_batched(pes_tracks, arm_velocity_rad_s,
                                                 accel_a_m_s2, accel_b_m_s2)
        L = self._adapt(pes_tracks)
        seeking = not self._detent  # the switching sample's current is the seek law's
        ad = self.adcs
        if self._dec:
            r_free = ad.unit_free(accel_a_m_s2, accel_b_m_s2)
            u = self._servo_voltage(pes_tracks, arm_velocity_rad_s)
            i = self._amp * (u + L * r_free) / (1.0 + self._kdec * L)
        else:
            r = ad.unit(accel_a_m_s2, accel_b_m_s2)
            u = self._servo_voltage(pes_tracks, arm_velocity_rad_s)
            i = self._amp * (u + L * r)
        clipped = False
        if i > self._lim:
            i, clipped = self._lim, True
        elif i < self._nlim:
            i, clipped = self._nlim, True
        if self._dec:
            r = ad.unit_commit(i)
        self.adcs_v = L * r
        self._observe(r, seeking or clipped)
        return i

    def _output(self):
        """``x_k = H_sec[L_0 r]_k``, tracks: the modes' outputs (r up to k-1)."""
        x = 0.0
        for (_, _, c), s in zip(self._reals, self._sr, strict=True):
            x = x + c * s
        sp = self._sp
        for j, pair in enumerate(self._pairs):
            x = x + pair[4] * sp[2 * j] + pair[5] * sp[2 * j + 1]
        return x

    def _adapt(self, pes):
        """The step at sample k from ``e_k`` and ``x_k`` (which holds ``r`` up to k-1)."""
        x = self._output()
        P = self._P + self._lam * (x * x - self._P)
        self._P = P
        if self._hold > 0.0:
            self._hold -= 1.0
        else:
            L = self._L - self._mu * pes * x / (self._eps + P)
            if L < 0.0:
                L = 0.0
            elif L > self._lmax:
                L = self._lmax
            self._L = L
        self.adcs_gain = self._L
        return self._L

    def _observe(self, r, freeze) -> None:
        """Advance ``H_sec`` with this sample's unit-gain voltage; re-arm the hold."""
        self._sr = [a * s + b * r for (a, b, _), s in zip(self._reals, self._sr, strict=True)]
        sp = self._sp
        out = []
        for j, (sg, om, b1, b2, _, _) in enumerate(self._pairs):
            s1, s2 = sp[2 * j], sp[2 * j + 1]
            out.append(sg * s1 + om * s2 + b1 * r)
            out.append(sg * s2 - om * s1 + b2 * r)
        self._sp = out
        if freeze:
            self._hold = float(self._hold_n)

    def _update_adaptive_batched(self, pes, vel, acc_a, acc_b):
        """Numpy version of :meth:`update`: the same operations, masked."""
        L = self._adapt_batched(pes)
        seeking = ~self._detent
        ad = self.adcs
        if self._dec:
            r_free = ad.unit_free(acc_a, acc_b)
            u = self._servo_voltage_batched(pes, vel)
            raw = self._amp * (u + L * r_free) / (1.0 + self._kdec * L)
        else:
            r = ad.unit(acc_a, acc_b)
            u = self._servo_voltage_batched(pes, vel)
            raw = self._amp * (u + L * r)
        i = np.minimum(np.maximum(raw, self._nlim), self._lim)
        clipped = (raw > self._lim) | (raw < self._nlim)
        if self._dec:
            r = ad.unit_commit(i)
        self.adcs_v = L * r
        self._observe_batched(r, seeking | clipped)
        return i

    def _adapt_batched(self, pes):
        x = self._output()
        P = self._P + self._lam * (x * x - self._P)
        self._P = P
        active = self._hold <= 0.0
        L = self._L - self._mu * pes * x / (self._eps + P)
        L = np.minimum(np.maximum(L, 0.0), self._lmax)
        self._L = np.where(active, L, self._L)
        self._hold = np.where(active, self._hold, self._hold - 1.0)
        self.adcs_gain = self._L
        return self._L

    def _observe_batched(self, r, freeze) -> None:
        self._observe(r, False)
        self._hold = np.where(freeze, float(self._hold_n), self._hold)
