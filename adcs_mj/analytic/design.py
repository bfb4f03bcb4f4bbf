"""A designed ADCS compensator ``C(z)`` behind the sensor low-pass (``adcs-mj design``).

The static gain ``L_opt`` cancels the frame's effect on the track only where the
sensor path is transparent; behind the 400 Hz filter the 80 Hz error falls about 3.3x.
A filter ``C(z)`` after the sensor filter restores the cancellation over a band.

Everything here is computed from the sampled loop the simulator runs
(:mod:`adcs_mj.analytic.discrete`), on whatever :func:`adcs_mj.analytic.plant_matrices`
and the accelerometer chain of the configuration contain (mount modes, HDA flexible
modes, the sensor's resonance and AC coupling), so a design is predicted exactly as
MuJoCo will run it.

**The loop, broken at the compensator's output.** With ``w`` the volts put in the
place of ``C``'s output (summed into the amplifier input) and ``y`` the sensor
filter's output scaled by ``L Q`` (the compensator's input), the loop with the
position servo closed is, per frequency (``z = exp(j w T)``),

.. math::

    y = G_{yd} d + G_{yw} w, \\qquad X_e = G_{xd} d + G_{xw} w, \\qquad w = C y

so that the track error and the ADCS loop gain are

.. math::

    \\frac{X_e}{d} = G_{xd} + \\frac{G_{xw} C G_{yd}}{1 - C G_{yw}}, \\qquad
    \\ell(z) = -C(z) G_{yw}(z)

and ``G_xd`` is the error with ADCS off (``L = 0``). The improvement is
``|G_xd| / |X_e / d|``. ``G`` is computed once; each trial ``C`` then costs a few
array operations, and the closed loop's poles (one eigenvalue problem) certify it.

**Margins.** The loop is broken at the ADCS path's output (the volts it sums into the
amplifier input), with the position loop closed; ``ell`` is that open loop, stable at
``L = 0``. The gain margin is the factor on the whole ADCS path (equivalently on L)
at which a sampled closed-loop pole leaves the unit circle, found by the stability-limit
scan (:func:`adcs_mj.analytic.sampled_stability_limit`); it agrees with
``1 / |ell|`` at the phase crossover. The phase margin is ``180 - |arg ell|`` at every
gain crossover ``|ell| = 1`` (unbounded, reported ``None``, if ``|ell| < 1`` at
every frequency). The synthesis constrains the modulus margin
``min |1 + ell| >= 0.52``, which guarantees both at once (``GM >= 1 / (1 - 0.52)``
= 6.4 dB, ``PM >= 2 asin(0.26)`` = 30.1 deg).

**Synthesis** (:func:`design_compensator`). ``C`` of order N (N poles, N zeros,
biproper), its denominator parametrised inside the stability triangle of each
second-order section (stable by construction). The starting point is model matching:
``C0 = F_fc(z) / F(z)`` with ``F`` the configured sensor filter and ``F_fc`` the same
low-pass at a corner ``fc`` = 12x the band's top (both Tustin, so their zeros at z = -1
cancel and ``C0`` is a biquad). From it, SLSQP (scipy) solves the epigraph form of the
minimax problem: maximise the smallest ratio of achieved to required improvement over
the band, subject to the modulus margin, the closed loop's poles inside
``|z| <= 0.9995`` and ``|C F| <= 4`` at every frequency (the combined path may not
amplify the sensor's noise more than 4x over the unfiltered path at any frequency).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from adcs_mj.analytic.discrete import _SampledBuilder, sampled_track_error_response
from adcs_mj.analytic.hda import FRAME_STATE_SLICE
from adcs_mj.analytic.loop import LOOP_INPUTS
from adcs_mj.analytic.response import freqresp
from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.errors import OptionError
from adcs_mj.filter_value import Filter

__all__ = [
    "DesignTargets",
    "CompensatorDesign",
    "LoopData",
    "loop_data",
    "adcs_loop_gain",
    "adcs_margins",
    "predicted_improvement",
    "design_compensator",
    "with_compensator",
    "MODULUS_MARGIN",
    "METHOD",
]

#: ``min |1 + ell|`` the synthesis keeps: >= 6 dB gain and >= 30 deg phase margin.
MODULUS_MARGIN = 0.52
#: Largest ``|C F|`` allowed at any frequency (noise gain over the unfiltered path).
MAX_PATH_GAIN = 4.0
#: Largest closed-loop pole modulus the synthesis accepts (a little inside |z| = 1).
MAX_POLE_RADIUS = 0.9995
#: The method, in one line, for records.
METHOD = ("model matching C0 = F_fc / F (fc = 12 x band top), refined by SLSQP minimax "
          "of the sampled loop's track-error ratio to target, with modulus-margin "
          "(>= 0.52), closed-loop-pole and |C F| <= 4 constraints; C's poles "
          "parametrised inside the stability triangle")


@dataclass(frozen=True)
class DesignTargets:
    """What a design must achieve, against ``L = 0``, in the sampled analytic loop.

    Attributes
    ----------
    band_hz : (float, float)
        Band of the main target, Hz.
    factor : float
        Improvement required at every frequency of ``band_hz``.
    extend_to_hz : float
        Upper end of the extended band (from the band's top), Hz.
    extend_factor : float
        Improvement required on the extended band.
    gain_margin_db, phase_margin_deg : float
        Margins of the ADCS loop (broken at the path's output), dB and degrees.
    cushion : float
        The synthesis aims at ``cushion`` times the required improvement, so that
        small model errors leave the targets met.
    """

    band_hz: tuple[float, float] = (20.0, 200.0)
    factor: float = 10.0
    extend_to_hz: float = 300.0
    extend_factor: float = 5.0
    gain_margin_db: float = 6.0
    phase_margin_deg: float = 30.0
    cushion: float = 1.25

    def grid(self, per_hz: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
        """Frequencies (Hz) and the improvement required at each, the ends included."""
        lo, hi = self.band_hz
        top = max(hi, self.extend_to_hz)
        f = np.unique(np.concatenate([np.arange(lo, top, 1.0 / per_hz), [hi, top]]))
        need = np.where(f <= hi, self.factor, self.extend_factor)
        return f, need


@dataclass(frozen=True)
class LoopData:
    """The sampled loop broken before ``C(z)``, at a set of frequencies.

    Attributes
    ----------
    freqs_hz : ndarray
        Hz.
    gxd, gxw, gyd, gyw : ndarray of complex
        Responses from the frame x acceleration ``d`` (m/s^2) and the injected volts
        ``w`` to the track error (tracks) and to the compensator's input ``y`` (V).
    z : ndarray of complex
        ``exp(j 2 pi f T)``.
    """

    freqs_hz: np.ndarray
    gxd: np.ndarray
    gxw: np.ndarray
    gyd: np.ndarray
    gyw: np.ndarray
    z: np.ndarray


def loop_data(cfg: DriveConfig, freqs_hz, *, gain: float | None = None, filter=None,
              input: str = "xs_dd") -> LoopData:
    """Frequency responses of the loop broken at the compensator's place.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (its own ``adcs.compensator`` is left out).
    freqs_hz : array_like of float
        Hz, below the servo's Nyquist frequency.
    gain : float, optional
        ADCS gain L, V/V; default ``cfg.l_opt``.
    filter : optional
        Sensor filter (default ``cfg.sensor.filter``).
    input : str
        Disturbance, one of :data:`adcs_mj.analytic.LOOP_INPUTS`.

    Returns
    -------
    LoopData
    """
    gain = cfg.l_opt if gain is None else gain
    b = _SampledBuilder(cfg, filter)
    A, B, C, D = b.open_matrices(gain, compensator=False)
    j = LOOP_INPUTS.index(input)
    f = np.asarray(freqs_hz, dtype=float)
    z = np.exp(2j * math.pi * f * b.T)
    H = freqresp(A, B[:, [j, 6]], C, D[:, [j, 6]], z)
    return LoopData(f, H[:, 0, 0], H[:, 0, 1], H[:, 1, 0], H[:, 1, 1], z)


def _tf(num, den, z) -> np.ndarray:
    return np.polyval(num, z) / np.polyval(den, z)


def _track_error(data: LoopData, c: np.ndarray) -> np.ndarray:
    return data.gxd + data.gxw * c * data.gyd / (1.0 - c * data.gyw)


def with_compensator(cfg: DriveConfig, num, den, *, path: str | None = None,
                     filter: str | None = None) -> DriveConfig:
    """The drive with ``C(z) = num / den`` in its ADCS path (and path / filter set)."""
    over = {"adcs.compensator_num": [float(x) for x in num],
            "adcs.compensator_den": [float(x) for x in den]}
    if path is not None:
        over["adcs.path"] = path
    if filter is not None:
        over["sensor.filter"] = filter
    return with_overrides(cfg, over)


def predicted_improvement(cfg: DriveConfig, freqs_hz, *, gain: float | None = None,
                          input: str = "xs_dd") -> np.ndarray:
    """``|Xe(L = 0)| / |Xe(L)|`` of the sampled loop with ``cfg``'s filter and ``C(z)``.

    Parameters
    ----------
    cfg : DriveConfig
    freqs_hz : array_like of float
        Hz.
    gain : float, optional
        L, V/V (default ``cfg.l_opt``).
    input : str
        Disturbance input.

    Returns
    -------
    ndarray
        Dimensionless, one per frequency.
    """
    gain = cfg.l_opt if gain is None else gain
    e0 = sampled_track_error_response(cfg, 0.0, None, freqs_hz, input)
    e = sampled_track_error_response(cfg, gain, None, freqs_hz, input)
    return np.abs(e0) / np.abs(e)


def adcs_loop_gain(cfg: DriveConfig, freqs_hz, *, gain: float | None = None) -> np.ndarray:
    """``ell(z)``: the ADCS loop broken at the path's output, position loop closed.

    Includes ``cfg``'s filter and compensator; the closed loop is ``w = v``, i.e.
    ``1 + ell = 0`` on its poles.

    Returns
    -------
    ndarray of complex
        Dimensionless, one per frequency (Hz).
    """
    gain = cfg.l_opt if gain is None else gain
    b = _SampledBuilder(cfg, None)
    A, B, C, D = b.open_matrices(gain, compensator=True)
    z = np.exp(2j * math.pi * np.asarray(freqs_hz, dtype=float) * b.T)
    return -freqresp(A, B[:, 6:7], C[1:2], D[1:2, 6:7], z)[:, 0, 0]


def _margin_grid(cfg: DriveConfig, n: int = 6000) -> np.ndarray:
    nyq = 0.5 * cfg.servo.sample_rate_hz
    return np.geomspace(1.0, nyq * (1 - 1e-6), n)


def _crossings(f, x):
    """Frequencies where ``x`` changes sign, linearly interpolated."""
    i = np.flatnonzero(np.sign(x[:-1]) * np.sign(x[1:]) < 0)
    return f[i] - x[i] * (f[i + 1] - f[i]) / (x[i + 1] - x[i])


def adcs_margins(cfg: DriveConfig, *, gain: float | None = None, scan: bool = True) -> dict:
    """Gain and phase margin of the ADCS loop (broken at the path's output).

    Parameters
    ----------
    cfg : DriveConfig
        With its filter, compensator and path.
    gain : float, optional
        Nominal L, V/V (default ``cfg.l_opt``).
    scan : bool
        Also find the gain margin by the stability-limit scan (the reported one).

    Returns
    -------
    dict
        ``gain_margin_db`` (scan, or Nyquist when ``scan=False``),
        ``gain_margin_nyquist_db`` (``-20 log10 |ell|`` at the phase crossovers, min),
        ``phase_crossover_hz``, ``phase_margin_deg`` (``None``: no gain crossover, the
        margin is unbounded), ``gain_crossover_hz``, ``loop_gain_peak`` (max ``|ell|``),
        ``modulus_margin`` (min ``|1 + ell|``), ``stability_limit_over_nominal``.
    """
    gain = cfg.l_opt if gain is None else gain
    f = _margin_grid(cfg)
    ell = adcs_loop_gain(cfg, f, gain=gain)
    # phase crossovers: ell real and negative (Im changes sign where Re < 0)
    xs = _crossings(f, ell.imag)
    xs = [x for x in xs if np.interp(x, f, ell.real) < 0]
    gm_nyq = (min(-20 * math.log10(abs(np.interp(x, f, ell.real))) for x in xs)
              if xs else math.inf)
    mag = np.abs(ell)
    gcs = _crossings(f, mag - 1.0)
    pms = []
    for x in gcs:
        v = complex(np.interp(x, f, ell.real), np.interp(x, f, ell.imag))
        pms.append(180.0 - abs(math.degrees(np.angle(v))))
    out = {
        "gain_margin_nyquist_db": gm_nyq,
        "phase_crossover_hz": [float(x) for x in xs],
        "phase_margin_deg": min(pms) if pms else None,
        "gain_crossover_hz": [float(x) for x in gcs],
        "loop_gain_peak": float(mag.max()),
        "loop_gain_peak_hz": float(f[int(np.argmax(mag))]),
        "modulus_margin": float(np.abs(1.0 + ell).min()),
    }
    if scan:
        limit = _stability_limit(cfg, gain)
        out["stability_limit_over_nominal"] = limit / gain
        out["gain_margin_db"] = 20 * math.log10(limit / gain) if math.isfinite(limit) \
            else math.inf
    else:
        out["gain_margin_db"] = gm_nyq
    return out


def _stability_limit(cfg: DriveConfig, gain: float) -> float:
    """The smallest L at which the sampled loop (with ``cfg``'s C) turns unstable, V/V."""
    from adcs_mj.analytic.analyses import first_unstable_gain

    b = _SampledBuilder(cfg, None)

    def unstable(g):
        A = b.matrices(g, outputs=("Xe",))[0]
        keep = np.ones(A.shape[0], dtype=bool)
        keep[FRAME_STATE_SLICE] = False
        return bool(np.abs(np.linalg.eigvals(A[np.ix_(keep, keep)])).max() > 1.0)

    return first_unstable_gain(unstable, 0.05 * gain, 400.0 * gain, ratio=1.05, rtol=1e-5)


# -- synthesis --------------------------------------------------------------------------
def _den_from_params(p: np.ndarray, order: int) -> np.ndarray:
    """Monic denominator of degree ``order`` with every root inside the unit circle."""
    den = np.array([1.0])
    k = 0
    for _ in range(order // 2):  # a2 in (-1, 1), |a1| < 1 + a2: the stability triangle
        a2 = math.tanh(p[k])
        a1 = (1.0 + a2) * math.tanh(p[k + 1])
        den = np.polymul(den, [1.0, a1, a2])
        k += 2
    if order % 2:
        den = np.polymul(den, [1.0, math.tanh(p[k])])
    return den


def _params_from_den(den: np.ndarray, order: int) -> np.ndarray:
    """Inverse of :func:`_den_from_params` (roots paired: complex pairs, then reals)."""
    roots = np.roots(den) if order else np.array([])
    cplx = sorted([r for r in roots if r.imag > 1e-12], key=lambda r: -abs(r))
    reals = sorted([r.real for r in roots if abs(r.imag) <= 1e-12], key=abs, reverse=True)
    sections = [[1.0, -2 * r.real, abs(r) ** 2] for r in cplx]
    while len(reals) >= 2 and len(sections) < order // 2:
        r1, r2 = reals.pop(0), reals.pop(0)
        sections.append([1.0, -(r1 + r2), r1 * r2])
    clip = 1 - 1e-9
    out = []
    for _, a1, a2 in sections:
        a2c = float(np.clip(a2, -clip, clip))
        out += [math.atanh(a2c), math.atanh(float(np.clip(a1 / (1 + a2c), -clip, clip)))]
    if order % 2:
        out.append(math.atanh(float(np.clip(-reals[0], -clip, clip))))
    return np.array(out)


def _initial_guess(cfg: DriveConfig, filter: str, order: int, band_top_hz: float):
    """``C0 = F_fc / F`` (model matching), padded or cut to ``order``."""
    from adcs_mj.controllers.adcs import sensor_filter_coefficients

    corner = Filter.named(filter, error=OptionError).corners
    fc = min(12.0 * band_top_hz, 0.35 * cfg.servo.sample_rate_hz)
    if corner is None:  # unfiltered: start from the identity
        num, den = np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    else:
        bf, af = sensor_filter_coefficients(cfg, corner)
        bc, ac = sensor_filter_coefficients(cfg, fc)
        num, den = af * (bc[0] / bf[0]), ac  # (z + 1)^2 cancels
    if order == 1:
        # a first-order lead with C0's phase at the band's top
        w = 2 * math.pi * band_top_hz * cfg.servo.sample_period_s
        ph = float(np.angle(_tf(num, den, np.exp(1j * w))))
        pole = 0.3
        zero = _lead_zero(pole, ph, w)
        k = abs(np.polyval(den, 1.0) / np.polyval(num, 1.0)) ** -1
        num1 = np.array([1.0, -zero])
        num1 = num1 * k * (1 - pole) / (1 - zero)
        return num1, np.array([1.0, -pole])
    while len(den) - 1 < order:  # extra pole-zero pairs at the origin cancel
        num, den = np.append(num, 0.0), np.append(den, 0.0)
    return num, den


def _lead_zero(pole: float, phase: float, w: float) -> float:
    """The zero of ``(z - q) / (z - pole)`` giving ``phase`` at ``exp(j w)``."""
    zz = np.exp(1j * w)
    target = phase + np.angle(zz - pole)
    # arg(zz - q) = target: q on the real axis where the ray from zz at that angle hits
    q = zz.real - zz.imag / math.tan(target) if abs(math.tan(target)) > 1e-12 else 0.0
    return float(np.clip(q, -0.99, 0.99))


@dataclass(frozen=True)
class CompensatorDesign:
    """A synthesised ``C(z)`` and what the sampled analytic loop predicts for it.

    Attributes
    ----------
    num, den : tuple of float
        ``C(z)``, descending powers of z, ``den[0] == 1`` (dimensionless; runs at L).
    cfg : DriveConfig
        The drive holding it (``adcs.path``, ``sensor.filter``, ``adcs.compensator_*``).
    improvement_hz : list of [float, float]
        ``[Hz, |Xe(L = 0)| / |Xe|]`` over the targets' grid.
    margins : dict
        :func:`adcs_margins` of the design.
    meets_targets : bool
    worst_ratio : float
        Smallest achieved / required improvement over the grid (>= 1: met).
    targets : DesignTargets
    static : list of [float, float]
        The same improvement with ``C = 1`` (the static ``L_opt``), for comparison.
    path_gain_peak : float
        ``max |C F|`` over frequency (the unfiltered path's is 1).
    noise_gain : float
        rms gain of ``C F`` for white sensor noise up to Nyquist (unfiltered: 1).
    optimizer : dict
        SLSQP's outcome.
    """

    num: tuple
    den: tuple
    cfg: DriveConfig
    improvement_hz: list
    margins: dict
    meets_targets: bool
    worst_ratio: float
    targets: DesignTargets
    static: list = field(default_factory=list)
    path_gain_peak: float = 0.0
    noise_gain: float = 0.0
    optimizer: dict = field(default_factory=dict)

    @property
    def order(self) -> int:
        """Number of poles of C."""
        return len(self.den) - 1


def _check_options(cfg: DriveConfig, targets: DesignTargets, order, filter):
    nyq = 0.5 * cfg.servo.sample_rate_hz
    lo, hi = targets.band_hz
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi < nyq):
        raise OptionError("band", f"{lo:g},{hi:g}",
                          f"two frequencies LO,HI in Hz with 0 < LO < HI < {nyq:g} "
                          "(the servo's Nyquist frequency)")
    if not (math.isfinite(targets.extend_to_hz) and hi <= targets.extend_to_hz < nyq):
        raise OptionError("extend_to", targets.extend_to_hz,
                          f"a frequency in Hz from the band's top {hi:g} to below {nyq:g}")
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 8:
        raise OptionError("order", order, "a whole number of poles from 1 to 8")
    Filter.named(filter, error=OptionError)


def design_compensator(cfg: DriveConfig, *, filter: str = "lp400", path: str = "decoupled",
                       targets: DesignTargets | None = None, order: int = 2,
                       maxiter: int = 200) -> CompensatorDesign:
    """Synthesise ``C(z)`` for the drive behind ``filter`` on the ADCS ``path``.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (its plant as :func:`~adcs_mj.analytic.plant_matrices` builds it,
        flexible modes and sensor chain included; any compensator it holds is
        replaced).
    filter : str
        Sensor low-pass the design sits behind (``"lp400"``, ``"lp200"``, ``"none"``).
    path : {"decoupled", "digital"}
        ADCS path the design assumes; written into the returned configuration.
    targets : DesignTargets, optional
        Default: 10x over 20-200 Hz, 5x to 300 Hz, 6 dB, 30 deg.
    order : int
        Poles of ``C`` (1-8; 2 = a biquad).
    maxiter : int
        SLSQP iterations.

    Returns
    -------
    CompensatorDesign

    Raises
    ------
    OptionError
        On a bad band, order or filter.
    """
    targets = targets or DesignTargets()
    _check_options(cfg, targets, order, filter)
    base = with_compensator(cfg, [1.0], [1.0], path=path, filter=filter)
    f, need = targets.grid(per_hz=0.5)
    data = loop_data(base, f)
    fm = _margin_grid(base, 1500)
    mdata = loop_data(base, fm)
    from adcs_mj.controllers.adcs import sensor_filter_coefficients

    corner = Filter.named(filter, error=OptionError).corners
    if corner is None:
        fresp = np.ones_like(mdata.z)
    else:
        fresp = _tf(*sensor_filter_coefficients(base, corner), mdata.z)
    # white sensor noise: the path's gain on a uniform grid up to Nyquist
    fn = np.linspace(0.0, 0.5 * base.servo.sample_rate_hz, 1001)[1:-1]
    ndata_z = np.exp(2j * math.pi * fn * base.servo.sample_period_s)
    nresp = (np.ones_like(ndata_z) if corner is None
             else _tf(*sensor_filter_coefficients(base, corner), ndata_z))
    e0 = np.abs(data.gxd)
    num0, den0 = _initial_guess(base, filter, order, targets.band_hz[1])
    b = _SampledBuilder(base, None)
    Ao, Bo, Co, Do = b.open_matrices(base.l_opt, compensator=False)
    keep = np.ones(Ao.shape[0], dtype=bool)
    keep[FRAME_STATE_SLICE] = False
    Ao, Bw, Cy, Dyw = Ao[np.ix_(keep, keep)], Bo[keep, 6:7], Co[1:2, keep], Do[1, 6]
    scale = float(abs(num0[0])) or 1.0
    x0 = np.concatenate([_params_from_den(den0, order), np.asarray(num0) / scale])

    def unpack(x):
        return x[order:] * scale, _den_from_params(x[:order], order)

    def log_ratio(x):
        num, den = unpack(x)
        c = _tf(num, den, data.z)
        return np.log(need * np.abs(_track_error(data, c)) / e0)

    def pole_radius(x):
        from scipy.signal import tf2ss

        num, den = unpack(x)
        Ac, Bc, Cc, Dc = tf2ss(num, den)
        dc = float(Dc.ravel()[0]) if Dc.size else num[0] / den[0]
        # close w = C y around the broken loop (C's states appended)
        k = 1.0 / (1.0 - dc * Dyw)
        n, nc = Ao.shape[0], Ac.shape[0]
        A = np.zeros((n + nc, n + nc))
        A[:n, :n] = Ao + Bw * (k * dc) @ Cy
        if nc:
            A[:n, n:] = Bw * k @ Cc.reshape(1, nc)
            A[n:, :n] = Bc.reshape(nc, 1) * (1 + dc * Dyw * k) @ Cy
            A[n:, n:] = Ac + Bc.reshape(nc, 1) * (Dyw * k) @ Cc.reshape(1, nc)
        return float(np.abs(np.linalg.eigvals(A)).max())

    def margins(x):
        num, den = unpack(x)
        c = _tf(num, den, mdata.z)
        ell = -c * mdata.gyw
        return np.concatenate([np.abs(1.0 + ell) - MODULUS_MARGIN,
                               MAX_PATH_GAIN - np.abs(c * fresp)])

    # the least noisy C that meets the targets: minimise the white-noise (H2) gain of
    # C F, relative to the unfiltered path, with the improvement and margins as
    # constraints; the cushion keeps the targets met under small model errors
    cushion = math.log(targets.cushion)

    def noise(x):
        num, den = unpack(x)
        return float(np.mean(np.abs(_tf(num, den, ndata_z) * nresp) ** 2))

    cons = [
        {"type": "ineq", "fun": lambda x: -cushion - log_ratio(x)},
        {"type": "ineq", "fun": margins},
        {"type": "ineq", "fun": lambda x: MAX_POLE_RADIUS - pole_radius(x)},
    ]
    res = optimize.minimize(noise, x0, method="SLSQP", constraints=cons,
                            options={"maxiter": maxiter, "ftol": 1e-8})
    x = res.x
    if not _feasible(x, log_ratio, margins, pole_radius):
        x = x0  # SLSQP did not reach the feasible set: report the start (and say so)
    num, den = unpack(x)
    num = num / den[0]
    den = den / den[0]
    dcfg = with_compensator(base, num, den)
    ratio = np.exp(-log_ratio(x))  # achieved / required
    imp = ratio * need
    static = np.abs(data.gxd) / np.abs(_track_error(data, np.ones_like(data.z)))
    m = adcs_margins(dcfg)
    ok = bool(ratio.min() >= 1.0 and m["gain_margin_db"] >= targets.gain_margin_db
              and (m["phase_margin_deg"] is None
                   or m["phase_margin_deg"] >= targets.phase_margin_deg))
    return CompensatorDesign(
        num=tuple(float(v) for v in num), den=tuple(float(v) for v in den), cfg=dcfg,
        improvement_hz=[[float(a), float(v)] for a, v in zip(f, imp, strict=True)],
        margins=m, meets_targets=ok, worst_ratio=float(ratio.min()), targets=targets,
        static=[[float(a), float(v)] for a, v in zip(f, static, strict=True)],
        path_gain_peak=float(np.abs(_tf(num, den, mdata.z) * fresp).max()),
        noise_gain=math.sqrt(noise(x)),
        optimizer={"success": bool(res.success), "message": str(res.message),
                   "iterations": int(res.nit),
                   "result": "model-matching start" if x is x0 else "SLSQP"})


def _feasible(x, log_ratio, margins, pole_radius) -> bool:
    """Within the constraints (the targets themselves, without the cushion)."""
    return bool(np.all(np.isfinite(x)) and log_ratio(x).max() <= 1e-9
                and np.all(margins(x) >= -1e-9) and pole_radius(x) < 1.0)
