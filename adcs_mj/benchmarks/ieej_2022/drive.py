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

from adcs_mj.controllers.state_space import StateSpaceServo, load_state_space_servo
from adcs_mj.errors import ConfigError
from adcs_mj.modal_tables import check_int, check_keys, check_number, parse_modes

from .disturbances import RotationalVibration
from .plants import Mode

__all__ = ["Case", "BenchmarkDrive", "load_benchmark_drive", "drive_from_dict",
           "default_drive_path", "CASE_FIELDS"]

#: Longest run a benchmark drive file may ask for, s (memory: ~0.25 GB per second a case).
MAX_DURATION_S = 10.0

#: Fields of one ``[[benchmark.cases]]`` row besides ``case``.
CASE_FIELDS = ("actuator_freq_factor", "actuator_damping_factor",
               "microactuator_freq_factor", "microactuator_damping_factor",
               "microactuator_gain")

_RV_FIELDS = ("gain", "lead_hz", "lag_hz", "zero_hz", "zero_damping", "pole_hz",
              "pole_damping", "seed")
_SEED_MAX = 2**32 - 1  # MT19937's seed range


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


def _positive(field: str, table, key: str) -> float:
    return check_number(f"{field}.{key}", table[key], low=0.0, low_open=True)


def _file(field: str, value: Any, base_dir: Path) -> Path:
    if not isinstance(value, str) or not value:
        raise ConfigError(field, value, "a file name (relative to the drive file)")
    p = Path(value)
    p = p if p.is_absolute() else base_dir / p
    if not p.is_file():
        raise ConfigError(field, value, f"an existing file (looked for {p})")
    return p


def drive_from_dict(data: dict, *, base_dir: Path, source: str = "") -> BenchmarkDrive:
    """Validate the parsed TOML ``data`` (files relative to ``base_dir``)."""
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
    act = check_keys("actuator", data["actuator"], ("modes",), ("modes",))
    actuator_modes = parse_modes("actuator.modes", act["modes"], rigid_body=True)
    if actuator_modes[0].residue <= 0:
        raise ConfigError("actuator.modes[0].residue", actuator_modes[0].residue,
                          "a number > 0 (the rigid-body gain Kp: a positive input "
                          "accelerates the head outward)")
    micro = check_keys("microactuator", data["microactuator"],
                       ("static_gain", "stroke_limit_m", "modes"),
                       ("static_gain", "stroke_limit_m", "modes"))
    micro_modes = parse_modes("microactuator.modes", micro["modes"], rigid_body=False)
    if sum(m.residue / (2 * np.pi * m.freq_hz) ** 2 for m in micro_modes) == 0.0:
        raise ConfigError("microactuator.modes", "P(0) = 0",
                          "a table of non-zero static gain (it is normalised by |P(0)|)")
    servo = check_keys("servo", data["servo"],
                       ("kind", "controller_file", "sample_rate_hz", "multirate_factor",
                        "plant_substeps", "track_pitch_m"),
                       ("kind", "controller_file", "sample_rate_hz", "multirate_factor",
                        "plant_substeps", "track_pitch_m"))
    if servo["kind"] != "state_space":
        raise ConfigError("servo.kind", servo["kind"], "'state_space' (the benchmark's "
                          "servo: controllers and multirate filters from a file)")
    mr_f = check_int("servo.multirate_factor", servo["multirate_factor"], low=1)
    mr_p = check_int("servo.plant_substeps", servo["plant_substeps"], low=1)
    if mr_p % mr_f:
        raise ConfigError("servo.plant_substeps", mr_p,
                          f"a multiple of servo.multirate_factor = {mr_f}")
    bench = check_keys("benchmark", data["benchmark"],
                       ("duration_s", "score_start_s", "score_revolutions",
                        "sectors_per_revolution", "rotational_vibration", "fan", "run_out",
                        "cases"),
                       ("duration_s", "score_start_s", "score_revolutions",
                        "sectors_per_revolution", "rotational_vibration", "fan", "run_out",
                        "cases"))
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
    rate = _positive("servo", servo, "sample_rate_hz")
    if start + revs * sectors / rate > duration + 1.0 / rate:
        raise ConfigError("benchmark.score_revolutions", revs,
                          f"at most {int((duration - start) * rate // sectors)} revolutions "
                          f"(they must fit between score_start_s and duration_s)")
    rv_t = check_keys("benchmark.rotational_vibration", bench["rotational_vibration"],
                      _RV_FIELDS, _RV_FIELDS)
    rv_vals = {}
    for key in _RV_FIELDS:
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
    ro_file = _file("benchmark.run_out.file", ro["file"], base_dir)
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
        cases.append(Case(number, *(_positive(name, row, k) for k in CASE_FIELDS)))
    return BenchmarkDrive(
        actuator_modes=actuator_modes,
        microactuator_modes=micro_modes,
        microactuator_static_gain=_positive("microactuator", micro, "static_gain"),
        stroke_limit_m=_positive("microactuator", micro, "stroke_limit_m"),
        controller_file=_file("servo.controller_file", servo["controller_file"], base_dir),
        sample_rate_hz=rate,
        multirate_factor=mr_f,
        plant_substeps=mr_p,
        track_pitch_m=_positive("servo", servo, "track_pitch_m"),
        duration_s=duration,
        score_start_s=start,
        score_revolutions=revs,
        sectors_per_revolution=sectors,
        rotational_vibration=RotationalVibration(**rv_vals),
        fan_modes=tuple(fan_modes),
        fan_seeds=tuple(fan_seeds),
        run_out_m=sectors_raw.astype(float) * scale,
        cases=tuple(cases),
        source=source,
    )
