"""The linear engine: the benchmark's multirate track-following loop, lifted exactly.

Timing (the benchmark's, no computation delay): at servo sample k (fast step n = M k,
M = Mr_p fast steps per servo period) the head position y[n] is sampled, the error
e = d_RRO[k] - y[n] enters each actuator's feedback controller, whose output is held
for the period; each multirate filter steps ``Mr_f`` times per period on that held
value and its outputs are held for M / Mr_f fast steps each; the plants are ZOH models
at Tsc = Ts / M. Because every block is linear and time invariant, one servo period
is one linear map of the stacked state [controllers, filters, plants]:

    X[k+1] = Phi X[k] + g r[k] + f[k],    r[k] = d_RRO[k] - d_p[M k],

where f[k] carries the RV's per-fast-step input into the VCM plant over the period
(precomputed for all k with one matrix product). Only that recursion is a loop (one
matrix-vector product per servo sample); the fast-rate head position inside every
period then follows exactly, vectorised, from the period's start state and its held
inputs (:meth:`~adcs_mj.benchmarks.ieej_2022.plants.FastPlant.outputs`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from adcs_mj.controllers.state_space import StateSpaceServo
from adcs_mj.errors import SimulationDiverged

from .plants import FastPlant

__all__ = ["ClosedLoop", "Excitation", "simulate_linear", "LinearRun"]


class ClosedLoop:
    """The servo-period map of a state-space servo around one or two modal plants.

    Parameters
    ----------
    servo : StateSpaceServo
        Its channels' names select the plants (``"vcm"``, ``"pzt"``).
    plants : dict of str to FastPlant
        One fast plant per channel, same timing.
    servo_period_s : float, optional
        Ts, s (for messages).
    """

    def __init__(self, servo: StateSpaceServo, plants: dict[str, FastPlant],
                 servo_period_s: float | None = None):
        self.servo = servo
        self.plants = plants
        self.servo_period_s = servo_period_s
        self.names = [ch.name for ch in servo.channels]
        sizes = []
        for ch in servo.channels:
            sizes.append((f"Cd_{ch.name}", ch.feedback.order))
            if ch.multirate is not None:
                sizes.append((f"Fm_{ch.name}", ch.multirate.order))
        sizes += [(f"P_{name}", plants[name].order) for name in self.names]
        self.slices = {}
        start = 0
        for key, n in sizes:
            self.slices[key] = slice(start, start + n)
            start += n
        self.n = start
        self._build()

    def _rows(self, key: str, Z: np.ndarray) -> np.ndarray:
        return Z[self.slices[key]]

    def _build(self) -> None:
        """Phi, g and the held-input maps, composed over z = [X; r] (N + 1 columns)."""
        N = self.n
        Z = np.eye(N + 1)
        r = Z[N:N + 1]
        y = sum(self.plants[name].C @ self._rows(f"P_{name}", Z) for name in self.names)
        e = r - y
        nxt = np.zeros((N, N + 1))
        self.held = {}
        mr = self.servo.multirate_factor
        for ch in self.servo.channels:
            fb = ch.feedback
            xc = self._rows(f"Cd_{ch.name}", Z)
            ud = fb.C @ xc + fb.D * e
            nxt[self.slices[f"Cd_{ch.name}"]] = fb.A @ xc + fb.B @ e
            if ch.multirate is None:
                uc = [ud] * mr
            else:
                fm = ch.multirate
                xf = self._rows(f"Fm_{ch.name}", Z)
                uc = []
                for _ in range(mr):
                    uc.append(fm.C @ xf + fm.D * ud)
                    xf = fm.A @ xf + fm.B @ ud
                nxt[self.slices[f"Fm_{ch.name}"]] = xf
            self.held[ch.name] = np.vstack(uc)  # (Mr_f, N + 1)
            plant = self.plants[ch.name]
            Phi_p, G, _ = plant.lifted()
            nxt[self.slices[f"P_{ch.name}"]] = (Phi_p @ self._rows(f"P_{ch.name}", Z)
                                                + G @ self.held[ch.name])
        self.Phi = nxt[:, :N]
        self.g = nxt[:, N]
        self.c_y = y[0, :N]

    def spectral_radius(self) -> float:
        """Largest |eigenvalue| of the period map (< 1: the loop is stable)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.Phi))))

    def sensitivity(self, freq_hz: np.ndarray, servo_period_s: float) -> np.ndarray:
        """S(z) = e / d_RRO = 1 - c_y (zI - Phi)^-1 g at the servo samples.

        Parameters
        ----------
        freq_hz : ndarray
            Frequencies, Hz (below the servo Nyquist frequency).
        servo_period_s : float
            Ts, s.

        Returns
        -------
        ndarray of complex
        """
        freq_hz = np.atleast_1d(np.asarray(freq_hz, dtype=float))
        # one eigen-decomposition, then a diagonal solve per frequency
        lam, V = np.linalg.eig(self.Phi)
        left = self.c_y @ V
        right = np.linalg.solve(V, self.g)
        z = np.exp(2j * np.pi * freq_hz * servo_period_s)
        return 1.0 - (left * right / (z[:, None] - lam[None, :])).sum(axis=1)


@dataclass(frozen=True)
class Excitation:
    """What drives one run of the loop (every term optional, zero when absent).

    Attributes
    ----------
    rro_m : ndarray or None
        Run-out at each servo sample, m (enters the error only: e = d_RRO - y).
    plant_input : dict of str to ndarray
        Per-fast-step input added at a plant's input (``{"vcm": d_f}``), its units.
    head_m : ndarray or None
        Per-fast-step head-position disturbance d_p, m (added to y).
    feedforward : dict of str to ndarray
        Per-servo-sample input held for the period at a plant's input (ADCS).
    """

    rro_m: np.ndarray | None = None
    plant_input: dict = field(default_factory=dict)
    head_m: np.ndarray | None = None
    feedforward: dict = field(default_factory=dict)


@dataclass
class LinearRun:
    """One run's time series (one excitation).

    Attributes
    ----------
    y_m : ndarray
        True head position y_c, m, every fast step.
    y_actuator_m : dict of str to ndarray
        Each plant's output, m, every fast step (``"pzt"`` is the stroke).
    u_held : dict of str to ndarray
        Each actuator's input from the controller path, every fast step.
    error_m : ndarray
        Sampled error e, m, one per servo sample.
    """

    y_m: np.ndarray
    y_actuator_m: dict
    u_held: dict
    error_m: np.ndarray

    def __add__(self, other: LinearRun) -> LinearRun:
        return LinearRun(self.y_m + other.y_m,
                         {k: v + other.y_actuator_m[k] for k, v in self.y_actuator_m.items()},
                         {k: v + other.u_held[k] for k, v in self.u_held.items()},
                         self.error_m + other.error_m)


def simulate_linear(loop: ClosedLoop, n_fast: int,
                    excitations: dict[str, Excitation]) -> dict[str, LinearRun]:
    """Run the loop from rest for ``n_fast`` fast steps, once per excitation.

    The excitations run side by side in the one recursion (the state is a matrix of
    one column per excitation); by linearity their runs add up to the run of their sum.

    Parameters
    ----------
    loop : ClosedLoop
    n_fast : int
        Fast steps to simulate (every record has this many samples).
    excitations : dict of str to Excitation

    Returns
    -------
    dict of str to LinearRun
        Same keys.

    Raises
    ------
    SimulationDiverged
        If the state stops being finite (an unstable loop), naming the sample.
    """
    M = loop.plants[loop.names[0]].steps
    K = -(-n_fast // M)  # servo periods covering the record
    nf = K * M
    names = list(excitations)
    c = len(names)

    def fast(seq):
        out = np.zeros(nf)
        if seq is not None:
            out[:min(nf, len(seq))] = seq[:nf]
        return out.reshape(K, M)

    W = {name: loop.plants[name].lifted()[2] for name in loop.names}
    F = np.zeros((K, loop.n, c))
    R = np.zeros((K, c))
    dps, inputs = [], []
    for j, key in enumerate(names):
        ex = excitations[key]
        dp = fast(ex.head_m)
        r = -dp[:, 0]
        if ex.rro_m is not None:
            r = r + np.resize(np.asarray(ex.rro_m, dtype=float), K)
        R[:, j] = r
        F[:, :, j] = np.outer(r, loop.g)
        per_plant = {}
        for name in loop.names:
            u = fast(ex.plant_input.get(name))
            ff = ex.feedforward.get(name)
            if ff is not None:
                u = u + np.resize(np.asarray(ff, dtype=float), K)[:, None]
            per_plant[name] = u
            if np.any(u):
                F[:, loop.slices[f"P_{name}"], j] += u @ W[name].T
        dps.append(dp)
        inputs.append(per_plant)
    X = np.empty((K, loop.n, c))
    x = np.zeros((loop.n, c))
    Phi = loop.Phi
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging loop: said below
        for k in range(K):  # the one loop: sampled error -> controllers -> next state
            X[k] = x
            x = Phi @ x + F[k]
    finite = np.all(np.isfinite(X), axis=(1, 2))
    if not np.all(finite):
        k = int(np.argmax(~finite))
        period = loop.servo_period_s
        raise SimulationDiverged(
            k * period if period else float(k),
            f"the closed loop is unstable (servo sample {k}; its period map has spectral "
            f"radius {loop.spectral_radius():.6g} >= 1): the controller does not "
            "stabilise this case's plants")
    runs = {}
    for j, key in enumerate(names):
        Xj = X[:, :, j]
        Z = np.hstack([Xj, R[:, j:j + 1]])
        y = dps[j].ravel().copy()
        y_act, u_held = {}, {}
        for name in loop.names:
            plant = loop.plants[name]
            u_fast = np.repeat(Z @ loop.held[name].T, plant.hold, axis=1)
            u_held[name] = u_fast.ravel()[:n_fast]
            yp = plant.outputs(Xj[:, loop.slices[f"P_{name}"]], u_fast + inputs[j][name])
            y_act[name] = yp[:n_fast]
            y += yp
        runs[key] = LinearRun(y[:n_fast], y_act, u_held, R[:, j] - Xj @ loop.c_y)
    return runs
