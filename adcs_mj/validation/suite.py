"""The whole cross-validation, MuJoCo against the analytic model, as one JSON-ready report.

:func:`validate` runs the five checks on one configured drive and returns exactly the
``adcs-mj validate`` object of ``docs/commands.md`` (keys ``modes``, ``frf``,
``closed_loop``, ``identification``, ``rack``, ``pass``) plus the tolerances used, a pass flag
per entry and per check, and the details a reader needs to judge the numbers.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.progress import Progress
from adcs_mj.validation.closed_loop import (
    DEFAULT_CASES,
    FLEX_CASES,
    QUICK_CASES,
    compare_closed_loop,
)
from adcs_mj.validation.frf import (
    DEFAULT_FRF_FREQS_HZ,
    FLEX_FRF_FREQS_HZ,
    FRF_AXES,
    FRFResult,
    frame_frf,
)
from adcs_mj.validation.identification import IdentificationResult, identify_modes
from adcs_mj.validation.modes import compare_modes
from adcs_mj.validation.rack import VALIDATION_RACK, validate_rack

__all__ = ["Tolerances", "TOLERANCES", "QUICK_FRF_FREQS_HZ", "CHECKS", "validate"]

#: The five checks, in the order they run and are reported.
CHECKS = ("modes", "frf", "closed_loop", "identification", "rack")
#: FRF frequencies of ``--quick``: 6 points, logarithmic from 10 to 500 Hz.
QUICK_FRF_FREQS_HZ = tuple(float(f) for f in np.geomspace(10.0, 500.0, 6))
#: ``--quick`` with ``hda.flexible`` enabled: 10 to 500 Hz as above, plus 540, 1000,
#: 1700 and 2500 Hz (the flexible modes and beyond).
QUICK_FLEX_FRF_FREQS_HZ = QUICK_FRF_FREQS_HZ + (540.0, 1000.0, 1700.0, 2500.0)


@dataclass(frozen=True)
class Tolerances:
    """Pass limits of the checks.

    Attributes
    ----------
    mode_freq_rel : float
        Natural frequency, relative (0.5 %).
    mode_zeta_rel : float
        Damping ratio, relative (2 %).
    frf_db : float
        FRF magnitude, dB (0.5 dB).
    frf_deg : float
        FRF phase, degrees (3 degrees).
    closed_loop_rel : float
        Steady track-error amplitude against the sampled analytic loop, relative (2 %).
    identification_rel : float
        Impact-test frequency and damping ratio against the analytic modes, relative (5 %).
    """

    mode_freq_rel: float = 0.005
    mode_zeta_rel: float = 0.02
    frf_db: float = 0.5
    frf_deg: float = 3.0
    closed_loop_rel: float = 0.02
    identification_rel: float = 0.05


#: The tolerances :func:`validate` uses by default.
TOLERANCES = Tolerances()


def _modes_report(cfg, analytic_cfg, tol: Tolerances):
    res = compare_modes(cfg, analytic_cfg=analytic_cfg)
    rows = []
    for p in res.pairs:
        ok = abs(p.rel_error_hz) <= tol.mode_freq_rel and abs(p.rel_error_zeta) <= tol.mode_zeta_rel
        rows.append({
            "kind": p.kind, "dominant_dof": p.dominant_dof, "mujoco_joint": p.mujoco_joint,
            "analytic_hz": p.analytic_hz, "mujoco_hz": p.mujoco_hz,
            "analytic_damped_hz": p.analytic_damped_hz, "mujoco_damped_hz": p.mujoco_damped_hz,
            "analytic_zeta": p.analytic_zeta, "mujoco_zeta": p.mujoco_zeta,
            "rel_error_hz": p.rel_error_hz, "rel_error_zeta": p.rel_error_zeta, "pass": ok,
        })
        if (analytic_cfg or cfg).hda.flexible.enabled:
            rows[-1]["group"] = p.group  # mount or flexible (absent for the rigid HDA)
    extra = {"n_analytic": res.n_analytic, "n_mujoco": res.n_mujoco}
    return rows, res.passed(tol.mode_freq_rel, tol.mode_zeta_rel), extra


def _frf_rows(res: FRFResult, tol: Tolerances) -> list[dict]:
    rows = []
    db, deg = res.error_db, res.error_deg
    for i, out in enumerate(res.outputs):
        mdb, mdeg = float(res.max_error_db[i]), float(res.max_error_deg[i])
        rows.append({
            "input": res.input, "output": out,
            "max_error_db": mdb, "max_error_deg": mdeg,
            "pass": mdb <= tol.frf_db and mdeg <= tol.frf_deg,
            "freqs_hz": res.freqs_hz.tolist(),
            "analytic_db": (20 * np.log10(np.abs(res.analytic[:, i]))).tolist(),
            "error_db": db[:, i].tolist(), "error_deg": deg[:, i].tolist(),
            "max_steady_change": float(np.max(res.steady_change[:, i])),
        })
    return rows


def _identification_report(res: IdentificationResult, tol: Tolerances) -> dict:
    vs_an, vs_cfg = res.rel_errors("analytic"), res.rel_errors("configuration")
    tests = [{"axis": t.axis, "impulse": t.impulse, "signal": t.signal_name, "unit": t.unit,
              "fd_hz": t.fd_hz, "zeta": t.zeta, "first_peak": t.first_peak,
              "n_pairs": t.n_pairs, "peak_times_s": t.peak_times_s.tolist(),
              "peak_values": t.peak_values.tolist()}
             for t in res.translation + (res.rotation,)]
    return {
        "zeta_translation": res.zeta_translation, "zeta_rotation": res.zeta_rotation,
        "fd_translation_hz": res.fd_translation_hz, "fd_rotation_hz": res.fd_rotation_hz,
        "analytic": {"fd_translation_hz": res.analytic_fd_translation_hz,
                     "zeta_translation": res.analytic_zeta_translation,
                     "fd_rotation_hz": res.analytic_fd_rotation_hz,
                     "zeta_rotation": res.analytic_zeta_rotation},
        "configuration": {"translation_freq_hz": res.config_translation_hz,
                          "zeta_translation": res.config_zeta_translation,
                          "rotation_freq_hz": res.config_rotation_hz,
                          "zeta_rotation": res.config_zeta_rotation},
        "rel_error_vs_analytic": vs_an,
        "rel_error_vs_configuration": vs_cfg,
        "matches_configuration": res.passed(tol.identification_rel, "configuration"),
        "tests": tests,
        "reference": "analytic",
        "note": ("pass compares the impact tests with the analytic model's coupled modes "
                 "(translation: mean of the x+y and x-y pair). The configured frequencies "
                 "and damping ratios set K and B coordinate by coordinate; the CoM offset's "
                 "mass coupling moves the coupled modes away from them (see "
                 "rel_error_vs_configuration)."),
        "pass": res.passed(tol.identification_rel, "analytic"),
    }


def validate(cfg: DriveConfig, *, quick: bool = False, quiet: bool = True,
             tolerances: Tolerances = TOLERANCES,
             analytic_cfg: DriveConfig | None = None, rack=VALIDATION_RACK) -> dict:
    """Cross-validate the MuJoCo drive against the analytic model.

    Parameters
    ----------
    cfg : DriveConfig
        The drive.
    quick : bool
        Shorter run that still makes every check: FRF from frame x only at 6
        frequencies (10-500 Hz), closed loop at 80 Hz on x and theta only.
        Default: FRF from each frame axis at 18 frequencies, closed loop on
        :data:`adcs_mj.validation.closed_loop.DEFAULT_CASES`.
    quiet : bool
        No progress on stderr.
    tolerances : Tolerances
        Pass limits.
    analytic_cfg : DriveConfig, optional
        Drive of the analytic reference (default ``cfg``): another drive shows that
        the checks can fail.
    rack : RackConfig
        The rack of the rack check (default
        :data:`~adcs_mj.validation.rack.VALIDATION_RACK`: 3 drives, offset and turned),
        every drive ``cfg``: its linear modes against the analytic N-drive model
        (0.5 % in frequency and damping ratio) and the FRF from drive 1's coil current to
        drive 0's PES over 10-1000 Hz (``frf_db``, ``frf_deg``).

    With ``cfg.hda.flexible`` enabled every check covers the flexible modes too, with
    the same tolerances: six modes, FRFs from 10 to 2500 Hz
    (:data:`adcs_mj.validation.frf.FLEX_FRF_FREQS_HZ`) with the core's angular
    acceleration and the open-loop track error as extra outputs, and the closed-loop
    cases :data:`adcs_mj.validation.closed_loop.FLEX_CASES` on the rotational mode.

    Returns
    -------
    dict
        ``modes``: one entry per mount mode (natural ``analytic_hz``/``mujoco_hz``,
        ``analytic_zeta``/``mujoco_zeta``, damped frequencies, relative errors, pass);
        ``frf``: one entry per input/output pair (``max_error_db``, ``max_error_deg``,
        per-frequency errors); ``closed_loop``: one entry per case (``analytic_tracks``
        from the sampled loop, ``mujoco_tracks``, ``rel_error``, ``continuous_tracks``);
        ``modes_count``: how many modes each model has;
        ``identification``: ``fd_*_hz``, ``zeta_*`` and their references;
        ``rack``: :func:`~adcs_mj.validation.rack.validate_rack`'s record (the rack,
        ``modes`` rows, ``frf``, their pass flags);
        ``tolerances``, ``checks`` (pass per check), ``quick``, ``wall_time_s`` and
        ``pass`` (every check passed).
    """
    wall0 = time.perf_counter()
    axes = ("x",) if quick else FRF_AXES
    freqs = QUICK_FRF_FREQS_HZ if quick else DEFAULT_FRF_FREQS_HZ
    cases = QUICK_CASES if quick else DEFAULT_CASES
    if cfg.hda.flexible.enabled:
        freqs = QUICK_FLEX_FRF_FREQS_HZ if quick else FLEX_FRF_FREQS_HZ
        cases = cases + FLEX_CASES
    progress = Progress("validate", total=3 + len(axes) + len(cases), quiet=quiet,
                        min_interval_s=0.0)
    checks = {}

    modes, checks["modes"], modes_extra = _modes_report(cfg, analytic_cfg, tolerances)
    progress.advance(1, "modes")

    frf = []
    for axis in axes:
        frf += _frf_rows(frame_frf(cfg, freqs, axis=axis, analytic_cfg=analytic_cfg), tolerances)
        progress.advance(1, f"FRF from frame {axis}")
    checks["frf"] = all(r["pass"] for r in frf)

    closed = []
    for c in compare_closed_loop(cfg, cases, analytic_cfg=analytic_cfg, progress=progress):
        closed.append({
            "case": c.case.name, "axis": c.case.axis, "freq_hz": c.case.freq_hz,
            "amp": c.case.amp, "amp_si": c.amp_si, "gain": c.gain,
            "analytic_tracks": c.analytic_tracks, "mujoco_tracks": c.mujoco_tracks,
            "rel_error": c.rel_error, "continuous_tracks": c.continuous_tracks,
            "current_peak_a": c.current_peak_a, "saturated": c.saturated,
            "pass": c.rel_error <= tolerances.closed_loop_rel and not c.saturated,
        })
    checks["closed_loop"] = all(r["pass"] for r in closed)

    ident = _identification_report(identify_modes(cfg, analytic_cfg=analytic_cfg), tolerances)
    checks["identification"] = ident["pass"]
    progress.advance(1, "identification")

    # the rack's damping ratios are held to the frequency tolerance (0.5 %): its modes
    # come from one linearisation, not an identification
    rack_rec = validate_rack(rack, cfg, analytic_cfg=analytic_cfg,
                             tolerances={"mode_rel": tolerances.mode_freq_rel,
                                         "frf_db": tolerances.frf_db,
                                         "frf_deg": tolerances.frf_deg})
    checks["rack"] = rack_rec["pass"]
    progress.advance(1, f"rack of {rack.drives}")
    progress.finish()

    return {
        "modes": modes, "modes_count": modes_extra,
        "frf": frf, "closed_loop": closed, "identification": ident, "rack": rack_rec,
        "tolerances": asdict(tolerances), "checks": checks, "quick": bool(quick),
        "wall_time_s": time.perf_counter() - wall0,
        "pass": all(checks.values()),
    }
