"""Issue 18's sections of a drive file, parsed and validated once for every loader.

A drive file may describe a modal, dual-stage drive with sections the thesis drive's
own fields do not cover (``models/ieej_2022.toml`` is the example):

- ``[[actuator.modes]]``: the VCM's modal table, rigid-body term first
  (:func:`adcs_mj.modal_tables.parse_modes`);
- ``[microactuator]``: ``static_gain`` (|P(0)| after normalisation, > 0),
  ``stroke_limit_m`` (> 0) and ``[[microactuator.modes]]`` (no rigid-body term);
- in ``[servo]``: ``multirate_factor`` (Mr_f), ``plant_substeps`` (Mr_p, a multiple of
  Mr_f) and ``track_pitch_m`` (> 0);
- ``[benchmark]``: ``duration_s``, ``score_start_s``, ``score_revolutions``,
  ``sectors_per_revolution``, and the disturbances ``[benchmark.rotational_vibration]``,
  ``[benchmark.fan]`` (``modes``: ``freq_hz``, ``damping_ratio``, ``gain``, ``seed``),
  ``[benchmark.run_out]`` (``file``, ``scale_m``) and ``[[benchmark.cases]]``.

:func:`parse_sections` checks them (one :class:`~adcs_mj.errors.ConfigError` naming
the field, the value and what is allowed); the thesis loader
(:func:`adcs_mj.config.load_config`) and the benchmark's
(:func:`adcs_mj.benchmarks.ieej_2022.drive.drive_from_dict`) both call it. A file
without any of them gives ``None``: the thesis drive exactly as before.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from adcs_mj.errors import ConfigError
from adcs_mj.modal_tables import Mode, check_int, check_keys, check_number, parse_modes

__all__ = ["DriveSections", "parse_sections", "split_sections", "SERVO_KEYS", "CASE_FIELDS",
           "RV_FIELDS", "MAX_DURATION_S", "file_field",
           "drive_relative"]

#: Longest run a benchmark drive file may ask for, s (memory: ~0.25 GB per second a case).
MAX_DURATION_S = 10.0
#: Fields of one ``[[benchmark.cases]]`` row besides ``case``.
CASE_FIELDS = ("actuator_freq_factor", "actuator_damping_factor",
               "microactuator_freq_factor", "microactuator_damping_factor",
               "microactuator_gain")
#: Fields of ``[benchmark.rotational_vibration]``.
RV_FIELDS = ("gain", "lead_hz", "lag_hz", "zero_hz", "zero_damping", "pole_hz",
             "pole_damping", "seed")
#: The ``[servo]`` fields of this module (the thesis drive's ``[servo]`` has the others).
SERVO_KEYS = ("multirate_factor", "plant_substeps", "track_pitch_m")
_SEED_MAX = 2**32 - 1  # MT19937's seed range
_BENCHMARK_KEYS = ("duration_s", "score_start_s", "score_revolutions",
                   "sectors_per_revolution", "rotational_vibration", "fan", "run_out", "cases")


@dataclass(frozen=True)
class DriveSections:
    """Issue 18's sections of one drive file, validated (``None`` where absent).

    Attributes
    ----------
    actuator_modes : tuple of Mode
        VCM modal table, rigid-body term first (empty: none).
    microactuator_modes : tuple of Mode
    microactuator_static_gain, stroke_limit_m : float or None
        m per unit input; m.
    multirate_factor, plant_substeps : int or None
    track_pitch_m : float or None
    duration_s, score_start_s : float or None
    score_revolutions, sectors_per_revolution : int or None
    rotational_vibration : dict or None
        ``{field: value}`` of :data:`RV_FIELDS`.
    fan_modes : tuple of Mode
        ``residue`` is the row's ``gain``.
    fan_seeds : tuple of int
    run_out_m : tuple of float
        One value per sector, m.
    cases : tuple of dict
        ``{"case": n, **CASE_FIELDS}`` per row.
    """

    actuator_modes: tuple[Mode, ...] = ()
    microactuator_modes: tuple[Mode, ...] = ()
    microactuator_static_gain: float | None = None
    stroke_limit_m: float | None = None
    multirate_factor: int | None = None
    plant_substeps: int | None = None
    track_pitch_m: float | None = None
    duration_s: float | None = None
    score_start_s: float | None = None
    score_revolutions: int | None = None
    sectors_per_revolution: int | None = None
    rotational_vibration: dict | None = None
    fan_modes: tuple[Mode, ...] = ()
    fan_seeds: tuple[int, ...] = ()
    run_out_m: tuple[float, ...] = ()
    cases: tuple[dict, ...] = ()

    def present(self) -> tuple[str, ...]:
        """The dotted names of the sections and fields the file set, in file order."""
        out = []
        if self.actuator_modes:
            out.append("actuator.modes")
        if self.microactuator_modes:
            out.append("microactuator")
        out += [f"servo.{k}" for k in SERVO_KEYS if getattr(self, k) is not None]
        if self.duration_s is not None:
            out.append("benchmark")
        return tuple(out)


def _positive(field: str, table, key: str) -> float:
    return check_number(f"{field}.{key}", table[key], low=0.0, low_open=True)


def drive_relative(name: str, base_dir: Path) -> Path:
    """A file name as a drive file means it: absolute as given, else in ``base_dir``."""
    p = Path(name)
    return p if p.is_absolute() else base_dir / p


def file_field(field: str, value: Any, base_dir: Path) -> Path:
    """An existing file named relative to the drive file, or a ConfigError naming ``field``."""
    if not isinstance(value, str) or not value:
        raise ConfigError(field, value, "a file name (relative to the drive file)")
    p = drive_relative(value, base_dir)
    if not p.is_file():
        raise ConfigError(field, value, f"an existing file (looked for {p})")
    return p


def parse_sections(data: Mapping[str, Any], *, base_dir: Path, required: bool,
                   sample_rate_hz: float | None = None) -> DriveSections:
    """Validate issue 18's sections of the parsed TOML ``data`` (files relative to
    ``base_dir``).

    Parameters
    ----------
    data : mapping
        The whole file.
    base_dir : Path
        The drive file's folder.
    required : bool
        ``True`` (a benchmark drive): every section and field is required and
        ``[actuator]``/``[servo]`` hold nothing else. ``False`` (the thesis loader):
        what is present is checked, the other fields of those tables are the thesis
        drive's own.
    sample_rate_hz : float, optional
        The servo rate, Hz, when ``[servo]`` lacks ``sample_rate_hz`` (the thesis
        drive's).

    Returns
    -------
    DriveSections

    Raises
    ------
    ConfigError
        Naming the first bad field (the checks run in file order).
    """
    out: dict[str, Any] = {}
    act = data.get("actuator", {})
    if required:
        act = check_keys("actuator", act, ("modes",), ("modes",))
    if isinstance(act, Mapping) and "modes" in act:
        modes = parse_modes("actuator.modes", act["modes"], rigid_body=True)
        if modes[0].residue <= 0:
            raise ConfigError("actuator.modes[0].residue", modes[0].residue,
                              "a number > 0 (the rigid-body gain Kp: a positive input "
                              "accelerates the head outward)")
        out["actuator_modes"] = modes
    micro = None
    if required or "microactuator" in data:
        keys = ("static_gain", "stroke_limit_m", "modes")
        micro = check_keys("microactuator", data["microactuator"], keys, keys)
        micro_modes = parse_modes("microactuator.modes", micro["modes"], rigid_body=False)
        if sum(m.residue / (2 * np.pi * m.freq_hz) ** 2 for m in micro_modes) == 0.0:
            raise ConfigError("microactuator.modes", "P(0) = 0",
                              "a table of non-zero static gain (it is normalised by |P(0)|)")
        out["microactuator_modes"] = micro_modes
    servo = data.get("servo", {})
    if required:
        keys = ("kind", "controller_file", "sample_rate_hz", *SERVO_KEYS)
        servo = check_keys("servo", servo, keys, keys)
        if servo["kind"] != "state_space":
            raise ConfigError("servo.kind", servo["kind"], "'state_space' (the benchmark's "
                              "servo: controllers and multirate filters from a file)")
    servo = servo if isinstance(servo, Mapping) else {}
    mr_f = None
    if "multirate_factor" in servo:
        mr_f = out["multirate_factor"] = check_int("servo.multirate_factor",
                                                   servo["multirate_factor"], low=1)
    if "plant_substeps" in servo:
        mr_p = out["plant_substeps"] = check_int("servo.plant_substeps",
                                                 servo["plant_substeps"], low=1)
        if mr_f is not None and mr_p % mr_f:
            raise ConfigError("servo.plant_substeps", mr_p,
                              f"a multiple of servo.multirate_factor = {mr_f}")
    if required or "benchmark" in data:
        out.update(_benchmark(data["benchmark"], servo, base_dir, sample_rate_hz))
    if micro is not None:
        out["microactuator_static_gain"] = _positive("microactuator", micro, "static_gain")
        out["stroke_limit_m"] = _positive("microactuator", micro, "stroke_limit_m")
    if required:
        file_field("servo.controller_file", servo["controller_file"], base_dir)
    if "track_pitch_m" in servo:
        out["track_pitch_m"] = _positive("servo", servo, "track_pitch_m")
    return DriveSections(**out)


def _benchmark(table, servo, base_dir: Path, sample_rate_hz) -> dict[str, Any]:
    """``[benchmark]``: the run, its disturbances and its cases."""
    bench = check_keys("benchmark", table, _BENCHMARK_KEYS, _BENCHMARK_KEYS)
    duration = _positive("benchmark", bench, "duration_s")
    if duration > MAX_DURATION_S:  # every fast sample of every disturbance is held at once
        raise ConfigError("benchmark.duration_s", duration,
                          f"a run of at most {MAX_DURATION_S:g} s (the benchmark's is 1.1 s; "
                          "a case holds every fast sample of each disturbance in memory, "
                          "some 0.25 GB per simulated second)")
    start = check_number("benchmark.score_start_s", bench["score_start_s"], low=0.0)
    if start >= duration:
        raise ConfigError("benchmark.score_start_s", start,
                          f"a time before benchmark.duration_s = {duration:g} s")
    sectors = check_int("benchmark.sectors_per_revolution", bench["sectors_per_revolution"],
                        low=1)
    revs = check_int("benchmark.score_revolutions", bench["score_revolutions"], low=1)
    rate = (_positive("servo", servo, "sample_rate_hz") if "sample_rate_hz" in servo
            else float(sample_rate_hz))
    if start + revs * sectors / rate > duration + 1.0 / rate:
        raise ConfigError("benchmark.score_revolutions", revs,
                          f"at most {int((duration - start) * rate // sectors)} revolutions "
                          f"(they must fit between score_start_s and duration_s)")
    rv_t = check_keys("benchmark.rotational_vibration", bench["rotational_vibration"],
                      RV_FIELDS, RV_FIELDS)
    rv_vals = {}
    for key in RV_FIELDS:
        name = f"benchmark.rotational_vibration.{key}"
        if key == "seed":
            rv_vals[key] = check_int(name, rv_t[key], low=0, high=_SEED_MAX)
        elif key == "gain":
            rv_vals[key] = check_number(name, rv_t[key])
        elif key == "zero_damping":
            rv_vals[key] = check_number(name, rv_t[key], low=0.0)
        else:
            rv_vals[key] = check_number(name, rv_t[key], low=0.0, low_open=True)
    fan_t = check_keys("benchmark.fan", bench["fan"], ("modes",), ("modes",))
    if not isinstance(fan_t["modes"], list):
        raise ConfigError("benchmark.fan.modes", fan_t["modes"], "an array of tables")
    fan_modes, fan_seeds = [], []
    for i, row in enumerate(fan_t["modes"]):
        name = f"benchmark.fan.modes[{i}]"
        keys = ("freq_hz", "damping_ratio", "gain", "seed")
        check_keys(name, row, keys, keys)
        fan_modes.append(Mode(_positive(name, row, "freq_hz"),
                              _positive(name, row, "damping_ratio"),
                              check_number(f"{name}.gain", row["gain"])))
        fan_seeds.append(check_int(f"{name}.seed", row["seed"], low=0, high=_SEED_MAX))
    ro = check_keys("benchmark.run_out", bench["run_out"], ("file", "scale_m"),
                    ("file", "scale_m"))
    ro_file = file_field("benchmark.run_out.file", ro["file"], base_dir)
    try:
        sectors_raw = np.loadtxt(ro_file, delimiter=",", comments="#", ndmin=1)
    except ValueError as exc:
        raise ConfigError("benchmark.run_out.file", ro["file"],
                          f"comma-separated numbers ({exc})") from None
    if sectors_raw.size != sectors or not np.all(np.isfinite(sectors_raw)):
        raise ConfigError("benchmark.run_out.file", ro["file"],
                          f"{sectors} finite values (benchmark.sectors_per_revolution), "
                          f"found {sectors_raw.size}")
    scale = check_number("benchmark.run_out.scale_m", ro["scale_m"])
    if not isinstance(bench["cases"], list) or not bench["cases"]:
        raise ConfigError("benchmark.cases", bench["cases"], "a non-empty array of tables")
    cases, seen = [], set()
    for i, row in enumerate(bench["cases"]):
        name = f"benchmark.cases[{i}]"
        check_keys(name, row, ("case", *CASE_FIELDS), ("case", *CASE_FIELDS))
        number = check_int(f"{name}.case", row["case"], low=1)
        if number in seen:
            raise ConfigError(f"{name}.case", number, "a case number not used before")
        seen.add(number)
        cases.append({"case": number, **{k: _positive(name, row, k) for k in CASE_FIELDS}})
    return {"duration_s": duration, "score_start_s": start, "score_revolutions": revs,
            "sectors_per_revolution": sectors, "rotational_vibration": rv_vals,
            "fan_modes": tuple(fan_modes), "fan_seeds": tuple(fan_seeds),
            "run_out_m": tuple((sectors_raw.astype(float) * scale).tolist()),
            "cases": tuple(cases)}


def split_sections(data: dict, path, default_rate_hz: float) -> DriveSections | None:
    """Take issue 18's sections out of a thesis drive file's parsed TOML (in place).

    Parameters
    ----------
    data : dict
        The parsed file; on return it holds the thesis drive's fields only.
    path : str or Path or None
        The file (``None``: the shipped thesis drive, which has none).
    default_rate_hz : float
        The servo rate when ``[servo]`` sets none, Hz.

    Returns
    -------
    DriveSections or None
        ``None`` when the file has none of them.

    Raises
    ------
    ConfigError
        As :func:`parse_sections` (``required=False``).
    """
    if path is None or not isinstance(data, dict):
        return None
    act, servo = data.get("actuator"), data.get("servo")
    has = (isinstance(act, dict) and "modes" in act) or "microactuator" in data \
        or "benchmark" in data or (isinstance(servo, dict) and any(k in servo for k in SERVO_KEYS))
    if not has:
        return None
    sections = parse_sections(data, base_dir=Path(path).resolve().parent, required=False,
                              sample_rate_hz=default_rate_hz)
    if isinstance(act, dict):
        act.pop("modes", None)
    data.pop("microactuator", None)
    data.pop("benchmark", None)
    if isinstance(servo, dict):
        for k in SERVO_KEYS:
            servo.pop(k, None)
    return sections


def refuse_sections(cfg, what: str) -> None:
    """Refuse, in one line naming the first of them, a drive with issue 18's sections
    where ``what`` (a model of the thesis drive) cannot use them.

    Parameters
    ----------
    cfg : DriveConfig
    what : str
        What was asked, for the message (``"the MuJoCo model"``).

    Raises
    ------
    ConfigError
        If ``cfg.sections`` is set: the thesis drive's models have a rigid arm and one
        actuator; a modal dual-stage drive runs on ``adcs-mj score ieej-2022``.
    """
    sections = getattr(cfg, "sections", None)
    if sections is None:
        return
    name = sections.present()[0]
    shown = {"actuator.modes": f"[{len(sections.actuator_modes)} rows]",
             "microactuator": "[microactuator]", "benchmark": "[benchmark]"}
    value = shown.get(name, getattr(sections, name.partition(".")[2], None))
    raise ConfigError(name, value, f"a thesis drive without it for {what} (its arm is rigid "
                      "with one actuator; a modal dual-stage drive with these sections runs "
                      "on adcs-mj score ieej-2022 --config FILE)")


#: What :func:`refuse_unparsed` recognises: issue 18's section and field names.
_NAMES = ("actuator.modes", "microactuator", "benchmark", *(f"servo.{k}" for k in SERVO_KEYS))


def refuse_unparsed(name: str, value: Any) -> None:
    """Refuse one of issue 18's names met by a reader of the thesis fields alone
    (:func:`adcs_mj.config.config_from_dict`: a table, not a file), saying what reads it.

    Raises
    ------
    ConfigError
        If ``name`` is one of them; nothing otherwise (the caller refuses the unknown
        field itself).
    """
    if name in _NAMES:
        raise ConfigError(name, value, "a drive file read by adcs_mj.load_config(FILE), "
                          "which parses issue 18's sections (a modal dual-stage drive runs "
                          "on adcs-mj score ieej-2022 --config FILE)")
