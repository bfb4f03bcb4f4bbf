"""Scenarios and the MuJoCo simulator that plays them with the digital servo and ADCS.

- :mod:`adcs_mj.simulation.scenarios` -- what happens to the drive (plain data).
- :mod:`adcs_mj.simulation.simulator` -- the servo loop around ``mj_step``.
- :mod:`adcs_mj.simulation.results` -- recorded signals, metrics, saving.
"""

from adcs_mj.simulation.results import SimulationResult, compute_metrics, steady_amplitude
from adcs_mj.simulation.scenarios import (
    Scenario,
    compose,
    impulse,
    seek,
    shock,
    vibration,
    windup,
)

__all__ = [
    "Scenario", "SimulationResult", "compute_metrics", "steady_amplitude",
    "seek", "vibration", "shock", "impulse", "windup", "compose",
    "Simulator", "simulate",
]


def __getattr__(name):
    # the simulator imports MuJoCo; keep `import adcs_mj.simulation` light for analysis code
    if name in ("Simulator", "simulate"):
        from adcs_mj.simulation import simulator

        return getattr(simulator, name)
    raise AttributeError(name)
