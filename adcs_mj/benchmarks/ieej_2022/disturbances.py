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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from .plants import Mode, modal_state_space, zoh

__all__ = ["uniform_noise", "filter_held", "RotationalVibration", "fan_vibration",
           "rotational_vibration", "run_out"]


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
