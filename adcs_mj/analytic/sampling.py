"""What the sampled loops share: their output names and the Tustin state space.

Its own module so that the digital paths' sampled loop (:mod:`adcs_mj.analytic.discrete`)
and the analog path's hybrid one (:mod:`adcs_mj.analytic.hybrid`) both build on it
without importing each other.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import tf2ss

from adcs_mj.analytic.loop import LOOP_OUTPUTS
from adcs_mj.controllers.discretize import tustin

__all__ = ["SAMPLED_OUTPUTS"]

#: Outputs of the sampled loop at the sample instants: those of the continuous loop
#: plus the measurement the controller used, ``theta_hda_dd(t_k - delay)`` (rad/s^2).
SAMPLED_OUTPUTS = LOOP_OUTPUTS + ("theta_hda_dd_meas",)


def _discrete_ss(num, den, T: float):
    """``num(s) / den(s)`` by Tustin at period ``T`` (s) as single-input single-output
    ``(A, B, C, D)``; a static gain has no states."""
    b, a = tustin(num, den, T)
    if len(a) == 1:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[b[0] / a[0]]])
    A, B, C, D = tf2ss(b, a)
    n = A.shape[0]
    return A.reshape(n, n), B.reshape(n, 1), C.reshape(1, n), D.reshape(1, 1)
