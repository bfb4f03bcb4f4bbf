"""The comparison every study makes: the same run without ADCS (L = 0) and with it.

:func:`run_pair` simulates one scenario twice, at ``L = 0`` and at the ADCS gain, and
returns an :class:`AdcsPair`; the demo, the wind-up video, the seek statistics and
the report's sections all use it instead of writing the two runs out by hand.

>>> from adcs_mj.config import default_config
>>> from adcs_mj.simulation import scenarios
>>> pair = run_pair(default_config(), scenarios.seek(400))  # doctest: +SKIP
>>> settle_without, settle_with = pair.metric("settle_ms")  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

from adcs_mj.config import DriveConfig

__all__ = ["AdcsPair", "run_pair", "simulator_runner"]


class AdcsPair(NamedTuple):
    """Two results of one scenario: without ADCS (``L = 0``) and with ADCS.

    A tuple, so ``without, with_adcs = pair`` and ``[*pair]`` (the order every plot
    and video of a pair expects: without first) work.

    Attributes
    ----------
    without : SimulationResult
        The run at ``L = 0``.
    with_adcs : SimulationResult
        The run at the ADCS gain.
    """

    without: object
    with_adcs: object

    def metric(self, key: str) -> tuple:
        """``(without, with)`` values of one metric (units as in ``result.metrics``)."""
        return self.without.metrics[key], self.with_adcs.metrics[key]

    def improvement(self, key: str) -> float | None:
        """Without / with of one metric (dimensionless); None if either is missing or 0."""
        a, b = self.metric(key)
        if a is None or b is None or b == 0:
            return None
        return float(a) / float(b)


#: How a study runs one simulation: ``runner(scenario, gain, filter) -> SimulationResult``.
Runner = Callable[..., object]


def simulator_runner(cfg: DriveConfig, *, seed: int = 0, quiet: bool = True) -> Runner:
    """A :data:`Runner` that runs :class:`~adcs_mj.simulation.simulator.Simulator`.

    Parameters
    ----------
    cfg : DriveConfig
    seed : int
        Seed of every run.
    quiet : bool
        No per-run progress on stderr.
    """
    from adcs_mj.simulation.simulator import Simulator

    def run(scenario, gain, filter):
        return Simulator(cfg, scenario, gain=gain, filter=filter, seed=seed, quiet=quiet).run()

    return run


def run_pair(cfg: DriveConfig, scenario, *, gain="opt", filter=None, seed: int = 0,
             quiet: bool = True, runner: Runner | None = None) -> AdcsPair:
    """Simulate ``scenario`` without ADCS (``L = 0``) and with ADCS (``L = gain``).

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    scenario : Scenario
        What is simulated (the same for both runs).
    gain : "opt" or float
        ADCS gain of the second run, V/V (``"opt"``: ``cfg.l_opt``).
    filter : str, float or None
        Sensor filter of both runs (it has no effect at ``L = 0``); ``None`` takes
        ``cfg.sensor.filter``.
    seed : int
        Seed of both runs.
    quiet : bool
        No per-run progress on stderr.
    runner : callable, optional
        ``runner(scenario, gain, filter) -> SimulationResult`` to run (or look up) each
        run; default :func:`simulator_runner` with ``seed`` and ``quiet``.

    Returns
    -------
    AdcsPair
    """
    filt = cfg.sensor.filter if filter is None else filter
    run = runner or simulator_runner(cfg, seed=seed, quiet=quiet)
    return AdcsPair(run(scenario, 0.0, filt), run(scenario, gain, filt))
