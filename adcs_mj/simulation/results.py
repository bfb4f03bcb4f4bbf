"""Simulation results: the recorded signals, their metrics, and how they are saved.

Every saved file records the drive configuration, the scenario, the seed and the
package versions, and is written atomically (to a temporary name, then renamed), so
an interrupted save never leaves a half-written file.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import glob
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from adcs_mj.config import DriveConfig, config_to_dict
from adcs_mj.jsonio import to_jsonable
from adcs_mj.provenance import package_versions
from adcs_mj.simulation.scenarios import ARRIVAL_BAND_TRACKS, Scenario, steady_amplitude

__all__ = ["SimulationResult", "compute_metrics", "steady_amplitude", "atomic_write"]

# defined with the seek and the vibration metric, kept importable here
__all__ += ["ARRIVAL_BAND_TRACKS"]


def _scenario_metrics(scenario: Scenario) -> list:
    """The :class:`~adcs_mj.simulation.registry.Metric` s of the scenario's registered
    parts (``seek+vibration``: the seek's and the vibration's), in order; for a
    scenario built by hand under another name, every registered scenario's (each
    reports only what the scenario's data call for)."""
    from adcs_mj.simulation import registry

    known = registry.names()
    parts = scenario.name.split("+")
    defs = ([registry.get(p) for p in parts] if all(p in known for p in parts)
            else registry.all_defs())
    out = []
    for d in defs:
        out += [m for m in d.metrics if m not in out]
    return out


def compute_metrics(signals: dict[str, np.ndarray], scenario: Scenario) -> dict[str, Any]:
    """The metrics of a run: the common ones, then the scenario's own.

    Every run reports ``pes_peak_tracks`` and ``pes_rms_tracks`` (over the steady part
    when ``steady_from_s`` is set), ``hda_theta_peak_rad`` and ``current_peak_a``. Each
    scenario adds what its registry entry lists
    (:attr:`~adcs_mj.simulation.registry.ScenarioDef.metrics`): seeks ``arrival_ms``,
    ``settle_ms`` and ``pes_peak_after_arrival_tracks``; a vibration
    ``pes_amplitude_tracks``; the wind-up ``hda_theta_residual_peak_rad``.
    """
    t = signals["time_s"]
    pes = signals["pes_tracks"]
    if scenario.steady_from_s is not None:
        window = t >= scenario.steady_from_s
    else:
        window = np.ones_like(t, bool)
    out: dict[str, Any] = {
        "pes_peak_tracks": float(np.max(np.abs(pes[window]))),
        "pes_rms_tracks": float(np.sqrt(np.mean(pes[window] ** 2))),
        "hda_theta_peak_rad": float(np.max(np.abs(signals["hda_theta_rad"]))),
        "current_peak_a": float(np.max(np.abs(signals["current_a"]))),
    }
    for metric in _scenario_metrics(scenario):
        out.update(metric.fn(signals, scenario, window))
    return out


#: Signals that hold whole numbers (written as integers in a CSV).
INTEGER_SIGNALS = ("mode",)


def csv_sidecar(path: str | Path) -> Path:
    """The JSON sidecar of a run's CSV: ``run.csv`` -> ``run.csv.json`` (not ``run.json``,
    which a ``--render run.mp4`` beside it writes)."""
    p = Path(path)
    return p.with_name(p.name + ".json")


def remove_stale_partials(path: str | Path) -> list[Path]:
    """Remove the hidden partial files of earlier writers of ``path`` that no longer run.

    :func:`atomic_write` writes ``path`` as ``.STEM.PID.XXXXXXXX.SUFFIX`` beside it and
    renames it; a writer killed by SIGKILL (which cannot be caught) leaves that file.
    One whose ``PID`` is not a running process is removed; a running writer's is kept.

    Returns
    -------
    list of Path
        The files removed.
    """
    path = Path(path)
    removed = []
    try:
        candidates = list(path.parent.glob(f".{glob.escape(path.stem)}.*{path.suffix}"))
    except OSError:
        return removed
    for p in candidates:
        pid = p.name[len(path.stem) + 2:].split(".", 1)[0]
        if not pid.isdigit() or _running(int(pid)) or not p.is_file():
            continue
        with contextlib.suppress(OSError):
            p.unlink()
            removed.append(p)
    return removed


def _running(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True  # someone else's process (or not a pid): keep its file
    return True


def atomic_write(path: str | Path, write) -> Path:
    """Call ``write(tmp_path)`` and rename the result to ``path`` only if it succeeded."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_partials(path)
    # the writer's pid in the name: a later run can tell a killed writer's leftover
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.{os.getpid()}.", suffix=path.suffix,
                               dir=path.parent)
    os.close(fd)
    # mkstemp makes the file private (0600); give it the permissions a plain open() would
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _scenario_record(scenario: Scenario) -> dict[str, Any]:
    def plain(obj):
        if dataclasses.is_dataclass(obj):
            fields = dataclasses.asdict(obj)
            return {"type": type(obj).__name__, **{k: plain(v) for k, v in fields.items()}}
        if isinstance(obj, (list, tuple)):
            return [plain(v) for v in obj]
        if isinstance(obj, dict):
            return {k: plain(v) for k, v in obj.items()}
        return obj

    rec = {f.name: plain(getattr(scenario, f.name)) for f in dataclasses.fields(scenario)}
    rec["frame_motion"] = [
        {"type": type(m).__name__, **dataclasses.asdict(m)} for m in scenario.frame_motion]
    rec["impulses"] = [dataclasses.asdict(i) for i in scenario.impulses]
    rec["open_loop"] = dataclasses.asdict(scenario.open_loop) if scenario.open_loop else None
    return rec


@dataclass(frozen=True)
class SimulationResult:
    """One simulated run.

    Attributes
    ----------
    config : DriveConfig
        The drive that was simulated.
    scenario : Scenario
        What it was subjected to.
    gain : float
        ADCS gain L that was used (V/V).
    filter : str
        ADCS sensor filter name.
    seed : int
        Seed of every random stream (sensor noise).
    signals : dict of ndarray
        Sampled at the servo instants ``time_s`` (s): ``pes_tracks``, ``current_a``,
        ``mode`` (0 seek, 1 detent, -1 open loop), ``hda_x_m``, ``hda_y_m``,
        ``hda_theta_rad`` (HDA relative to the frame), ``frame_x_m``, ``frame_y_m``,
        ``frame_theta_rad``, ``arm_angle_rad`` (arm relative to the HDA),
        ``accel_a_m_s2``, ``accel_b_m_s2`` (the accelerometers as the servo saw them),
        ``hda_theta_dd_sensed_rad_s2``, ``frame_accel_sensed`` (n x 3: m/s^2, m/s^2,
        rad/s^2, the frame's actual acceleration), ``frame_accel_cmd`` (n x 3), ``qpos``
        (n x nq, MuJoCo's full position, for replay), ``ctl_<name>`` for every
        attribute the controller lists in its ``telemetry``, and with
        ``adcs.path = "analog"`` ``coil_current_a`` (the amplifier's coil current, A;
        ``current_a`` is then the servo's command).
    metrics : dict
        See :func:`compute_metrics` (scalars: what the JSON record carries).
    arrays : dict of ndarray
        Array-valued results of the metrics (a random run's PES spectrum
        ``pes_psd_freq_hz``, ``pes_psd_tracks2_per_hz``), saved in the ``.npz``.
    wall_time_s : float
        Wall-clock time of the run, s (not part of any saved comparison).
    """

    config: DriveConfig
    scenario: Scenario
    gain: float
    filter: str
    seed: int
    signals: dict[str, np.ndarray]
    metrics: dict[str, Any]
    wall_time_s: float = 0.0
    controller_name: str = "DriveServo"
    arrays: dict = dataclasses.field(default_factory=dict)

    @property
    def sample_rate_hz(self) -> float:
        """Servo sample rate of the run, Hz."""
        return self.config.servo.sample_rate_hz

    def record(self) -> dict[str, Any]:
        """JSON-able description: scenario, gain, filter, seed, metrics, configuration, versions."""
        return {
            "scenario": self.scenario.name,
            "gain": self.gain,
            "filter": self.filter,
            "controller": ("open-loop current" if self.scenario.open_loop is not None
                           else self.controller_name),
            "sample_rate_hz": self.sample_rate_hz,
            "timestep_s": self.config.simulation.timestep_s,
            "duration_s": self.scenario.duration_s,
            "seed": self.seed,
            **self.metrics,
            "scenario_options": self.scenario.options,
            "scenario_record": _scenario_record(self.scenario),
            "config": config_to_dict(self.config),
            "versions": package_versions(),
        }

    def save_npz(self, path: str | Path) -> Path:
        """Save signals plus a JSON record (configuration, seed, versions) to ``.npz``."""
        meta = json.dumps(to_jsonable(self.record()))

        def write(tmp):
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, metadata=np.array(meta), **self.signals,
                                    **self.arrays)

        return atomic_write(path, write)

    def save_csv(self, path: str | Path) -> Path:
        """Save the signals as a plain CSV and the JSON record in a sidecar beside it.

        The CSV is one header row of column names and one row per servo sample, so
        ``pandas.read_csv(path)`` (or :mod:`csv`) reads it as it is; integer signals
        (:data:`INTEGER_SIGNALS`, e.g. the servo ``mode``) are written as integers,
        floats in their shortest exact form. The record (configuration, seed, versions,
        metrics) and the columns' names go in ``PATH.json`` (:func:`csv_sidecar`),
        as the ``.npz`` holds them inside.
        """
        cols, names = [], []
        for key, val in self.signals.items():
            arr = np.asarray(val)
            if arr.ndim == 1:
                cols.append(arr)
                names.append(key)
            else:
                for j in range(arr.shape[1]):
                    cols.append(arr[:, j])
                    names.append(f"{key}_{('x', 'y', 'theta')[j] if arr.shape[1] == 3 else j}")
        whole = [np.issubdtype(c.dtype, np.integer) or np.issubdtype(c.dtype, np.bool_)
                 or n in INTEGER_SIGNALS for c, n in zip(cols, names, strict=True)]
        meta = dict(to_jsonable(self.record()), csv={
            "file": Path(path).name, "columns": names,
            "integer_columns": [n for n, w in zip(names, whole, strict=True) if w]})

        def write(tmp):
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(names)
                for i in range(len(cols[0]) if cols else 0):
                    w.writerow([str(int(c[i])) if wh else repr(float(c[i]))
                                for c, wh in zip(cols, whole, strict=True)])

        sidecar = csv_sidecar(path)
        atomic_write(sidecar, lambda tmp: Path(tmp).write_text(json.dumps(meta, indent=1)))
        return atomic_write(path, write)


