"""A discrete-time state-space servo: one or two actuators, optional multirate filters.

A servo of kind ``state_space`` (the IEEJ 2022 benchmark's baseline, or the user's own
design in the same layout) is, per actuator, a feedback controller ``Cd`` run at the
servo period Ts on the position error and, optionally, a multirate filter ``Fm`` run
``multirate`` times per servo period on the controller's held output; the filter's
output is what the actuator receives, held for ``Ts / multirate``. Both are plain
``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]`` systems with no computation
delay (the benchmark's convention).

The ``.npz`` layout is the benchmark's: ``{Cd,Fm}_{ACT}_{A,B,C,D}`` with ``ACT`` the
actuator's name (``vcm``, ``pzt``), e.g. ``Cd_vcm_A``. An actuator without ``Fm_*``
keys has no multirate filter (its controller output is held for the whole period).

This module knows nothing of plants or MuJoCo; :mod:`adcs_mj.benchmarks.ieej_2022`
closes the loop around it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["DiscreteSS", "ActuatorChannel", "StateSpaceServo", "load_state_space_servo",
           "ACTUATOR_NAMES"]

#: Actuator names a ``.npz`` may hold, in the order the servo drives them.
ACTUATOR_NAMES = ("vcm", "pzt")


@dataclass(frozen=True)
class DiscreteSS:
    """A single-input single-output discrete state-space system.

    Attributes
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)
    C : ndarray, shape (1, n)
    D : ndarray, shape (1, 1)
    name : str
        Where it came from (``"Cd_vcm"``), for messages.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    name: str = "system"

    def __post_init__(self):
        n = np.shape(self.A)[0] if np.ndim(self.A) == 2 else -1
        want = {"A": (n, n), "B": (n, 1), "C": (1, n), "D": (1, 1)}
        for key, shape in want.items():
            arr = np.asarray(getattr(self, key), dtype=float)
            if n < 0 or arr.shape != shape:
                got = np.shape(getattr(self, key))
                raise ValueError(f"{self.name}_{key} = shape {got} is not allowed: "
                                 f"expected shape {shape if n >= 0 else '(n, n)'} "
                                 "(a single-input single-output system)")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{self.name}_{key} = non-finite entries is not allowed: "
                                 "expected finite numbers")
            object.__setattr__(self, key, arr)

    @property
    def order(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def spectral_radius(self) -> float:
        """Largest |eigenvalue| of A (0 for a static gain)."""
        if self.order == 0:
            return 0.0
        return float(np.max(np.abs(np.linalg.eigvals(self.A))))

    def freqresp(self, z: np.ndarray) -> np.ndarray:
        """Transfer function C (zI - A)^-1 B + D at the points ``z`` (complex)."""
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        eye = np.eye(self.order)
        out = np.empty(z.shape, dtype=complex)
        for i, zi in enumerate(z):
            out[i] = (self.C @ np.linalg.solve(zi * eye - self.A, self.B))[0, 0] + self.D[0, 0]
        return out


@dataclass(frozen=True)
class ActuatorChannel:
    """One actuator's path from position error to actuator input.

    Attributes
    ----------
    name : str
        ``"vcm"`` or ``"pzt"``.
    feedback : DiscreteSS
        The controller ``Cd`` at the servo period (input: position error, m).
    multirate : DiscreteSS or None
        The filter ``Fm`` at ``Ts / multirate_factor`` (input: Cd's held output).
    """

    name: str
    feedback: DiscreteSS
    multirate: DiscreteSS | None = None


@dataclass(frozen=True)
class StateSpaceServo:
    """A state-space servo of one or two actuators.

    Attributes
    ----------
    channels : tuple of ActuatorChannel
        In :data:`ACTUATOR_NAMES` order.
    multirate_factor : int
        Filter steps per servo period (the benchmark's Mr_f = 2); 1 if no channel has
        a multirate filter.
    source : str
        File the servo came from, or ``"baseline"``.
    """

    channels: tuple[ActuatorChannel, ...]
    multirate_factor: int = 1
    source: str = ""

    def channel(self, name: str) -> ActuatorChannel | None:
        """The channel of actuator ``name``, or ``None``."""
        for ch in self.channels:
            if ch.name == name:
                return ch
        return None

    def outputs_per_period(self, e: np.ndarray, states: dict | None = None) -> dict:
        """Reference step: the actuator inputs of one servo period (used by tests).

        Parameters
        ----------
        e : float
            Position error at the sample, m.
        states : dict, optional
            ``{"Cd_vcm": x, "Fm_vcm": x, ...}``, updated in place (zeros if absent).

        Returns
        -------
        dict
            ``{name: ndarray (multirate_factor,)}``: each filter output, held in turn.
        """
        states = {} if states is None else states
        out = {}
        for ch in self.channels:
            key = f"Cd_{ch.name}"
            x = states.setdefault(key, np.zeros(ch.feedback.order))
            fb = ch.feedback
            ud = float(fb.C[0] @ x + fb.D[0, 0] * e)
            states[key] = fb.A @ x + fb.B[:, 0] * e
            if ch.multirate is None:
                out[ch.name] = np.full(self.multirate_factor, ud)
                continue
            key = f"Fm_{ch.name}"
            xf = states.setdefault(key, np.zeros(ch.multirate.order))
            fm = ch.multirate
            uc = np.empty(self.multirate_factor)
            for j in range(self.multirate_factor):
                uc[j] = float(fm.C[0] @ xf + fm.D[0, 0] * ud)
                xf = fm.A @ xf + fm.B[:, 0] * ud
            states[key] = xf
            out[ch.name] = uc
        return out


def load_state_space_servo(path: str | Path, *, multirate_factor: int = 2,
                           actuators: tuple[str, ...] = ACTUATOR_NAMES,
                           source: str | None = None) -> StateSpaceServo:
    """Load a state-space servo from an ``.npz`` in the benchmark's layout.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file.
    multirate_factor : int
        Filter steps per servo period, >= 1.
    actuators : tuple of str
        The actuators the drive has (each needs its ``Cd_*`` keys).
    source : str, optional
        Name recorded as :attr:`StateSpaceServo.source` (default: the path).

    Returns
    -------
    StateSpaceServo

    Raises
    ------
    ValueError
        A missing key, a matrix of the wrong shape (naming it), a non-finite entry, or
        an unreadable file.
    """
    path = Path(path)
    if isinstance(multirate_factor, bool) or not isinstance(multirate_factor, int) \
            or multirate_factor < 1:
        raise ValueError(f"multirate_factor = {multirate_factor!r} is not allowed: "
                         "expected an integer >= 1")
    try:
        with np.load(path, allow_pickle=False) as data:
            if not hasattr(data, "files"):  # a lone .npy array, not an archive
                raise ValueError("a single array, not an .npz archive")
            arrays = {k: np.array(data[k]) for k in data.files}
    except Exception as exc:  # noqa: BLE001 - any unreadable file is one refusal
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "pickled" in why:
            why = "not an .npz archive of numbers"
        raise ValueError(f"controller file {str(path)!r} is not allowed: expected a "
                         f"readable .npz of Cd_vcm_A ... arrays ({why})") from None
    for key, a in arrays.items():  # real numbers only: a complex or text entry is no matrix
        if not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
            raise ValueError(f"controller file {str(path)!r} array {key!r} of dtype "
                             f"{a.dtype} is not allowed: expected real numbers")
    channels = []
    for name in actuators:
        systems = {}
        for kind in ("Cd", "Fm"):
            keys = [f"{kind}_{name}_{m}" for m in "ABCD"]
            present = [k in arrays for k in keys]
            if not any(present) and kind == "Fm":
                systems[kind] = None
                continue
            if not all(present):
                missing = [k for k, p in zip(keys, present, strict=True) if not p]
                raise ValueError(f"controller file {str(path)!r} lacks {', '.join(missing)}"
                                 f" is not allowed: expected all of {keys}")
            systems[kind] = DiscreteSS(*(arrays[k] for k in keys), name=f"{kind}_{name}")
        channels.append(ActuatorChannel(name, systems["Cd"], systems["Fm"]))
    unknown = sorted(k for k in arrays
                     if not any(k.startswith(f"{kind}_{n}_") for kind in ("Cd", "Fm")
                                for n in actuators))
    if unknown:
        raise ValueError(f"controller file {str(path)!r} key {unknown[0]!r} is not allowed:"
                         f" expected Cd_/Fm_ keys of the actuators {list(actuators)}")
    return StateSpaceServo(tuple(channels), multirate_factor,
                           str(path) if source is None else source)
