"""Constants shared by every layer of adcs-mj, defined once.

Nothing here depends on a drive's configuration: physical constants, the names of
the sensor filters and of the servo's and the frame's modes, and the thresholds that
decide what a run's signals mean. Modules import them from here instead of repeating
the numbers, so that a change (a new filter, a different saturation test) is made in
one place.

>>> from adcs_mj.constants import FILTER_NAMES, STANDARD_GRAVITY_M_S2
>>> FILTER_NAMES
('none', 'lp200', 'lp400')
>>> 0.5 * STANDARD_GRAVITY_M_S2
4.903325
"""

from __future__ import annotations

__all__ = [
    "STANDARD_GRAVITY_M_S2",
    "FILTER_CORNERS_HZ",
    "FILTER_NAMES",
    "SATURATION_FRACTION",
    "MODE_SEEK",
    "MODE_DETENT",
    "MODE_OPEN_LOOP",
    "SERVO_MODE_NAMES",
    "FRAME_MODES",
    "YIELD_THRESHOLDS",
]

#: Standard gravity, m/s^2: converts accelerations given in g (frame vibration,
#: accelerometer ratings and noise) to SI.
STANDARD_GRAVITY_M_S2 = 9.80665

#: The named sensor low-pass filters of the ADCS path: name -> corner frequency, Hz
#: (``None``: no filter). The analytic loop, the controllers and the CLI choices all
#: read this table.
FILTER_CORNERS_HZ = {"none": None, "lp200": 200.0, "lp400": 400.0}

#: The filter names, in the order tables and plots show them.
FILTER_NAMES = tuple(FILTER_CORNERS_HZ)

#: A coil current at or above this fraction of ``servo.current_limit_a`` counts as
#: saturated (a margin below 1 because the clipped value is compared after float
#: round-off).
SATURATION_FRACTION = 0.999

#: Servo mode codes logged per sample (``signals["mode"]``): velocity-loop seek ...
MODE_SEEK = 0.0
#: ... detent (track following) ...
MODE_DETENT = 1.0
#: ... and an open-loop current player (no servo).
MODE_OPEN_LOOP = -1.0

#: Readable names of the mode codes.
SERVO_MODE_NAMES = {MODE_SEEK: "seek", MODE_DETENT: "detent", MODE_OPEN_LOOP: "open loop"}

#: How the drive's frame is held: bolted to a rigid plate, or on its joints (driven by
#: a shaker, free to be tapped).
FRAME_MODES = ("rigid", "mounted")

#: Improvement factors (error without ADCS / error with ADCS) whose yield -- the share
#: of drives at or above -- a sweep's summary reports and its histogram marks; 5x is the
#: headline one.
YIELD_THRESHOLDS = (2.0, 5.0, 10.0, 20.0)
