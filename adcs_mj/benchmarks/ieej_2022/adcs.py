"""ADCS on the benchmark drive: the base's angular acceleration fed forward to the VCM.

The benchmark's rotational vibration d_f is a signal at the VCM input. Physically it is
the drive's base turning in its chassis with an angular acceleration alpha: a balanced
arm on a frictionless pivot stays still in inertial space, so the head moves relative
to the tracks by -R alpha (R: the arm's effective length from pivot to head,
``ARM_LENGTH_M``), and the rigid-body plant y'' = Kp (u + d_f) makes that

    alpha = -Kp d_f / R.

Feeding alpha forward through the gain L = R / Kp (VCM input per rad/s^2: the
analogue of the source's L_opt, the gain that cancels the rigid-body response) adds
u_ff = L alpha to the VCM input; it passes through the same resonances as the RV.

- ``ideal``: the true alpha at each servo sample, held for the period; the residual
  is the hold (d_f moves within the period) and nothing else.
- ``accelerometer``: the pair at +-s/2 from the base's rotation axis, tangential
  readings +-(s/2) alpha, through the accelerometer chain of
  :class:`adcs_mj.physics.sensors.AccelerometerChannel` with the sheet of
  ``docs/sensors.md`` (:data:`SENSOR_SHEET`) at the benchmark's servo rate; alpha is
  their difference over s.

R and s cancel from the ideal path; they set the accelerations the sensors see
(noise, range and converter act on m/s^2).
"""

from __future__ import annotations

import numpy as np

from adcs_mj.errors import OptionError

__all__ = ["ARM_LENGTH_M", "SENSOR_SHEET", "base_acceleration", "adcs_gain", "feedforward",
           "sensor_config", "sensor_from_file"]

#: Effective arm length, pivot to head, m (a 3.5-inch drive's arm).
ARM_LENGTH_M = 0.046

#: The accelerometer sheet of docs/sensors.md (the source's piezoelectric pair).
SENSOR_SHEET = {
    "sensor.gain_error_a": 0.025,
    "sensor.gain_error_b": -0.025,
    "sensor.transverse_sensitivity": 0.05,
    "sensor.discharge_time_s": 0.1,
    "sensor.resonance_hz": 120e3,
    "sensor.resonance_damping_ratio": 0.025,
    "sensor.noise_density_g_rthz": 2e-4,
    "sensor.range_g": 1000.0,
    "sensor.adc_bits": 16,
    "sensor.adc_range_g": 1000.0,
}


def _kp(drive) -> float:
    return drive.actuator_modes[0].residue


def base_acceleration(drive, rv: np.ndarray) -> np.ndarray:
    """alpha = -Kp d_f / R, rad/s^2, of the RV sequence ``rv`` (VCM input units)."""
    return -_kp(drive) * np.asarray(rv) / ARM_LENGTH_M


def adcs_gain(drive) -> float:
    """L = R / Kp, VCM input per rad/s^2: cancels the rigid-body response to alpha."""
    return ARM_LENGTH_M / _kp(drive)


def sensor_config(drive, overrides: dict | None = None):
    """A DriveConfig carrying the accelerometer sheet at the benchmark's servo rate."""
    from adcs_mj.config import default_config, with_overrides

    sheet = dict(SENSOR_SHEET if overrides is None else overrides)
    sheet["servo.sample_rate_hz"] = drive.sample_rate_hz
    sheet["simulation.timestep_s"] = drive.fast_period_s  # a whole fraction of Ts
    return with_overrides(default_config(), sheet)


def sensor_from_file(drive, path):
    """The ``[sensor]`` table of a drive file (``adcs-mj`` TOML) at the benchmark's rates.

    Only the file's accelerometer chain is used; its servo and physics step are the
    benchmark's. A bad field is the thesis loader's one-line ConfigError.
    """
    from adcs_mj.config import config_to_dict, load_config
    from adcs_mj.errors import OptionError
    from adcs_mj.infile import load_toml

    # checked as --sensor-config's file first, so a bad file names the option it came from
    if "sensor" not in load_toml(path, "--sensor-config"):
        raise OptionError("sensor_file", str(path), "a drive file with a [sensor] table "
                          "(the accelerometer chain to use; without one the pair is ideal: "
                          "--adcs ideal)")
    table = config_to_dict(load_config(path))["sensor"]
    table.pop("filter", None)  # the benchmark's ADCS path has no analog filter
    if table.get("faults"):  # a score is of healthy sensors, comparable with the paper's
        raise OptionError("sensor_file", str(path), "a [sensor] without "
                          "[[sensor.faults]] (the benchmark scores healthy sensors; faults "
                          "run in simulate and sweep, docs/faults.md)")
    return sensor_config(drive, {f"sensor.{k}": v for k, v in table.items()})


def feedforward(drive, dist, adcs: str, sensor=None, seed: int = 0) -> np.ndarray:
    """The ADCS input held at the VCM input, one value per servo sample.

    Parameters
    ----------
    drive : BenchmarkDrive
    dist : Disturbances
    adcs : {"ideal", "accelerometer"}
    sensor : DriveConfig, optional
        The accelerometer chain (default: :func:`sensor_config`, the sheet).
    seed : int
        The sensors' noise seed.
    """
    alpha = base_acceleration(drive, dist.rv[::drive.plant_substeps])
    if adcs == "ideal":
        return adcs_gain(drive) * alpha
    if adcs != "accelerometer":
        raise OptionError("adcs", adcs, "one of ['off', 'ideal', 'accelerometer']")
    from adcs_mj.physics.sensors import AccelerometerChannel, angular_acceleration

    cfg = sensor_config(drive) if sensor is None else sensor
    s = cfg.sensor.separation_m
    chan = AccelerometerChannel(cfg, seed)
    a_true = 0.5 * s * alpha
    # tangential to the rotation; perpendicular: the centripetal term, negligible here
    chan.reset(float(a_true[0]), float(-a_true[0]), 0.0, 0.0)
    out = np.empty(len(alpha))
    for k, a in enumerate(a_true.tolist()):
        if k:
            chan.push(a, -a, 0.0, 0.0)
        ma, mb = chan.measure()
        out[k] = angular_acceleration(ma, mb, s)
    return adcs_gain(drive) * out
