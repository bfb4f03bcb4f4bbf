"""The pair's angular reading and its separation each have one definition: the
configuration's ``sensor.separation_m`` and :func:`adcs_mj.accel_pair.angular_acceleration`."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from adcs_mj.accel_pair import angular_acceleration
from adcs_mj.config import default_config, with_overrides
from adcs_mj.controllers import AdcsPath
from adcs_mj.physics.plant import DrivePlant
from adcs_mj.physics.sensors import angular_acceleration as from_sensors

CFG = default_config()
RNG = np.random.default_rng(7)
A, B = RNG.normal(0.0, 3.0, 64), RNG.normal(0.0, 3.0, 64)


def test_a_known_rotation():
    # 2 rad/s^2 about +z: the tangential readings at +-s/2 are +-s (two-sided), s = 5 cm
    assert angular_acceleration(0.05, -0.05, 0.05) == 2.0
    assert from_sensors is angular_acceleration  # re-exported, not a second definition


@pytest.mark.parametrize("decoupled", [False, True])
def test_the_paths_hot_inline_equals_the_definition(decoupled):
    cfg = with_overrides(CFG, {"adcs.path": "decoupled" if decoupled else "digital"})
    path = AdcsPath(cfg, gain=3e-4, filter="none")
    path.reset(n_worlds=len(A))
    want = path.scaled_gain * angular_acceleration(A, B, cfg.sensor.separation_m)
    got = path.free(A, B) if decoupled else path.voltage(A, B)
    assert_array_equal(got, want)  # the decoupled one adds c i_(k-1) = 0 at the start
    path.reset()
    for a, b, w in zip(A[:5], B[:5], want[:5], strict=True):
        assert (path.free(a, b) if decoupled else path.voltage(a, b)) == w
        if decoupled:
            path.commit(0.0)


@pytest.mark.parametrize("sep", [0.05, 0.06, 0.1 / 3])
def test_the_plant_takes_the_configurations_separation(sep):
    # the model's sites are that far apart up to rounding (0.06 and 0.1/3 differ by an ulp)
    plant = DrivePlant(with_overrides(CFG, {"sensor.separation_m": sep}))
    assert plant.separation_m == sep
    m = plant.model
    ids = [m.site(n).id for n in ("accel_a", "accel_b")]
    geometric = float(np.linalg.norm(m.site_pos[ids[0]] - m.site_pos[ids[1]]))
    assert geometric == pytest.approx(sep, rel=1e-12)
    sd = plant.data.sensordata
    assert plant.hda_angular_accel_sensed() == angular_acceleration(
        sd[plant.accel_a_adr], sd[plant.accel_b_adr], sep)
