"""Servo and ADCS controllers (installed as ``adcs_mj.controllers``).

Controllers map measurements to a coil current and know nothing of MuJoCo; any object
following :class:`Controller` can drive the simulated drive. See ``controllers/README.md``.

- :mod:`~adcs_mj.controllers.protocol` -- the controller protocol.
- :mod:`~adcs_mj.controllers.adcs` -- the ADCS path (sensor, gain, filter, noise).
- :mod:`~adcs_mj.controllers.paths` -- one module per ADCS path, and their registry.
- :mod:`~adcs_mj.controllers.gain` -- the ADCS gain as a typed value, resolved once.
- :mod:`~adcs_mj.controllers.servo_interface` -- the servo interface ``Servo``.
- :mod:`~adcs_mj.controllers.servo` -- the drive's seek/detent servo with ADCS.
- :mod:`~adcs_mj.controllers.servo_state_space` -- the thesis drive's state-space
  track follower (``servo.kind = "state_space"``).
- :mod:`~adcs_mj.controllers.reference_plant` -- the bare arm as a test plant.
- :mod:`~adcs_mj.controllers.discretize` -- Tustin discretisation shared with the
  sampled analytic model.
- :mod:`~adcs_mj.controllers.state_space` -- a discrete state-space servo of one or
  two actuators with multirate filters, from an ``.npz`` (the IEEJ 2022 benchmark's).
"""

if __name__ != "adcs_mj.controllers":  # a source checkout's top-level ``controllers``
    # the installed modules themselves, not a second copy whose classes differ (when
    # adcs_mj.controllers is installed from this very folder)
    from adcs_mj._aliases import alias_package, same_folder

    if same_folder("adcs_mj.controllers", __path__[0]):
        alias_package(__name__, "adcs_mj.controllers")

from .adcs import AdcsPath, resolve_filter_corners, resolve_gain  # noqa: E402
from .discretize import tustin
from .gain import Gain
from .protocol import (
    MODE_DETENT,
    MODE_OPEN_LOOP,
    MODE_SEEK,
    Controller,
    check_controller,
)
from .reference_plant import PureInertiaArm, ReferenceRun, run_reference
from .servo import DriveServo, SeekProfile, detent_lead_coefficients
from .servo_interface import Servo

__all__ = [
    "Controller", "check_controller", "MODE_SEEK", "MODE_DETENT", "MODE_OPEN_LOOP",
    "AdcsPath", "Gain", "resolve_gain", "resolve_filter_corners",
    "DriveServo", "SeekProfile", "detent_lead_coefficients", "Servo",
    "PureInertiaArm", "ReferenceRun", "run_reference",
    "tustin",
]
