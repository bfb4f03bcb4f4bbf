"""A sensor-chain term as a plug-in (issue 17): a toy term defined here alone.

The toy is a first-order roll-off of each accelerometer at ``corner_hz``, the Tustin
discretisation of ``1 / (1 + s / w_c)`` at the servo rate, acting on the sensed reading
(stage ``"input"``). Registered at run time, it is set through a configuration, runs in
``simulate`` and in the batched engine (equal bit for bit), is refused out of range
naming its field, appears in ``config --dump``, is seen by the sampled analytic
model, and its effect matches independent references: scipy's bilinear map of the
continuous roll-off on the raw reading of a run, and the closed form
``|H(e^{jwT})| = 1 / sqrt(1 + (W / w_c)^2)``, ``W = (2/T) tan(wT/2)`` (the Tustin map
of ``s`` on the unit circle), of a sine through the channel.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from adcs_mj import sensor_terms
from adcs_mj.analytic.discrete import _sensor_chain_ss
from adcs_mj.cli import main
from adcs_mj.config import (
    config_from_dict,
    config_to_dict,
    default_config,
    load_config,
    with_overrides,
)
from adcs_mj.errors import ConfigError
from adcs_mj.field_ranges import markdown
from adcs_mj.physics.sensors import AccelerometerChannel
from adcs_mj.scale.batch import BatchSimulator, World
from adcs_mj.sensor_terms import SensorTerm, TermField, register_term, unregister_term
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

CFG = default_config()
T = CFG.servo.sample_period_s
F_VIB = 500.0   # Hz, the vibration
F_C = 400.0     # Hz, the roll-off's corner
DUR = 0.03


class _FirstOrder:
    """One accelerometer's ``y = (b0 + b1 z^-1) / (1 + a1 z^-1) x`` (direct form II T)."""

    def __init__(self, b0, b1, a1):
        self.b0, self.b1, self.a1, self.s = b0, b1, a1, 0.0

    def reset(self, x):
        self.s = x - self.b0 * x  # at rest on x: unity DC gain, y = x
        return x

    def __call__(self, x):
        y = self.s + self.b0 * x
        self.s = self.b1 * x - self.a1 * y
        return y


def _coefficients(corner_hz, period_s):
    """``b0, b1, a1`` of the Tustin roll-off (floats or one per world); 0 Hz: identity."""
    on = np.asarray(corner_hz) > 0
    c = 2.0 / (2.0 * np.pi * np.where(on, corner_hz, 1.0) * period_s)
    b0, a1 = np.where(on, 1.0 / (1.0 + c), 1.0), np.where(on, (1.0 - c) / (1.0 + c), 0.0)
    b1 = np.where(on, b0, 0.0)
    if np.ndim(corner_hz) == 0:
        return float(b0), float(b1), float(a1)
    return b0, b1, a1


class RollOff(SensorTerm):
    name = "rolloff"
    stage = "input"
    fields = (TermField("corner_hz", 0.0, "Hz", 0.0, 1e6, doc="0 = no roll-off"),)

    def check(self, values, cfg):
        nyq = 0.5 * cfg.servo.sample_rate_hz
        if values["corner_hz"] >= nyq:
            raise ConfigError("sensor.rolloff.corner_hz", values["corner_hz"],
                              f"below the servo's Nyquist frequency {nyq:g} Hz")

    def build(self, values, period_s):
        return _FirstOrder(*_coefficients(values["corner_hz"], period_s))

    def discrete_tf(self, values, period_s):
        b0, b1, a1 = _coefficients(values["corner_hz"], period_s)
        return [b0, b1], [1.0, a1]


@pytest.fixture(autouse=True)
def rolloff():
    term = register_term(RollOff())
    yield term
    unregister_term("rolloff")


def _cfg(corner_hz=F_C, cfg=CFG):
    return with_overrides(cfg, {"sensor.rolloff.corner_hz": corner_hz})


def _scn():
    return scenarios.vibration("x", F_VIB, 0.5, duration_s=DUR)


def _closed_form(f_hz, fc_hz, period_s):
    """``|H(e^{j w T})|`` of the Tustin roll-off: ``|1 / (1 + j W / w_c)|``, W warped."""
    warped = (2.0 / period_s) * np.tan(np.pi * f_hz * period_s)
    return 1.0 / np.hypot(1.0, warped / (2.0 * np.pi * fc_hz))


def _amplitude(t, x, f_hz):
    """Least-squares amplitude of ``x`` at ``f_hz`` (with an offset), on the later half."""
    keep = t >= t[-1] / 2
    w = 2.0 * np.pi * f_hz * t[keep]
    basis = np.column_stack([np.sin(w), np.cos(w), np.ones_like(w)])
    coef = np.linalg.lstsq(basis, x[keep], rcond=None)[0]
    return float(np.hypot(coef[0], coef[1]))


def test_set_by_toml_table_or_dotted_name_and_round_trips(tmp_path):
    cfg = _cfg()
    assert sensor_terms.term_values(cfg, "rolloff") == {"corner_hz": F_C}
    assert config_from_dict({"sensor": {"rolloff": {"corner_hz": F_C}}}) == cfg
    assert config_to_dict(cfg)["sensor"]["rolloff"] == {"corner_hz": F_C}
    assert config_from_dict(config_to_dict(cfg)) == cfg
    path = tmp_path / "drive.toml"
    path.write_text(f"[sensor.rolloff]\ncorner_hz = {F_C}\n")
    assert load_config(path) == cfg
    assert load_config(None, {"sensor.rolloff.corner_hz": F_C}) == cfg
    # a drive that does not set it carries nothing: its record is as before the term
    assert "rolloff" not in config_to_dict(CFG)["sensor"] and CFG.sensor_terms == ()


@pytest.mark.parametrize("value, allowed", [(-1.0, r"\[0, 1e\+06\]"), ("fast", r"\[0, 1e"),
                                            (1e4, "Nyquist frequency 10000 Hz")])
def test_refused_in_one_line_naming_its_field(value, allowed):
    with pytest.raises(ConfigError, match=allowed) as err:
        _cfg(value)
    msg = str(err.value)
    assert "sensor.rolloff.corner_hz" in msg and "\n" not in msg


def test_unknown_field_and_unregistered_term_are_refused():
    with pytest.raises(ConfigError, match=r"sensor.rolloff.corner.*one of \['corner_hz'\]"):
        config_from_dict({"sensor": {"rolloff": {"corner": 1.0}}})
    unregister_term("rolloff")
    with pytest.raises(ConfigError, match="sensor.rolloff"):
        config_from_dict({"sensor": {"rolloff": {"corner_hz": F_C}}})
    register_term(RollOff())


def test_refused_with_the_analog_path_which_has_no_sampled_channel():
    with pytest.raises(ConfigError, match="sensor.rolloff .*absent with adcs.path = 'analog'"):
        with_overrides(CFG, {"adcs.path": "analog", "sensor.rolloff.corner_hz": F_C})


def test_a_name_of_sensor_cannot_be_taken():
    class Shadow(RollOff):
        name = "filter"

    with pytest.raises(ValueError, match="'filter'.*taken"):
        register_term(Shadow())


def test_in_config_dump_and_the_ranges_page(tmp_path, capsys):
    path = tmp_path / "drive.toml"
    path.write_text(f"[sensor.rolloff]\ncorner_hz = {F_C}\n")
    assert main(["config", "--dump", "--config", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"[sensor.rolloff]\ncorner_hz = {F_C}" in out
    dumped = tmp_path / "dumped.toml"
    dumped.write_text(out)
    assert load_config(dumped) == _cfg()
    assert "| `sensor.rolloff.corner_hz` | a finite number in [0, 1e+06] Hz" in markdown()


def test_channel_passthrough_only_without_it():
    assert AccelerometerChannel(CFG).passthrough
    assert not AccelerometerChannel(_cfg()).passthrough
    assert AccelerometerChannel(_cfg(0.0)).passthrough is False  # set: composed (identity)


def test_the_reading_is_the_raw_one_through_the_continuous_roll_off_bilinear():
    """ADCS off (L = 0): the motion is the same with and without the term, and the
    reading is the raw one through scipy's bilinear map of ``1 / (1 + s / w_c)``,
    started at rest on the first reading."""
    from scipy.signal import bilinear, lfilter, lfilter_zi

    on = Simulator(_cfg(), _scn(), gain=0.0).run()
    off = Simulator(CFG, _scn(), gain=0.0).run()
    assert_array_equal(on.signals["hda_x_m"], off.signals["hda_x_m"])  # same motion
    wc = 2.0 * np.pi * F_C
    b, a = bilinear([1.0], [1.0 / wc, 1.0], fs=1.0 / T)
    for k in ("accel_a_m_s2", "accel_b_m_s2"):
        raw = off.signals[k]
        want = lfilter(b, a, raw, zi=lfilter_zi(b, a) * raw[0])[0]
        assert_allclose(on.signals[k], want, rtol=1e-9, atol=1e-9 * np.abs(raw).max(),
                        err_msg=k)
        assert not np.allclose(on.signals[k], raw, rtol=1e-2)  # a real effect


def test_its_amplitude_at_a_frequency_is_the_closed_form():
    """A pure sine through the channel: amplitude |H(e^{jwT})| of the Tustin map."""
    chan = AccelerometerChannel(_cfg())
    chan.reset(0.0, 0.0)
    k = np.arange(4000)
    x = np.sin(2.0 * np.pi * F_VIB * k * T)
    got = []
    for xk in x:
        chan.push(xk, -xk)
        got.append(chan.measure())
    got = np.array(got)
    t = k * T
    for j, sign in ((0, 1.0), (1, -1.0)):
        amp = _amplitude(t, sign * got[:, j], F_VIB)
        assert_allclose(amp, _closed_form(F_VIB, F_C, T), rtol=1e-6)
    assert _closed_form(F_VIB, F_C, T) < 0.65  # a real effect, not the identity


def test_simulate_and_batched_engine_equal_bit_for_bit():
    worlds = [World(_cfg(), _scn(), "opt", "none", 0), World(CFG, _scn(), "opt", "lp400", 0),
              World(_cfg(250.0), _scn(), 1e-4, "none", 0)]
    out = BatchSimulator(worlds, threads=1).run()
    for w, res in zip(worlds, out.results, strict=True):
        ref = Simulator(w.cfg, w.scenario, gain=w.gain, filter=w.filter).run()
        for k in ("pes_tracks", "accel_a_m_s2", "accel_b_m_s2", "current_a"):
            assert_array_equal(res.signals[k], ref.signals[k], err_msg=k)
    # and the term acts in the loop: not the run without it
    plain = Simulator(CFG, _scn(), gain="opt").run()
    assert not np.array_equal(out.results[0].signals["pes_tracks"],
                              plain.signals["pes_tracks"])


def test_the_sampled_analytic_model_sees_its_transfer():
    A, B, C, D = _sensor_chain_ss(_cfg())
    z = np.exp(2j * np.pi * F_VIB * T)
    h = (C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B) + D)[0, 0]
    assert_allclose(abs(h), _closed_form(F_VIB, F_C, T), rtol=1e-12)
    assert _sensor_chain_ss(CFG)[0].shape == (0, 0)  # without it: the identity as before
