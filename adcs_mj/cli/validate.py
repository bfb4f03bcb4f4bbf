"""``adcs-mj validate``: the MuJoCo testbed against the analytic model, on one configured drive.

Five checks (see :mod:`adcs_mj.validation`): mount modes of MuJoCo linearised at rest;
stepped-sine frequency responses from frame acceleration to the HDA's accelerations,
10-500 Hz; closed-loop track error under frame vibration at ``L = 0`` and ``L_opt``
against the sampled analytic loop; hammer-test identification of the mount modes; a
rack of drives on a compliant cage (its modes and the FRF from one drive's coil to
another's PES) against the analytic N-drive model -- the rack of ``--config`` when the
file has a ``[rack]`` table (as ``adcs-mj rack --config`` reads it), else three drives
offset and turned.
Exit status 1 if any check fails.
"""

from __future__ import annotations

import argparse

from adcs_mj.config import DriveConfig
from adcs_mj.validation import validate

NAME = "validate"
HELP = "MuJoCo against the analytic model: modes, FRFs, closed-loop error, hammer tests"

__all__ = ["NAME", "HELP", "add_arguments", "load_config", "run", "summary", "exit_status"]


def load_config(path) -> DriveConfig:
    """The drive of ``--config``; a rack file's ``[rack]`` table is read again by :func:`run`."""
    from adcs_mj.physics.rack import load_rack

    return load_rack(path)[0]


def _file_rack(path):
    """The ``[rack]`` of ``--config``, or ``None`` (no file, or a drive file without one)."""
    from adcs_mj.physics.rack import has_rack_table, load_rack

    return load_rack(path)[1] if has_rack_table(path) else None


def add_arguments(p: argparse.ArgumentParser) -> None:
    """``--quick``: fewer frequencies and cases, every check still made."""
    p.add_argument("--quick", action="store_true",
                   help="FRF from frame x only at 6 frequencies, closed loop at 80 Hz on x "
                        "and theta only (every check is still made)")
    p.add_argument("--rack-drives", type=int, default=None, metavar="N",
                   help="drives of the rack check, 2-16 in the default layout (default: the "
                        "[rack] of --config, else 3 drives offset and turned 0, 30, -90 deg)")


def run(args: argparse.Namespace, cfg: DriveConfig) -> dict:
    """Run :func:`adcs_mj.validation.validate`."""
    from adcs_mj.errors import ConfigError, ScenarioError
    from adcs_mj.physics.rack import MAX_DRIVES, RackConfig
    from adcs_mj.validation.rack import VALIDATION_RACK

    file_rack = _file_rack(args.config)
    rack = VALIDATION_RACK if file_rack is None else file_rack
    if args.rack_drives is not None:
        n = args.rack_drives
        if not 2 <= n <= MAX_DRIVES:  # one drive has no neighbour to couple to
            raise ScenarioError("--rack-drives", n, f"an integer from 2 to {MAX_DRIVES}")
        # the file's cage and mounting, the default layout for that many (as rack --drives)
        rack = RackConfig(drives=n) if file_rack is None else file_rack.with_drives(n)
    elif file_rack is not None and file_rack.drives < 2:
        raise ConfigError("rack.drives", file_rack.drives,
                          f"2 to {MAX_DRIVES} for validate's rack check (one drive has no "
                          "neighbour to couple to; --rack-drives N checks N)")
    if rack.cage == "rigid":
        raise ConfigError("rack.cage", rack.cage,
                          "'compliant' for validate's rack check (a rigid cage couples no "
                          "drive to another: there is nothing to check)")
    return validate(cfg, quick=args.quick, quiet=args.quiet, rack=rack)


def exit_status(result: dict) -> int:
    """0 when every check passed, else 1."""
    return 0 if result["pass"] else 1


def _ok(flag: bool) -> str:
    return "ok" if flag else "FAIL"


def summary(result: dict) -> str:
    """A readable table of :func:`adcs_mj.validation.validate`'s result."""
    tol = result["tolerances"]
    lines = [f"Mount modes (tolerance {tol['mode_freq_rel']:.1%} in frequency, "
             f"{tol['mode_zeta_rel']:.0%} in damping ratio):",
             "  kind          analytic Hz  MuJoCo Hz   error     analytic zeta  MuJoCo zeta  "
             "error"]
    for m in result["modes"]:
        lines.append(f"  {m['kind']:12s} {m['analytic_hz']:11.4f} {m['mujoco_hz']:10.4f} "
                     f"{m['rel_error_hz']:9.2e} {m['analytic_zeta']:14.5f} "
                     f"{m['mujoco_zeta']:12.5f} {m['rel_error_zeta']:9.2e}  {_ok(m['pass'])}")
    freqs = result["frf"][0]["freqs_hz"]
    lines += ["", f"Frequency responses, {freqs[0]:g}-{freqs[-1]:g} Hz, {len(freqs)} "
              f"frequencies (tolerance {tol['frf_db']:g} dB, {tol['frf_deg']:g} deg):",
              "  input      output     max error dB  max error deg"]
    for f in result["frf"]:
        lines.append(f"  {f['input']:10s} {f['output']:10s} {f['max_error_db']:12.2e} "
                     f"{f['max_error_deg']:14.2e}  {_ok(f['pass'])}")
    lines += ["", f"Closed-loop track error amplitude (tolerance {tol['closed_loop_rel']:.0%} "
              "against the sampled analytic loop):",
              "  case                                sampled     MuJoCo      rel error  "
              "continuous"]
    for c in result["closed_loop"]:
        lines.append(f"  {c['case']:35s} {c['analytic_tracks']:10.5g} {c['mujoco_tracks']:10.5g} "
                     f"{c['rel_error']:10.2e} {c['continuous_tracks']:10.4g}  {_ok(c['pass'])}")
    idn = result["identification"]
    an, cf = idn["analytic"], idn["configuration"]
    ea, ec = idn["rel_error_vs_analytic"], idn["rel_error_vs_configuration"]
    lines += ["", f"Hammer-test identification (tolerance {tol['identification_rel']:.0%} "
              "against the analytic coupled modes):",
              "  quantity             impact test   analytic (error)       configured (error)"]
    rows = [("fd translation, Hz", "fd_translation_hz", "fd_translation", "translation_freq_hz"),
            ("zeta translation", "zeta_translation", "zeta_translation", "zeta_translation"),
            ("fd rotation, Hz", "fd_rotation_hz", "fd_rotation", "rotation_freq_hz"),
            ("zeta rotation", "zeta_rotation", "zeta_rotation", "zeta_rotation")]
    for label, key, err, cfg_key in rows:
        lines.append(f"  {label:20s} {idn[key]:11.4f}   {an[key]:8.4f} ({ea[err]:+.2%})"
                     f"     {cf[cfg_key]:8.4f} ({ec[err]:+.2%})")
    lines.append(f"  {_ok(idn['pass'])} against the analytic modes; "
                 + ("matches the configured values within the tolerance"
                    if idn["matches_configuration"] else
                    "does not match the configured values within the tolerance: the CoM "
                    "offset couples the modes (hda.frequency_convention = \"modal\" "
                    "tunes the mounts to them)"))
    rk = result["rack"]
    r = rk["rack"]
    lines += ["", f"Rack of {r['drives']} drives on a {r['cage']} cage against the analytic "
              f"N-drive model (tolerance {rk['tolerances']['mode_rel']:.1%} per mode, "
              f"{rk['tolerances']['frf_db']:g} dB, {rk['tolerances']['frf_deg']:g} deg):"]
    worst_f = max((m["freq_error"] for m in rk["modes"]), default=0.0)
    worst_z = max((m["zeta_error"] for m in rk["modes"]), default=0.0)
    lines.append(f"  {len(rk['modes'])} modes, {rk['modes'][0]['mujoco_hz']:.2f}-"
                 f"{rk['modes'][-1]['mujoco_hz']:.2f} Hz: worst error {worst_f:.2e} in "
                 f"frequency, {worst_z:.2e} in damping ratio  {_ok(rk['modes_pass'])}"
                 if rk["modes"] else f"  no modes  {_ok(rk['modes_pass'])}")
    f = rk["frf"]
    if f is not None:
        lines.append(f"  FRF coil {f['source']} -> PES {f['victim']}, {f['freqs_hz'][0]:g}-"
                     f"{f['freqs_hz'][1]:g} Hz: {f['max_db_error']:.2e} dB, "
                     f"{f['max_deg_error']:.2e} deg  {_ok(f['pass'])}")
    if rk["hda_flexible_ignored"]:
        lines.append("  (the HDA's flexible modes are not in the analytic rack: checked rigid)")
    checks = ", ".join(f"{k} {_ok(v)}" for k, v in result["checks"].items())
    lines += ["", f"{'PASS' if result['pass'] else 'FAIL'}: {checks} "
              f"({'quick, ' if result['quick'] else ''}{result['wall_time_s']:.1f} s)"]
    return "\n".join(lines)
