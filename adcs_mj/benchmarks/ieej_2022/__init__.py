"""The IEEJ 2022 HDD benchmark ("Magnetic-head positioning control system in HDDs").

A near-line 3.5-inch drive of 2022 (7200 rpm, 482 kTPI, VCM + PZT dual-stage
actuator, 50.4 kHz servo with multirate filters) track-following under rotational
vibration, fan-induced vibration and repeatable run-out, in nine plant-variation cases.
See ``docs/ieej_2022.md``.

- :mod:`.drive` -- the drive file (``models/ieej_2022.toml``), parsed and validated;
- :mod:`.plants` -- modal tables to exact ZOH models, lifted to the servo period;
- :mod:`.disturbances` -- the seeded noise sequences and their filters;
- :mod:`.engine` -- the linear engine (the multirate loop, one recursion per sample);
- :mod:`.adcs` -- the base's angular acceleration fed forward (ideal, accelerometers);
- :mod:`.score` -- a case scored as the benchmark's authors do.
"""

from .drive import BenchmarkDrive, Case, load_benchmark_drive
from .score import ADCS_MODES, PUBLISHED, run_case

__all__ = ["BenchmarkDrive", "Case", "load_benchmark_drive", "run_case", "ADCS_MODES",
           "PUBLISHED"]
