"""Discretisation of the servo's continuous-time filters, shared by the digital
controllers and the sampled analytic loop so that both use the same numbers."""

from __future__ import annotations

import functools

import numpy as np
from scipy import signal

__all__ = ["tustin"]


def tustin(num, den, sample_period_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear (Tustin) discretisation of ``num(s)/den(s)``.

    Parameters
    ----------
    num, den : sequence of float
        Coefficients in descending powers of s (s in rad/s).
    sample_period_s : float
        Sample period T, s.

    Returns
    -------
    b, a : ndarray
        Coefficients in descending powers of z, ``a[0] == 1``, both of length
        ``len(den)``.

    Notes
    -----
    .. math:: s \\leftarrow \\frac{2}{T} \\frac{z - 1}{z + 1}

    Examples
    --------
    >>> b, a = tustin([1.0], [1.0, 1.0], 0.1)
    >>> round(float(sum(b) / sum(a)), 12)  # DC gain is kept
    1.0
    """
    num = tuple(float(x) for x in np.atleast_1d(np.asarray(num, dtype=float)))
    den = tuple(float(x) for x in np.atleast_1d(np.asarray(den, dtype=float)))
    b, a = _tustin(num, den, float(sample_period_s))
    return b.copy(), a.copy()


@functools.lru_cache(maxsize=4096)
def _tustin(num: tuple, den: tuple, sample_period_s: float):
    # a batch of many drives asks for the same few filters: scipy's bilinear costs ~5 ms
    num = np.concatenate([np.zeros(len(den) - len(num)), np.array(num)])
    b, a = signal.bilinear(num, np.array(den), fs=1.0 / sample_period_s)
    b = np.concatenate([np.zeros(len(den) - len(b)), b]) / a[0]
    return b, a / a[0]
