"""The controller protocol: what the simulator asks of any servo, the drive's or yours.

A controller maps the servo's measurements at one sample to the coil current for the
next servo period. It knows nothing of MuJoCo: the simulator (and the pure-inertia
:class:`~adcs_mj.controllers.reference_plant.PureInertiaArm`, and the batched engine)
call it through the three members below, so any object that has them can drive the
simulated disk drive::

    from adcs_mj.simulation.simulator import Simulator
    Simulator(cfg, scenario, controller=my_controller).run()

Call sequence (see ``docs/timing.md``, the digital-servo timing contract)::

    ctl.reset(target_tracks=1300.0)               # once, before sample 0
    for k in range(n_samples):                    # t_k = k T, T = 1 / sample_rate_hz
        i_k = ctl.update(pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2)
        # i_k is held (zero-order hold) on the coil for one servo period

Measurements at sample k:

- ``pes_tracks``: track position error ``K_tpd * phi(t_k) - target_tracks`` (phi the
  arm's angle relative to the HDA, rad; ``K_tpd = cfg.servo.tracks_per_rad``). The
  distance still to go is ``-pes_tracks``.
- ``arm_velocity_rad_s``: ``dphi/dt(t_k)``, rad/s, arm relative to the HDA.
- ``accel_a_m_s2``, ``accel_b_m_s2``: the tangential readings of the two accelerometers
  on the HDA (m/s^2), taken one physics step before the sample. Their difference over
  ``cfg.sensor.separation_m`` is the HDA's angular acceleration (rad/s^2):
  ``theta_hda_dd = (accel_a - accel_b) / separation``.

Scalar and batched use
----------------------
With ``reset(..., n_worlds=None)`` every measurement is a Python ``float`` and
``update`` returns a ``float``. With ``n_worlds=N`` the batched engine passes float64
arrays of shape ``(N,)`` (one entry per simulated drive) and expects an ``(N,)`` array
back. The drive's own :class:`~adcs_mj.controllers.servo.DriveServo` gives, world by
world, bit-for-bit the numbers of N scalar runs.

Performance
-----------
``update`` runs 20 000 times per simulated second from Python, next to five MuJoCo
steps of ~3.4 us each, so it must cost about a microsecond: keep it to float
arithmetic on attributes precomputed in ``__init__``/``reset`` (``__slots__`` help), no
numpy calls on scalars, no allocation. Pass Python floats, not numpy scalars: numpy
scalar arithmetic is several times slower than float arithmetic.
A controller may also offer ``per_sample_update()``, returning (after ``reset``) the
bound callable the simulator calls every sample in place of ``update``: the same
numbers, with the dispatch done once (``DriveServo`` inlines its ADCS and detent lead
for one drive on the plain digital path). Without it, ``update`` is called.

Telemetry
---------
A controller may list in ``telemetry`` the names of attributes the simulator should
record after each ``update`` (floats, or ``(N,)`` arrays in batched use), e.g.
``("adcs_v", "velocity_ref_rad_s")``. ``mode`` is always recorded.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

# Values of ``Controller.mode``: seeking (velocity loop), track following (detent), and
# controllers without feedback (played currents).
from adcs_mj.constants import MODE_DETENT, MODE_OPEN_LOOP, MODE_SEEK

__all__ = ["Controller", "MODE_SEEK", "MODE_DETENT", "MODE_OPEN_LOOP", "check_controller"]


@runtime_checkable
class Controller(Protocol):
    """A digital head-positioning servo, called once per servo sample.

    Attributes
    ----------
    mode : float or ndarray
        ``0.0`` seek, ``1.0`` detent (``-1.0`` open loop); an ``(N,)`` array in
        batched use. Read by the simulator after every ``update``.
    telemetry : tuple of str, optional
        Names of further attributes to record after every ``update`` (not required).
    """

    mode: Any

    def reset(self, *, target_tracks, n_worlds=None) -> None:
        """Forget all history and prepare for a run.

        Parameters
        ----------
        target_tracks : float or ndarray
            Target track of the run (the simulator has already subtracted it from
            ``pes_tracks``; a controller may use it, e.g. to plan a profile).
            ``(N,)`` or a float in batched use.
        n_worlds : int, optional
            ``None``: scalar use (floats in, float out). ``N``: batched use, the
            measurements are ``(N,)`` float64 arrays.
        """
        ...

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        """Coil current for the coming servo period, A.

        Parameters
        ----------
        pes_tracks : float or ndarray
            Track position error at the sample, tracks.
        arm_velocity_rad_s : float or ndarray
            Arm angular velocity relative to the HDA, rad/s.
        accel_a_m_s2, accel_b_m_s2 : float or ndarray
            Tangential readings of accelerometers A and B, m/s^2.

        Returns
        -------
        float or ndarray
            Coil current, A (held for one servo period).
        """
        ...


def check_controller(obj: object) -> None:
    """Raise ``TypeError`` naming what is missing if ``obj`` does not follow the protocol.

    Parameters
    ----------
    obj : object
        A candidate controller.

    Raises
    ------
    TypeError
        If ``reset`` or ``update`` is not callable or ``mode`` is missing.

    Examples
    --------
    >>> check_controller(object())
    Traceback (most recent call last):
    ...
    TypeError: controller object lacks reset(), update(), mode: see adcs_mj.controllers.protocol
    """
    missing = [f"{name}()" for name in ("reset", "update")
               if not callable(getattr(obj, name, None))]
    if not hasattr(obj, "mode"):
        missing.append("mode")
    if missing:
        raise TypeError(f"controller {type(obj).__name__} lacks {', '.join(missing)}: "
                        "see adcs_mj.controllers.protocol")
