"""The IEEJ 2022 benchmark's disturbances as registered scenario terms: where each
enters, its seeds from the drive file, and a term registered here alone composed by
the scorer like the built-in ones."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from adcs_mj.benchmarks.ieej_2022 import score
from adcs_mj.benchmarks.ieej_2022.disturbances import (
    TERMS,
    DisturbanceTerm,
    fan_vibration,
    register_term,
    rotational_vibration,
)
from adcs_mj.benchmarks.ieej_2022.drive import load_benchmark_drive

DRIVE = load_benchmark_drive()
#: 0.12 s scored on 2 revolutions after 0.1 s: the same loop, a shorter record.
SHORT = dataclasses.replace(DRIVE, duration_s=0.12, score_revolutions=2)


def test_the_three_terms_enter_where_the_benchmark_puts_them_with_its_seeds():
    assert {k: t.enters for k, t in TERMS.items()} == {
        "rv": "vcm_input", "fan": "head", "rro": "measurement"}
    assert TERMS["rv"].seeds(DRIVE) == (DRIVE.rotational_vibration.seed,)
    assert TERMS["fan"].seeds(DRIVE) == tuple(DRIVE.fan_seeds)
    assert TERMS["rro"].seeds(DRIVE) == ()
    # each term's sequence is the generator's own, bit for bit
    dist = score.disturbances(SHORT)
    n, dt = dist.n_fast, SHORT.fast_period_s
    assert np.array_equal(dist.rv, rotational_vibration(SHORT.rotational_vibration, n, dt))
    assert np.array_equal(dist.fan_m, fan_vibration(SHORT.fan_modes, SHORT.fan_seeds, n, dt))
    assert np.array_equal(dist.rro_m, np.resize(SHORT.run_out_m, len(dist.rro_m)))


def test_a_term_enters_at_a_known_point_once():
    bad = DisturbanceTerm("x", "elsewhere", lambda d, n, k: None, lambda d: ())
    with pytest.raises(ValueError, match="enters = 'elsewhere' is not allowed"):
        register_term(bad)
    with pytest.raises(ValueError, match="already registered"):
        register_term(TERMS["rv"])


@pytest.fixture
def step_at_head():
    """A 1 nm head offset from the first fast step: its own run and score."""
    term = register_term(DisturbanceTerm(
        "step", "head", lambda d, n, k: np.full(n, 1e-9), lambda d: ()))
    yield term
    TERMS.pop("step")
    score._CACHE.clear()


def test_a_registered_term_is_composed_by_the_scorer(step_at_head):
    servo = SHORT.servo()
    before = score.run_case(SHORT, 2, servo)
    # the run without the term (computed after the fixture registered it: pop it)
    TERMS.pop("step")
    score._CACHE.clear()
    alone = score.run_case(SHORT, 2, servo)
    TERMS["step"] = step_at_head
    score._CACHE.clear()
    # the built-in terms' runs and scores do not move
    for key in ("rv", "fan", "rro"):
        assert np.array_equal(before.runs[key].y_m, alone.runs[key].y_m)
        k = f"{key}_only_three_sigma_percent_track"
        assert before.summary[k] == alone.summary[k]
    # the total is the sum in registration order, the new term last
    assert np.array_equal(before.runs["total"].y_m,
                          alone.runs["total"].y_m + before.runs["step"].y_m)
    # its score is listed after the built-in terms'
    assert list(before.summary)[:6] == [
        "case", "three_sigma_percent_track", "rv_only_three_sigma_percent_track",
        "fan_only_three_sigma_percent_track", "rro_only_three_sigma_percent_track",
        "step_only_three_sigma_percent_track"]
