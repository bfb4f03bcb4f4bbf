"""The ADCS path: measured HDA angular acceleration, filtered and scaled, in volts.

Per servo sample, from the two accelerometer readings ``a_A``, ``a_B`` (m/s^2) as the
sensor channel delivers them (:mod:`adcs_mj.physics.sensors`: delay, sensitivity error
and noise are the sensor's, not the controller's):

.. math::

    \\ddot\\theta_{meas} = \\frac{a_A - a_B}{s}, \\qquad
    v_{ADCS} = F(z)\\,[\\,L\\, Q\\, \\ddot\\theta_{meas}\\,]

with ``s = cfg.sensor.separation_m``, ``Q = cfg.sensor.gain_v_per_rad_s2``, ``L`` the
ADCS gain and ``F`` the optional two-pole low-pass
``wc^2 / (s^2 + 2 zeta wc s + wc^2)`` (unity DC gain,
``zeta = cfg.sensor.filter_damping_ratio``) discretised with
:func:`~adcs_mj.controllers.discretize.tustin` at the servo period and run as a
direct-form-II-transposed difference equation. ``F`` is linear, so scaling its input by
``L Q`` equals the source's ``L * F(Q theta_dd)``; doing it first saves one
multiplication per sample. Unfiltered, ``v_ADCS = (L Q) * theta_dd`` exactly.

``adcs.compensator_num`` / ``compensator_den`` (``C(z)``, e.g. from ``adcs-mj design``)
add a stage after the filter, ``v_ADCS = C(z) F(z) [L Q theta_dd_meas]``, run as a
direct-form-II-transposed difference equation of any order with ``a[0]`` normalised
to 1 (:func:`compensator_coefficients`); the identity default skips it, so a drive
without one computes exactly what it did before.

``adcs.path = "decoupled"`` (:meth:`AdcsPath.free` / :meth:`AdcsPath.commit`): the sample
``theta_meas`` still holds the reaction of the current held before it,
``theta_meas = theta_d - c i_(k-1)`` with ``c`` the coil-to-HDA coupling
(:func:`adcs_mj.analytic.loop.coil_coupling`, times ``1 + adcs.coupling_error``). The
path adds ``c i_(k-1)`` back, and the servo solves the algebraic loop of the sample,
``i = amp (u + F[L Q (theta_est - c i)])``, as the continuous loop does:
``i = amp (u + v_free) / (1 + amp b0 L Q c)`` with ``v_free`` the path's output for
``theta_est`` and ``b0`` its direct feedthrough (filter's times compensator's).

The same object serves one drive (floats) or N drives at once (``(N,)`` arrays): the
per-sample arithmetic has no branch, so world i of a batch is bit-identical to the
scalar run with world i's parameters. Gain and filter can be given per world.
"""

from __future__ import annotations

import math
from numbers import Integral

import numpy as np

from adcs_mj.accel_pair import angular_acceleration
from adcs_mj.adcs_paths import path_strategy
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.filter_value import Filter

from .discretize import tustin
from .gain import Gain

__all__ = [
    "AdcsPath",
    "resolve_gain",
    "resolve_filter_corners",
    "sensor_filter_coefficients",
    "compensator_coefficients",
]

def resolve_gain(cfg: DriveConfig, gain) -> float | np.ndarray:
    """The ADCS gain L as a number (or one per world): :meth:`Gain.resolve`'s value.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (for ``L_opt``).
    gain : Gain, "opt", float, or sequence
        ``"opt"`` is ``cfg.l_opt``; ``0`` turns ADCS off; a 1-D sequence gives one gain
        per world; a :class:`~adcs_mj.controllers.gain.Gain` is read as resolved.

    Returns
    -------
    float or ndarray
        L in V per V of sensor output.

    Raises
    ------
    ScenarioError
        If ``gain`` is another string, not finite, negative, or not 1-D.
    """
    return Gain.resolve(cfg, gain).value


def resolve_filter_corners(cfg: DriveConfig, filter=None) -> float | None | list:
    """Corner frequency of the servo's sensor low-pass (or one per world).

    The digital ADCS path runs named or corner-frequency low-passes only; the analytic
    loop's :func:`adcs_mj.analytic.resolve_filter` also takes any continuous system.

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    filter : str, float, sequence or None
        ``"none"``, ``"lp200"``, ``"lp400"``, a corner in Hz below half the servo rate,
        or a sequence of these (one per world); ``None`` takes ``cfg.sensor.filter``.

    Returns
    -------
    float, None or list
        Corner in Hz, ``None`` for no filter, or a list of those per world.

    Raises
    ------
    ScenarioError
        On an unknown name, a corner <= 0 or at/above half the servo rate, or an
        empty or nested sequence.
    """
    return Filter.resolve(cfg, filter).corners


def sensor_filter_coefficients(cfg: DriveConfig, corner_hz: float | None):
    """Tustin coefficients of the two-pole sensor low-pass at the servo period.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (servo rate and ``sensor.filter_damping_ratio``).
    corner_hz : float or None
        Corner frequency ``wc / 2 pi``, Hz; ``None`` gives the identity filter.

    Returns
    -------
    b, a : ndarray
        Length-3 coefficients in descending powers of z, ``a[0] == 1``.

    Notes
    -----
    .. math:: F(s) = \\frac{\\omega_c^2}{s^2 + 2 \\zeta \\omega_c s + \\omega_c^2}
    """
    if corner_hz is None:
        return np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    wc = 2.0 * math.pi * corner_hz
    zeta = cfg.sensor.filter_damping_ratio
    return tustin([wc * wc], [1.0, 2.0 * zeta * wc, wc * wc], cfg.servo.sample_period_s)


def compensator_coefficients(cfg: DriveConfig):
    """The ADCS compensator ``C(z)`` as difference-equation coefficients, or None.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (``adcs.compensator_num``, ``adcs.compensator_den``).

    Returns
    -------
    (b, a) or None
        Both of length ``n + 1`` (``n = len(den) - 1``, the order; ``b`` zero-padded
        in front, since the coefficients are in descending powers of z), ``a[0] == 1``:
        ``y_k = sum_i b_i x_(k-i) - sum_(i>=1) a_i y_(k-i)``. ``None`` for the
        identity (no compensator).
    """
    if not cfg.adcs.has_compensator:
        return None
    num = np.asarray(cfg.adcs.compensator_num, dtype=float)
    den = np.asarray(cfg.adcs.compensator_den, dtype=float)
    b = np.concatenate([np.zeros(len(den) - len(num)), num]) / den[0]
    return b, den / den[0]


def _pad(coeffs, n: int) -> np.ndarray:
    """Coefficients of order ``n``: trailing zeros add states that stay exactly 0."""
    return np.concatenate([coeffs, np.zeros(n + 1 - len(coeffs))])


def _per_world_len(**params) -> tuple[int | None, str | None]:
    """Common number of worlds of the per-world parameters, checking they agree."""
    n, who = None, None
    for name, value in params.items():
        if isinstance(value, (list, np.ndarray)):
            m = len(value)
            if n is not None and m != n:
                raise ScenarioError(name, value, f"{n} per-world values, like {who}; got {m}")
            n, who = m, name
    return n, who


def _check_n_worlds(n_worlds, per_world: int | None, who: str | None) -> int | None:
    """Validate reset()'s n_worlds against the per-world parameters."""
    if n_worlds is None:
        if per_world is not None:
            raise ScenarioError("n_worlds", None,
                                f"{per_world} ({who} has one value per world)")
        return None
    if isinstance(n_worlds, bool) or not isinstance(n_worlds, Integral) or n_worlds < 1:
        raise ScenarioError("n_worlds", n_worlds, "None (one drive) or an integer >= 1")
    if per_world is not None and n_worlds != per_world:
        raise ScenarioError("n_worlds", n_worlds,
                            f"{per_world} ({who} has one value per world)")
    return int(n_worlds)


class AdcsPath:
    """The ADCS feed-forward: accelerometer readings in, amplifier-input volts out.

    Parameters
    ----------
    cfg : DriveConfig
        The drive: sensor gain, separation, filter damping, servo rate.
    gain : "opt", float or sequence
        ADCS gain L (see :func:`resolve_gain`); default ``"opt"`` = ``cfg.l_opt``.
    filter : str, float, sequence or None
        Sensor low-pass (see :func:`resolve_filter_corners`); default ``cfg.sensor.filter``.

    Attributes
    ----------
    gain : float or ndarray
        L, V/V.
    corner_hz : float, None or list
        Filter corner(s), Hz.
    filter_b, filter_a : ndarray or None
        Tustin coefficients, shape (3,) (one filter) or (N, 3) (per world); ``None``
        when unfiltered.
    comp_b, comp_a : ndarray or None
        The compensator's coefficients (:func:`compensator_coefficients`), shape
        (n + 1,) or (N, n + 1) (per world, see :meth:`set_compensators`); ``None``
        without one.
    sample : callable
        ``sample(a_A, a_B)``: this run's per-sample voltage, V (chosen in
        :meth:`reset`; :meth:`voltage` calls it; a path may wrap it).
    scaled_gain : float or ndarray
        ``L Q``, V per rad/s^2 (after :meth:`reset`).
    separation_m : float
        The pair's separation ``sensor.separation_m``, m.
    coupling : float or ndarray
        The decoupled path's coefficient ``c'``, rad/s^2 per A (0 on the others).

    Examples
    --------
    >>> from adcs_mj.config import DriveConfig
    >>> path = AdcsPath(DriveConfig(), gain=1e-3)
    >>> path.reset()
    >>> round(path.voltage(0.05, 0.0), 12)   # 1 rad/s^2 over 5 cm, Q = 1 V/(rad/s^2)
    0.001
    """

    __slots__ = (
        "cfg", "gain", "filter", "corner_hz", "filter_b", "filter_a", "decoupled", "coupling",
        "n_worlds", "_per_world", "_who", "sample", "scaled_gain", "separation_m",
        "_b0", "_b1", "_b2", "_a1", "_a2", "_s1", "_s2", "_zero",
        "_c", "_i_prev", "_theta", "_q",
        "comp_b", "comp_a", "_cb", "_ca", "_cs", "_cn", "_cb0", "_stage",
    )

    # -- the path's strategy: what the servo, the engine, the analytic model and the
    # comparison study read of it (docs/architecture.md, "The ADCS path") ---------
    #: The ``adcs.path`` value this class runs (:mod:`adcs_mj.adcs_paths`).
    name = "digital"
    #: Whether the servo solves the sample's algebraic loop (:meth:`free`, :meth:`commit`).
    solves_algebraic_loop = False
    #: Whether the ADCS runs in the amplifier (the engine's analog stepper and the
    #: analytic model's hybrid loop), the servo adding none.
    runs_in_amplifier = False

    @classmethod
    def analytic_stage(cls, cfg: DriveConfig):
        """An extra stage the path runs after the filter and ``C(z)``, for the sampled
        analytic loop (:mod:`adcs_mj.analytic.discrete`).

        Returns
        -------
        (num, den) or None
            Coefficients in descending powers of z (``den[0] != 0``), or ``None`` when
            the path computes exactly ``C(z) F(z) [L Q theta_dd_meas]``.
        """
        return None

    @classmethod
    def comparison_rows(cls, base: DriveConfig) -> dict:
        """The rows of the compensator comparison (report section 12) on this path.

        Parameters
        ----------
        base : DriveConfig
            The drive with a digital path, ideal current source and no ``C(z)``.

        Returns
        -------
        dict
            Row label -> the drive of that row (none: the path is not compared).
        """
        return {}

    def __init__(self, cfg: DriveConfig, *, gain="opt", filter=None):
        self.cfg = cfg
        self.gain = resolve_gain(cfg, gain)
        self.filter = Filter.resolve(cfg, filter)
        self.corner_hz = self.filter.corners
        self._per_world, self._who = _per_world_len(gain=self.gain, filter=self.corner_hz)
        if isinstance(self.corner_hz, list):
            bs, as_ = zip(*(sensor_filter_coefficients(cfg, c) for c in self.corner_hz),
                          strict=True)
            if all(c is None for c in self.corner_hz):
                self.filter_b = self.filter_a = None
            else:
                self.filter_b, self.filter_a = np.array(bs), np.array(as_)
        elif self.corner_hz is None:
            self.filter_b = self.filter_a = None
        else:
            self.filter_b, self.filter_a = sensor_filter_coefficients(cfg, self.corner_hz)
        # a subclass is its own path; the base class runs the configuration's
        kind = path_strategy(cfg.adcs.path) if type(self) is AdcsPath else type(self)
        self.decoupled = kind.solves_algebraic_loop
        self.coupling = 0.0
        if self.decoupled:
            from adcs_mj.analytic.loop import coil_coupling

            self.coupling = coil_coupling(cfg) * (1.0 + cfg.adcs.coupling_error)
        coeffs = compensator_coefficients(cfg)
        self.comp_b, self.comp_a = (None, None) if coeffs is None else coeffs
        self.n_worlds = None
        self.reset(n_worlds=self._per_world)

    def set_compensators(self, coefficients) -> None:
        """One compensator per world (the batched servo of ``DriveServo.for_worlds``).

        Parameters
        ----------
        coefficients : sequence of (b, a) or None
            Each world's :func:`compensator_coefficients`. Orders may differ: the
            shorter are zero-padded (their extra states stay exactly 0, so world i
            still equals its scalar run).
        """
        coefficients = list(coefficients)
        if all(c is None for c in coefficients):
            self.comp_b = self.comp_a = None
        else:
            n = max(len(c[1]) - 1 for c in coefficients if c is not None)
            ident = (np.array([1.0]), np.array([1.0]))
            pairs = [ident if c is None else c for c in coefficients]
            self.comp_b = np.array([_pad(b, n) for b, _ in pairs])
            self.comp_a = np.array([_pad(a, n) for _, a in pairs])
        self.reset(n_worlds=len(coefficients))

    @property
    def direct_feedthrough(self) -> float | np.ndarray:
        """The filter's times the compensator's direct feedthrough, ``b0 cb0`` (V/V):
        the share of this sample's input in this sample's output, which the decoupled
        path's algebraic loop needs (after :meth:`reset`)."""
        b0 = 1.0 if self.filter_b is None else self._b0
        return b0 * self._cb0

    @property
    def filtered(self) -> bool:
        """Whether a low-pass runs on the sensor signal (in any world)."""
        return self.filter_b is not None

    def reset(self, n_worlds: int | None = None) -> None:
        """Clear the filter state.

        Parameters
        ----------
        n_worlds : int, optional
            ``None`` for one drive (floats), ``N`` for ``(N,)`` arrays.

        Raises
        ------
        ScenarioError
            If ``n_worlds`` disagrees with a per-world parameter.
        """
        n = _check_n_worlds(n_worlds, self._per_world, self._who)
        self.n_worlds = n
        # numpy multiplies element by element with the same rounding as floats
        self.scaled_gain = self.gain * self.cfg.sensor.gain_v_per_rad_s2
        self._q = self.cfg.sensor.gain_v_per_rad_s2
        zero = 0.0 if n is None else np.zeros(n)
        self._zero = zero
        self.separation_m = self.cfg.sensor.separation_m
        if self.filter_b is not None:
            b, a = self.filter_b, self.filter_a
            if b.ndim == 1:
                self._b0, self._b1, self._b2 = (float(x) for x in b)
                self._a1, self._a2 = float(a[1]), float(a[2])
            else:
                self._b0, self._b1, self._b2 = (b[:, i].copy() for i in range(3))
                self._a1, self._a2 = a[:, 1].copy(), a[:, 2].copy()
            self._s1 = zero
            self._s2 = zero
        self.sample = self._plain if self.filter_b is None else self._filtered
        self._stage = self.comp_b is not None
        self._cb0 = 1.0
        if self._stage:
            b, a = self.comp_b, self.comp_a
            self._cn = b.shape[-1] - 1
            if b.ndim == 1:
                self._cb = [float(x) for x in b]
                self._ca = [float(x) for x in a]
            else:
                self._cb = [b[:, i].copy() for i in range(b.shape[1])]
                self._ca = [a[:, i].copy() for i in range(a.shape[1])]
            self._cb0 = self._cb[0]
            self._cs = [zero] * self._cn
            self.sample = self._plain_comp if self.filter_b is None else self._filtered_comp
        # the decoupled path: its coefficient, the previous current, this sample's estimate
        self._c = self.coupling
        self._i_prev = zero
        self._theta = zero


    def voltage(self, accel_a_m_s2, accel_b_m_s2):
        """ADCS amplifier-input voltage for this sample, V (advances the filter).

        Parameters
        ----------
        accel_a_m_s2, accel_b_m_s2 : float or ndarray
            Tangential readings of accelerometers A and B, m/s^2.

        Returns
        -------
        float or ndarray
            ``F[L Q theta_dd_meas]``, V.
        """
        return self.sample(accel_a_m_s2, accel_b_m_s2)

    def free(self, accel_a_m_s2, accel_b_m_s2):
        """Decoupled path, first half: the filter's output for this sample's estimate, V.

        ``theta_est = (a_A - a_B) / s + c i_(k-1)``; no state changes until
        :meth:`commit` hands in the current the servo settled on.
        """
        theta = (angular_acceleration(accel_a_m_s2, accel_b_m_s2, self.separation_m)
                 + self._c * self._i_prev)
        self._theta = theta
        x = self.scaled_gain * theta
        if self.filter_b is not None:
            x = self._s1 + self._b0 * x
        if self._stage:
            return (self._cs[0] + self._cb0 * x) if self._cn else self._cb0 * x
        return x

    def commit(self, current_a):
        """Decoupled path, second half: advance the filter with ``theta_est - c i``, V.

        Returns the ADCS voltage the sample actually applied.
        """
        self._i_prev = current_a
        x = self._low_pass(self.scaled_gain * (self._theta - self._c * current_a))
        return self._compensate(x) if self._stage else x

    # -- unit gain, for a gain applied after the path (controllers/adaptive.py) -----
    def unit(self, accel_a_m_s2, accel_b_m_s2):
        """Digital path at unit gain: ``F[Q theta_dd_meas]``, V (advances the filter).

        A time-varying gain multiplies this output (``v = L_k F[Q theta]``), so that
        the adaptation's regressor is the filter's output itself.
        """
        return self._low_pass(
            self._q * angular_acceleration(accel_a_m_s2, accel_b_m_s2, self.separation_m))

    def unit_free(self, accel_a_m_s2, accel_b_m_s2):
        """Decoupled path at unit gain, first half: ``s1 + b0 Q theta_est``, V.

        As :meth:`free` without the gain; the servo solves
        ``i = amp (u + L r_free) / (1 + amp b0 L Q c')``.
        """
        theta = (angular_acceleration(accel_a_m_s2, accel_b_m_s2, self.separation_m)
                 + self._c * self._i_prev)
        self._theta = theta
        x = self._q * theta
        if self.filter_b is None:
            return x
        return self._s1 + self._b0 * x

    def unit_commit(self, current_a):
        """Decoupled path at unit gain, second half: ``F[Q (theta_est - c' i)]``, V."""
        self._i_prev = current_a
        return self._low_pass(self._q * (self._theta - self._c * current_a))

    def unit_gain_is_exact(self) -> bool:
        """Whether :meth:`unit` / :meth:`unit_free` / :meth:`unit_commit` are this path at
        ``L = 1``: true unless the instance's ``sample`` (after :meth:`reset`), ``free`` or
        ``commit`` is not this class's own (a path that rewrites them, as a delayed one
        does, is not what the unit-gain methods compute; the adaptive gain refuses it).
        """
        cls = type(self)
        if cls.free is not AdcsPath.free or cls.commit is not AdcsPath.commit:
            return False
        own = (AdcsPath._plain, AdcsPath._filtered, AdcsPath._plain_comp,
               AdcsPath._filtered_comp)
        return getattr(self.sample, "__func__", None) in own

    def _low_pass(self, x):
        """One sample of the sensor low-pass (the identity unfiltered), advancing its state.

        The digital path's hot :meth:`_filtered` runs the same lines inline.
        """
        if self.filter_b is None:
            return x
        # direct form II transposed, in scipy.signal.lfilter's order of operations
        y = self._s1 + self._b0 * x
        self._s1 = (self._s2 + x * self._b1) - y * self._a1
        self._s2 = x * self._b2 - y * self._a2
        return y

    # -- the two per-sample variants (chosen in reset) --------------------------
    # (a_A - a_B) / s is adcs_mj.accel_pair.angular_acceleration, inlined: the hot path
    # (tests/test_accel_pair.py checks the two agree bit for bit)
    def _plain(self, accel_a_m_s2, accel_b_m_s2):
        return self.scaled_gain * ((accel_a_m_s2 - accel_b_m_s2) / self.separation_m)

    def _filtered(self, accel_a_m_s2, accel_b_m_s2):
        x = self.scaled_gain * ((accel_a_m_s2 - accel_b_m_s2) / self.separation_m)
        # direct form II transposed, in scipy.signal.lfilter's order of operations
        y = self._s1 + self._b0 * x
        self._s1 = (self._s2 + x * self._b1) - y * self._a1
        self._s2 = x * self._b2 - y * self._a2
        return y

    # the compensator C(z) after the filter: direct form II transposed of order n,
    # the biquad's order of operations generalised (s_n is 0, so it is left out)
    def _compensate(self, x):
        b, a, s, n = self._cb, self._ca, self._cs, self._cn
        if n == 0:
            return b[0] * x
        y = s[0] + b[0] * x
        for j in range(n - 1):
            s[j] = (s[j + 1] + x * b[j + 1]) - y * a[j + 1]
        s[n - 1] = x * b[n] - y * a[n]
        return y

    def _plain_comp(self, accel_a_m_s2, accel_b_m_s2):
        return self._compensate(
            self.scaled_gain * angular_acceleration(accel_a_m_s2, accel_b_m_s2,
                                                    self.separation_m))

    def _filtered_comp(self, accel_a_m_s2, accel_b_m_s2):
        return self._compensate(self._filtered(accel_a_m_s2, accel_b_m_s2))
