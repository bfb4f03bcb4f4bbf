"""The analog path's compiled step arithmetic against the plain column loops it replaces.

:func:`adcs_mj.simulation.analog.step_functions` must give every product and sum of the
loops ``acc = 0.0; acc += coeff * w`` in column order, bit for bit, for floats (one
drive) and for ``(N,)`` coefficient columns (a batch).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.simulation.analog import analog_step_coefficients, step_functions


def _loops(P, K, C0, w):
    """The reference: the column loops, summed from 0.0 (the code before compilation)."""
    def dot(row):
        acc = 0.0
        for c, x in zip(row, w, strict=True):
            acc += c * x
        return acc
    return dot(K), [dot(row) for row in P], dot(C0)


@pytest.mark.parametrize("bw, filt", [(math.inf, "none"), (10000.0, "none"),
                                      (5000.0, "lp400"), (math.inf, "lp200")])
def test_the_compiled_step_equals_the_column_loops_bit_for_bit(bw, filt):
    cfg = with_overrides(DriveConfig(), {"adcs.path": "analog",
                                         "actuator.current_loop_bandwidth_hz": bw})
    P, K, C0 = analog_step_coefficients(cfg, cfg.l_opt, filt, 3.7e3, 2e-5)
    advance, first = step_functions(P, K, C0)
    rng = np.random.default_rng(7)
    nz = len(P)
    for _ in range(200):
        w = [float(x) for x in rng.standard_normal(nz + 3) * 10.0 ** rng.integers(-6, 4)]
        z, a, sigma, s = tuple(w[:nz]), w[nz], w[nz + 1], w[nz + 2]
        i_ref, z_ref, i0_ref = _loops(P, K, C0, w)
        i, zn = advance(z, a, sigma, s)
        assert (i, list(zn), first(z, a, sigma, s)) == (i_ref, z_ref, i0_ref)
        assert len(zn) == nz


def test_a_negative_zero_sum_keeps_the_loops_sign():
    # every product -0.0: the loops' 0.0 + (-0.0) gives +0.0, a sum started from the
    # first term would give -0.0
    ones = [1.0, 1.0, 1.0, 1.0]
    advance, first = step_functions([ones], ones, ones)
    i, (z,) = advance((-0.0,), -0.0, -0.0, -0.0)
    assert math.copysign(1.0, i) == 1.0 and math.copysign(1.0, z) == 1.0
    assert math.copysign(1.0, first((-0.0,), -0.0, -0.0, -0.0)) == 1.0
    assert math.copysign(1.0, -0.0 + -0.0) == -1.0  # what the test would catch


def test_the_compiled_step_takes_coefficient_columns_over_worlds():
    # a batch's (N,) columns: each world's result is its scalar run's
    rng = np.random.default_rng(3)
    nz, nw = 2, 5
    P = [[rng.standard_normal(nw) for _ in range(nz + 3)] for _ in range(nz)]
    K = [rng.standard_normal(nw) for _ in range(nz + 3)]
    C0 = [rng.standard_normal(nw) for _ in range(nz + 3)]
    w = [rng.standard_normal(nw) for _ in range(nz + 3)]
    i, zn = step_functions(P, K, C0)[0](tuple(w[:nz]), *w[nz:])
    for j in range(nw):
        col = [float(x[j]) for x in w]
        i_ref, z_ref, _ = _loops([[float(c[j]) for c in row] for row in P],
                                 [float(c[j]) for c in K], [float(c[j]) for c in C0], col)
        assert float(i[j]) == i_ref
        assert_array_equal([float(x[j]) for x in zn], z_ref)
