"""The thesis drive's servo of kind ``state_space``: a discrete state-space track follower.

``servo.kind = "state_space"`` replaces the source's seek/detent servo by the
controller of ``servo.controller_file`` (the layout of
:mod:`~adcs_mj.controllers.state_space`, with the one actuator ``vcm`` and no
multirate filter; ``docs/servo_kinds.md``). Per servo sample, with ``e = pes_tracks``
(tracks) and ``v_A`` the ADCS voltage of the digital
:class:`~adcs_mj.controllers.adcs.AdcsPath`:

.. math::

    u_k = C x_k + D e_k, \\qquad x_{k+1} = A x_k + B e_k, \\qquad
    i_k = \\mathrm{clip}(K_{amp} (u_k + v_A), \\pm I_{lim})

so ``u`` is the amplifier input in V, as the source's ``-K_p,det C_det(z) pes`` is: the
source's detent loop written as ``(A, B, C, D)`` gives its track-following run to
rounding (``tests/test_servo_kinds.py``). There is no computation delay (the current
of sample k is held from ``t_k``, the source's convention) and no seek: the servo
follows track 0 (a nonzero target is refused before any work).

Scalar and batched use
----------------------
One code path: the states are a list of ``n`` floats (one drive) or of ``n`` ``(N,)``
arrays (a batch), and every sum runs in the same order, so world i of a batch equals a
scalar run of that world bit for bit.
"""

from __future__ import annotations

import numpy as np

from adcs_mj.errors import ConfigError, ScenarioError

from .adcs import AdcsPath
from .protocol import MODE_DETENT
from .state_space import StateSpaceServo, load_state_space_servo

__all__ = ["StateSpaceDriveServo", "load_drive_controller"]


def load_drive_controller(path: str) -> StateSpaceServo:
    """Load ``servo.controller_file`` for the thesis drive, or refuse it in one line.

    Parameters
    ----------
    path : str
        The ``.npz`` (``Cd_vcm_A``, ``Cd_vcm_B``, ``Cd_vcm_C``, ``Cd_vcm_D``).

    Returns
    -------
    StateSpaceServo
        One channel ``"vcm"``, no multirate filter.

    Raises
    ------
    ConfigError
        Naming ``servo.controller_file``: unreadable, of the wrong layout or shapes, a
        second actuator (the thesis drive has one; a dual-stage controller runs on
        ``adcs-mj score ieej-2022``) or a multirate filter (the thesis engine holds the
        coil current for the whole servo period).
    """
    name = "servo.controller_file"
    try:
        with np.load(path, allow_pickle=False) as data:
            keys = list(getattr(data, "files", ()))
    except Exception:  # noqa: BLE001 - unreadable: the loader below says why
        keys = []
    if any(k.startswith(("Cd_pzt_", "Fm_pzt_")) for k in keys):
        raise ConfigError(name, path, "a single-actuator (VCM) controller: the thesis drive "
                          "has one actuator (a dual-stage controller runs on the benchmark "
                          "drive: adcs-mj score ieej-2022 --controller FILE)")
    if any(k.startswith("Fm_vcm_") for k in keys):
        raise ConfigError(name, path, "a controller without a multirate filter (Fm_vcm_*): "
                          "the thesis engine holds the coil current for the whole servo "
                          "period (a multirate servo runs on adcs-mj score ieej-2022)")
    try:
        return load_state_space_servo(path, multirate_factor=1, actuators=("vcm",))
    except ValueError as exc:
        raise ConfigError(name, path, f"a controller .npz of Cd_vcm_A/B/C/D ({exc})") from None


class StateSpaceDriveServo:
    """A state-space track follower with ADCS, for the thesis drive.

    Follows :class:`~adcs_mj.controllers.servo_interface.Servo` (kind
    ``"state_space"``, no seek).

    Parameters
    ----------
    cfg : DriveConfig
        The drive; ``servo.controller_file`` is read unless ``controller`` is given.
    gain : "opt", float or sequence
        ADCS gain L, as for :class:`~adcs_mj.controllers.servo.DriveServo`.
    filter : str, float, sequence or None
        ADCS sensor low-pass, as for ``DriveServo``.
    controller : StateSpaceServo, optional
        The controller (one ``vcm`` channel without multirate filter) instead of the
        file's.

    Attributes
    ----------
    mode : float or ndarray
        Always ``MODE_DETENT`` (1.0).
    adcs_v : float or ndarray
        Latest ADCS voltage term, V.
    adcs : AdcsPath
    controller : StateSpaceServo
    """

    kind = "state_space"
    can_seek = False
    telemetry = ("adcs_v",)

    def __init__(self, cfg, *, gain="opt", filter=None, controller: StateSpaceServo | None = None):
        self.cfg = cfg
        if controller is None:
            controller = load_drive_controller(cfg.servo.controller_file)
        ch = controller.channel("vcm")
        if len(controller.channels) != 1 or ch is None or ch.multirate is not None:
            raise ConfigError("servo.controller_file", controller.source or "<controller>",
                              "one vcm channel without a multirate filter")
        self.controller = controller
        fb = ch.feedback
        self._n = fb.order
        self._A = [[float(v) for v in row] for row in fb.A]
        self._B = [float(v) for v in fb.B[:, 0]]
        self._C = [float(v) for v in fb.C[0]]
        self._D = float(fb.D[0, 0])
        self.adcs = AdcsPath(cfg, gain=gain, filter=filter)
        self._amp = cfg.actuator.amplifier_a_per_v
        self._lim = cfg.servo.current_limit_a
        self.reset(target_tracks=0.0, n_worlds=self.adcs._per_world)

    @classmethod
    def for_worlds(cls, cfgs, *, gain, filter=None) -> StateSpaceDriveServo:
        """One batched servo for N drives that share the controller file.

        Parameters
        ----------
        cfgs : sequence of DriveConfig
            One per world; they must share ``servo.controller_file``,
            ``actuator.amplifier_a_per_v``, ``servo.current_limit_a`` and the sensor
            fields the ADCS path holds once.
        gain : sequence of float
            ADCS gain L per world.
        filter
            One per world or one for all.

        Returns
        -------
        StateSpaceDriveServo
            To be used with ``reset(..., n_worlds=len(cfgs))``.

        Raises
        ------
        ScenarioError
            If the drives disagree in a shared field.
        """
        cfgs = list(cfgs)
        if not cfgs:
            raise ScenarioError("cfgs", cfgs, "at least one drive configuration")
        first = cfgs[0]
        for name, get in (("servo.controller_file", lambda c: c.servo.controller_file),
                          ("actuator.amplifier_a_per_v", lambda c: c.actuator.amplifier_a_per_v),
                          ("servo.current_limit_a", lambda c: c.servo.current_limit_a),
                          ("servo.sample_rate_hz", lambda c: c.servo.sample_rate_hz),
                          ("sensor.separation_m", lambda c: c.sensor.separation_m),
                          ("sensor.gain_v_per_rad_s2", lambda c: c.sensor.gain_v_per_rad_s2)):
            for i, c in enumerate(cfgs):
                if get(c) != get(first):
                    raise ScenarioError(name, get(c), f"{get(first)!r} as in world 0 (world {i} "
                                        "differs; simulate it in another batch)")
        return cls(first, gain=np.asarray(gain, dtype=float), filter=filter)

    def reset(self, *, target_tracks, n_worlds=None) -> None:
        """Start a run: controller states and ADCS at rest.

        Parameters
        ----------
        target_tracks : float or ndarray
            Must be 0: the servo follows the track it starts on.
        n_worlds : int, optional
            ``None``: floats; ``N``: ``(N,)`` arrays.

        Raises
        ------
        ScenarioError
            A nonzero target (a seek), or ``n_worlds`` against a per-world parameter.
        """
        if np.any(np.asarray(target_tracks, dtype=float) != 0.0):
            raise ScenarioError("target_tracks", target_tracks,
                                "0 with servo.kind = 'state_space' (a track follower cannot "
                                "seek; use servo.kind = 'source')")
        self.adcs.reset(n_worlds=n_worlds)
        n = self.adcs.n_worlds
        zero = 0.0 if n is None else np.zeros(n)
        self._x = [zero] * self._n
        self.mode = MODE_DETENT if n is None else np.full(n, MODE_DETENT)
        self.adcs_v = zero
        self._batched = n is not None

    def per_sample_update(self):
        """:meth:`update` itself (the servo interface's per-run callable)."""
        return self.update

    def retarget(self, worlds=None) -> None:
        """Refused: a track follower does not seek.

        Raises
        ------
        ScenarioError
        """
        raise ScenarioError("targets", worlds, "none with servo.kind = 'state_space' (a "
                            "track follower cannot seek; use servo.kind = 'source')")

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        """Coil current for the coming servo period, A (see the module docstring).

        Parameters
        ----------
        pes_tracks : float or ndarray
            Track error, tracks (the controller's input).
        arm_velocity_rad_s : float or ndarray
            Not used (the controller sees the track error only).
        accel_a_m_s2, accel_b_m_s2 : float or ndarray
            Accelerometer readings, m/s^2 (the ADCS path's input).

        Returns
        -------
        float or ndarray
            Coil current, A, within ``+-cfg.servo.current_limit_a``.
        """
        adcs = self.adcs.voltage(accel_a_m_s2, accel_b_m_s2)
        self.adcs_v = adcs
        x, e = self._x, pes_tracks
        u = self._D * e
        for c, xj in zip(self._C, x, strict=True):
            u = u + c * xj
        new = []
        for row, b in zip(self._A, self._B, strict=True):
            acc = b * e
            for a, xj in zip(row, x, strict=True):
                acc = acc + a * xj
            new.append(acc)
        self._x = new
        i = self._amp * (u + adcs)
        if self._batched:
            return np.minimum(np.maximum(i, -self._lim), self._lim)
        if i > self._lim:
            return self._lim
        if i < -self._lim:
            return -self._lim
        return i
