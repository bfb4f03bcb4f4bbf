"""Mode identification as the source did it: hammer impacts on the HDA and free decay.

The servo is off (coil current 0; the balanced arm then puts no load on the HDA) and
the frame is welded to the world. An exact impulse (:meth:`DrivePlant.apply_hda_impulse`)
starts a free decay, recorded at every physics step. The damped frequency comes from
the spacing of successive positive peaks and the damping ratio from the logarithmic
decrement

.. math::

    \\zeta = \\frac{\\delta}{\\sqrt{4 \\pi^2 + \\delta^2}}, \\qquad
    \\delta = \\ln (A_1 / A_2),

both exact for a single damped mode (any signal ``A e^{-\\sigma t} \\cos(\\omega_d t + \\phi)``
has peaks ``2 pi / omega_d`` apart and a ratio ``e^{2 pi sigma / omega_d}``). The
drive has three coupled modes, so each test picks the signal in which its mode
dominates:

- **Translation**: x impulse at the mount centre; the signals are the sum and the
  difference of the mount deflections, ``x + y`` and ``x - y``. The x-y coupling of K
  and B (``c_k``, ``c_b``) splits the translational mode into this pair: x alone
  carries both and beats. Displacement rather than acceleration, because it weighs
  the faster rotational mode (which the impulse at the mount centre also excites
  through the CoM offset) down by ``(f_t / f_r)^2``; and the first peak is skipped,
  because that mode (decaying about three times faster) still shows there. The
  reported translational mode is the average of the pair, as the source's "x and y,
  averaged".
- **Rotation**: torque impulse; the signal is the HDA angular acceleration sensed by
  the accelerometer pair, ``(a_A - a_B) / s`` (the drive's own ADCS sensor), which
  weighs the slower translational modes down by ``(f_t / f_r)^2``. Only the first pair
  of peaks is used: later, the translational modes (decaying slower) take over.

The results are compared with the analytic model's coupled modes
(:func:`adcs_mj.analytic.hda_modes`), which is what MuJoCo must reproduce, and, for
information, with the configured 35 Hz / 0.20 and 75 Hz / 0.225. Those set K and B
coordinate by coordinate (``k = w^2 m``, ``k_r = w^2 I``, with ``w = 2 pi f`` in the
source's "damped" convention); the mass coupling of the CoM offset (7 mm from the mount
centre) moves the coupled modes away from them. For the thesis drive the coupled
rotational mode of the source's own matrices is at 79.3 Hz damped with zeta 0.255, so
a hammer test of the model cannot give back 75 Hz / 0.225; with the CoM on the mount
centre, no x-y coupling and the "natural" convention it gives them back exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from adcs_mj.accel_pair import angular_acceleration
from adcs_mj.analytic import hda_modes
from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.physics.plant import DrivePlant

__all__ = [
    "ImpactTest",
    "IdentificationResult",
    "find_peaks",
    "decay_estimate",
    "impact_test",
    "identify_modes",
]

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
#: Signals an impact test can record.
_SIGNALS = ("x", "y", "theta", "x+y", "x-y", "theta_dd")
_UNITS = {"x": "m", "y": "m", "theta": "rad", "x+y": "m", "x-y": "m", "theta_dd": "rad/s^2"}


@dataclass(frozen=True)
class ImpactTest:
    """One free decay after a hammer impulse, with its peaks and the estimates from them.

    Attributes
    ----------
    axis : str
        Impulse axis: ``"x"``, ``"y"`` (N s at ``at_m``) or ``"theta"`` (N m s).
    impulse : float
        Impulse, N s or N m s.
    signal_name : str
        ``"x"``, ``"y"``, ``"theta"`` (mount deflections relative to the frame),
        ``"x+y"``, ``"x-y"``, or ``"theta_dd"`` (sensed angular acceleration).
    unit : str
        Unit of ``signal``: ``"m"``, ``"rad"`` or ``"rad/s^2"``.
    time_s : ndarray
        Sample times from the impulse, one per physics step, s.
    signal : ndarray
        The recorded signal, its sign chosen so that its largest swing is positive.
    peak_times_s, peak_values : ndarray
        Every positive peak found (parabolic interpolation), s and signal unit.
    first_peak, n_pairs : int
        The estimate uses peaks ``first_peak`` .. ``first_peak + n_pairs``.
    fd_hz : float
        Damped frequency ``n_pairs / (t_last - t_first)``, Hz.
    zeta : float
        Damping ratio from the mean decrement ``ln(A_first / A_last) / n_pairs``.
    pair_fd_hz, pair_zeta : ndarray
        The same from each pair of successive peaks (for inspection).
    """

    axis: str
    impulse: float
    signal_name: str
    unit: str
    time_s: np.ndarray
    signal: np.ndarray
    peak_times_s: np.ndarray
    peak_values: np.ndarray
    first_peak: int
    n_pairs: int
    fd_hz: float
    zeta: float
    pair_fd_hz: np.ndarray
    pair_zeta: np.ndarray


@dataclass(frozen=True)
class IdentificationResult:
    """Translational and rotational modes identified by impact tests.

    Attributes
    ----------
    translation : tuple of ImpactTest
        The ``x + y`` and ``x - y`` tests (the split translational pair).
    rotation : ImpactTest
        The ``theta_dd`` test.
    fd_translation_hz, zeta_translation : float
        Average of the translational pair, Hz and dimensionless.
    fd_rotation_hz, zeta_rotation : float
        Rotational mode.
    analytic_fd_translation_hz, analytic_zeta_translation : float
        Average damped frequency and damping ratio of the analytic translational modes.
    analytic_fd_rotation_hz, analytic_zeta_rotation : float
        The analytic rotational mode.
    config_translation_hz, config_zeta_translation : float
        Configured ``hda.translation_freq_hz`` and damping ratio.
    config_rotation_hz, config_zeta_rotation : float
        Configured ``hda.rotation_freq_hz`` and damping ratio.
    """

    translation: tuple
    rotation: ImpactTest
    fd_translation_hz: float
    zeta_translation: float
    fd_rotation_hz: float
    zeta_rotation: float
    analytic_fd_translation_hz: float
    analytic_zeta_translation: float
    analytic_fd_rotation_hz: float
    analytic_zeta_rotation: float
    config_translation_hz: float
    config_zeta_translation: float
    config_rotation_hz: float
    config_zeta_rotation: float

    def rel_errors(self, reference: str = "analytic") -> dict[str, float]:
        """Relative errors of the four estimates against ``"analytic"`` or ``"configuration"``.

        Returns
        -------
        dict
            ``{"fd_translation": .., "zeta_translation": .., "fd_rotation": ..,
            "zeta_rotation": ..}``, each ``estimate / reference - 1``.

        Raises
        ------
        ValueError
            If ``reference`` is neither.
        """
        if reference == "analytic":
            ref = (self.analytic_fd_translation_hz, self.analytic_zeta_translation,
                   self.analytic_fd_rotation_hz, self.analytic_zeta_rotation)
        elif reference == "configuration":
            ref = (self.config_translation_hz, self.config_zeta_translation,
                   self.config_rotation_hz, self.config_zeta_rotation)
        else:
            raise ValueError(f"reference: {reference!r}; expected 'analytic' or 'configuration'")
        est = (self.fd_translation_hz, self.zeta_translation, self.fd_rotation_hz,
               self.zeta_rotation)
        keys = ("fd_translation", "zeta_translation", "fd_rotation", "zeta_rotation")
        return {k: e / r - 1.0 for k, e, r in zip(keys, est, ref, strict=True)}

    def passed(self, rel_tol: float, reference: str = "analytic") -> bool:
        """Whether all four estimates are within ``rel_tol`` of ``reference``."""
        return all(abs(v) <= rel_tol for v in self.rel_errors(reference).values())


def find_peaks(time_s: np.ndarray, signal: np.ndarray, *, floor: float = 1e-4,
               max_peaks: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Positive local maxima of a sampled decay, refined by parabolic interpolation.

    Parameters
    ----------
    time_s : ndarray
        Uniform sample times, s.
    signal : ndarray
        Samples.
    floor : float
        Peaks below ``floor`` times the largest ``|signal|`` are ignored (numerical
        noise at the end of a decay).
    max_peaks : int
        At most this many peaks, the earliest.

    Returns
    -------
    peak_times_s, peak_values : ndarray
    """
    x = np.asarray(signal, dtype=float)
    dt = float(time_s[1] - time_s[0])
    inner = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
    inner = inner[x[inner] > floor * np.max(np.abs(x))][:max_peaks]
    y0, y1, y2 = x[inner - 1], x[inner], x[inner + 1]
    curv = y0 - 2.0 * y1 + y2
    shift = np.where(curv != 0.0, 0.5 * (y0 - y2) / np.where(curv != 0.0, curv, 1.0), 0.0)
    return time_s[inner] + shift * dt, y1 - 0.25 * (y0 - y2) * shift


def decay_estimate(peak_times_s: np.ndarray, peak_values: np.ndarray, *, first_peak: int = 0,
                   n_pairs: int = 1) -> tuple[float, float]:
    """Damped frequency and damping ratio from peaks ``first_peak .. first_peak + n_pairs``.

    Parameters
    ----------
    peak_times_s, peak_values : ndarray
        Successive positive peaks of a free decay, s and any unit.
    first_peak, n_pairs : int
        Which peaks to use.

    Returns
    -------
    fd_hz : float
        ``n_pairs / (t_last - t_first)``, Hz.
    zeta : float
        ``d / sqrt(4 pi^2 + d^2)`` with ``d = ln(A_first / A_last) / n_pairs``.

    Raises
    ------
    ValueError
        If there are too few peaks.

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-5)
    >>> wd, sigma = 2 * np.pi * 10.0, 2.0
    >>> tp, ap = find_peaks(t, np.exp(-sigma * t) * np.sin(wd * t))
    >>> fd, zeta = decay_estimate(tp, ap)
    >>> round(fd, 6), round(zeta, 6), round(float(sigma / np.hypot(sigma, wd)), 6)
    (10.0, 0.031815, 0.031815)
    """
    last = first_peak + n_pairs
    if first_peak < 0 or n_pairs < 1 or last >= len(peak_times_s):
        raise ValueError(f"decay_estimate: peaks {first_peak}..{last} requested, "
                         f"{len(peak_times_s)} found (record longer or hit harder)")
    fd = n_pairs / (peak_times_s[last] - peak_times_s[first_peak])
    d = np.log(peak_values[first_peak] / peak_values[last]) / n_pairs
    return float(fd), float(d / np.sqrt(4.0 * np.pi**2 + d * d))


def _free_decay(plant: DrivePlant, axis: str, impulse: float, at_m, duration_s: float):
    """Impulse at t = 0, then free decay: qpos and sensordata at t = k h, k = 0..n-1."""
    m = plant.model
    plant.reset()
    plant.data.ctrl[:] = 0.0  # servo off
    plant.apply_hda_impulse(impulse, axis, at_m)
    mujoco.mj_forward(m, plant.data)
    n = int(round(duration_s / m.opt.timestep))
    state0 = np.empty(mujoco.mj_stateSize(m, _STATE))
    mujoco.mj_getState(m, plant.data, state0, _STATE)
    state, sens = rollout.rollout(m, plant.data, state0[None], np.zeros((1, n, m.nu)))
    # state[k] follows step k; sensordata[k] was computed at its start (t = k h).
    qpos = np.vstack([state0[None, 1:1 + m.nq], state[0, :-1, 1:1 + m.nq]])
    return np.arange(n) * m.opt.timestep, qpos, sens[0]


def impact_test(plant: DrivePlant, axis: str, impulse: float, signal_name: str, *,
                at_m=(0.0, 0.0), duration_s: float = 0.15, first_peak: int = 0,
                n_pairs: int = 1, smooth_periods_s=()) -> ImpactTest:
    """One hammer test on a rigid-frame plant, and the decay estimate of one signal.

    Parameters
    ----------
    plant : DrivePlant
        Frame ``"rigid"``; its state is reset first.
    axis : {"x", "y", "theta"}
    impulse : float
        N s (x, y) or N m s (theta); small, to stay linear.
    signal_name : {"x", "y", "theta", "x+y", "x-y", "theta_dd"}
    at_m : (float, float)
        Point of application relative to the mount centre, m.
    duration_s : float
        Recorded time, s.
    first_peak, n_pairs : int
        Peaks used by :func:`decay_estimate`.
    smooth_periods_s : sequence of float
        For each period P (s), a running mean over P of the signal before the peaks
        are found: it nulls a sinusoid of period P (a faster flexible mode) and leaves
        any slower damped mode ``A e^{-sigma t} cos(w_d t + phi)`` a damped mode with the
        same ``w_d`` and ``sigma`` (scaled and shifted alike at every peak), once the
        window has filled.

    Returns
    -------
    ImpactTest

    Raises
    ------
    ScenarioError
        If ``signal_name`` is unknown or the plant's frame is not rigid.
    """
    if signal_name not in _SIGNALS:
        raise ScenarioError("signal_name", signal_name, f"one of {list(_SIGNALS)}")
    if plant.frame_mode != "rigid":
        raise ScenarioError("frame", plant.frame_mode, "'rigid' for an impact test")
    t, qpos, sens = _free_decay(plant, axis, impulse, at_m, duration_s)
    hx, hy, ht = plant.hda_qpos_adr
    if signal_name == "theta_dd":
        sig = angular_acceleration(sens[:, plant.accel_a_adr], sens[:, plant.accel_b_adr],
                                   plant.separation_m)
    else:
        cols = {"x": qpos[:, hx], "y": qpos[:, hy], "theta": qpos[:, ht]}
        cols["x+y"], cols["x-y"] = cols["x"] + cols["y"], cols["x"] - cols["y"]
        sig = cols[signal_name]
    h = float(plant.model.opt.timestep)
    for period in smooth_periods_s:
        n = max(1, int(round(period / h)))
        sig = np.convolve(sig, np.full(n, 1.0 / n))[:len(sig)]
    # Peaks are taken on the sign of the largest swing (a decay may start negative).
    sign = 1.0 if np.max(sig) >= -np.min(sig) else -1.0
    sig = sign * sig
    tp, ap = find_peaks(t, sig)
    fd, zeta = decay_estimate(tp, ap, first_peak=first_peak, n_pairs=n_pairs)
    d = np.log(ap[:-1] / ap[1:])
    return ImpactTest(axis=axis, impulse=float(impulse), signal_name=signal_name,
                      unit=_UNITS[signal_name], time_s=t, signal=sig, peak_times_s=tp,
                      peak_values=ap, first_peak=first_peak, n_pairs=n_pairs, fd_hz=fd,
                      zeta=zeta, pair_fd_hz=1.0 / np.diff(tp),
                      pair_zeta=d / np.sqrt(4.0 * np.pi**2 + d * d))


def identify_modes(cfg: DriveConfig, *, analytic_cfg: DriveConfig | None = None,
                   translation_impulse_n_s: float = 0.01,
                   rotation_impulse_n_m_s: float = 1e-4) -> IdentificationResult:
    """The translational and rotational impact tests of the source, on the MuJoCo drive.

    Parameters
    ----------
    cfg : DriveConfig
        The drive simulated (frame rigid, coil current 0).
    analytic_cfg : DriveConfig, optional
        Drive of the analytic reference modes (default ``cfg``).
    translation_impulse_n_s : float
        x impulse at the mount centre, N s.
    rotation_impulse_n_m_s : float
        Torque impulse, N m s.

    Returns
    -------
    IdentificationResult

    Notes
    -----
    Translation: peaks 1 to 3 of ``x + y`` and of ``x - y`` (first peak skipped),
    averaged over the pair; rotation: peaks 0 and 1 of the sensed ``theta_dd`` (of the
    mount deflection ``theta`` with ``hda.flexible`` enabled). The reference is the
    analytic model's mount modes (the flexible ones are not what a hammer test of the
    mounts identifies; :func:`adcs_mj.validation.modes.compare_modes` checks them).
    See the module docstring for why.
    """
    plant = DrivePlant(cfg, frame="rigid", scene=False)
    fx = cfg.hda.flexible
    # With flexible modes the sensed acceleration rings at 540 Hz and above: the mount
    # deflection weighs them down by (f_mount / f_flex)^2, and a running mean over each
    # flexible period removes what is left of them.
    rot_signal, smooth = "theta_dd", ()
    if fx.enabled:
        rot_signal = "theta"
        smooth = (1.0 / fx.rotation_freq_hz, 1.0 / fx.translation_freq_hz)
    tr = tuple(impact_test(plant, "x", translation_impulse_n_s, name, first_peak=1, n_pairs=2,
                           smooth_periods_s=smooth)
               for name in ("x+y", "x-y"))
    rot = impact_test(plant, "theta", rotation_impulse_n_m_s, rot_signal, first_peak=0,
                      n_pairs=1, smooth_periods_s=smooth)
    ref = cfg if analytic_cfg is None else analytic_cfg
    modes = [m for m in hda_modes(ref) if m.group == "mount"]  # the hammer tests' modes
    trans = [m for m in modes if m.kind == "translation"]
    rotm = [m for m in modes if m.kind == "rotation"]
    h = ref.hda
    return IdentificationResult(
        translation=tr, rotation=rot,
        fd_translation_hz=float(np.mean([t.fd_hz for t in tr])),
        zeta_translation=float(np.mean([t.zeta for t in tr])),
        fd_rotation_hz=rot.fd_hz, zeta_rotation=rot.zeta,
        analytic_fd_translation_hz=float(np.mean([m.damped_freq_hz for m in trans])),
        analytic_zeta_translation=float(np.mean([m.damping_ratio for m in trans])),
        analytic_fd_rotation_hz=float(rotm[0].damped_freq_hz),
        analytic_zeta_rotation=float(rotm[0].damping_ratio),
        config_translation_hz=h.translation_freq_hz,
        config_zeta_translation=h.translation_damping_ratio,
        config_rotation_hz=h.rotation_freq_hz, config_zeta_rotation=h.rotation_damping_ratio)
