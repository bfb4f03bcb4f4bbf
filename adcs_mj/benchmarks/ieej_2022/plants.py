"""Continuous plants from modal tables, and their exact zero-order-hold discretisation.

A modal table is a sum of second-order terms,

    P(s) = sum_i r_i / (s^2 + 2 zeta_i w_i s + w_i^2),   w_i = 2 pi f_i,

(the rigid-body term is ``f = 0, zeta = 0``: r / s^2). Its state space is block
diagonal, one (position, velocity) pair per mode, so the zero-order hold of the sum is
the sum of the modes' holds and every matrix power stays block diagonal and well
conditioned (no high-order polynomial is ever formed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from adcs_mj.modal_tables import Mode

__all__ = ["Mode", "modal_state_space", "static_gain", "zoh", "FastPlant", "scaled_modes"]


def scaled_modes(modes, freq_factor: float = 1.0, damping_factor: float = 1.0,
                 gain: float = 1.0) -> tuple[Mode, ...]:
    """The table with every w_i x ``freq_factor``, zeta_i x ``damping_factor``, r_i x ``gain``.

    Residues are not scaled with the frequency: the benchmark's variation cases keep
    each mode's kappa_i Kp (its high-frequency gain) and move its frequency.
    """
    return tuple(Mode(m.freq_hz * freq_factor, m.damping_ratio * damping_factor,
                      m.residue * gain) for m in modes)


def static_gain(modes) -> float:
    """P(0) = sum r_i / w_i^2 of a table without a rigid-body term (output per input).

    Examples
    --------
    >>> import math
    >>> w = 2 * math.pi * 100.0
    >>> round(static_gain([Mode(100.0, 0.3, w * w), Mode(200.0, 0.1, 4 * w * w)]), 12)
    2.0
    """
    total = 0.0
    for m in modes:
        w = 2.0 * np.pi * m.freq_hz
        if w == 0.0:
            raise ValueError("a table with a rigid-body term has no finite static gain")
        total += m.residue / w**2
    return total


def modal_state_space(modes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous (A, B, C) of a modal table: block diagonal, state (q_i, q_i') per mode.

    Returns
    -------
    A : ndarray (2m, 2m)
    B : ndarray (2m, 1)
    C : ndarray (1, 2m)
        ``y = sum_i q_i`` with ``q_i'' + 2 zeta_i w_i q_i' + w_i^2 q_i = r_i u``.
    """
    n = 2 * len(modes)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    for i, m in enumerate(modes):
        w = 2.0 * np.pi * m.freq_hz
        A[2 * i, 2 * i + 1] = 1.0
        A[2 * i + 1, 2 * i] = -w * w
        A[2 * i + 1, 2 * i + 1] = -2.0 * m.damping_ratio * w
        B[2 * i + 1, 0] = m.residue
        C[0, 2 * i] = 1.0
    return A, B, C


def zoh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation: (e^{A dt}, int_0^dt e^{A s} ds B).

    Computed from one matrix exponential of the augmented matrix [[A, B], [0, 0]] dt.
    """
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * dt
    M[:n, n:] = B * dt
    E = expm(M)
    return E[:n, :n], E[:n, n:]


@dataclass(frozen=True)
class FastPlant:
    """A plant held and sampled at the fast period, lifted to the servo period.

    The plant's input is held for ``hold`` fast steps at a time, ``holds`` times per
    servo period (the multirate filter's outputs), so one servo period is
    ``steps = hold * holds`` fast steps. Output convention (the benchmark's): the
    output at fast step n is ``C x[n]``, the state before the step's update.

    Attributes
    ----------
    Ad, Bd, C : ndarray
        Fast-rate ZOH model.
    steps : int
        Fast steps per servo period (Mr_p).
    hold : int
        Fast steps per held input (Mr_p / Mr_f).
    """

    Ad: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    steps: int
    hold: int

    @classmethod
    def from_modes(cls, modes, dt: float, steps: int, hold: int) -> FastPlant:
        """ZOH of a modal table at ``dt`` (the fast period, s)."""
        A, B, C = modal_state_space(modes)
        Ad, Bd = zoh(A, B, dt)
        return cls(Ad, Bd, C, steps, hold)

    @property
    def order(self) -> int:
        """Number of states."""
        return self.Ad.shape[0]

    def powers(self) -> list[np.ndarray]:
        """[Ad^0, Ad^1, ..., Ad^steps]."""
        out = [np.eye(self.order)]
        for _ in range(self.steps):
            out.append(self.Ad @ out[-1])
        return out

    def lifted(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The servo-period map: x[k+1] = Phi x[k] + G [u_0 .. u_{h-1}] + W d[k].

        Returns
        -------
        Phi : ndarray (n, n)
            Ad^steps.
        G : ndarray (n, holds)
            Column j: the effect of the j-th held input (``hold`` fast steps).
        W : ndarray (n, steps)
            Column i: the effect of an input at fast step i of the period alone
            (for the exogenous, per-fast-step inputs).
        """
        P = self.powers()
        n_hold = self.steps // self.hold
        W = np.hstack([P[self.steps - 1 - i] @ self.Bd for i in range(self.steps)])
        G = np.stack([W[:, j * self.hold:(j + 1) * self.hold].sum(axis=1)
                      for j in range(n_hold)], axis=1)
        return P[self.steps], G, W

    def intra_period(self) -> tuple[np.ndarray, np.ndarray]:
        """The fast outputs inside a period from its start state and its fast inputs.

        Returns
        -------
        Obs : ndarray (steps, n)
            Row i: C Ad^i (the free response at fast step i).
        T : ndarray (steps, steps)
            Lower triangular, T[i, l] = C Ad^(i-1-l) Bd for l < i (no feedthrough).
        """
        P = self.powers()
        Obs = np.vstack([self.C @ P[i] for i in range(self.steps)])
        markov = np.array([(self.C @ P[i] @ self.Bd)[0, 0] for i in range(self.steps)])
        T = np.zeros((self.steps, self.steps))
        for i in range(1, self.steps):
            T[i, :i] = markov[i - 1::-1]
        return Obs, T

    def outputs(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Fast outputs of every period, vectorised.

        Parameters
        ----------
        X : ndarray (K, n)
            Plant state at the start of each servo period.
        U : ndarray (K, steps)
            The fast-rate input sequence, one row per period.

        Returns
        -------
        ndarray (K * steps,)
            y[n] = C x[n] for every fast step.
        """
        Obs, T = self.intra_period()
        return (X @ Obs.T + U @ T.T).ravel()
