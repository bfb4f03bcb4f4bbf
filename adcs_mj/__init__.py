"""adcs-mj: a MuJoCo testbed for active compensation of shock, vibration and seek
wind-up in disk drives (after D. B. Davies, MIT 1991).

Modules, by concept:

- :mod:`adcs_mj.config` -- drive parameters (frozen dataclasses, TOML).
- :mod:`adcs_mj.analytic` -- the analytic state-space model and its analyses.
- :mod:`adcs_mj.physics` -- the MuJoCo model of the drive and its read-outs.
- :mod:`adcs_mj.controllers` -- servo and ADCS (know nothing of MuJoCo).
- :mod:`adcs_mj.simulation` -- scenarios and the simulator that runs them.
- :mod:`adcs_mj.validation` -- MuJoCo against the analytic model.
- :mod:`adcs_mj.viz` -- plots, videos and the reproduction report.
- :mod:`adcs_mj.scale` -- batched worlds, sweeps, executors and benchmarks.
- :mod:`adcs_mj.cli` -- the ``adcs-mj`` command.
"""

# First, before anything imports mujoco: an invalid MUJOCO_GL would make `import mujoco`
# fail for every command; adcs_mj.viz.gl reports it when a video is asked for.
from adcs_mj import _glenv  # noqa: F401, I001
from adcs_mj.config import DriveConfig, default_config, load_config
from adcs_mj.errors import ConfigError, ScenarioError, SimulationDiverged

__version__ = "0.1.0"

__all__ = [
    "DriveConfig",
    "default_config",
    "load_config",
    "ConfigError",
    "ScenarioError",
    "SimulationDiverged",
    "__version__",
]
