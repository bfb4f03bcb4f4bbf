"""``adcs-mj identify``: mount fits from shaker FRFs, FITTED.toml, bad inputs (issue 19)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from adcs_mj.cli import main
from adcs_mj.config import DriveConfig, load_config, with_overrides
from adcs_mj.errors import ConfigError, OptionError
from adcs_mj.identify import identify_mounts
from adcs_mj.identify.drive_file import fitted_toml
from adcs_mj.identify.measurements import SHAKER_OUTPUTS, MeasuredFRF, read_frf_csv
from adcs_mj.identify.mounts import MOUNT_FIELDS, model_response

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: A drive unlike the thesis drive (35 Hz / 0.20, 75 Hz / 0.225, c 0.05 / 0.035,
#: CoM (-5, +5) mm): every mount field moved.
TRUE = {"translation_freq_hz": 42.0, "translation_damping_ratio": 0.15,
        "rotation_freq_hz": 90.0, "rotation_damping_ratio": 0.18,
        "stiffness_coupling": 0.08, "damping_coupling": 0.02,
        "com_x_m": -3.0e-3, "com_y_m": 7.0e-3}
#: The issue's tolerances: (kind, absolute or relative, bound).
TOL = {"translation_freq_hz": ("rel", 0.005), "rotation_freq_hz": ("rel", 0.005),
       "translation_damping_ratio": ("rel", 0.03), "rotation_damping_ratio": ("rel", 0.03),
       "stiffness_coupling": ("abs", 0.003), "damping_coupling": ("abs", 0.003),
       "com_x_m": ("abs", 1e-4), "com_y_m": ("abs", 1e-4)}


def true_drive() -> DriveConfig:
    return with_overrides(DriveConfig(), {f"hda.{k}": v for k, v in TRUE.items()})


def noisy_frf(axis: str, freqs, rng, noise=0.01, outputs=SHAKER_OUTPUTS) -> MeasuredFRF:
    """The true drive's response with complex Gaussian noise of ``noise`` relative rms."""
    m0 = MeasuredFRF(axis, np.asarray(freqs, float), tuple(outputs),
                     np.zeros((len(freqs), len(outputs)), complex))
    H = model_response(true_drive(), m0)
    e = (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2)
    return MeasuredFRF(axis, m0.freqs_hz, m0.outputs, H * (1 + noise * e))


def write_csv(path, m: MeasuredFRF, form="re") -> None:
    cols, names = [m.freqs_hz], ["freq_hz"]
    for j, o in enumerate(m.outputs):
        h = m.response[:, j]
        if form == "re":
            cols += [h.real, h.imag]
            names += [f"{o}_re", f"{o}_im"]
        else:
            cols += [20 * np.log10(np.abs(h)), np.degrees(np.angle(h))]
            names += [f"{o}_mag_db", f"{o}_phase_deg"]
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=",".join(names),
               comments="", fmt="%.17g")


def check_tolerances(fitted, std, factor=1.0, sigmas=4.0):
    for k, (kind, bound) in TOL.items():
        err = fitted[k] - TRUE[k]
        size = abs(err) / abs(TRUE[k]) if kind == "rel" else abs(err)
        assert size <= factor * bound, f"{k}: fitted {fitted[k]:.6g}, true {TRUE[k]:.6g}"
        if sigmas is not None:
            assert abs(err) <= sigmas * std[k], f"{k}: error {err:.3g} > {sigmas} std {std[k]:.3g}"


@pytest.fixture(scope="module")
def two_axis_fit():
    rng = np.random.default_rng(19)
    f = np.geomspace(5.0, 300.0, 400)
    meas = [noisy_frf("x", f, rng), noisy_frf("y", f, rng)]
    return meas, identify_mounts(meas, DriveConfig())


def test_round_trip_from_the_analytic_model(two_axis_fit):
    """1 % complex noise, 400 points 5-300 Hz: the issue's tolerances, each within 4 std."""
    meas, (fit, rec) = two_axis_fit
    check_tolerances(rec["fitted"], rec["std"])
    # the residual is the noise: nrmse near its 1 % rms, on every output
    for axis in ("x", "y"):
        for o in SHAKER_OUTPUTS:
            assert 0.007 < rec["nrmse"][axis][o] < 0.013
    assert rec["points_used"] == 2 * 400 * 3
    assert {"fitted", "std", "nrmse", "method", "points_used"} <= set(rec)
    assert "coherence_min" not in rec  # no time records


def test_standard_errors_scale_with_the_noise():
    """Ten times the noise, ten times the standard errors (the residual variance)."""
    f = np.geomspace(5.0, 300.0, 120)
    stds = []
    for noise in (0.002, 0.02):
        rng = np.random.default_rng(3)
        meas = [noisy_frf("x", f, rng, noise), noisy_frf("y", f, rng, noise)]
        stds.append(identify_mounts(meas, DriveConfig())[1]["std"])
    for k in MOUNT_FIELDS:
        assert stds[1][k] / stds[0][k] == pytest.approx(10.0, rel=0.25), k


def test_mag_phase_columns_read_as_re_im(tmp_path):
    rng = np.random.default_rng(0)
    m = noisy_frf("x", np.geomspace(5, 300, 30), rng, outputs=("hda_x_dd", "hda_theta_dd"))
    write_csv(tmp_path / "a.csv", m, "re")
    write_csv(tmp_path / "b.csv", m, "db")
    a, b = read_frf_csv(tmp_path / "a.csv", "x"), read_frf_csv(tmp_path / "b.csv", "x")
    assert a.outputs == b.outputs == ("hda_x_dd", "hda_theta_dd")
    np.testing.assert_allclose(b.response, a.response, rtol=1e-12)
    np.testing.assert_array_equal(a.freqs_hz, m.freqs_hz)


def test_cli_writes_a_drive_file_every_command_reads(tmp_path, capsys):
    """Two outputs of one axis on 150 points: FITTED.toml keeps the base's comments and
    other sections, holds the fitted values, and loads."""
    rng = np.random.default_rng(5)
    f = np.geomspace(5.0, 300.0, 150)
    write_csv(tmp_path / "x.csv", noisy_frf("x", f, rng, outputs=("hda_x_dd", "hda_theta_dd")))
    write_csv(tmp_path / "y.csv", noisy_frf("y", f, rng, outputs=("hda_y_dd", "hda_theta_dd")))
    out = tmp_path / "fit" / "FITTED.toml"
    rc = main(["identify", "--quiet", "--json", "--shaker", f"x={tmp_path / 'x.csv'}",
               "--shaker", f"y={tmp_path / 'y.csv'}", "--out", str(out),
               "--plot", str(tmp_path / "fit.png")])
    rec = json.loads(capsys.readouterr().out)
    assert rc == 0
    check_tolerances(rec["fitted"], rec["std"], factor=2.0)
    assert set(rec["nrmse"]) == {"x", "y"} and set(rec["nrmse"]["x"]) == {"hda_x_dd",
                                                                         "hda_theta_dd"}
    assert rec["points_used"] == 2 * 150 * 2
    assert len(rec["inputs"][0]["sha256"]) == 64 and rec["versions"]["numpy"]
    text = out.read_text()
    assert "# head/disk assembly on its shock mounts" in text  # the base file's comments
    assert "[servo]" in text and "detent_lead_num" in text
    cfg = load_config(out)
    for k in MOUNT_FIELDS:
        assert getattr(cfg.hda, k) == rec["fitted"][k]
    assert cfg.hda.mass_kg == DriveConfig().hda.mass_kg  # weighed, not fitted
    assert cfg.servo == load_config(None).servo
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fitted_toml_adds_an_hda_table_and_missing_fields():
    values = dict(TRUE)
    std = {k: 1e-3 for k in values}
    text = fitted_toml('[servo]\ndetent_gain = 0.21\n', DriveConfig(), values, std, ["made"])
    data = tomllib.loads(text)
    assert data["hda"] == pytest.approx(values) and data["servo"]["detent_gain"] == 0.21
    text = fitted_toml('[hda]\nmass_kg = 2.6  # weighed\n\n[hda.flexible]\nenabled = false\n',
                       DriveConfig(), values, std, [])
    data = tomllib.loads(text)
    assert data["hda"]["mass_kg"] == 2.6 and data["hda"]["com_y_m"] == TRUE["com_y_m"]
    assert data["hda"]["flexible"] == {"enabled": False}
    # a layout the line editor does not follow: the whole configuration, written out
    base = with_overrides(DriveConfig(), {"hda.mass_kg": 2.6})  # that file, loaded
    text = fitted_toml('hda.mass_kg = 2.6\n', base, values, std, ["made"])
    data = tomllib.loads(text)
    assert data["hda"]["mass_kg"] == 2.6 and data["hda"]["rotation_freq_hz"] == 90.0


_GOOD = "freq_hz,hda_x_dd_re,hda_x_dd_im\n" + "".join(
    f"{f:g},1.0,0.1\n" for f in np.linspace(10, 200, 12))


@pytest.mark.parametrize("content, needle", [
    ("f,hda_x_dd_re,hda_x_dd_im\n10,1,0\n", "a column freq_hz"),
    (_GOOD.replace("hda_x_dd_re,hda_x_dd_im", "hda_z_dd_re,hda_z_dd_im"), "hda_z_dd_re"),
    (_GOOD.replace("hda_x_dd_im", "hda_y_dd_im"), "a column hda_x_dd_im"),
    ("freq_hz,hda_x_dd_re,hda_x_dd_im\n10,1,0\n30,1,0\n20,1,0\n" + "".join(
        f"{f},1,0\n" for f in range(40, 120, 10)), "strictly increasing"),
    ("freq_hz,hda_x_dd_re,hda_x_dd_im\n10,1,0\n10,1,0\n" + "".join(
        f"{f},1,0\n" for f in range(20, 120, 10)), "duplicate"),
    (_GOOD.replace(",1.0,0.1\n", ",nan,0.1\n", 1), "NaN"),
    ("freq_hz,hda_x_dd_re,hda_x_dd_im\n10,1,0\n20,1,0\n30,1,0\n", "at least 8"),
    ("freq_hz,hda_x_dd_re,hda_x_dd_im\n-1,1,0\n" + "".join(
        f"{f},1,0\n" for f in range(20, 120, 10)), "> 0 Hz"),
    ("freq_hz,hda_x_dd_re,hda_x_dd_im\n10,1\n", "3 comma-separated values"),
    ("# only a comment\n", "a header row"),
    (_GOOD.replace(",1.0,0.1\n", ",one,0.1\n", 1), "a number"),
])
def test_bad_shaker_file_is_one_line_exit_2_nothing_written(tmp_path, capsys, content,
                                                            needle):
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    out = tmp_path / "new" / "FITTED.toml"
    rc = main(["identify", "--quiet", "--shaker", f"x={bad}", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and needle in err and "--shaker" in err, err
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("args, needle", [
    (["--shaker", "z=FILE"], "AXIS=FILE"),
    (["--shaker", "x"], "AXIS=FILE"),
    ([], "at least one --shaker"),
    (["--shaker", "x=/no/such/file.csv"], "a readable"),
    (["--shaker", "x=GOOD", "--out", "fit.json"], "ending in .toml"),
    (["--shaker", "x=GOOD", "--plot", "fit.pdf"], "ending in .png"),
    (["--shaker", "x=GOOD", "--shaker", "x=GOOD"], "one test per frame axis"),
    (["--shaker", "x=JUNK"], "data the mount model fits"),
])
def test_bad_options_are_one_line_exit_2(tmp_path, capsys, args, needle):
    good = tmp_path / "good.csv"
    rng = np.random.default_rng(1)
    write_csv(good, noisy_frf("x", np.geomspace(5, 300, 40), rng))
    junk = tmp_path / "junk.csv"
    H = rng.standard_normal(50) + 1j * rng.standard_normal(50)
    np.savetxt(junk, np.column_stack([np.geomspace(5, 300, 50), H.real, H.imag]),
               delimiter=",", header="freq_hz,hda_theta_dd_re,hda_theta_dd_im", comments="")
    args = [a.replace("GOOD", str(good)).replace("JUNK", str(junk)) for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "new" / "FITTED.toml")]
    rc = main(["identify", "--quiet", *args])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "new").exists() and not (tmp_path / "fit.json").exists()


def test_flexible_base_is_refused():
    base = with_overrides(DriveConfig(), {"hda.flexible.enabled": True})
    rng = np.random.default_rng(0)
    with pytest.raises(ConfigError, match="hda.flexible.enabled"):
        identify_mounts([noisy_frf("x", np.geomspace(5, 300, 20), rng)], base)
    with pytest.raises(OptionError, match="one test per frame axis"):
        m = noisy_frf("x", np.geomspace(5, 300, 20), rng)
        identify_mounts([m, m], DriveConfig())


def shaker_records(axis, rng, seconds=12.0, fs=1000.0, over=10, noise=0.03):
    """Time records of a random shaker test of the true drive, independent of the fit's model.

    The HDA in coordinates relative to the frame, ``M zdd + B zd + K z = -M e a``,
    ``X_dd = -M^-1 (B zd + K z)``, simulated by :func:`scipy.signal.lsim` at ``over``
    times the record's rate (its linear interpolation of the input then costs < 0.3 %
    at 300 Hz) and sampled; the frame acceleration is white noise band-passed to
    5-300 Hz; each output gets white noise of ``noise`` times its rms.
    """
    from scipy import signal

    from adcs_mj.analytic.hda import mount_matrices

    h = true_drive().hda
    M, B, K = mount_matrices(
        h, (h.translation_stiffness_n_per_m, h.rotation_stiffness_n_m_per_rad),
        (h.translation_damping_n_s_per_m, h.rotation_damping_n_m_s_per_rad))
    Mi = np.linalg.inv(M)
    e = np.zeros(3)
    e[{"x": 0, "y": 1, "theta": 2}[axis]] = 1.0
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Mi @ K, -Mi @ B]])
    Bs = np.concatenate([np.zeros(3), -e])[:, None]
    C = np.hstack([-Mi @ K, -Mi @ B])
    n = int(seconds * fs * over)
    t = np.arange(n) / (fs * over)
    sos = signal.butter(4, [5.0, 300.0], btype="band", fs=fs * over, output="sos")
    a = signal.sosfilt(sos, rng.standard_normal(n))
    _, y, _ = signal.lsim((A, Bs, C, np.zeros((3, 1))), a, t)
    t, a, y = t[::over], a[::over], y[::over]
    y = y + noise * y.std(axis=0) * rng.standard_normal(y.shape)
    return t, a, dict(zip(SHAKER_OUTPUTS, y.T, strict=True))


def test_round_trip_from_time_records():
    """H1 by Welch from noisy random-shaker records: within twice the FRF tolerances,
    low-coherence points (the band edges, where the shaker puts little energy) reported."""
    from adcs_mj.identify.measurements import LOW_COHERENCE, frf_from_time

    rng = np.random.default_rng(7)
    meas = [frf_from_time(*shaker_records(ax, rng), ax, source=ax) for ax in ("x", "y")]
    assert meas[0].averages >= 10
    fit, rec = identify_mounts(meas, DriveConfig())
    check_tolerances(rec["fitted"], rec["std"], factor=2.0, sigmas=None)
    cmin = min(v for d in rec["coherence_min"].values() for v in d.values())
    assert cmin < LOW_COHERENCE and rec["low_coherence_points"] > 0
    # inside the shaken band, where the shaker's energy is, the coherence is high
    m = meas[0]
    band = (m.freqs_hz > 20) & (m.freqs_hz < 150)
    assert np.all(m.coherence[band, 0] > 0.95)


def test_cli_time_records(tmp_path, capsys):
    rng = np.random.default_rng(11)
    t, a, ys = shaker_records("x", rng, seconds=8.0)
    path = tmp_path / "rec.csv"
    np.savetxt(path, np.column_stack([t, a, ys["hda_x_dd"], ys["hda_theta_dd"]]),
               delimiter=",", header="t_s,frame_x_dd,hda_x_dd,hda_theta_dd",
               comments="# a simulated random shaker test\n", fmt="%.12g")
    out = tmp_path / "FITTED.toml"
    rc = main(["identify", "--quiet", "--json", "--shaker-time", f"x={path}", "--out",
               str(out), "--plot", str(tmp_path / "fit.png")])
    rec = json.loads(capsys.readouterr().out)
    assert rc == 0 and out.exists()
    assert set(rec["coherence_min"]["x"]) == {"hda_x_dd", "hda_theta_dd"}
    assert "Welch" in rec["method"]
    # one axis, two outputs: the translational mode and the CoM's y offset are seen
    assert abs(rec["fitted"]["translation_freq_hz"] / TRUE["translation_freq_hz"] - 1) < 0.01
    assert abs(rec["fitted"]["com_y_m"] - TRUE["com_y_m"]) < 2e-4


@pytest.mark.parametrize("content, needle", [
    ("t_s,hda_x_dd\n0,1\n", "a column frame_x_dd"),
    ("t_s,frame_x_dd\n" + "".join(f"{i / 1000},{i % 7}\n" for i in range(100)),
     "at least one measured output"),
    ("t_s,frame_x_dd,hda_x_dd\n" + "".join(f"{i / 1000},1,2\n" for i in range(10)),
     "at least 64 samples"),
    ("t_s,frame_x_dd,hda_x_dd\n" + "".join(f"{(i + (i > 50)) / 1000},{i % 7},1\n"
                                           for i in range(100)), "uniformly spaced"),
    ("t_s,frame_x_dd,hda_q\n0,1,2\n", "hda_q"),
])
def test_bad_time_records(tmp_path, capsys, content, needle):
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    rc = main(["identify", "--quiet", "--shaker-time", f"x={bad}", "--out",
               str(tmp_path / "new" / "F.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and needle in err and "--shaker-time" in err, err
    assert not (tmp_path / "new").exists()


def write_uff(path, m: MeasuredFRF, by="id1") -> None:
    """Dataset 58 records written by pyuff itself: the output named in id1 or by rsp_dir."""
    import pyuff

    dirs = {"hda_x_dd": 1, "hda_y_dd": 2, "hda_theta_dd": 6}
    sets = [pyuff.prepare_58(binary=0, id1=o if by == "id1" else "HDA accelerometer",
                             func_type=4, rsp_node=1, rsp_dir=dirs[o], ref_node=2, ref_dir=1,
                             abscissa_spec_data_type=18, ordinate_spec_data_type=12,
                             orddenom_spec_data_type=12, data=m.response[:, j],
                             x=m.freqs_hz) for j, o in enumerate(m.outputs)]
    pyuff.UFF(str(path)).write_sets(sets, mode="overwrite")


@pytest.mark.parametrize("by", ["id1", "rsp_dir"])
def test_uff58_reads_as_the_csv(tmp_path, by):
    from adcs_mj.identify.measurements import read_uff58

    rng = np.random.default_rng(2)
    m = noisy_frf("y", np.geomspace(5, 300, 25), rng, outputs=("hda_y_dd", "hda_theta_dd"))
    write_uff(tmp_path / "y.uff", m, by)
    u = read_uff58(tmp_path / "y.uff", "y")
    assert u.outputs == m.outputs and u.axis == "y"
    # pyuff's ASCII writes the abscissa to 6 digits and the ordinates to 12
    np.testing.assert_allclose(u.freqs_hz, m.freqs_hz, rtol=1e-5)
    np.testing.assert_allclose(u.response, m.response, rtol=1e-10)


def test_cli_fits_uff_files(tmp_path, capsys):
    rng = np.random.default_rng(4)
    f = np.geomspace(5.0, 300.0, 150)
    for ax in ("x", "y"):
        write_uff(tmp_path / f"{ax}.uff", noisy_frf(ax, f, rng))
    rc = main(["identify", "--quiet", "--json", "--shaker", f"x={tmp_path / 'x.uff'}",
               "--shaker", f"y={tmp_path / 'y.uff'}", "--out", str(tmp_path / "F.toml")])
    rec = json.loads(capsys.readouterr().out)
    assert rc == 0
    check_tolerances(rec["fitted"], rec["std"], factor=2.0, sigmas=None)


def test_uff_of_another_dataset_is_refused(tmp_path, capsys):
    import pyuff

    path = tmp_path / "nodes.uff"
    pyuff.UFF(str(path)).write_sets([pyuff.prepare_15(node_nums=[1], def_cs=[0], disp_cs=[0],
                                                      color=[1], x=[0.0], y=[0.0], z=[0.0])],
                                    mode="overwrite")
    rc = main(["identify", "--quiet", "--shaker", f"x={path}", "--out",
               str(tmp_path / "new" / "F.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and "dataset 58 records only" in err and err.count("\n") == 1, err


def test_mujoco_round_trip_identifies_the_configured_drive():
    """The report's stepped sine on a drive unlike the thesis drive, fitted from a
    neutral start (frequencies 25 % off, no coupling, CoM centred): the configured
    mount fields come back within the issue's tolerances."""
    from adcs_mj.identify.round_trip import mujoco_round_trip

    res = mujoco_round_trip(true_drive())
    check_tolerances(res["fitted"], res["std"], sigmas=None)
    assert res["pass"] and all(e["pass"] for e in res["errors"].values())
    assert res["configured"] == TRUE
    # noise-free: the misfit is MuJoCo's own discretisation, far below a percent
    assert max(v for d in res["nrmse"].values() for v in d.values()) < 1e-3


def test_modal_convention_base_fits_the_coupled_modes():
    """With a base in the "modal" convention the frequencies fitted are the coupled
    modes': the fitted drive has the true drive's modes (hda_modes), and the couplings
    and CoM (convention-free) are the same as in the damped fit."""
    from adcs_mj.analytic import hda_modes

    rng = np.random.default_rng(8)
    f = np.geomspace(5.0, 300.0, 100)
    meas = [noisy_frf("x", f, rng, 0.002), noisy_frf("y", f, rng, 0.002)]
    base = with_overrides(DriveConfig(), {"hda.frequency_convention": "modal"})
    fit, rec = identify_mounts(meas, base)
    assert fit.cfg.hda.frequency_convention == "modal"
    for got, want in zip(hda_modes(fit.cfg), hda_modes(true_drive()), strict=True):
        assert got.damped_freq_hz == pytest.approx(want.damped_freq_hz, rel=1e-3)
        assert got.damping_ratio == pytest.approx(want.damping_ratio, rel=1e-2)
    for k in ("stiffness_coupling", "damping_coupling", "com_x_m", "com_y_m"):
        kind, bound = TOL[k]
        assert abs(rec["fitted"][k] - TRUE[k]) <= bound / 3, k


def test_same_inputs_same_outputs_bit_for_bit(tmp_path, capsys):
    rng = np.random.default_rng(12)
    write_csv(tmp_path / "x.csv", noisy_frf("x", np.geomspace(5, 300, 60), rng))
    outs = []
    for k in range(2):
        out = tmp_path / f"F{k}.toml"
        assert main(["identify", "--quiet", "--json", "--shaker", f"x={tmp_path / 'x.csv'}",
                     "--out", str(out)]) == 0
        rec = json.loads(capsys.readouterr().out)
        rec.pop("out")
        outs.append((out.read_bytes(), rec))
    assert outs[0] == outs[1]


def test_nperseg_beyond_the_record_is_refused(tmp_path, capsys):
    t, a, ys = shaker_records("x", np.random.default_rng(0), seconds=0.5)
    path = tmp_path / "rec.csv"
    np.savetxt(path, np.column_stack([t, a, ys["hda_x_dd"]]), delimiter=",",
               header="t_s,frame_x_dd,hda_x_dd", comments="")
    rc = main(["identify", "--quiet", "--shaker-time", f"x={path}", "--nperseg", "4096",
               "--out", str(tmp_path / "new" / "F.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and "--nperseg = 4096" in err and err.count("\n") == 1, err


def test_a_base_far_from_the_drive_is_rescued_by_the_grid():
    """Base at 20 / 160 Hz with no coupling and the CoM centred (the refinement from it
    fails): the grid's starts find the drive."""
    rng = np.random.default_rng(21)
    f = np.geomspace(5.0, 300.0, 120)
    meas = [noisy_frf("x", f, rng), noisy_frf("y", f, rng)]
    base = with_overrides(DriveConfig(), {
        "hda.translation_freq_hz": 20.0, "hda.rotation_freq_hz": 160.0,
        "hda.com_x_m": 0.0, "hda.com_y_m": 0.0, "hda.stiffness_coupling": 0.0,
        "hda.damping_coupling": 0.0})
    _, rec = identify_mounts(meas, base)
    check_tolerances(rec["fitted"], rec["std"], factor=2.0, sigmas=None)


def test_plot_marks_the_low_coherence_points():
    """Measured and fitted magnitude and phase per output; points of coherence < 0.9
    drawn again as crosses, exactly those."""
    from adcs_mj.identify.plots import plot_mount_fit

    f = np.geomspace(5, 300, 30)
    m = noisy_frf("x", f, np.random.default_rng(0), outputs=("hda_x_dd", "hda_theta_dd"))
    coh = np.full(m.response.shape, 0.99)
    coh[:4, 1] = 0.5
    m = MeasuredFRF("x", m.freqs_hz, m.outputs, m.response, coherence=coh, averages=16)
    fig = plot_mount_fit([m], [model_response(true_drive(), m)])
    mag_theta = fig.axes[1]  # row 0: magnitudes; column 1: hda_theta_dd
    crosses = [ln for ln in mag_theta.get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1 and len(crosses[0].get_xdata()) == 4
    assert not [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "x"]
    assert mag_theta.get_title() == "frame x to hda_theta_dd"


def test_mirror_image_in_y_is_seen_only_through_y(capsys, tmp_path):
    """Flipping both couplings and com_x mirrors the drive in y: it changes exactly the
    responses between y and x or theta. Without one of them, a warning and the record
    say the sign is not the data's."""
    from adcs_mj.identify.mounts import sees_y_sign

    h = true_drive().hda
    mirror = with_overrides(true_drive(), {"hda.stiffness_coupling": -h.stiffness_coupling,
                                           "hda.damping_coupling": -h.damping_coupling,
                                           "hda.com_x_m": -h.com_x_m})
    f = np.geomspace(5, 300, 40)
    for axis, flipped in (("x", "hda_y_dd"), ("y", "hda_x_dd")):
        m = MeasuredFRF(axis, f, SHAKER_OUTPUTS, np.zeros((40, 3), complex))
        a, b = model_response(true_drive(), m), model_response(mirror, m)
        for j, o in enumerate(SHAKER_OUTPUTS):
            flips = (o == flipped) or (axis == "y" and o == "hda_theta_dd")
            np.testing.assert_allclose(b[:, j], -a[:, j] if flips else a[:, j], rtol=1e-9)
    m = noisy_frf("x", f, np.random.default_rng(0), outputs=("hda_x_dd", "hda_theta_dd"))
    assert not sees_y_sign([m])
    assert sees_y_sign([noisy_frf("x", f, np.random.default_rng(0), outputs=("hda_y_dd",))])
    write_csv(tmp_path / "x.csv", m)
    assert main(["identify", "--quiet", "--json", "--shaker", f"x={tmp_path / 'x.csv'}",
                 "--out", str(tmp_path / "F.toml")]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["y_sign_determined"] is False
    assert out.err.count("\n") == 1 and "mirror image in y" in out.err
