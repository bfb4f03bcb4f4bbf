"""The measurement seam: the plant's state in, what the digital servo sees out.

At servo sample k (``t_k = k T``) a controller is given four measurements (see
``docs/timing.md``):

- ``pes_tracks = K_tpd * phi(t_k) - target`` from the arm hinge angle ``phi`` relative
  to the HDA;
- ``arm_velocity_rad_s = dphi/dt(t_k)``;
- ``accel_a_m_s2``, ``accel_b_m_s2``: the two accelerometers' tangential readings,
  taken ``sensor.delay_s`` before the sample (0: at ``t_k``) with the inputs then held,
  then scaled by the sensitivity error and summed with the noise:

  .. math:: a_{meas} = (1 + e)\\, a(t_k - \\delta) + \\sigma z

The engine (:mod:`adcs_mj.simulation.engine`) takes the raw readings from MuJoCo at
the physics step the delay names and hands them to an
:class:`AccelerometerChannel`, which owns the delay line, the gain error and the noise
streams; controllers never see MuJoCo's indices or buffers.

Noise stream
------------
World ``i`` owns ``numpy.random.default_rng(seed_i)``; the noise of accelerometer A at
sample k is ``sigma * z[2k]`` and of B ``sigma * z[2k + 1]``, ``z`` that Generator's
standard-normal stream and ``sigma = noise_rms_g * g``. The stream is drawn in blocks
(a Generator fills arrays element by element, so blocks do not change it).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from adcs_mj import sensor_terms
from adcs_mj.accel_pair import angular_acceleration  # noqa: F401 (defined there)
from adcs_mj.config import DriveConfig
from adcs_mj.constants import STANDARD_GRAVITY_M_S2
from adcs_mj.physics.faults import FaultInjector

__all__ = [
    "STANDARD_GRAVITY_M_S2",
    "AccelerometerChannel",
    "noise_sigma_m_s2",
    "angular_acceleration",
    "delay_split",
    "sensor_levers",
]


#: Noise samples drawn per refill (per accelerometer and world).
_NOISE_BLOCK = 1024


def delay_split(cfg: DriveConfig) -> tuple[int, int]:
    """The accelerometer delay as whole servo periods and remaining physics steps.

    Parameters
    ----------
    cfg : DriveConfig
        ``sensor.delay_s`` (a whole number of physics steps, checked at load).

    Returns
    -------
    periods, steps : int
        ``delay_s = periods * T + steps * h`` with ``0 <= steps < N``.

    Examples
    --------
    >>> from adcs_mj.config import default_config, with_overrides
    >>> delay_split(with_overrides(default_config(), {"sensor.delay_s": 7e-5}))
    (1, 2)
    """
    return cfg.sensor_delay_split


def _hp_coefficients(tau_s: float, period_s: float) -> tuple[float, float, float]:
    """Tustin discretisation of the AC coupling ``s tau / (s tau + 1)``: ``b0, b1, a1``."""
    if tau_s == 0.0:
        return 1.0, 0.0, 0.0
    c = 2.0 * tau_s
    return c / (c + period_s), -c / (c + period_s), (period_s - c) / (period_s + c)


def _resonance_coefficients(freq_hz: float, zeta: float, period_s: float) -> np.ndarray:
    """Tustin discretisation of ``wn^2 / (s^2 + 2 zeta wn s + wn^2)``: ``b0 b1 b2 a1 a2``.

    0 Hz gives the identity. A resonance far above the servo's Nyquist frequency (the
    source's 120 kHz at 20 kHz) keeps, below ~fs/10, the continuous filter's small gain
    and phase; the peak itself lies beyond what the sampled signal can show.
    """
    if freq_hz == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    wn = 2.0 * np.pi * freq_hz
    k = 2.0 / period_s
    a0 = k * k + 2.0 * zeta * wn * k + wn * wn
    b = np.array([wn * wn, 2.0 * wn * wn, wn * wn]) / a0
    a = np.array([2.0 * (wn * wn - k * k), k * k - 2.0 * zeta * wn * k + wn * wn]) / a0
    return np.concatenate([b, a])


def noise_sigma_m_s2(cfg: DriveConfig) -> float:
    """Noise per accelerometer at the servo rate, m/s^2 rms (rms and density combined)."""
    se = cfg.sensor
    var_g2 = se.noise_rms_g ** 2 + se.noise_density_g_rthz ** 2 * 0.5 * cfg.servo.sample_rate_hz
    return float(np.sqrt(var_g2)) * STANDARD_GRAVITY_M_S2


class AccelerometerChannel:
    """The accelerometer pair's signal chain for one drive (floats) or N drives (arrays).

    Per accelerometer and servo sample, in the order of the hardware (transducer,
    charge amplifier, converter; ``docs/sensors.md``)::

        x = (1 + e)(1 + e_i) (a_sense + t a_perp)      sensitivity, transverse sensitivity
        x = R(z) x                                      mechanical resonance
        x = HP(z) x                                     AC coupling (discharge time)
        x = x(k - q)                                    whole periods of delay
        x = clip(x + sigma z, +-range)                  noise, measuring range
        x = q_adc * round(x / q_adc)                    converter

    and the registered plug-in terms (:mod:`adcs_mj.sensor_terms`) that a drive sets, at
    their stage: ``"input"`` before the resonance, ``"filter"`` before the delay line,
    ``"output"`` after the converter.
    with the scheduled faults of ``sensor.faults`` (:mod:`adcs_mj.physics.faults`) on
    the delayed reading (transducer faults) and on the output (output faults).

    Every term is off by default and then costs nothing: :attr:`passthrough`.

    Parameters
    ----------
    cfgs : DriveConfig or sequence of DriveConfig
        One drive (scalar use) or one per world (batched use); every world must share
        ``sensor.delay_s`` and the timing (one delay line for all).
    seeds : int or sequence of int
        Seed of each world's noise stream (drawn only where the noise is on).

    Attributes
    ----------
    delay_periods : int
        Whole servo periods of the delay.
    needs_transverse : bool
        Whether :meth:`push` needs the perpendicular readings.
    """

    __slots__ = ("n_worlds", "delay_periods", "seeds", "needs_transverse", "_fifo",
                 "_unit", "_noisy", "_rngs", "_noise", "_j", "_ga", "_gb", "_t",
                 "_res", "_rc", "_rs", "_hp", "_hc", "_hs", "_clip", "_range", "_quant",
                 "_q", "_qsafe", "_sigma", "_faults", "_input", "_after", "_output")

    def __init__(self, cfgs, seeds=0):
        single = isinstance(cfgs, DriveConfig)
        cfgs = [cfgs] if single else list(cfgs)
        seeds = [seeds] if single else list(seeds)
        self.n_worlds = None if single else len(cfgs)
        splits = {delay_split(c) for c in cfgs}
        if len(splits) != 1:
            raise ValueError("worlds of one accelerometer channel must share sensor.delay_s")
        self.delay_periods = splits.pop()[0]
        self.seeds = [int(x) for x in seeds]

        def per_world(values):
            return float(values[0]) if single else np.array(values, dtype=float)

        se = [c.sensor for c in cfgs]
        ga = [(1.0 + x.gain_error) * (1.0 + x.gain_error_a) for x in se]
        gb = [(1.0 + x.gain_error) * (1.0 + x.gain_error_b) for x in se]
        self._unit = all(g == 1.0 for g in ga + gb)
        self._ga, self._gb = per_world(ga), per_world(gb)
        self.needs_transverse = any(x.transverse_sensitivity != 0.0 for x in se)
        self._t = per_world([x.transverse_sensitivity for x in se])
        self._res = any(x.resonance_hz > 0.0 for x in se)
        rc = np.array([_resonance_coefficients(x.resonance_hz, x.resonance_damping_ratio,
                                               c.servo.sample_period_s)
                       for x, c in zip(se, cfgs, strict=True)])
        self._rc = tuple(per_world(rc[:, i]) for i in range(5))
        self._hp = any(x.discharge_time_s > 0.0 for x in se)
        hc = np.array([_hp_coefficients(x.discharge_time_s, c.servo.sample_period_s)
                       for x, c in zip(se, cfgs, strict=True)])
        self._hc = tuple(per_world(hc[:, i]) for i in range(3))
        sigma = [noise_sigma_m_s2(c) for c in cfgs]
        self._noisy = any(x > 0 for x in sigma)
        self._sigma = per_world(sigma)
        self._clip = any(x.range_g > 0.0 for x in se)
        self._range = per_world([x.range_g * STANDARD_GRAVITY_M_S2 if x.range_g > 0 else np.inf
                                 for x in se])
        self._quant = any(x.adc_bits > 0.0 for x in se)
        q = [2.0 * x.adc_range_g * STANDARD_GRAVITY_M_S2 / 2.0 ** x.adc_bits
             if x.adc_bits > 0 else 0.0 for x in se]
        self._q = per_world(q)
        self._qsafe = per_world([x if x > 0 else 1.0 for x in q])
        self._fifo: deque = deque()
        self._rngs = None
        # scheduled faults (docs/faults.md): none, and nothing per sample, by default
        faults = FaultInjector(cfgs, self.seeds, not single)
        self._faults = faults if faults.any else None
        # plug-in terms (adcs_mj.sensor_terms): a pair of filters (A, B) per term set
        self._input, self._after, self._output = _term_stages(cfgs, single)

    @property
    def passthrough(self) -> bool:
        """No term of the chain is on: the servo sees the raw readings."""
        return (self.delay_periods == 0 and self._unit and not self._noisy
                and not self.needs_transverse and not self._res and not self._hp
                and not self._clip and not self._quant and self._faults is None
                and not (self._input or self._after or self._output))

    def reset(self, accel_a_m_s2, accel_b_m_s2, perp_a_m_s2=0.0, perp_b_m_s2=0.0) -> None:
        """Start a run from the readings at t = 0 (the drive at rest before it).

        The filters start in their steady state for those readings (the high-pass at
        rest on them: the discharged amplifier), and the delay line is filled with them.
        """
        zero = 0.0 * accel_a_m_s2
        self._rs = [zero, zero, zero, zero]  # resonance states: s1, s2 of A, then of B
        self._hs = [zero, zero]              # high-pass states of A and B
        xa, xb = self._sense(accel_a_m_s2, accel_b_m_s2, perp_a_m_s2, perp_b_m_s2)
        sa, sb = xa, xb  # the input terms' own input; the built-ins start on their output
        xa, xb = _reset_pairs(self._input, xa, xb)
        if self._res:
            b0, b1, b2, a1, a2 = self._rc
            # steady state of DF2T for a constant input x: y = x (unity DC gain)
            self._rs = [xa - b0 * xa, (b2 - a2) * xa, xb - b0 * xb, (b2 - a2) * xb]
        if self._hp:
            b0, b1, a1 = self._hc
            # the coupled amplifier at rest has discharged: a constant input gives 0
            self._hs = [-b0 * xa, -b0 * xb]
        first = _reset_pairs(self._after, *self._filters(sa, sb, after=False))
        _reset_pairs(self._output, *first)  # at rest on the noise-free first reading
        self._fifo = deque([first] * (self.delay_periods + 1))
        if self._noisy:
            self._rngs = [np.random.default_rng(x) for x in self.seeds]
            self._refill()
        if self._faults is not None:
            self._faults.reset()

    def _sense(self, a, b, pa, pb):
        if self.needs_transverse:
            a, b = a + self._t * pa, b + self._t * pb
        if not self._unit:
            a, b = self._ga * a, self._gb * b
        return a, b

    def _filters(self, a, b, after=True):
        if self._input:
            a, b = _run_pairs(self._input, a, b)
        if self._res:
            b0, b1, b2, a1, a2 = self._rc
            s = self._rs
            ya = s[0] + b0 * a
            s[0] = (s[1] + a * b1) - ya * a1
            s[1] = a * b2 - ya * a2
            yb = s[2] + b0 * b
            s[2] = (s[3] + b * b1) - yb * a1
            s[3] = b * b2 - yb * a2
            a, b = ya, yb
        if self._hp:
            b0, b1, a1 = self._hc
            s = self._hs
            ya = s[0] + b0 * a
            s[0] = a * b1 - ya * a1
            yb = s[1] + b0 * b
            s[1] = b * b1 - yb * a1
            a, b = ya, yb
        if after and self._after:
            a, b = _run_pairs(self._after, a, b)
        return a, b

    def push(self, accel_a_m_s2, accel_b_m_s2, perp_a_m_s2=0.0, perp_b_m_s2=0.0) -> None:
        """Hand in the raw readings taken during the period just simulated.

        ``perp_*`` are the in-plane accelerations perpendicular to each sensing axis
        (needed only with a transverse sensitivity, :attr:`needs_transverse`).
        """
        fifo = self._fifo
        fifo.append(self._filters(*self._sense(accel_a_m_s2, accel_b_m_s2,
                                               perp_a_m_s2, perp_b_m_s2)))
        fifo.popleft()

    def measure(self):
        """The pair of readings the servo sees at this sample, m/s^2 (advances the noise).

        Returns
        -------
        (float, float) or (ndarray, ndarray)
        """
        a, b = self._fifo[0]
        faults = self._faults
        if faults is not None:  # the transducer's faults, before noise, range, converter
            a, b = faults.before(a, b)
        if self._noisy:
            j = self._j
            if j == 2 * _NOISE_BLOCK:
                self._refill()
                j = 0
            self._j = j + 2
            buf = self._noise
            a, b = a + buf[j], b + buf[j + 1]
        if self._clip:
            r = self._range
            if self.n_worlds is None:
                a, b = min(max(a, -r), r), min(max(b, -r), r)
            else:
                a, b = np.minimum(np.maximum(a, -r), r), np.minimum(np.maximum(b, -r), r)
        if self._quant:
            q, qs = self._q, self._qsafe
            if self.n_worlds is None:
                if q > 0:
                    a, b = round(a / q) * q, round(b / q) * q
            else:
                a = np.where(q > 0, np.rint(a / qs) * qs, a)
                b = np.where(q > 0, np.rint(b / qs) * qs, b)
        if self._output:
            a, b = _run_pairs(self._output, a, b)
        if faults is not None:  # the output's faults (stuck, dropout, rail, intermittent)
            a, b = faults.after(a, b)
        return a, b

    def _refill(self) -> None:
        """Draw the next block of noise: a flat list [n_A0, n_B0, n_A1, n_B1, ...]."""
        sigma = self._sigma
        if self.n_worlds is None:
            z = self._rngs[0].standard_normal(2 * _NOISE_BLOCK)
            self._noise = (sigma * z).tolist()
        else:
            z = np.stack([g.standard_normal(2 * _NOISE_BLOCK) for g in self._rngs], axis=1)
            self._noise = list(sigma[None, :] * z)  # rows: (N,) arrays, one per reading
        self._j = 0


def _term_stages(cfgs, single: bool):
    """The plug-in terms any world sets, as (A, B) filter pairs per stage.

    A world that does not set a term runs it at the term's defaults (off: the identity).
    Returns three tuples (``"input"``, ``"filter"``, ``"output"``), empty when no world
    sets a term: then nothing runs per sample.
    """
    names = {n for c in cfgs for n, _ in c.sensor_terms}
    stages = {s: [] for s in sensor_terms.STAGES}
    if not names:
        return (), (), ()
    period = {c.servo.sample_period_s for c in cfgs}
    if len(period) != 1:
        raise ValueError("worlds of one accelerometer channel must share the servo rate")
    period_s = period.pop()
    for term in sensor_terms.registered_terms():
        if term.name not in names:
            continue
        rows = [sensor_terms.term_values(c, term.name) or {} for c in cfgs]
        values = {}
        for f in term.fields:
            col = [r.get(f.name, float(f.default)) for r in rows]
            values[f.name] = float(col[0]) if single else np.array(col, dtype=float)
        stages[term.stage].append((term.build(values, period_s), term.build(values, period_s)))
    return tuple(tuple(stages[s]) for s in sensor_terms.STAGES)


def _run_pairs(pairs, a, b):
    for fa, fb in pairs:
        a, b = fa(a), fb(b)
    return a, b


def _reset_pairs(pairs, a, b):
    for fa, fb in pairs:
        a, b = fa.reset(a), fb.reset(b)
    return a, b


def sensor_levers(cfg: DriveConfig) -> np.ndarray | None:
    """How each accelerometer's two in-plane axes read the rigid HDA's planar motion.

    An axis ``u`` of a site at ``r`` in the HDA's frame reads
    ``u_x x_dd + u_y y_dd + (u_y r_x - u_x r_y) theta_dd`` (the centripetal term,
    ``theta_d^2 r``, left out: below 1e-6 of a reading here). The measuring axis is the
    site's x, the perpendicular one (``sensor.transverse_sensitivity``) its y.

    Parameters
    ----------
    cfg : DriveConfig

    Returns
    -------
    ndarray or None
        Shape (2, 2, 3): sensor (A, B), axis (measuring, perpendicular),
        ``[u_x, u_y, lever_m]`` (per m/s^2 of ``x_dd`` and ``y_dd``; m, per rad/s^2 of
        ``theta_dd``); ``None`` when the sites are not on the rigid HDA's body
        (``hda.flexible`` carrying the sensors).
    """
    import mujoco

    from adcs_mj.physics.model import build_spec

    model = build_spec(cfg, frame="rigid", scene=False).compile()
    out = np.zeros((2, 2, 3))
    for i, name in enumerate(("accel_a", "accel_b")):
        site = model.site(name)
        if model.body(int(site.bodyid[0])).name != "hda":
            return None
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, site.quat)
        rx, ry = site.pos[0], site.pos[1]
        for j in range(2):  # the site's x, then y axis, in the body's frame
            ux, uy = rot[j], rot[3 + j]
            out[i, j] = (ux, uy, uy * rx - ux * ry)
    return out
