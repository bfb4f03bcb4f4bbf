"""The benchmark drive as a configuration: ``models/ieej_2022.toml``, parsed and validated.

Sections (every field is required unless a default is given; an unknown field, a value
out of range or a missing file is one :class:`~adcs_mj.errors.ConfigError` naming the
field, the value and what is allowed):

- ``[[actuator.modes]]``: the VCM's modal table, rigid-body term first
  (:func:`adcs_mj.modal_tables.parse_modes`);
- ``[microactuator]``: ``static_gain`` (|P(0)| after normalisation, > 0),
  ``stroke_limit_m`` (> 0) and ``[[microactuator.modes]]`` (no rigid-body term);
- ``[servo]``: ``kind = "state_space"``, ``controller_file`` (an ``.npz`` in the
  baseline's layout, relative to the TOML file), ``sample_rate_hz``,
  ``multirate_factor`` (Mr_f), ``plant_substeps`` (Mr_p, a multiple of Mr_f),
  ``track_pitch_m``;
- ``[benchmark]``: ``duration_s``, ``score_start_s``, ``score_revolutions``,
  ``sectors_per_revolution``, and the disturbances ``[benchmark.rotational_vibration]``,
  ``[benchmark.fan]`` (``modes``: ``freq_hz``, ``damping_ratio``, ``gain``, ``seed``),
  ``[benchmark.run_out]`` (``file``, ``scale_m``) and ``[[benchmark.cases]]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from adcs_mj.config_sections import (
    CASE_FIELDS,
    MAX_DURATION_S,  # noqa: F401 - re-exported
    file_field,
    parse_sections,
)
from adcs_mj.config_sections import RV_FIELDS as _RV_FIELDS
from adcs_mj.controllers.state_space import StateSpaceServo, load_state_space_servo
from adcs_mj.errors import ConfigError

from .disturbances import RotationalVibration
from .plants import Mode

__all__ = ["Case", "BenchmarkDrive", "load_benchmark_drive", "drive_from_dict",
           "default_drive_path", "CASE_FIELDS"]

#: MAX_DURATION_S, CASE_FIELDS: re-exported from adcs_mj.config_sections, where the
#: sections are validated for every loader.


@dataclass(frozen=True)
class Case:
    """One benchmark case: factors on the plants' modal tables.

    Attributes
    ----------
    case : int
        Its number (1..9 in the benchmark).
    actuator_freq_factor, actuator_damping_factor : float
        Multiply every w_i and zeta_i of the VCM table.
    microactuator_freq_factor, microactuator_damping_factor : float
        Same for the PZT table (before its normalisation to ``static_gain``).
    microactuator_gain : float
        Multiplies the normalised PZT.
    """

    case: int
    actuator_freq_factor: float
    actuator_damping_factor: float
    microactuator_freq_factor: float
    microactuator_damping_factor: float
    microactuator_gain: float


@dataclass(frozen=True)
class BenchmarkDrive:
    """The benchmark drive, validated.

    Attributes
    ----------
    actuator_modes, microactuator_modes : tuple of Mode
    microactuator_static_gain : float
        m per unit input.
    stroke_limit_m : float
    controller_file : Path
    sample_rate_hz : float
    multirate_factor, plant_substeps : int
    track_pitch_m : float
    duration_s, score_start_s : float
    score_revolutions, sectors_per_revolution : int
    rotational_vibration : RotationalVibration
    fan_modes : tuple of Mode
        ``residue`` is the row's ``gain``.
    fan_seeds : tuple of int
    run_out_m : ndarray
        One value per sector, m.
    cases : tuple of Case
    source : str
        The file it was read from.
    """

    actuator_modes: tuple[Mode, ...]
    microactuator_modes: tuple[Mode, ...]
    microactuator_static_gain: float
    stroke_limit_m: float
    controller_file: Path
    sample_rate_hz: float
    multirate_factor: int
    plant_substeps: int
    track_pitch_m: float
    duration_s: float
    score_start_s: float
    score_revolutions: int
    sectors_per_revolution: int
    rotational_vibration: RotationalVibration
    fan_modes: tuple[Mode, ...]
    fan_seeds: tuple[int, ...]
    run_out_m: np.ndarray
    cases: tuple[Case, ...]
    source: str = ""

    @property
    def servo_period_s(self) -> float:
        """Ts, s."""
        return 1.0 / self.sample_rate_hz

    @property
    def fast_period_s(self) -> float:
        """Tsc = Ts / Mr_p, s."""
        return self.servo_period_s / self.plant_substeps

    def case(self, number: int) -> Case:
        """The case numbered ``number`` (ConfigError if there is none)."""
        for c in self.cases:
            if c.case == number:
                return c
        raise ConfigError("case", number, f"one of {[c.case for c in self.cases]}")

    def servo(self, path: str | Path | None = None) -> StateSpaceServo:
        """The state-space servo of ``path`` (default: the drive's ``controller_file``).

        Raises
        ------
        ConfigError
            Naming ``servo.controller_file`` for a missing key or a wrong shape.
        """
        path = self.controller_file if path is None else Path(path)
        try:
            return load_state_space_servo(path, multirate_factor=self.multirate_factor)
        except ValueError as exc:  # the loader's words without its own "not allowed"
            why = str(exc).removeprefix(f"controller file {str(path)!r} ")
            why = why.replace(" is not allowed: expected ", "; expected ").replace(
                "is not allowed: expected ", "expected ")
            raise ConfigError("servo.controller_file", str(path),
                              f"a controller file in the baseline's layout ({why})") from None

    def to_dict(self) -> dict[str, Any]:
        """The drive as plain data (what a result records as its configuration)."""
        def modes(ms):
            return [{"freq_hz": m.freq_hz, "damping_ratio": m.damping_ratio,
                     "residue": m.residue} for m in ms]
        rv = self.rotational_vibration
        return {
            "source": self.source,
            "actuator": {"modes": modes(self.actuator_modes)},
            "microactuator": {"static_gain": self.microactuator_static_gain,
                              "stroke_limit_m": self.stroke_limit_m,
                              "modes": modes(self.microactuator_modes)},
            "servo": {"kind": "state_space", "controller_file": str(self.controller_file),
                      "sample_rate_hz": self.sample_rate_hz,
                      "multirate_factor": self.multirate_factor,
                      "plant_substeps": self.plant_substeps,
                      "track_pitch_m": self.track_pitch_m},
            "benchmark": {
                "duration_s": self.duration_s, "score_start_s": self.score_start_s,
                "score_revolutions": self.score_revolutions,
                "sectors_per_revolution": self.sectors_per_revolution,
                "rotational_vibration": {k: getattr(rv, k) for k in _RV_FIELDS},
                "fan": {"modes": [{"freq_hz": m.freq_hz, "damping_ratio": m.damping_ratio,
                                   "gain": m.residue, "seed": s}
                                  for m, s in zip(self.fan_modes, self.fan_seeds,
                                                  strict=True)]},
                "run_out_sectors": len(self.run_out_m),
                "cases": [vars(c).copy() for c in self.cases],
            },
        }


def default_drive_path() -> Path:
    """The shipped benchmark drive, ``models/ieej_2022.toml``."""
    import adcs_mj.models as models

    return Path(models.__file__).resolve().parent / "ieej_2022.toml"


def load_benchmark_drive(path: str | Path | None = None) -> BenchmarkDrive:
    """Read and validate a benchmark drive file (default: the shipped one).

    Raises
    ------
    ConfigError
        An unreadable file, or any field out of range (see the module).
    """
    from adcs_mj.infile import load_toml

    path = default_drive_path() if path is None else Path(path)
    # checked as every input file is (a FIFO, a folder, a huge or deep file), named as
    # the option it comes with
    data = load_toml(path, "--config")
    return drive_from_dict(data, base_dir=path.parent, source=str(path))


def drive_from_dict(data: dict, *, base_dir: Path, source: str = "") -> BenchmarkDrive:
    """Validate the parsed TOML ``data`` (files relative to ``base_dir``).

    The sections are checked by :func:`adcs_mj.config_sections.parse_sections`, the
    validation the thesis loader runs on the same sections.
    """
    sections = ("actuator", "microactuator", "servo", "benchmark")
    for key in data:  # name the section, not its (long) contents
        if key not in sections:
            raise ConfigError(key, f"[{key}]", f"a section of a benchmark drive file, one of "
                              f"{list(sections)} (a thesis-drive file is not a benchmark "
                              "drive: see models/ieej_2022.toml)")
    for key in sections:
        if key not in data:
            raise ConfigError(key, None, f"a [{key}] section (required in a benchmark "
                              "drive file, see models/ieej_2022.toml)")
    s = parse_sections(data, base_dir=base_dir, required=True)
    servo = data["servo"]
    return BenchmarkDrive(
        actuator_modes=s.actuator_modes,
        microactuator_modes=s.microactuator_modes,
        microactuator_static_gain=s.microactuator_static_gain,
        stroke_limit_m=s.stroke_limit_m,
        controller_file=file_field("servo.controller_file", servo["controller_file"], base_dir),
        sample_rate_hz=float(servo["sample_rate_hz"]),
        multirate_factor=s.multirate_factor,
        plant_substeps=s.plant_substeps,
        track_pitch_m=s.track_pitch_m,
        duration_s=s.duration_s,
        score_start_s=s.score_start_s,
        score_revolutions=s.score_revolutions,
        sectors_per_revolution=s.sectors_per_revolution,
        rotational_vibration=RotationalVibration(**s.rotational_vibration),
        fan_modes=s.fan_modes,
        fan_seeds=s.fan_seeds,
        run_out_m=np.array(s.run_out_m, dtype=float),
        cases=tuple(Case(**c) for c in s.cases),
        source=source,
    )
