"""Accelerometer faults: scheduled events of the sensor chain (``[[sensor.faults]]``).

A fault names the sensor it hits (``"a"``, ``"b"`` or ``"both"``), its ``kind``, the
time it starts (``start_s``), optionally the time it ends (``end_s``; none: to the end
of the run) and the parameters of its kind (``docs/faults.md``). A fault is active at
the servo samples ``k`` with ``k0 <= k < k1``, ``k0 = ceil(start_s / T)`` and
``k1 = ceil(end_s / T)`` (``T`` the servo period).

Faults act at the output of the charge amplifier, on what the servo would otherwise
see at sample ``k`` (after the delay line of :class:`~adcs_mj.physics.sensors.
AccelerometerChannel`), in two stages around the channel's noise, range and converter:

============== ======================= ================================================
kind           parameters (default)    reading while active
============== ======================= ================================================
gain_step      factor (2.0)            ``factor * x``
drift          rate_per_s (10.0)       ``(1 + rate_per_s (t_k - start_s)) x``
bias_step      bias_g (1.0)            ``x + bias_g g``
noise_burst    rms_g (1.0)             ``x + rms_g g z_k`` (a seeded stream of its own)
-------------- ----------------------- ------------------------------------------------
stuck          --                      the output of sample ``k0 - 1``, held
dropout        --                      ``0``
rail           level_g (0: the range), ``sign * level``; level 0 takes
               sign (1.0)              ``sensor.range_g``, else ``adc_range_g``, else
                                       :data:`DEFAULT_RAIL_G`
intermittent   length_s (1e-3),        ``0`` during dropouts of ``length_s`` that start
               rate_hz (50.0)          with probability ``rate_hz T`` at each sample
                                       outside one (seeded)
============== ======================= ================================================

The first four are transducer faults (before noise, range and converter); the last four
replace the channel's output. Several faults apply in table order. A seeded kind of
fault ``j`` of world ``i`` draws from ``numpy.random.default_rng([seed_i, 20, j])``,
independent of the channel's noise stream, so a fault never changes the noise of the
other sensor or of the healthy samples. The same per-world float operations run in the
single-world and batched engines: world ``i`` of a batch equals its single run bit for
bit.
"""

from __future__ import annotations

import numpy as np

from adcs_mj.constants import STANDARD_GRAVITY_M_S2
from adcs_mj.fault_table import (
    ABRUPT_KINDS,
    DEFAULT_RAIL_G,
    FAULT_KINDS,
    FAULT_PARAMETERS,
    FAULT_SENSORS,
    SensorFault,
    check_fault,
    fault_from_dict,
    fault_text,
    faults_from_value,
    parse_fault,
)

__all__ = [
    "FAULT_KINDS",
    "FAULT_SENSORS",
    "FAULT_PARAMETERS",
    "ABRUPT_KINDS",
    "DEFAULT_RAIL_G",
    "SensorFault",
    "check_fault",
    "fault_from_dict",
    "faults_from_value",
    "parse_fault",
    "fault_text",
    "rail_level_m_s2",
    "FaultInjector",
]

#: Kinds applied before the channel's noise, range and converter (the transducer's).
_PRE = ("gain_step", "drift", "bias_step", "noise_burst")


def rail_level_m_s2(f: SensorFault, sensor_cfg) -> float:
    """The signed rail of a ``rail`` fault, m/s^2 (level 0: the sensor's own range)."""
    level = f.param("level_g")
    if level == 0.0:
        level = (sensor_cfg.range_g if sensor_cfg.range_g > 0 else
                 sensor_cfg.adc_range_g if sensor_cfg.adc_range_g > 0 else DEFAULT_RAIL_G)
    return f.param("sign") * level * STANDARD_GRAVITY_M_S2


class _Active:
    """One fault of one world, resolved to samples and numbers."""

    __slots__ = ("kind", "hits", "k0", "k1", "pre", "value", "rng", "held", "left",
                 "p", "length", "_t0", "_z")

    def __init__(self, f: SensorFault, cfg, seed: int, index: int):
        period = cfg.servo.sample_period_s
        self.kind = f.kind
        self.hits = (f.sensor in ("a", "both"), f.sensor in ("b", "both"))
        self.k0, self.k1 = f.active_samples(period)
        self.pre = f.kind in _PRE
        g = STANDARD_GRAVITY_M_S2
        self.value = {"gain_step": lambda: f.param("factor"),
                      "drift": lambda: f.param("rate_per_s"),
                      "bias_step": lambda: f.param("bias_g") * g,
                      "noise_burst": lambda: f.param("rms_g") * g,
                      "rail": lambda: rail_level_m_s2(f, cfg.sensor)}.get(
            f.kind, lambda: 0.0)()
        self.rng = (np.random.default_rng([int(seed), 20, index])
                    if f.kind in ("noise_burst", "intermittent") else None)
        self.p = f.param("rate_hz") * period if f.kind == "intermittent" else 0.0
        self.length = (max(1, int(round(f.param("length_s") / period)))
                       if f.kind == "intermittent" else 0)
        self.held = [0.0, 0.0]  # the stuck fault's frozen outputs (the sample before k0)
        self.left = 0           # samples of the intermittent dropout still to come
        self._t0 = (self.k0, period, f.start_s)
        self._z = (0.0, 0.0)

    def reading(self, k: int, x: float, which: int) -> float:
        """Sensor ``which`` (0: A, 1: B) at active sample ``k``, reading ``x``."""
        kind = self.kind
        if kind == "gain_step":
            return self.value * x
        if kind == "drift":
            _, period, start = self._t0
            return (1.0 + self.value * (k * period - start)) * x
        if kind == "bias_step":
            return x + self.value
        if kind == "noise_burst":
            return x + self.value * self._z[which]
        if kind == "stuck":
            if k == 0:  # a fault from the first sample freezes that sample's reading
                self.held[which] = x
            return self.held[which]
        if kind == "rail":
            return self.value
        if kind == "dropout":
            return 0.0
        return 0.0 if self.left > 0 else x  # intermittent

    def advance(self, k: int) -> None:
        """Draw what a seeded fault needs at active sample ``k`` (before its readings)."""
        if self.kind == "noise_burst":
            z = self.rng.standard_normal(2)
            self._z = (float(z[0]), float(z[1]))
        elif self.kind == "intermittent":
            if self.left > 0:
                self.left -= 1
            if self.left == 0 and self.rng.random() < self.p:
                self.left = self.length


class FaultInjector:
    """The faults of one world (floats) or N worlds (``(N,)`` arrays) of a channel.

    Parameters
    ----------
    cfgs : list of DriveConfig
        One per world (``sensor.faults`` of each).
    seeds : list of int
        Each world's seed (the seeded kinds' streams).
    batched : bool
        Readings are ``(N,)`` arrays (else floats, one world).
    """

    def __init__(self, cfgs, seeds, batched: bool):
        self.batched = batched
        self._cfgs, self._seeds = list(cfgs), [int(s) for s in seeds]
        self.reset()

    @property
    def any(self) -> bool:
        """Whether any world has a fault."""
        return any(c.sensor.faults for c in self._cfgs)

    def reset(self) -> None:
        """Start a run: sample 0, no fault active yet."""
        self._k = 0
        self._worlds = [[_Active(f, c, s, j) for j, f in enumerate(c.sensor.faults)]
                        for c, s in zip(self._cfgs, self._seeds, strict=True)]

    def _world(self, faults, k, a, b, pre):
        for f in faults:
            if f.pre != pre:
                continue
            if not f.k0 <= k < f.k1:
                continue
            if pre:
                f.advance(k)
            elif f.kind == "intermittent":
                f.advance(k)
            ha, hb = f.hits
            if ha:
                a = f.reading(k, a, 0)
            if hb:
                b = f.reading(k, b, 1)
        return a, b

    def _each(self, a, b, pre: bool):
        k = self._k
        if not self.batched:
            return self._world(self._worlds[0], k, a, b, pre)
        a, b = np.array(a, dtype=float), np.array(b, dtype=float)
        for j, faults in enumerate(self._worlds):
            if faults:
                a[j], b[j] = self._world(faults, k, float(a[j]), float(b[j]), pre)
        return a, b

    def before(self, a, b):
        """The transducer faults at this sample (before noise, range and converter)."""
        return self._each(a, b, True)

    def after(self, a, b):
        """The output faults at this sample; records the output a stuck fault freezes,
        then moves on to the next sample."""
        a, b = self._each(a, b, False)
        k = self._k
        for j, faults in enumerate(self._worlds):
            for f in faults:
                if f.kind == "stuck" and k < f.k0:  # the last healthy output, held
                    f.held = ([a, b] if not self.batched else [float(a[j]), float(b[j])])
        self._k = k + 1
        return a, b
