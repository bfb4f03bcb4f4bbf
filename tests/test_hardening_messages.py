"""Issue 21's last misleading messages, and the second fresh tour's findings
(``scripts/tour_bad_inputs_2.py``), as rows: each input ends in one error line naming
what the user gave, exit status 2, nothing written (the harness of
``tests/test_bad_inputs.py``); then the inputs that are fine and used to be refused,
checked against an independent reference (the same file without the quirk, the
table that generated the data).
"""

from __future__ import annotations

import re
import shlex

import numpy as np
import pytest
from numpy.testing import assert_allclose
from test_bad_inputs import _error_line, _run, _tree, workdir  # noqa: F401 - the fixture

#: a shaker FRF whose second output saw nothing, and an actuator table to sample
_F = np.linspace(20.0, 500.0, 60)
_H = 1.0 / (1.0 - (_F / 100.0) ** 2 + 0.1j * _F / 100.0)
_MODES = [(0.0, 0.0, 1e-3), (3200.0, 0.015, 150.0), (7400.0, 0.03, -80.0)]


def _actuator_response(freqs_hz):
    """Head position per coil current of :data:`_MODES` (the modal table's sum), m/A."""
    s = 2j * np.pi * np.asarray(freqs_hz)
    out = _MODES[0][2] / s**2
    for f, z, r in _MODES[1:]:
        w = 2 * np.pi * f
        out = out + r / (s**2 + 2 * z * w * s + w**2)
    return out


def _csv(header, cols):
    return header + "\n" + "\n".join(",".join(repr(float(v)) for v in row)
                                     for row in zip(*cols, strict=True)) + "\n"


#: (command line, pattern of the one error line)
MESSAGES = [
    # score names the option the controller file came with, not the drive's field
    ("score ieej-2022 --case 1 --controller badctl.npz",
     r"^adcs-mj score: error: --controller = 'badctl\.npz' .*lacks Cd_vcm_A, Cd_vcm_B, "
     r"Cd_vcm_C, Cd_vcm_D; expected all of"),
    ("score ieej-2022 --case 1 --controller missing.npz",
     r"^adcs-mj score: error: --controller = 'missing\.npz' .*No such file"),
    ("score ieej-2022 --case 1 --controller adir.npz",
     r"^adcs-mj score: error: --controller = 'adir\.npz' .*Is a directory"),
    # identify: a zero column is one refusal naming it, no numpy warnings before it
    ("identify --shaker x=zero.csv --out fit.toml",
     r"^adcs-mj identify: error: --shaker = 'x=zero\.csv: hda_theta_dd' .*zero at every "
     r"frequency"),
    ("identify --shaker-time x=zerotime.csv --out fit.toml",
     r"^adcs-mj identify: error: --shaker-time = 'x=zerotime\.csv: hda_theta_dd' .*zero"),
]

#: the second tour's findings (scripts/tour_bad_inputs_2.py), now refusals
TOUR = [
    # an empty item in a list option was dropped and the rest ran
    ("seek-stats --lengths 10,,20", r"^adcs-mj seek-stats: error: --lengths = '10,,20'"),
    ("reproduce --out rep --only 1,,2", r"^adcs-mj reproduce: error: --only = '1,,2'"),
    # score's drive file is named --config (it was 'config'), and checked as every file is
    ("score ieej-2022 --config dup.toml",
     r"^adcs-mj score: error: --config = 'dup\.toml' .*valid TOML"),
    ("score ieej-2022 --config adir.npz", r"^adcs-mj score: error: --config = 'adir\.npz' "
                                          r".*\(it is a folder\)"),
    # bench names the option that makes the work long, and bounds its threads
    ("bench --batched-repeats 100000000",
     r"^adcs-mj bench: error: --batched-repeats = 100000000 .*within 7 days"),
    ("bench --repeats 100000000", r"^adcs-mj bench: error: --repeats = 100000000 "),
    ("bench --threads 100000",
     r"^adcs-mj bench: error: --threads = 100000 .*an integer from 1 to 1024"),
    # design quotes the band as typed (it showed '20,1e+09')
    ("design --band 20,1e9 --out d.toml",
     r"^adcs-mj design: error: --band = '20,1e9' .*Nyquist"),
]


@pytest.fixture
def files(workdir):  # noqa: F811 - the fixture of test_bad_inputs, plus this module's
    np.savez(workdir / "badctl.npz", a=np.ones(3))
    (workdir / "dup.toml").write_text("[hda]\nmass_kg = 1.0\nmass_kg = 2.0\n")
    (workdir / "zero.csv").write_text(_csv(
        "freq_hz,hda_x_dd_re,hda_x_dd_im,hda_theta_dd_re,hda_theta_dd_im",
        [_F, _H.real, _H.imag, 0 * _F, 0 * _F]))
    t = np.arange(4096) / 2000.0
    x = np.random.default_rng(0).standard_normal(t.size)
    (workdir / "zerotime.csv").write_text(_csv(
        "t_s,frame_x_dd,hda_x_dd,hda_theta_dd", [t, x, 0.9 * x, 0 * t]))
    return workdir


@pytest.mark.parametrize("line,pattern", MESSAGES + TOUR, ids=[c[0] for c in MESSAGES + TOUR])
def test_refused_naming_what_the_user_gave(line, pattern, files, capsys):
    before = _tree(files)
    code, out, err = _run(shlex.split(line) + ["--quiet"], capsys)
    assert code == 2, err
    assert ": warning: " not in err, err  # nothing from numpy before the refusal
    assert re.search(pattern, _error_line(err)), err
    assert out == "" and _tree(files) == before


def test_help_of_every_command_is_printed(capsys):
    """``adcs-mj --help`` used to end in a TypeError: score's help had a bare ``% of``."""
    code, out, err = _run(["--help"], capsys)
    assert code == 0 and "Traceback" not in err, err
    commands = re.findall(r"^    ([a-z-]+)\s", out, flags=re.M)
    assert {"score", "identify", "simulate", "config"} <= set(commands), out
    for name in commands:
        code, out, err = _run([name, "--help"], capsys)
        assert code == 0 and out.startswith(f"usage: adcs-mj {name}"), (name, err)
    assert "percent of track" in _run(["--help"], capsys)[1]


def test_a_csv_with_a_byte_order_mark_reads_as_without(tmp_path):
    """A spreadsheet's "CSV UTF-8" starts with U+FEFF: the same table, not "no freq_hz"."""
    from adcs_mj.identify.actuator import read_actuator_csv
    from adcs_mj.identify.measurements import read_frf_csv

    text = _csv("freq_hz,hda_x_dd_re,hda_x_dd_im", [_F, _H.real, _H.imag])
    (tmp_path / "plain.csv").write_text(text, encoding="utf-8")
    (tmp_path / "bom.csv").write_text(text, encoding="utf-8-sig")
    assert (tmp_path / "bom.csv").read_bytes()[:3] == b"\xef\xbb\xbf"
    a, b = read_frf_csv(tmp_path / "plain.csv", "x"), read_frf_csv(tmp_path / "bom.csv", "x")
    assert a.outputs == b.outputs == ("hda_x_dd",)
    assert np.array_equal(a.freqs_hz, b.freqs_hz) and np.array_equal(a.response, b.response)
    f = np.geomspace(100.0, 2e4, 50)
    p = _actuator_response(f)
    act = _csv("freq_hz,head_position_re,head_position_im", [f, p.real, p.imag])
    (tmp_path / "act.csv").write_text(act, encoding="utf-8-sig")
    fa, pa = read_actuator_csv(tmp_path / "act.csv")
    assert np.array_equal(fa, f) and np.array_equal(pa, p)


def test_auto_modes_on_a_noise_free_response_find_its_table():
    """Noise-free data made every order of the diagram above 2 singular, and ``--modes
    auto`` was refused as "singular: too few or repeated points?"; the diagram now ends
    at the highest order it resolves, and the fit returns the table that made the data."""
    from adcs_mj.identify.actuator import fit_actuator

    f = np.geomspace(100.0, 2e4, 300)
    fit = fit_actuator(f, _actuator_response(f), "auto")
    assert fit.n_modes == 2 and fit.nrmse < 1e-9
    got = [(m["freq_hz"], m["damping_ratio"], m["residue"]) for m in fit.modes]
    assert_allclose(np.array(got)[1:], np.array(_MODES)[1:], rtol=1e-7)
    assert_allclose(got[0][2], _MODES[0][2], rtol=1e-7)


def test_auto_modes_on_noisy_data_are_unchanged():
    """Measured data never reach the truncation: the diagram's top order stays max_modes."""
    from adcs_mj.identify.actuator import stabilisation

    f = np.geomspace(100.0, 2e4, 300)
    rng = np.random.default_rng(3)
    p = _actuator_response(f) * (1 + 0.01 * (rng.standard_normal(f.size)
                                             + 1j * rng.standard_normal(f.size)))
    _, diagram = stabilisation(f, p, 12)
    assert max(d["order"] for d in diagram) == 12


def test_no_invented_project_address():
    """The repository records no public address: the metadata say none, and the docs say so."""
    from pathlib import Path

    import tomllib

    root = Path(__file__).resolve().parents[1]
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    assert "urls" not in project
    cff = (root / "CITATION.cff").read_text()
    assert not re.search(r"^(url|repository-code|repository):", cff, flags=re.M)
    assert "no public address" in (root / "docs" / "commands.md").read_text()


def test_a_toml_file_with_a_byte_order_mark_reads_as_without(tmp_path):
    """Notepad's "UTF-8" writes U+FEFF first: the same drive, not "Invalid statement"."""
    from adcs_mj.config import load_config

    text = "[hda]\nmass_kg = 2.5\n"
    (tmp_path / "plain.toml").write_text(text, encoding="utf-8")
    (tmp_path / "bom.toml").write_text(text, encoding="utf-8-sig")
    assert load_config(tmp_path / "bom.toml") == load_config(tmp_path / "plain.toml")
    assert load_config(tmp_path / "bom.toml").hda.mass_kg == 2.5


def test_a_list_starting_with_a_negative_number_is_a_value():
    """``--lengths -5,10`` was "expected one argument" (argparse took it for a flag)."""
    from adcs_mj.cli import build_parser

    parser, _ = build_parser()
    args = parser.parse_args(["seek-stats", "--lengths", "-5,10"])
    assert args.lengths == "-5,10"


@pytest.mark.parametrize("call,pattern", [
    (lambda p, c: p.plot_frf("models/thesis_drive.toml"),
     r"^cfg = 'models/thesis_drive\.toml' .*a DriveConfig \(adcs_mj\.load_config"),
    (lambda p, c: p.plot_flexible_modes(c, {"hda": {}}, [10.0]), r"^flexible = .*config_from_dict"),
    (lambda p, c: p.actuator_margins(None), r"^cfg = None .*default_config"),
    (lambda p, c: p.plot_gain_error([], []), r"^errors = \[\] .*at least one"),
    (lambda p, c: p.plot_runs([]), r"^runs = \[\] .*at least one"),
    (lambda p, c: p.plot_seeks(()), r"^pairs = \[\] .*at least one"),
    (lambda p, c: p.plot_impact_decay([]), r"^decays = \[\] .*at least one"),
])
def test_plot_api_misuse_names_the_parameter(call, pattern):
    """A path for a drive was an AttributeError from inside; nothing to draw, an empty
    figure or numpy's "zero-size array"."""
    from adcs_mj.config import DriveConfig
    from adcs_mj.viz import plots

    with pytest.raises((TypeError, ValueError)) as info:
        call(plots, DriveConfig())
    assert re.search(pattern, str(info.value)), str(info.value)


def test_a_chosen_exaggeration_keeps_the_hda_under_a_quarter_turn():
    """``render --exaggerate 1e12`` wrote a video of an HDA spun by 5e8 rad; the bound is
    the run's own peak rotation: G at the limit passes, just above it is refused."""
    import math

    from adcs_mj.config import DriveConfig
    from adcs_mj.errors import OptionError
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator
    from adcs_mj.viz.plan import MAX_ROTATION_RAD, auto_exaggeration

    res = Simulator(DriveConfig(), scenarios.windup(14.0, duration_s=0.02), gain=0.0).run()
    theta = float(np.max(np.abs(res.signals["hda_theta_rad"])))
    assert MAX_ROTATION_RAD == math.pi / 2 and theta > 0
    g_max = MAX_ROTATION_RAD / theta
    assert auto_exaggeration([res], exaggerate=0.999 * g_max).hda == 0.999 * g_max
    with pytest.raises(OptionError,
                       match=r"^exaggerate = 1000000000000\.0 .*at most .* for this run"):
        auto_exaggeration([res], exaggerate=1e12)
