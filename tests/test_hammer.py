"""Finite-contact hammer taps on the HDA: the held half-sine, the impulse MuJoCo applies,
MuJoCo against the sampled analytic loop, what the ADCS does with a tap it can see, and
bad contact times.

References: the half-sine's closed-form integral and ``scipy.integrate.quad``;
conservation of the drive's total linear momentum (the mounts and the VCM are internal
forces); :func:`adcs_mj.studies.references.hda_impulse_analytic` (the sampled analytic loop,
``adcs_mj.analytic.simulate_sampled_loop`` on the internal-force inputs).
"""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np
import pytest
from scipy.integrate import quad

from adcs_mj.cli import main
from adcs_mj.config import default_config, with_overrides
from adcs_mj.errors import ScenarioError
from adcs_mj.physics.plant import hammer_direction
from adcs_mj.scale.spec import build_scenario
from adcs_mj.simulation import scenarios as S
from adcs_mj.simulation.engine import _hammer_forces as hammer_forces
from adcs_mj.simulation.engine import _ideal_impulses as impulse_schedule
from adcs_mj.simulation.simulator import Simulator
from adcs_mj.studies.references import hda_impulse_analytic

CFG = default_config()
T = CFG.servo.sample_period_s
DUR = 0.05


def _k0(scn):
    return int(math.ceil(scn.impulses[0].time_s / T - 1e-9))


# ---------------------------------------------------------------- the held pulse
@pytest.mark.parametrize("rate_hz", [20000.0, 10000.0])
@pytest.mark.parametrize("contact_ms", [0.2, 0.23, 0.5, 1.0, 1.37])
def test_pulse_samples_are_period_means_of_the_half_sine(contact_ms, rate_hz):
    period, tc, j = 1.0 / rate_hz, contact_ms * 1e-3, 2.5e-4
    f = S.half_sine_pulse_samples(j, tc, period)
    assert len(f) == math.ceil(tc / period - 1e-9)
    assert math.fsum(f) * period == pytest.approx(j, rel=1e-12, abs=0.0), "impulse as applied"
    # the continuous pulse of impulse j: (pi j / 2 Tc) sin(pi t / Tc); mean over each period
    peak = math.pi * j / (2.0 * tc)
    ref = [quad(lambda t: peak * math.sin(math.pi * t / tc), k * period,
                min((k + 1) * period, tc), epsabs=0.0, epsrel=1e-13)[0] / period
           for k in range(len(f))]
    np.testing.assert_allclose(f, ref, rtol=1e-10, err_msg="period means of the half-sine")
    if abs(tc / period - round(tc / period)) < 1e-9:
        np.testing.assert_allclose(f, f[::-1], rtol=1e-12, err_msg="whole periods: symmetric")


@pytest.mark.parametrize("axis, at", [("theta", (0.0, 0.0)), ("x", (0.03, -0.02)),
                                      ("y", (-0.05, 0.04))])
def test_the_hammer_motors_apply_exactly_the_impulse(axis, at):
    j = 1e-3
    scn = S.impulse(axis, j, at_m=at, contact_ms=0.5, duration_s=DUR)
    n = round(DUR / T)
    f = hammer_forces(CFG, scn, n)
    assert impulse_schedule(CFG, scn, n) == {}, "a finite contact is no velocity jump"
    nz = np.flatnonzero(np.any(f != 0.0, axis=1))
    k0 = _k0(scn)
    np.testing.assert_array_equal(nz, np.arange(k0, k0 + 10), err_msg="0.5 ms = 10 periods")
    applied = np.array([math.fsum(c) for c in f.T]) * T
    np.testing.assert_allclose(applied, j * np.array(hammer_direction(axis, at)), rtol=1e-12,
                               atol=1e-12 * j, err_msg="sum(F_k) T = J along (fx, fy, tz)")


def test_only_a_finite_contact_builds_the_hammer_motors():
    """They cost ~5-10 % of a physics step; zero controls would change no number."""
    for contact_ms, nu in ((0.0, 1), (0.5, 4)):
        scn = S.impulse("theta", 1e-4, contact_ms=contact_ms, duration_s=DUR)
        assert Simulator(CFG, scn).plant.model.nu == nu, contact_ms


@pytest.mark.parametrize("axis, at", [("x", (0.03, -0.02)), ("y", (-0.05, 0.04))])
def test_total_momentum_gained_is_the_impulse(axis, at):
    """Mounted frame, not driven: only the hammer is external in the plane."""
    j = 2e-3
    scn = S.impulse(axis, j, at_m=at, contact_ms=0.5, duration_s=0.01, frame="mounted")
    sim = Simulator(CFG, scn, gain="opt")
    res = sim.run()
    m, d = sim.plant.model, sim.plant.data  # the state at the end of the run
    p = np.zeros(m.nv)
    mujoco.mj_mulM(m, d, p, d.qvel)
    # frame_x / frame_y carry the whole drive: their generalised momenta are the total's
    along, across = (0, 1) if axis == "x" else (1, 0)
    got = p[sim.plant.frame_dof_adr[along]], p[sim.plant.frame_dof_adr[across]]
    assert got[0] == pytest.approx(j, rel=1e-9), "total momentum along the tap"
    # the force follows the HDA's axes, which turn by the HDA's absolute angle
    turn = np.abs(res.signals["hda_theta_rad"] + res.signals["frame_theta_rad"]).max()
    assert abs(got[1]) <= j * turn, "across the tap: at most J sin(angle)"


# ---------------------------------------------------------------- MuJoCo vs analytic
TAPS = {
    "theta 0.5 ms": ("theta", 1e-4, (0.0, 0.0), 0.5),
    "x off-centre 0.5 ms": ("x", 1e-3, (0.05, 0.01), 0.5),
    "y off-centre 1 ms": ("y", 1e-3, (-0.03, 0.02), 1.0),
    "theta ideal": ("theta", 1e-4, (0.0, 0.0), 0.0),
    "x off-centre ideal": ("x", 1e-3, (0.05, 0.01), 0.0),
}


@pytest.fixture(scope="module")
def runs():
    """MuJoCo and the sampled analytic loop for every tap, at L = 0 and L_opt."""
    out = {}
    for name, (axis, j, at, c) in TAPS.items():
        scn = S.impulse(axis, j, at_m=at, contact_ms=c, duration_s=DUR)
        for gain in (0.0, CFG.l_opt):
            pes = Simulator(CFG, scn, gain=gain).run().signals["pes_tracks"]
            an = hda_impulse_analytic(CFG, gain, "none", j, _k0(scn), len(pes),
                                      contact_s=c * 1e-3, axis=axis, at_m=at)
            out[name, gain] = (pes, an)
    return out


def _peak(x):
    return float(np.max(np.abs(x)))


def _rms(x):
    return float(np.sqrt(np.mean(x ** 2)))


@pytest.mark.parametrize("gain", [0.0, CFG.l_opt], ids=["L0", "Lopt"])
@pytest.mark.parametrize("name", list(TAPS))
def test_mujoco_matches_the_sampled_analytic_loop(runs, name, gain):
    pes, an = runs[name, gain]
    assert _peak(an) > 0.0
    # measured: 2e-10 (theta) and 1e-6 (x, y: the force turns with the HDA, the linear
    # model's does not) relative; the brief's bound is 2 %
    for what, f in (("peak", _peak), ("rms", _rms)):
        assert f(pes) == pytest.approx(f(an), rel=1e-5), f"{name}, L = {gain:g}: {what}"
    np.testing.assert_allclose(pes, an, rtol=0, atol=1e-5 * _peak(an), err_msg=name)


def test_the_adcs_cancels_a_tap_it_can_see(runs):
    """Finite contact: the accelerometers see the force, the arm follows the HDA."""
    for name in ("theta 0.5 ms", "x off-centre 0.5 ms", "y off-centre 1 ms"):
        for what, f in (("peak", _peak), ("rms", _rms)):
            mj = f(runs[name, 0.0][0]) / f(runs[name, CFG.l_opt][0])
            an = f(runs[name, 0.0][1]) / f(runs[name, CFG.l_opt][1])
            assert mj == pytest.approx(an, rel=2e-5), f"{name} {what}: MuJoCo vs analytic"
            # the analytic loop predicts 8.9x (peak) and 11x (rms) for the 0.5 ms tap
            assert an > 8.0, f"{name} {what}: improvement {an:.3g}"
    # the ideal impulse: nothing seen while it acts, so no improvement at all
    for name in ("theta ideal", "x off-centre ideal"):
        an = _peak(runs[name, 0.0][1]) / _peak(runs[name, CFG.l_opt][1])
        assert an < 1.0, f"{name}: an unseen tap is not helped ({an:.3g})"


def test_a_longer_contact_is_seen_better():
    lopt = CFG.l_opt
    n = round(DUR / T)
    ratios = [_peak(hda_impulse_analytic(CFG, 0.0, "none", 1e-4, 40, n, contact_s=c))
              / _peak(hda_impulse_analytic(CFG, lopt, "none", 1e-4, 40, n, contact_s=c))
              for c in (0.1e-3, 0.2e-3, 0.5e-3, 1e-3)]
    assert all(b > a for a, b in zip(ratios, ratios[1:], strict=False)), ratios


# ---------------------------------------------------------------- defaults and bad values
def test_defaults_command_line_and_sweep_half_a_millisecond():
    assert S.HAMMER_CONTACT_MS == 0.5
    # one default: the Python API taps like the command line and sweeps
    assert S.impulse("theta", 1e-4).impulses[0].contact_s == pytest.approx(5e-4, rel=1e-15)
    scn = build_scenario("impulse", {}, CFG)
    assert scn.impulses[0].contact_s == pytest.approx(S.HAMMER_CONTACT_MS * 1e-3, rel=1e-15)
    assert scn.options["contact_ms"] == S.HAMMER_CONTACT_MS


@pytest.mark.parametrize("kwargs, match", [
    ({"contact_ms": -0.5}, r"^contact_ms = -0\.5 .*0 \(the ideal impulse\) or a contact time"),
    ({"contact_ms": math.nan}, r"^contact_ms = nan .*a finite number"),
    ({"contact_ms": math.inf}, r"^contact_ms = inf .*a finite number"),
    ({"contact_ms": "0.5"}, r"^contact_ms = '0\.5' .*a finite number"),
])
def test_bad_contact_in_the_scenario(kwargs, match):
    with pytest.raises(ScenarioError, match=match):
        S.impulse("theta", 1e-4, **kwargs)


@pytest.mark.parametrize("cfg, contact_ms, match", [
    (CFG, 0.05, r"contact_ms = 0\.05 .*at least 2 servo periods: >= 0\.1 ms at 20000 Hz"),
    (CFG, 0.0999, r"contact_ms = 0\.0999 .*>= 0\.1 ms"),
    (with_overrides(CFG, {"servo.sample_rate_hz": 10000.0, "simulation.timestep_s": 2e-5}),
     0.15, r"contact_ms = 0\.15 .*>= 0\.2 ms at 10000 Hz"),
    (CFG, 60.0, r"contact_ms = 60\.0 .*a contact that ends within the run"),
])
def test_bad_contact_fails_before_the_run(cfg, contact_ms, match):
    with pytest.raises(ScenarioError, match=match):
        Simulator(cfg, S.impulse("theta", 1e-4, contact_ms=contact_ms, duration_s=DUR))


def test_the_shortest_contact_is_two_periods():
    f = S.half_sine_pulse_samples(1e-4, 2 * T, T)
    np.testing.assert_allclose(f, [1e-4 / (2 * T)] * 2, rtol=1e-12)


@pytest.mark.parametrize("value, match", [
    ("-1", r"--contact-ms = -1\.0 is not allowed"),
    ("nan", r"--contact-ms = nan is not allowed"),
    ("0.05", r"--contact-ms = 0\.05 is not allowed: .*>= 0\.1 ms at 20000 Hz"),
    ("99", r"--contact-ms = 99\.0 is not allowed: .*ends within the run"),
    ("60", r"^adcs-mj simulate: error: --contact-ms = 60\.0 is not allowed: expected a "
           r"contact that ends within the run \(the tap at 0\.002 s, run length 0\.02 s\)$"),
    ("abc", r"argument --contact-ms: invalid float value: 'abc'"),
])
def test_cli_bad_contact_exits_2_with_one_line(value, match, capsys):
    argv = ["simulate", "impulse", "--axis", "x", "--amp", "1e-3", "--at", "0.05,0",
            "--contact-ms", value, "--duration", "0.02", "--quiet"]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own type errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert re.search(match, err), err


def test_cli_contact_reaches_the_run(capsys):
    base = ["simulate", "impulse", "--json", "--quiet", "--duration", "0.02"]
    assert main([*base, "--contact-ms", "0.3"]) == 0
    seen = capsys.readouterr().out
    assert main([*base, "--contact-ms", "0"]) == 0
    ideal = capsys.readouterr().out
    assert '"contact_ms": 0.3' in seen and '"contact_ms": 0.0' in ideal
    assert seen != ideal


def test_cli_sweep_rejects_a_contact_the_servo_cannot_resolve(tmp_path, capsys):
    code = main(["sweep", "--scenario", "impulse", "--grid", "contact_ms=0.5,0.05",
                 "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert re.search(r"--contact-ms = 0\.05 .*>= 0\.1 ms .*row 1", err), err
