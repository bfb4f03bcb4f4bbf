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
the instant :func:`reading_substep` names and hands them to an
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

from adcs_mj.config import DriveConfig
from adcs_mj.constants import STANDARD_GRAVITY_M_S2

__all__ = [
    "STANDARD_GRAVITY_M_S2",
    "AccelerometerChannel",
    "angular_acceleration",
    "delay_split",
    "reading_substep",
]


#: Noise samples drawn per refill (per accelerometer and world).
_NOISE_BLOCK = 1024


def angular_acceleration(accel_a_m_s2, accel_b_m_s2, separation_m: float):
    """The HDA's angular acceleration from the accelerometer pair, rad/s^2.

    ``(a_A - a_B) / separation``: the two tangential readings differ by the angular
    acceleration times the distance between the sensors; a common linear
    acceleration cancels.

    Examples
    --------
    >>> angular_acceleration(0.05, 0.0, 0.05)
    1.0
    """
    return (accel_a_m_s2 - accel_b_m_s2) / separation_m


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


def reading_substep(cfg: DriveConfig) -> int:
    """After how many of a period's N physics steps the accelerometers are read.

    ``N`` (the end of the period, i.e. the next sample instant) without a delay.
    """
    return cfg.steps_per_sample - delay_split(cfg)[1]


class AccelerometerChannel:
    """The accelerometer pair's signal chain for one drive (floats) or N drives (arrays).

    Parameters
    ----------
    cfgs : DriveConfig or sequence of DriveConfig
        One drive (scalar use) or one per world (batched use); every world must share
        ``sensor.delay_s`` and the timing (one delay line for all).
    seeds : int or sequence of int
        Seed of each world's noise stream (drawn only where ``noise_rms_g > 0``).

    Attributes
    ----------
    delay_periods : int
        Whole servo periods of the delay.
    gain : float or ndarray
        ``1 + sensor.gain_error`` per world.
    noise_rms_m_s2 : float or ndarray
        Noise per accelerometer, m/s^2 rms.
    """

    __slots__ = ("n_worlds", "delay_periods", "gain", "noise_rms_m_s2", "seeds",
                 "_fifo", "_unit", "_noisy", "_rngs", "_noise", "_j", "_out")

    def __init__(self, cfgs, seeds=0):
        single = isinstance(cfgs, DriveConfig)
        cfgs = [cfgs] if single else list(cfgs)
        seeds = [seeds] if single else list(seeds)
        self.n_worlds = None if single else len(cfgs)
        splits = {delay_split(c) for c in cfgs}
        if len(splits) != 1:
            raise ValueError("worlds of one accelerometer channel must share sensor.delay_s")
        self.delay_periods = splits.pop()[0]
        gain = [1.0 + c.sensor.gain_error for c in cfgs]
        sigma = [c.sensor.noise_rms_g * STANDARD_GRAVITY_M_S2 for c in cfgs]
        self._unit = all(g == 1.0 for g in gain)
        self._noisy = any(s > 0 for s in sigma)
        if single:
            self.gain, self.noise_rms_m_s2 = gain[0], sigma[0]
        else:
            self.gain, self.noise_rms_m_s2 = np.array(gain), np.array(sigma)
        self.seeds = [int(s) for s in seeds]
        self._fifo: deque = deque()
        self._rngs = None
        self._out = None

    @property
    def passthrough(self) -> bool:
        """No delay line, no gain error, no noise: the servo sees the raw readings."""
        return self.delay_periods == 0 and self._unit and not self._noisy

    def reset(self, accel_a_m_s2, accel_b_m_s2) -> None:
        """Start a run from the readings at t = 0 (the drive at rest before it).

        The delay line is filled with them: before the run the drive was at rest.
        """
        self._fifo = deque([(accel_a_m_s2, accel_b_m_s2)] * (self.delay_periods + 1))
        if self._noisy:
            self._rngs = [np.random.default_rng(s) for s in self.seeds]
            self._refill()

    def push(self, accel_a_m_s2, accel_b_m_s2) -> None:
        """Hand in the raw readings taken during the period just simulated."""
        fifo = self._fifo
        fifo.append((accel_a_m_s2, accel_b_m_s2))
        fifo.popleft()

    def measure(self):
        """The pair of readings the servo sees at this sample, m/s^2 (advances the noise).

        Returns
        -------
        (float, float) or (ndarray, ndarray)
        """
        a, b = self._fifo[0]
        if not self._unit:
            a, b = self.gain * a, self.gain * b
        if self._noisy:
            j = self._j
            if j == 2 * _NOISE_BLOCK:
                self._refill()
                j = 0
            self._j = j + 2
            buf = self._noise
            a, b = a + buf[j], b + buf[j + 1]
        return a, b

    def _refill(self) -> None:
        """Draw the next block of noise: a flat list [n_A0, n_B0, n_A1, n_B1, ...]."""
        sigma = self.noise_rms_m_s2
        if self.n_worlds is None:
            z = self._rngs[0].standard_normal(2 * _NOISE_BLOCK)
            self._noise = (sigma * z).tolist()
        else:
            z = np.stack([g.standard_normal(2 * _NOISE_BLOCK) for g in self._rngs], axis=1)
            self._noise = list(sigma * z)  # rows: (N,) arrays, one per reading
        self._j = 0
