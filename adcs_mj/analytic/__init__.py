"""The analytic model of the drive: continuous and sampled state space, and its analyses.

Modules, by concept:

- :mod:`adcs_mj.analytic.hda` -- the HDA on its mounts: ``M, B, K``, the 12-state
  model with frame inputs, the transfer matrix ``T``, mount modes, row 3 of ``T``; with
  ``[hda.flexible]`` the 18-state base + core model and its flexible modes.
- :mod:`adcs_mj.analytic.mounts` -- the mount physics under it: ``M, B, K`` from
  per-axis constants, the ``"modal"`` convention's mount constants and the flexible
  joints, solved from the measured modes (the configuration calls it; it imports no
  configuration).
- :mod:`adcs_mj.analytic.loop` -- the continuous detent loop with ADCS and sensor filters.
- :mod:`adcs_mj.analytic.analyses` -- stability limit, root locus, optimal gain,
  improvement factors.
- :mod:`adcs_mj.analytic.discrete` -- the same loop at the servo sample rate, per the
  simulator's timing contract.
- :mod:`adcs_mj.analytic.response` -- direct evaluation of state-space frequency responses.
"""

from adcs_mj.analytic.analyses import (
    DEFAULT_BAND_HZ,
    VANISHING_ERROR_RATIO,
    band_error,
    closed_loop_poles,
    improvement_at_lopt,
    improvement_vs_gain_error,
    is_stable,
    l_opt,
    optimal_gain_vs_frequency,
    root_locus,
    stability_limit,
)
from adcs_mj.analytic.discrete import (
    SAMPLED_OUTPUTS,
    SampledRun,
    sampled_closed_loop,
    sampled_closed_loop_matrices,
    sampled_closed_loop_poles,
    sampled_config,
    sampled_stability_limit,
    sampled_track_error_response,
    sampled_voltage_path,
    sampled_vs_continuous,
    simulate_sampled_loop,
)
from adcs_mj.analytic.hda import (
    FLEX_OUTPUTS,
    FLEX_STATES,
    FRAME_STATE_SLICE,
    HDA_INPUTS,
    HDA_OUTPUTS,
    HDA_STATES,
    HDAMode,
    RationalTF,
    damping_matrix,
    flexible_matrices,
    hda_matrices,
    hda_modes,
    hda_output_names,
    hda_state_names,
    hda_state_space,
    hda_tf_row3,
    hda_transfer_matrix,
    mass_matrix,
    stiffness_matrix,
)
from adcs_mj.analytic.hybrid import analog_config, analog_inner_loop, digital_config
from adcs_mj.analytic.loop import (
    LOOP_INPUTS,
    LOOP_OUTPUTS,
    PLANT_OUTPUTS,
    LoopPlant,
    SensorFilter,
    closed_loop,
    closed_loop_matrices,
    plant_matrices,
    resolve_filter,
    sensor_filter,
    track_error_response,
)
from adcs_mj.analytic.response import check_freqs, freqresp

__all__ = [
    # hda
    "mass_matrix", "damping_matrix", "stiffness_matrix", "HDA_STATES", "HDA_INPUTS",
    "HDA_OUTPUTS", "FRAME_STATE_SLICE", "HDAMode", "RationalTF", "hda_matrices",
    "hda_state_space", "hda_transfer_matrix", "hda_modes", "hda_tf_row3",
    "FLEX_STATES", "FLEX_OUTPUTS", "flexible_matrices", "hda_state_names", "hda_output_names",
    # loop
    "LOOP_INPUTS", "LOOP_OUTPUTS", "PLANT_OUTPUTS", "LoopPlant", "SensorFilter",
    "resolve_filter", "sensor_filter", "plant_matrices", "closed_loop",
    "closed_loop_matrices", "track_error_response",
    # analyses
    "DEFAULT_BAND_HZ", "VANISHING_ERROR_RATIO", "l_opt", "closed_loop_poles", "is_stable",
    "stability_limit", "root_locus", "band_error", "improvement_vs_gain_error",
    "optimal_gain_vs_frequency", "improvement_at_lopt",
    # discrete
    "SAMPLED_OUTPUTS", "SampledRun", "sampled_config", "sampled_closed_loop",
    "sampled_closed_loop_matrices", "sampled_closed_loop_poles",
    "sampled_track_error_response", "simulate_sampled_loop", "sampled_stability_limit",
    "sampled_vs_continuous", "sampled_voltage_path",
    # hybrid (the analog ADCS path)
    "analog_config", "analog_inner_loop", "digital_config",
    # response
    "freqresp", "check_freqs",
]
