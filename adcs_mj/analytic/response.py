"""Frequency responses of state-space models, evaluated directly.

``C (s I - A)^-1 B + D`` is solved point by point (no transfer-function polynomials,
which lose digits above a few states). The same routine serves continuous models
(``s = j w``) and sampled ones (``z = exp(j w T)``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["freqresp", "check_freqs"]


def freqresp(A, B, C, D, s) -> np.ndarray:
    """Evaluate ``C (s I - A)^-1 B + D`` at each complex ``s``.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices, shapes (n, n), (n, m), (p, n), (p, m).
    s : array_like of complex
        Evaluation points: ``j w`` (rad/s) for a continuous model, ``exp(j w T)`` for
        a discrete one.

    Returns
    -------
    ndarray of complex, shape (len(s), p, m)

    Examples
    --------
    >>> H = freqresp([[-1.0]], [[1.0]], [[1.0]], [[0.0]], [0.0, 1j])
    >>> complex(H[1, 0, 0])
    (0.5-0.5j)
    """
    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C, D))
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D.astype(complex), (len(s),) + D.shape).copy()
    lhs = s[:, None, None] * np.eye(n) - A[None, :, :]
    X = np.linalg.solve(lhs, np.broadcast_to(B.astype(complex), (len(s),) + B.shape))
    return C[None] @ X + D[None]


def check_freqs(freqs_hz) -> np.ndarray:
    """Validate frequencies: a 1-D array of finite values > 0 Hz.

    Parameters
    ----------
    freqs_hz : array_like of float
        Frequencies, Hz.

    Returns
    -------
    ndarray of float, shape (n,)

    Raises
    ------
    ValueError
        Naming ``freqs_hz`` and what arrived.
    """
    freqs = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    if freqs.ndim != 1 or freqs.size == 0 or not np.all(np.isfinite(freqs)) \
            or not np.all(freqs > 0):
        raise ValueError(
            "freqs_hz must be a non-empty 1-D array of finite frequencies > 0 Hz, "
            f"got {freqs_hz!r}")
    return freqs
