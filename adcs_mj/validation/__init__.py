"""Cross-validation of the MuJoCo testbed against the analytic model (``adcs-mj validate``).

Modules, by concept:

- :mod:`adcs_mj.validation.modes` -- MuJoCo linearised at rest against the analytic
  mount modes.
- :mod:`adcs_mj.validation.frf` -- stepped-sine frequency responses, frame
  acceleration to HDA accelerations, against the analytic ``T``.
- :mod:`adcs_mj.validation.closed_loop` -- track error under frame vibration with the
  digital servo and ADCS, against the sampled analytic loop.
- :mod:`adcs_mj.validation.identification` -- hammer impacts and free decay, as the
  source identified its mount modes.
- :mod:`adcs_mj.validation.suite` -- all four as one report: :func:`validate`.
"""

from adcs_mj.validation.closed_loop import (
    DEFAULT_CASES,
    QUICK_CASES,
    ClosedLoopCase,
    ClosedLoopComparison,
    closed_loop_case,
    compare_closed_loop,
)
from adcs_mj.validation.frf import (
    DEFAULT_FRF_FREQS_HZ,
    FRF_AXES,
    FRF_INPUTS,
    FRF_OUTPUTS,
    FRFResult,
    frame_frf,
    snap_frequencies,
)
from adcs_mj.validation.identification import (
    IdentificationResult,
    ImpactTest,
    decay_estimate,
    find_peaks,
    identify_modes,
    impact_test,
)
from adcs_mj.validation.modes import ModeComparison, ModesResult, compare_modes
from adcs_mj.validation.suite import CHECKS, QUICK_FRF_FREQS_HZ, TOLERANCES, Tolerances, validate

__all__ = [
    # suite
    "validate", "Tolerances", "TOLERANCES", "CHECKS", "QUICK_FRF_FREQS_HZ",
    # modes
    "ModeComparison", "ModesResult", "compare_modes",
    # frf
    "FRF_AXES", "FRF_INPUTS", "FRF_OUTPUTS", "DEFAULT_FRF_FREQS_HZ", "FRFResult",
    "snap_frequencies", "frame_frf",
    # closed loop
    "ClosedLoopCase", "ClosedLoopComparison", "DEFAULT_CASES", "QUICK_CASES",
    "closed_loop_case", "compare_closed_loop",
    # identification
    "ImpactTest", "IdentificationResult", "find_peaks", "decay_estimate", "impact_test",
    "identify_modes",
]
