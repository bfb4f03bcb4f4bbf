"""The simulator: one drive, one scenario, one controller -- one world of the run kernel.

The per-sample loop, the measurements, the divergence checks and the signals live in
:mod:`adcs_mj.simulation.engine`, shared with the batched engine; this module is the
single-drive view of it (see ``docs/timing.md`` for the timing contract).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

from adcs_mj.config import DriveConfig
from adcs_mj.progress import Progress
from adcs_mj.simulation.engine import (
    Engine,
    OpenLoopPlayer,
    World,
    _check_seed,
    _default_controller,
    _PlantCache,
    prepare,
    resolve_gain,
)
from adcs_mj.simulation.results import SimulationResult
from adcs_mj.simulation.scenarios import Scenario

__all__ = ["Simulator", "simulate", "resolve_gain", "OpenLoopPlayer"]


class Simulator:
    """One drive, one scenario, one controller.

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    scenario : Scenario
        What happens to it.
    gain : float or "opt"
        ADCS gain L (ignored when a ``controller`` is given, except for the record).
    filter : str, float or None
        ADCS sensor filter: ``"none"``, ``"lp200"``, ``"lp400"`` or a corner in Hz;
        ``None`` (default) takes ``cfg.sensor.filter``, as the command line does.
    seed : int
        Seed of every random stream (the accelerometer noise).
    controller : object, optional
        Anything following :class:`adcs_mj.controllers.protocol.Controller`;
        default the drive's servo with ADCS.
    quiet : bool
        No progress on stderr.

    Attributes
    ----------
    cfg : DriveConfig
        The configuration the run uses (an open-loop current may raise its limit).
    plant : DrivePlant
        The physics-only plant the run steps.
    n_samples : int
        Servo samples of the run.
    t_s : ndarray
        Their times, s.

    Examples
    --------
    >>> from adcs_mj.config import default_config
    >>> from adcs_mj.simulation import scenarios
    >>> res = Simulator(default_config(), scenarios.seek(400), gain="opt").run()
    >>> res.metrics["arrival_ms"] < 10
    True
    """

    def __init__(self, cfg: DriveConfig, scenario: Scenario, *,
                 gain: float | str = "opt",
                 filter: str | float | None = None,
                 seed: int = 0, controller=None, quiet: bool = True):
        from adcs_mj.config import require_config

        require_config("cfg", cfg)  # a TypeError naming it, not an AttributeError inside
        require_scenario("scenario", scenario)
        seed = _check_seed("seed", seed)
        self.world = World(cfg, scenario, gain, filter, seed)
        # set-up is checked here, before any work (gain, filter, taps, durations)
        self._prep = prepare(0, self.world, _PlantCache())
        p = self._prep
        self.cfg, self.scenario = p.cfg, scenario
        self.gain, self.filter, self.seed = p.gain, p.filter, seed
        self.quiet = quiet
        self.n_samples, self.t_s, self.plant = p.n_samples, p.t_s, p.plant
        if scenario.open_loop is not None:
            self.controller = None
        elif controller is not None:
            self.controller = controller
        else:
            self.controller = _default_controller([p])

    def run(self) -> SimulationResult:
        """Simulate the scenario and return the recorded signals with their metrics.

        Raises
        ------
        SimulationDiverged
            If the state becomes non-finite, the track error grows without bound or
            beyond the divergence limit, the current chatters at its limit, or MuJoCo
            warns.
        """
        wall0 = time.perf_counter()
        progress = Progress(f"simulate {self.scenario.name}", total=self.n_samples,
                            quiet=self.quiet, min_interval_s=1.0)
        (res, _), = Engine([self._prep], controller=self.controller,
                           progress=progress).run()
        progress.finish()
        return replace(res, wall_time_s=time.perf_counter() - wall0)


def simulate(cfg: DriveConfig, scenario: Scenario, **kwargs) -> SimulationResult:
    """Shorthand for ``Simulator(cfg, scenario, **kwargs).run()``."""
    return Simulator(cfg, scenario, **kwargs).run()


def require_scenario(name: str, value: Any) -> Any:
    """``value`` if it is a :class:`~adcs_mj.simulation.scenarios.Scenario`."""
    hint = (f"adcs_mj.scenarios.{value}(...) builds one" if isinstance(value, str)
            and value.isidentifier() else "adcs_mj.scenarios.vibration(...), seek(...), ...")
    from adcs_mj._types import require

    return require(name, value, Scenario, f"a Scenario ({hint})")
