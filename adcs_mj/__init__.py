"""adcs-mj: a MuJoCo testbed for active compensation of shock, vibration and seek
wind-up in disk drives (after D. B. Davies, MIT 1991).

Modules, by concept:

- :mod:`adcs_mj.config` -- drive parameters (frozen dataclasses, TOML).
- :mod:`adcs_mj.analytic` -- the analytic state-space model and its analyses.
- :mod:`adcs_mj.physics` -- the MuJoCo model of the drive and its read-outs.
- :mod:`adcs_mj.controllers` -- servo and ADCS (know nothing of MuJoCo).
- :mod:`adcs_mj.simulation` -- scenarios and the simulator that runs them.
- :mod:`adcs_mj.validation` -- MuJoCo against the analytic model.
- :mod:`adcs_mj.studies` -- what runs simulations and analyses for presentation: the
  without/with-ADCS pair, the demo, the report's nine studies, seek statistics.
- :mod:`adcs_mj.viz` -- arrays and results drawn to files: plots, videos, Markdown/HTML.
- :mod:`adcs_mj.scale` -- batched worlds, sweeps, executors and benchmarks.
- :mod:`adcs_mj.cli` -- the ``adcs-mj`` command.
- :mod:`adcs_mj.constants` -- g, filter and mode names, thresholds, defined once.

The main entry points are here too: :func:`load_config`, :class:`Simulator` and
:mod:`scenarios` (the last two imported on first use, since they import MuJoCo).
"""

# First, before anything imports mujoco: an invalid MUJOCO_GL would make `import mujoco`
# fail for every command; adcs_mj.viz.gl reports it when a video is asked for.
from adcs_mj import _glenv  # noqa: F401, I001
from adcs_mj.config import DriveConfig, default_config, load_config
from adcs_mj.errors import ConfigError, OptionError, ScenarioError, SimulationDiverged

from typing import TYPE_CHECKING  # noqa: E402

if TYPE_CHECKING:  # what __getattr__ imports on first use, visible to type checkers
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator

from adcs_mj._version import __version__  # noqa: E402

__all__ = [
    "DriveConfig",
    "default_config",
    "load_config",
    "Simulator",
    "scenarios",
    "ConfigError",
    "ScenarioError",
    "OptionError",
    "SimulationDiverged",
    "__version__",
]


def __getattr__(name: str):
    # Simulator and scenarios import MuJoCo: only on first use, so `import adcs_mj` stays light
    if name == "Simulator":
        from adcs_mj.simulation.simulator import Simulator

        return Simulator
    if name == "scenarios":
        from adcs_mj.simulation import scenarios

        return scenarios
    raise AttributeError(f"module 'adcs_mj' has no attribute {name!r}")
