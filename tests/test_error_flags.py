"""The library names parameters, the command line names flags, in one place (cli/_flags.py).

Three tables:

- ``LIBRARY_ERRORS``: a library call that refuses a value names the *parameter*
  (``gain``, ``duration_s``), and that parameter maps to a flag of every command that
  passes it (:func:`adcs_mj.cli._flags.flag_for`);
- ``CLI_MESSAGES``: the command line's one-line errors for those values, word for word
  as they were when the library still wrote the flags itself;
- ``STILL_FLAGS``: the library raise sites that still name a flag, each with why (a new
  one fails, and one that is gone must leave the table).
"""

from __future__ import annotations

import ast
import shlex
from pathlib import Path

import numpy as np
import pytest

from adcs_mj.cli import build_parser, main
from adcs_mj.cli._flags import flag_for
from adcs_mj.config import default_config
from adcs_mj.errors import OptionError, ScenarioError
from adcs_mj.simulation import registry

ROOT = Path(__file__).resolve().parents[1]
CFG = default_config()


def _engine_duration():
    from adcs_mj.simulation.engine import sample_count
    from adcs_mj.simulation.scenarios import shock

    sample_count(CFG, shock("x", 5.0, 2.0, duration_s=1e-5))


def _rack_gain():
    from adcs_mj.simulation.rack import rack_gain

    rack_gain(CFG, "adaptive")


def _rack_duration():
    from adcs_mj.simulation.rack import check_rack_memory

    check_rack_memory(4, float("inf"), 20000.0)


def _rack_seed():
    from adcs_mj.simulation.rack import WORKLOADS, workload_targets

    workload_targets(WORKLOADS[0], 2, seek_rate_hz=100.0, max_tracks=10, duration_s=0.01,
                     sample_rate_hz=20000.0, seed=-1)


def _rack_victim():
    from adcs_mj.simulation.rack import workload_targets

    workload_targets("idle-victim", 2, seek_rate_hz=10.0, max_tracks=5, duration_s=0.1,
                     sample_rate_hz=2e4, seed=0, victim=2)


def _rack_max_tracks():
    from adcs_mj.simulation.rack import workload_targets

    workload_targets("idle-victim", 2, seek_rate_hz=10.0, max_tracks=0, duration_s=0.1,
                     sample_rate_hz=2e4, seed=0)


def _predicted_axis():
    from adcs_mj.analytic.random_vibration import pes_sigma_prediction

    pes_sigma_prediction(CFG, 0.0, "none", "rv-enterprise", "z")


def _actuator_modes():
    from adcs_mj.identify.actuator import fit_actuator

    f = 100.0 + 10.0 * np.arange(8)
    fit_actuator(f, np.ones(8, dtype=complex), 3)  # 4 points per mode: at most 2


def _welch_nperseg():
    from adcs_mj.identify.measurements import frf_from_time

    t = np.arange(64) / 1e3
    frf_from_time(t, np.sin(300 * t), {"hda_x_dd": np.cos(300 * t)}, "x", nperseg=4096)


def _simulator_gain():
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator

    Simulator(CFG, scenarios.seek(10), gain="best")


def _simulator_seed():
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator

    Simulator(CFG, scenarios.seek(10), seed=-1)


def _tap_contact():
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator

    Simulator(CFG, scenarios.impulse("theta", 1e-4, contact_ms=60.0, duration_s=0.02))


def _mounts_twice():
    from adcs_mj.identify.measurements import MeasuredFRF
    from adcs_mj.identify.mounts import fit_mounts

    f = np.array([10.0, 20.0])
    m = MeasuredFRF("x", f, ("hda_theta_dd",), np.ones((2, 1), dtype=complex),
                    source="--shaker x=F")
    fit_mounts([m, m], CFG)


def _sensor_file_faults():
    import tempfile

    from adcs_mj.benchmarks.ieej_2022.adcs import sensor_from_file
    from adcs_mj.benchmarks.ieej_2022.drive import default_drive_path, load_benchmark_drive

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "faulty.toml"
        path.write_text('[sensor]\n[[sensor.faults]]\nsensor = "a"\nkind = "stuck"\n'
                        'start_s = 0.01\n')
        sensor_from_file(load_benchmark_drive(default_drive_path()), path)


#: (library call that raises, the parameter it names, commands passing it, their flag)
LIBRARY_ERRORS = [
    (_engine_duration, "duration_s", ("simulate", "render", "bench", "rack"), "--duration"),
    (_rack_gain, "gain", ("rack", "render"), "--gain"),
    (_rack_duration, "duration_s", ("rack", "render"), "--duration"),
    (_rack_seed, "seed", ("rack",), "--seed"),
    (_predicted_axis, "axis", ("simulate",), "--axis"),
    (_actuator_modes, "modes", ("identify",), "--modes"),
    (_welch_nperseg, "nperseg", ("identify",), "--nperseg"),
    (_simulator_gain, "gain", ("simulate", "render", "seek-stats"), "--gain"),
    (_simulator_seed, "seed", ("simulate",), "--seed"),
    (_tap_contact, "contact_ms", ("simulate",), "--contact-ms"),
    (_rack_victim, "victim", ("rack", "render"), "--victim"),
    (_rack_max_tracks, "max_tracks", ("rack", "render"), "--max-tracks"),
    (_mounts_twice, "measurements", ("identify",), "--shaker"),
    (_sensor_file_faults, "sensor_file", ("score",), "--sensor-config"),
]


@pytest.fixture(scope="module")
def parser():
    return build_parser()[0]


@pytest.mark.parametrize(("call", "param", "commands", "flag"), LIBRARY_ERRORS,
                         ids=[f"{r[0].__name__}" for r in LIBRARY_ERRORS])
def test_library_errors_name_parameters_that_map_to_flags(parser, call, param, commands, flag):
    with pytest.raises((ScenarioError, OptionError)) as info:
        call()
    assert info.value.option == param  # the parameter, never a flag
    assert not info.value.option.startswith("-")
    assert str(info.value).startswith(f"{param} = ")
    for command in commands:
        scenario = isinstance(info.value, ScenarioError)  # as in_flag_terms asks
        assert flag_for(parser, command, param, scenario=scenario) == flag, command
        own = set(parser.commands[command].flags.values())  # the flag is one it has
        if command in ("simulate", "sweep"):  # and the scenarios' own flags
            own |= {o.flag for d in registry.all_defs() for o in d.options if o.cli}
        assert flag in own, (command, flag)


def test_a_name_no_flag_sets_stays_as_it_is(parser):
    assert flag_for(parser, "simulate", "labels") is None
    assert flag_for(parser, "sweep", "gain") is None  # a sweep factor: the user typed gain=
    assert flag_for(parser, "simulate", "gain") == "--gain"
    assert flag_for(parser, "simulate", "freq_hz") == "--freq"  # a scenario's own parameter


#: (command line, its error line): as written before the library stopped naming flags
CLI_MESSAGES = [
    ("simulate vibration --gain abc",
     "--gain = 'abc' is not allowed: expected 'opt', 'adaptive', 0 or a finite number >= 0"),
    ("simulate shock --duration 0.00001",
     "--duration = 1e-05 is not allowed: expected at least one servo period (5e-05 s)"),
    ("simulate seek --duration 0.00001",
     "--duration = 1e-05 is not allowed: expected at least one servo period (5e-05 s)"),
    ("simulate random --psd 10:0.01,100:0.01",
     "--duration = None is not allowed: expected a simulated time > 0 s (the record's "
     "length; random vibration has no default)"),
    ("simulate random --duration 0.1 --discard 0.2",
     "--discard = 0.2 is not allowed: expected a start-up time >= 0 s and below --duration "
     "(0.1 s)"),
    ("simulate random --duration 0.1 --psd abc",
     "--psd = 'abc' is not allowed: expected breakpoints 'F1:S1,F2:S2,...' (Hz:level); "
     "breakpoint 1, 'abc', is not two numbers F:S"),
    ("simulate random --duration 0.1 --psd 10:0.01,100:0.01 --profile rv-enterprise",
     "--psd = '10:0.01,100:0.01' is not allowed: expected either --profile or --psd, not both"),
    ("simulate random --duration 0.3 --write-fault-tracks 0",
     "--write-fault-tracks = 0.0 is not allowed: expected a number > 0 tracks"),
    ("simulate random --duration 0.1 --seed -1",
     "--seed = -1 is not allowed: expected an integer >= 0"),
    ("simulate vibration --seed -1", "--seed = -1 is not allowed: expected an integer >= 0"),
    ("simulate impulse --contact-ms 50 --duration 0.02",
     "--contact-ms = 50.0 is not allowed: expected a contact that ends within the run (the "
     "tap at 0.002 s, run length 0.02 s)"),
    ("rack --gain abc",
     "--gain = 'abc' is not allowed: expected 'opt', 0 or a finite number >= 0"),
    ("rack --gain adaptive",
     "--gain = 'adaptive' is not allowed: expected 'opt', 0 or a finite number >= 0 (a "
     "rack's drives run the static ADCS gain; 'adaptive' is for one drive)"),
    ("rack --duration inf",
     "--duration = inf is not allowed: expected a finite simulated time > 0 s"),
    ("rack --duration 0",
     "--duration = 0.0 is not allowed: expected a finite simulated time > 0 s"),
    ("rack --seed -1", "--seed = -1 is not allowed: expected an integer >= 0"),
    ("render vibration --gain abc --out v.mp4",
     "--gain = 'abc' is not allowed: expected 'opt', 'adaptive', 0 or a finite number >= 0"),
    ("render rack --gain adaptive --out v.mp4",
     "--gain = 'adaptive' is not allowed: expected 'opt', 0 or a finite number >= 0 (a "
     "rack's drives run the static ADCS gain; 'adaptive' is for one drive)"),
    ("render rack --gain abc --out v.mp4",
     "--gain = 'abc' is not allowed: expected 'opt', 0 or a finite number >= 0"),
    ("render rack --duration inf --out v.mp4",
     "--duration = inf is not allowed: expected a finite simulated time > 0 s"),
    ("seek-stats --gain abc",
     "--gain = 'abc' is not allowed: expected 'opt', 'adaptive', 0 or a finite number >= 0"),
    ("sweep --scenario rack --grid duration=0 --out sw",
     "--duration = 0.0 is not allowed: expected a simulated time > 0 s (row 0: "
     "{'duration': 0.0})"),
    ("sweep --scenario rack --grid gain=adaptive --out sw",
     "gain = 'adaptive' is not allowed: expected 0, opt, nominal or a number for the rack "
     "(its drives run the static ADCS gain) (row 0: {'gain': 'adaptive'})"),
    ("sweep --scenario random --grid discard=5 --set duration=0.1 --out sw",
     "--discard = 5.0 is not allowed: expected a start-up time >= 0 s and below --duration "
     "(0.1 s) (row 0: {'discard': 5.0}; fixed: {'duration': 0.1})"),
    ("identify --actuator-frf act.csv --modes 3 --out FIT.toml",
     "--modes = 3 is not allowed: expected at most 2 for 8 frequencies (four per mode)"),
    ("bench --duration 0.00001",
     "--duration = 1e-05 is not allowed: expected at least one servo period (5e-05 s)"),
    ("rack --max-tracks 0", "--max-tracks = 0 is not allowed: expected an integer >= 1"),
    ("render rack --max-tracks 0 --out v.mp4",
     "--max-tracks = 0 is not allowed: expected an integer >= 1"),
    ("rack --seek-rate 0", "--seek-rate = 0.0 is not allowed: expected a finite rate > 0 Hz, "
     "at most the servo rate (20000 Hz)"),
    ("sweep --scenario rack --grid seek_rate=0 --out sw",
     "--seek-rate = 0.0 is not allowed: expected a finite rate > 0 Hz, at most the servo "
     "rate (20000 Hz) (row 0: {'seek_rate': 0.0})"),
    ("simulate vibration --gain 1,2",
     "--gain = '1,2' is not allowed: expected 'opt', 'adaptive', 0 or a finite number >= 0"),
    # a run flag's field named by its flag, nan too (nan != nan hid it before)
    ("simulate vibration --sample-rate nan",
     "--sample-rate = nan is not allowed: expected a finite number"),
    ("render vibration --sample-rate nan --out v.mp4",
     "--sample-rate = nan is not allowed: expected a finite number"),
    ("simulate vibration --sample-rate 0",
     "--sample-rate = 0.0 is not allowed: expected a finite number > 0"),
]


@pytest.mark.parametrize(("line", "message"), CLI_MESSAGES, ids=[r[0] for r in CLI_MESSAGES])
def test_cli_messages_name_the_flag_as_before(line, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    if "act.csv" in line:  # eight points of an actuator response
        rows = "".join(f"{100 + 10 * k},1,0\n" for k in range(8))
        (tmp_path / "act.csv").write_text("freq_hz,head_position_re,head_position_im\n" + rows)
    argv = shlex.split(line)
    argv.insert(1, "--quiet")
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == f"adcs-mj {argv[0]}: error: {message}"
    assert [p.name for p in tmp_path.iterdir()] in ([], ["act.csv"])  # nothing written


#: Library modules (outside adcs_mj/cli/) whose errors still name a flag, how many raise
#: sites do, and why; the flags they name are the command line's, passed through as they are.
STILL_FLAGS = {
    # a duplicate factor names the three options together ("--grid/--vary/--set"): no
    # one parameter or flag is at fault
    "adcs_mj/scale/spec.py": 1,
    # "--workload" and "--seek-rate" reach `sweep --scenario rack` as they are, and the
    # sweep's rack factors declare no flag to map them to (cli=False) until the rack is a
    # registered scenario whose options carry their flags
    "adcs_mj/simulation/rack.py": 2,
}
_ERRORS = {"ScenarioError", "OptionError", "ConfigError"}


def _flag_raises() -> dict[str, int]:
    found: dict[str, int] = {}
    files = sorted([*(ROOT / "adcs_mj").rglob("*.py"), *(ROOT / "controllers").rglob("*.py")])
    for path in files:
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("adcs_mj/cli/"):
            continue
        for node in ast.walk(ast.parse(path.read_text(), rel)):
            if not isinstance(node, ast.Call) or not node.args:
                continue
            f = node.func
            name = f.id if isinstance(f, ast.Name) else getattr(f, "attr", None)
            first = node.args[0]
            if name in _ERRORS and isinstance(first, ast.Constant) \
                    and isinstance(first.value, str) and first.value.startswith("--"):
                found[rel] = found.get(rel, 0) + 1
    return found


@pytest.mark.parametrize(("args", "message"), [
    ("--shaker x=two.csv --shaker x=two.csv",
     "--shaker = 'x' is not allowed: expected one test per frame axis"),
    ("--shaker x=two.csv",
     "--shaker = '2 complex points' is not allowed: expected at least 8 (one per fitted "
     "field)"),
])
def test_identify_names_the_shaker_flag_as_before(args, message, tmp_path, monkeypatch,
                                                  capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "two.csv").write_text("freq_hz,hda_theta_dd_re,hda_theta_dd_im\n"
                                      "10,1,0\n20,1,0\n")
    assert main(["identify", "--quiet", *args.split(), "--out", "new/F.toml"]) == 2
    assert capsys.readouterr().err.strip() == f"adcs-mj identify: error: {message}"
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize(("text", "message"), [
    ('[sensor]\n[[sensor.faults]]\nsensor = "a"\nkind = "stuck"\nstart_s = 0.01\n',
     "--sensor-config = 'f.toml' is not allowed: expected a [sensor] without "
     "[[sensor.faults]] (the benchmark scores healthy sensors; faults run in simulate and "
     "sweep, docs/faults.md)"),
    ("[hda]\nmass_kg = 2.5\n",
     "--sensor-config = 'f.toml' is not allowed: expected a drive file with a [sensor] "
     "table (the accelerometer chain to use; without one the pair is ideal: --adcs ideal)"),
])
def test_score_names_the_sensor_config_flag_as_before(text, message, tmp_path, monkeypatch,
                                                      capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "f.toml").write_text(text)
    argv = ["score", "--quiet", "ieej-2022", "--case", "1", "--adcs", "accelerometer",
            "--sensor-config", "f.toml", "--out", "o"]
    assert main(argv) == 2
    assert capsys.readouterr().err.strip() == f"adcs-mj score: error: {message}"
    assert [p.name for p in tmp_path.iterdir()] == ["f.toml"]


def test_overrides_keyed_by_no_text_name_the_key():
    from adcs_mj.config import with_overrides
    from adcs_mj.errors import ConfigError

    with pytest.raises(ConfigError) as info:  # an AttributeError ('int'.partition) before
        with_overrides(CFG, {5: 1})
    assert info.value.field == "5" and info.value.value == 1
    assert str(info.value) == ("5 = 1 is not allowed: expected a dotted field name (str) "
                               "such as 'hda.mass_kg'")


def test_the_library_raises_naming_no_new_flag():
    found = _flag_raises()
    assert found == STILL_FLAGS, "a library error names a flag: name the parameter " \
        "(cli/_flags.py maps it), or update STILL_FLAGS when one is converted"


def test_recorded_flags_are_argparse_own(parser):
    """What FlagParser recorded is what argparse holds (read here, in a test, from its
    private list, as the command line itself no longer does)."""
    assert set(parser.commands) == set(build_parser()[1])
    for command, sub in parser.commands.items():
        own: dict[str, str] = {}
        for action in sub._actions:
            longs = [s for s in action.option_strings if s.startswith("--")]
            if longs:
                own.setdefault(action.dest, max(longs, key=len))
        assert sub.flags == own, command
        assert own["config"] == "--config" and own["json"] == "--json", command
