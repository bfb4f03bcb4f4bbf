"""The servo interface: what the engine asks of the drive's servo, whatever its kind.

A drive's servo is a strategy chosen by ``servo.kind`` in the configuration
(``docs/servo_kinds.md``):

- ``"source"``: :class:`~adcs_mj.controllers.servo.DriveServo`, the source's seek
  (velocity loop) and detent (lead) servo with the bumpless switch;
- ``"state_space"``: :class:`~adcs_mj.controllers.servo_state_space.StateSpaceDriveServo`,
  a discrete state-space track-following controller read from ``servo.controller_file``
  (the layout of :mod:`~adcs_mj.controllers.state_space`).

Both follow :class:`Servo`, which is the :class:`~adcs_mj.controllers.protocol.Controller`
protocol (the three members any controller has) with the two members that say what a
servo of the drive can do. Per run the engine calls, in this order::

    servo.reset(target_tracks=0.0, n_worlds=None)   # once, before sample 0
    step = servo.per_sample_update()                # once: the callable of this run
    for k in range(n_samples):                      # t_k = k T, T = 1 / servo.sample_rate_hz
        i_k = step(pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2)
        mode_k = servo.mode                         # read after the update

with, at sample ``k`` (``docs/timing.md`` is the timing contract):

- ``pes_tracks``: track error ``K_tpd * phi(t_k) - target_tracks``, tracks;
- ``arm_velocity_rad_s``: ``dphi/dt(t_k)``, rad/s, arm relative to the HDA;
- ``accel_a_m_s2``, ``accel_b_m_s2``: the accelerometer pair's tangential readings as
  the sensor channel delivers them, m/s^2;
- ``i_k``: the coil current for the coming period, A, held (zero-order hold) until
  ``t_{k+1}``; within ``+-servo.current_limit_a``;
- ``mode_k``: ``MODE_SEEK`` (0.0), ``MODE_DETENT`` (1.0) or ``MODE_OPEN_LOOP`` (-1.0).

Scalar and batched use are the protocol's: floats with ``n_worlds=None``, ``(N,)``
float64 arrays with ``n_worlds=N``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

from adcs_mj.config_servo import SERVO_CLASSES, SERVO_KINDS  # the one list of the kinds

from .protocol import MODE_DETENT, MODE_OPEN_LOOP, MODE_SEEK, Controller

__all__ = ["Servo", "SERVO_KINDS", "make_servo", "MODE_SEEK", "MODE_DETENT", "MODE_OPEN_LOOP"]


@runtime_checkable
class Servo(Controller, Protocol):
    """A servo of the drive: a :class:`Controller` that says its kind and what it can do.

    Attributes
    ----------
    kind : str
        One of :data:`SERVO_KINDS`: the ``servo.kind`` it implements.
    can_seek : bool
        Whether it moves the heads to another track (a seek with a nonzero
        ``target_tracks``, or a ``retarget`` mid-run). A track-following controller
        (``False``) is refused for seeks before any work.
    mode : float or ndarray
        After the latest update: ``MODE_SEEK``, ``MODE_DETENT`` (``MODE_OPEN_LOOP`` for
        controllers without feedback).
    telemetry : tuple of str
        Further attributes the engine records after every update (floats, or ``(N,)``
        arrays), e.g. ``"adcs_v"``, the ADCS voltage in V.
    """

    kind: str
    can_seek: bool
    telemetry: tuple[str, ...]

    def per_sample_update(self) -> Callable:
        """After :meth:`reset`, the callable that computes :meth:`update` for this run.

        Returns
        -------
        callable
            ``(pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2) -> current_a``,
            the same numbers as ``update`` (a servo may choose a faster variant once).
        """
        ...


def make_servo(cfgs, *, gains, filters, targets, batched: bool = False,
               adaptive: bool = False) -> Servo:
    """The servo of a kind other than ``"source"`` for one drive or a batch.

    The kind's class (:data:`~adcs_mj.config_servo.SERVO_CLASSES`) has the constructor
    ``(cfg, *, gain, filter)``, ``for_worlds(cfgs, *, gain, filter)`` and the members
    of :class:`Servo`.

    Parameters
    ----------
    cfgs : sequence of DriveConfig
        One per world, all of the same ``servo.kind``.
    gains, filters : sequence
        The ADCS gain L (V/V) and filter of each world, resolved.
    targets : sequence of float
        Each world's seek target, tracks (0: track following).
    batched : bool
        ``True``: the ``(N,)`` interface even for one world.
    adaptive : bool
        Whether the gain is adaptive (the source's servo only).

    Returns
    -------
    Servo

    Raises
    ------
    ScenarioError
        Mixed kinds in a batch, an adaptive gain, or a seek with a kind that cannot seek.
    """
    import importlib

    from adcs_mj.errors import ScenarioError

    kinds = sorted({c.servo.kind for c in cfgs})
    if len(kinds) > 1:
        raise ScenarioError("servo.kind", kinds, "one servo kind per batch group")
    kind = kinds[0]
    module, _, name = SERVO_CLASSES[kind].partition(":")
    cls = getattr(importlib.import_module(module), name)
    if adaptive:
        raise ScenarioError("gain", "adaptive", f"a fixed gain with servo.kind = {kind!r} "
                            "(the adaptive gain wraps the source's servo)")
    seeks = [t for t in targets if t != 0.0]
    if seeks and not cls.can_seek:
        raise ScenarioError("target_tracks", seeks[0], f"0 with servo.kind = {kind!r}: a track "
                            "follower cannot seek (simulate vibration, shock, random or "
                            "impulse, or use servo.kind = 'source')")
    if len(cfgs) == 1 and not batched:
        return cls(cfgs[0], gain=gains[0], filter=filters[0])
    return cls.for_worlds(list(cfgs), gain=list(gains), filter=list(filters))
