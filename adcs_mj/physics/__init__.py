"""The MuJoCo side of adcs-mj: the drive model built from a configuration, and its plant.

- :mod:`adcs_mj.physics.model` -- :func:`build_model` / :func:`build_spec`: the shipped
  MJCF (``models/drive/``) with every physics number set from a :class:`DriveConfig`.
  :func:`physics_model` is the same without visuals, what simulations step.
- :mod:`adcs_mj.physics.plant` -- :class:`DrivePlant`: named read-outs and commands,
  :func:`linearize` and :func:`modes_from_linearization`.
- :mod:`adcs_mj.physics.sensors` -- the measurement seam: what the servo sees of the
  plant (timing, delay, sensitivity error, noise of the accelerometer pair).
"""

from adcs_mj.physics.model import (
    FRAME_ACTUATORS,
    FRAME_JOINTS,
    FRAME_MODES,
    MIN_MUJOCO_VERSION,
    HDABodyInertial,
    MountSplit,
    build_model,
    build_spec,
    hda_body_inertial,
    mount_split,
    physics_model,
)
from adcs_mj.physics.plant import (
    IMPULSE_AXES,
    DrivePlant,
    Linearization,
    Mode,
    linearize,
    modes_from_linearization,
)

__all__ = [
    "FRAME_ACTUATORS",
    "FRAME_JOINTS",
    "FRAME_MODES",
    "MIN_MUJOCO_VERSION",
    "HDABodyInertial",
    "MountSplit",
    "build_model",
    "build_spec",
    "hda_body_inertial",
    "mount_split",
    "physics_model",
    "IMPULSE_AXES",
    "DrivePlant",
    "Linearization",
    "Mode",
    "linearize",
    "modes_from_linearization",
]
