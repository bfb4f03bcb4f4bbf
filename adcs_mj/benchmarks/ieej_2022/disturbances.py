"""The benchmark's disturbances as exact, vectorised sequences at the fast period Tsc.

Each continuous disturbance filter is driven by uniform noise in [-0.5, 0.5), one value
per Tsc held over the step (zero-order hold), the noise of seed k being numpy's
``RandomState(k).random_sample(n)`` - 0.5 (MT19937 with MATLAB's ``rng(k, 'twister')``
initialisation: the same numbers as the original's ``rand``). The output at fast step n
is ``C x[n]``, the filter's state before the step's update: the benchmark reads its
filters that way, so a biproper filter's direct term (the RV filter's) never reaches
the output. The filters are simulated in their eigen-coordinates, one first-order
recursion per pole (``scipy.signal.lfilter``), which is exact and never forms a
high-order polynomial.

Each disturbance is a registered term (:class:`DisturbanceTerm`, :data:`TERMS`): its
name, where it enters the loop (:data:`ENTRY_POINTS`: the RV at the VCM input, the fan
vibration at the head, the sector run-out in the measurement) and how its sequence is
made from the drive file, with its noise seed(s). The scorer composes the registered
terms (:func:`~adcs_mj.benchmarks.ieej_2022.score.disturbances`, ``run_case``): one
run per term, the total their sum in registration order, a ``NAME_only`` score each.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import signal

from .engine import Excitation
from .plants import Mode, modal_state_space, zoh

__all__ = ["uniform_noise", "filter_held", "RotationalVibration", "fan_vibration",
           "rotational_vibration", "run_out", "ENTRY_POINTS", "DisturbanceTerm", "TERMS",
           "register_term"]


def uniform_noise(seed: int, n: int) -> np.ndarray:
    """n samples of uniform noise in [-0.5, 0.5) from MT19937 seeded with ``seed``."""
    return np.random.RandomState(seed).random_sample(n) - 0.5


def filter_held(A: np.ndarray, B: np.ndarray, C: np.ndarray, u: np.ndarray,
                dt: float) -> np.ndarray:
    """Output ``C x[n]`` of the continuous (A, B, C) driven by ``u`` held over ``dt``.

    Parameters
    ----------
    A, B, C : ndarray
        Continuous state space, single input and output (D is not applied).
    u : ndarray (n,)
        Input, one value per step, held.
    dt : float
        Step, s.

    Returns
    -------
    ndarray (n,)
        y[n] = C x[n], x[0] = 0, x[n+1] = Ad x[n] + Bd u[n].
    """
    Ad, Bd = zoh(A, B, dt)
    lam, V = np.linalg.eig(Ad)
    b = np.linalg.solve(V, Bd[:, 0].astype(complex))
    c = C[0] @ V
    uc = np.asarray(u, dtype=complex)
    y = np.zeros(len(uc), dtype=complex)
    for li, bi, ci in zip(lam, b, c, strict=True):  # z_i[n+1] = l_i z_i[n] + b_i u[n]
        if li.imag < 0.0:  # a real matrix's eigenpairs come in conjugates: counted twice
            continue
        weight = 2.0 if li.imag > 0.0 else 1.0
        y += weight * ci * signal.lfilter([0.0, bi], [1.0, -li], uc)
    return y.real


@dataclass(frozen=True)
class RotationalVibration:
    """The RV filter at the VCM input (per unit noise, in VCM input units):

    G(s) = gain (s + 2 pi f_lead)/(s + 2 pi f_lag)
           (s^2 + 2 zeta_z w_z s + w_z^2)/(s^2 + 2 zeta_p w_p s + w_p^2).
    """

    gain: float
    lead_hz: float
    lag_hz: float
    zero_hz: float
    zero_damping: float
    pole_hz: float
    pole_damping: float
    seed: int

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Continuous (A, B, C) of G(s) (its direct term is not used, see module)."""
        w1, w2 = 2 * np.pi * self.zero_hz, 2 * np.pi * self.pole_hz
        num = self.gain * np.polymul([1.0, 2 * np.pi * self.lead_hz],
                                     [1.0, 2 * self.zero_damping * w1, w1 * w1])
        den = np.polymul([1.0, 2 * np.pi * self.lag_hz],
                         [1.0, 2 * self.pole_damping * w2, w2 * w2])
        A, B, C, _ = signal.tf2ss(num, den)
        return A, B, C


def rotational_vibration(rv: RotationalVibration, n: int, dt: float) -> np.ndarray:
    """The RV sequence d_f at the VCM input, n fast steps of ``dt`` s."""
    A, B, C = rv.state_space()
    return filter_held(A, B, C, uniform_noise(rv.seed, n), dt)


def fan_vibration(modes: tuple[Mode, ...], seeds: tuple[int, ...], n: int,
                  dt: float) -> np.ndarray:
    """The fan-induced head vibration d_p, m: the sum of the modes' filtered noises.

    Parameters
    ----------
    modes : tuple of Mode
        ``residue`` is the term's gain G in G/(s^2 + 2 zeta w s + w^2).
    seeds : tuple of int
        One noise seed per mode.
    n : int
        Fast steps.
    dt : float
        Fast step, s.
    """
    total = np.zeros(n)
    for mode, seed in zip(modes, seeds, strict=True):
        A, B, C = modal_state_space((mode,))
        total += filter_held(A, B, C, uniform_noise(seed, n), dt)
    return total


def run_out(sectors_m: np.ndarray, n_samples: int) -> np.ndarray:
    """The repeatable run-out at each servo sample, m: sector k mod N in turn."""
    return np.resize(np.asarray(sectors_m, dtype=float), n_samples)


# ------------------------------------------------------------------ the registered terms
#: Where a term enters the loop: added to the VCM's input (per fast step, its units), to
#: the head position (per fast step, m), or to the measured position error only (per
#: servo sample, m: e = d_RRO - y).
ENTRY_POINTS = ("vcm_input", "head", "measurement")


@dataclass(frozen=True)
class DisturbanceTerm:
    """One of the benchmark's disturbances, as a scenario term.

    Attributes
    ----------
    key : str
        Its name in the runs, the spectra and the scores (``"rv"`` gives
        ``rv_only_three_sigma_percent_track``).
    enters : str
        One of :data:`ENTRY_POINTS`.
    sequence : callable
        ``sequence(drive, n_fast, n_samples) -> ndarray``: per fast step (``vcm_input``,
        ``head``) or per servo sample (``measurement``), from the drive file.
    seeds : callable
        ``seeds(drive) -> tuple of int``: the noise seed(s) the drive file gives it
        (``()`` for a deterministic term).
    """

    key: str
    enters: str
    sequence: Callable
    seeds: Callable

    def excitation(self, seq: np.ndarray, feedforward: dict | None = None) -> Excitation:
        """The loop's input for a run of this term alone (``feedforward``: the ADCS
        input held at the VCM, for a term at the VCM input)."""
        if self.enters == "vcm_input":
            return Excitation(plant_input={"vcm": seq}, feedforward=feedforward or {})
        if self.enters == "head":
            return Excitation(head_m=seq)
        return Excitation(rro_m=seq)


#: The registered terms, in the order the scores list them and the total sums them.
TERMS: dict[str, DisturbanceTerm] = {}


def register_term(term: DisturbanceTerm) -> DisturbanceTerm:
    """Add a term; every case scored afterwards composes it."""
    if term.enters not in ENTRY_POINTS:
        raise ValueError(f"term {term.key!r}: enters = {term.enters!r} is not allowed: "
                         f"expected one of {list(ENTRY_POINTS)}")
    if term.key in TERMS or term.key == "total":
        raise ValueError(f"term {term.key!r} is already registered (or reserved)")
    TERMS[term.key] = term
    return term


register_term(DisturbanceTerm(
    "rv", "vcm_input",
    lambda drive, n, k: rotational_vibration(drive.rotational_vibration, n,
                                             drive.fast_period_s),
    lambda drive: (drive.rotational_vibration.seed,)))
register_term(DisturbanceTerm(
    "fan", "head",
    lambda drive, n, k: fan_vibration(drive.fan_modes, drive.fan_seeds, n, drive.fast_period_s),
    lambda drive: tuple(drive.fan_seeds)))
register_term(DisturbanceTerm(
    "rro", "measurement", lambda drive, n, k: run_out(drive.run_out_m, k), lambda drive: ()))
