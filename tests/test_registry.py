"""The scenario registry: one schema per scenario from which ``simulate``'s options and
the sweep's factors are generated, unchanged defaults, parameter names in the library
and flags on the command line, refused options a scenario would ignore, and a toy
scenario registered here appearing everywhere at once."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from adcs_mj.cli import build_parser, main
from adcs_mj.config import config_to_dict, default_config
from adcs_mj.errors import ScenarioError
from adcs_mj.scale import spec as sweep_spec
from adcs_mj.simulation import registry
from adcs_mj.simulation import scenarios as S
from adcs_mj.simulation.registry import Option, ScenarioDef

CFG = default_config()

#: The command line's defaults before the registry (cli/simulate.py add_arguments).
OLD_CLI_DEFAULTS = {
    "vibration": {"axis": "x", "freq": 80.0, "amp": 0.5, "duration": None},
    "shock": {"axis": "x", "amp": 5.0, "duration_ms": 2.0, "duration": None},
    "seek": {"tracks": 1300.0, "frame": "rigid", "vibration": None, "duration": None,
             "settle_tracks": 0.1},
    "impulse": {"axis": "theta", "amp": 1e-4, "at": (0.0, 0.0), "contact_ms": 0.5,
                "duration": 0.1},
    "windup": {"seek_ms": 14.0, "amp": 1.0, "duration": None},
}
#: The sweep's SCENARIO_OPTIONS before the registry (scale/spec.py), in its order.
OLD_SWEEP_OPTIONS = {
    "vibration": {"axis": (str, "x"), "freq": (float, 80.0), "amp": (float, 0.5),
                  "duration": (float, None)},
    "seek": {"tracks": (float, 1300.0), "frame": (str, "rigid"), "duration": (float, None),
             "settle_tracks": (float, 0.1)},
    "shock": {"axis": (str, "x"), "amp": (float, 5.0), "duration_ms": (float, 2.0),
              "duration": (float, None)},
    "impulse": {"axis": (str, "theta"), "amp": (float, 1e-4), "at_x": (float, 0.0),
                "at_y": (float, 0.0), "time": (float, 0.002), "duration": (float, 0.1),
                "frame": (str, "rigid"), "contact_ms": (float, 0.5)},
}


def _cli(argv, capsys):
    """Exit status and stderr of ``adcs-mj ARGV`` (argparse exits included)."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr()


def _parsed(name: str, *extra: str):
    parser, _ = build_parser()
    return parser.parse_args(["simulate", name, *extra])


# -- defaults unchanged, command line and sweep from one schema ---------------------------
@pytest.mark.parametrize("name", list(OLD_CLI_DEFAULTS))
def test_command_line_defaults_are_unchanged(name):
    values, run = registry.cli_values(_parsed(name), registry.get(name))
    assert {k: values[k] for k in OLD_CLI_DEFAULTS[name]} == OLD_CLI_DEFAULTS[name]
    assert run == {"gain": "opt", "filter": None, "sample_rate": None, "timestep": None,
                   "seed": 0, "adcs_path": None}


#: Factors added since, after the old ones (issue 9: snubbers and large shocks).
NEW_SWEEP_OPTIONS = {"shock": {"snubbers": (str, None), "write_fault_tracks": (float, 0.15)}}


def test_sweep_options_are_unchanged_in_content_and_order():
    # scenarios added since (random vibration) come after the old ones
    got = {k: dict(v) for k, v in sweep_spec.SCENARIO_OPTIONS.items() if k in OLD_SWEEP_OPTIONS}
    assert list(sweep_spec.SCENARIO_OPTIONS)[:len(OLD_SWEEP_OPTIONS)] == list(OLD_SWEEP_OPTIONS)
    for name, extra in NEW_SWEEP_OPTIONS.items():
        assert list(got[name])[-len(extra):] == list(extra)
        assert {k: got[name].pop(k) for k in extra} == extra
    assert got == OLD_SWEEP_OPTIONS
    assert [list(v) for v in got.values()] == [list(v) for v in OLD_SWEEP_OPTIONS.values()]
    assert tuple(sweep_spec.SWEEP_SCENARIOS)[:4] == ("vibration", "seek", "shock", "impulse")
    assert {k: v for k, v in sweep_spec.DEFAULT_METRIC.items() if k in OLD_SWEEP_OPTIONS} == {
        "vibration": "pes_amplitude_tracks", "seek": "pes_rms_post_arrival_tracks",
        "shock": "pes_peak_tracks", "impulse": "pes_peak_tracks"}


@pytest.mark.parametrize("name", registry.sweep_names())
def test_command_line_and_sweep_agree_on_every_shared_option(name):
    """Both come from the same Option objects: same names, types and defaults."""
    sdef = registry.get(name)
    # a scenario without a default duration (random vibration) is given one both ways
    given = {} if name != "random" else {"duration": 0.3}
    values, _ = registry.cli_values(_parsed(name, *(["--duration", "0.3"] if given else [])),
                                    sdef)
    factors = {k: d for k, (_, d) in sweep_spec.SCENARIO_OPTIONS[name].items()}
    factors.update(given)
    as_options = registry.sweep_values(name, factors)  # at_x, at_y -> at
    assert set(as_options) == {o.name for o in sdef.options if o.sweep}
    for option in sdef.options:
        if option.sweep and option.cli:
            assert values[option.name] == as_options[option.name], option.name
        if option.sweep and option.type in (float, str):
            assert sweep_spec.SCENARIO_OPTIONS[name][option.name][0] is option.type
    # the built scenario is the same whichever door it came in by
    a = registry.get(name).make(values, CFG)
    b = sweep_spec.build_scenario(name, given, CFG)
    assert a == b


def test_every_scenario_is_a_subcommand_with_its_schema_as_options():
    parser, _ = build_parser()
    sub = next(a for a in parser._subparsers._group_actions if a.dest == "command")
    simulate = sub.choices["simulate"]
    scn_action = next(a for a in simulate._actions if a.dest == "scenario")
    assert tuple(scn_action.choices) == registry.names()
    for name, sp in scn_action.choices.items():
        dests = {a.dest for a in sp._actions}
        assert {o.name for o in registry.get(name).options if o.cli} <= dests, name


# -- one contact default ------------------------------------------------------------------
def test_impulse_has_one_default_contact_everywhere():
    api = S.impulse("theta", 1e-4).impulses[0].contact_s
    cli = registry.get("impulse").make(registry.cli_values(
        _parsed("impulse"), registry.get("impulse"))[0], CFG).impulses[0].contact_s
    sweep = sweep_spec.build_scenario("impulse", {}, CFG).impulses[0].contact_s
    assert api == cli == sweep == S.HAMMER_CONTACT_MS * 1e-3


# -- parameter names in the library, flags on the command line ---------------------------
@pytest.mark.parametrize("make, param", [
    (lambda: S.vibration("q", 80, 0.5), "axis"),
    (lambda: S.vibration("x", -1, 0.5), "freq_hz"),
    (lambda: S.shock("x", 5, -2), "duration_ms"),
    (lambda: S.seek(float("inf")), "tracks"),
    (lambda: S.impulse("x", 1e-3, at_m=(np.nan, 0)), "at_m"),
    (lambda: S.impulse("x", 1e-3, time_s=-1), "time_s"),
    (lambda: S.impulse("x", 1e-3, contact_ms=-1), "contact_ms"),
    (lambda: S.windup(14, amp_a=0), "amp_a"),
    (lambda: S.Scenario("seek", -1.0), "duration_s"),
    (lambda: S.Scenario("seek", 0.1, settle_tracks=0.0), "settle_tracks"),
    # the library checks against the drive what the command line checks
    (lambda: registry.get("vibration").make({"freq": 1e9}, CFG), "freq_hz"),
    (lambda: S.check_for_drive(S.vibration("x", 1e9, 0.5), CFG), "freq_hz"),
    (lambda: S.check_for_drive(S.impulse("theta", 1e-4, contact_ms=0.05), CFG), "contact_ms"),
    (lambda: registry.get("shock").make({"freq": 80.0}), "freq"),
])
def test_library_errors_name_the_parameter(make, param):
    with pytest.raises(ScenarioError) as info:
        make()
    assert info.value.option == param
    assert not str(info.value).startswith("--"), str(info.value)


@pytest.mark.parametrize("param, flag", [
    ("freq_hz", "--freq"), ("duration_s", "--duration"), ("at_m", "--at"),
    ("amp_a", "--amp"), ("contact_ms", "--contact-ms"), ("settle_tracks", "--settle-tracks"),
    ("time_s", "--time"), ("vibration", "--vibration"), ("axis", "--axis"),
])
def test_one_mapping_from_parameter_to_flag(param, flag):
    assert registry.flag_of(param) == flag
    exc = registry.cli_error(ScenarioError(param, 1.0, "something"))
    assert str(exc) == f"{flag} = 1.0 is not allowed: expected something"


def test_mapping_leaves_other_errors_alone():
    # analysis code raises ScenarioError("gain"/"input", ...): not scenario parameters
    for name in ("gain", "input", "--grid", "hda.mass_kg"):
        exc = ScenarioError(name, 1, "x")
        assert registry.cli_error(exc) is exc


# -- the command line refuses options a scenario ignores, names flags ---------------------
@pytest.mark.parametrize("argv, match", [
    (["windup", "--gain", "0.01", "--filter", "lp400"],
     r"--gain = '0\.01' .*no --gain with windup"),
    (["windup", "--filter", "lp400"], r"--filter = 'lp400' .*open-loop"),
    (["--gain", "0.01", "windup"], r"--gain = '0\.01'"),
    (["windup", "--seed", "3"], r"--seed = 3 .*no --seed with windup"),
    (["--settle-tracks", "0.2", "vibration"], r"--settle-tracks = 0\.2 .*vibration takes --axis"),
    (["vibration", "--settle-tracks", "0.2"], r"unrecognized arguments: --settle-tracks"),
    (["vibration", "--freq", "1e9"], r"--freq = 1000000000\.0 .*below 10000 Hz"),
    (["vibration", "--freq", "0"], r"--freq = 0\.0 .*a frequency > 0 Hz"),
    (["vibration", "--amp", "nan"], r"--amp = nan .*a finite number"),
    (["seek", "--tracks", "0"], r"--tracks = 0\.0 .*non-zero"),
    (["seek", "--vibration", "q,80,0.5"], r"--vibration = 'q,80,0\.5' .*axis one of"),
    (["seek", "--vibration", "x,1e9,0.5"], r"--vibration = 'x,1e\+09,0\.5' .*below 10000 Hz"),
    (["shock", "--duration-ms", "-2"], r"--duration-ms = -2\.0"),
    (["impulse", "--time", "-1"], r"--time = -1\.0 .*>= 0 s"),
    (["impulse", "--at", "nan,0"], r"--at = \(nan, 0\.0\) .*finite point"),
    (["impulse", "--at", "1"], r"--at = '1' .*X,Y"),
    (["--duration", "0", "impulse"], r"--duration = 0\.0 .*> 0 s"),
    (["windup", "--amp", "-1"], r"--amp = -1\.0 .*current amplitude > 0 A"),
])
def test_cli_bad_or_ignored_option_exits_2_with_one_line(argv, match, capsys, tmp_path):
    code, cap = _cli(["simulate", *argv, "--quiet", "--out", str(tmp_path / "r.npz")], capsys)
    assert code == 2, cap.err
    assert len(cap.err.strip().splitlines()) == 1 and "Traceback" not in cap.err
    assert re.search(match, cap.err), cap.err
    assert not list(tmp_path.iterdir())  # refused before any work


def test_windup_records_no_adcs(capsys):
    code, cap = _cli(["simulate", "windup", "--duration", "0.02", "--json", "--quiet"], capsys)
    assert code == 0, cap.err
    rec = json.loads(cap.out)
    assert rec["gain"] == 0.0 and rec["filter"] == "none"
    assert rec["controller"] == "open-loop current"
    assert rec["scenario_options"] == {"seek_ms": 14.0, "amp_a": 1.0}


# -- metrics -------------------------------------------------------------------------------
@pytest.mark.parametrize("name, opts", [
    ("vibration", {"duration": 0.02}), ("seek", {"tracks": 50.0, "duration": 0.02}),
    ("shock", {"duration": 0.02}), ("impulse", {"duration": 0.02}),
    ("windup", {"duration": 0.02, "seek_ms": 5.0}),
])
def test_each_scenario_reports_exactly_its_registered_metrics(name, opts):
    from adcs_mj.scale.sweep import metric_columns
    from adcs_mj.simulation.simulator import Simulator

    sdef = registry.get(name)
    scn = sdef.make(opts, CFG)
    res = Simulator(CFG, scn, gain=0.0 if not sdef.closed_loop else "opt").run()
    assert tuple(res.metrics) == registry.metric_keys(name)
    if sdef.sweep_metric:
        # the sweep's columns are these plus the measures it computes itself
        extra = set(metric_columns(name)) - set(registry.metric_keys(name))
        assert extra <= {"pes_rms_post_arrival_tracks"}
        assert sdef.sweep_metric in metric_columns(name)


# -- a toy scenario registered here appears in the command line and in sweeps --------------
LEVEL = Option("level", float, 0.25, param="level_g", unit="g", low=0.0,
               allowed="a level > 0 g", metavar="G", help="frame acceleration step")


def _toy(level_g: float = 0.25, *, duration_s: float | None = None) -> S.Scenario:
    level = LEVEL.validate(level_g)
    # a constant push on the frame: the simplest disturbance a new scenario could add
    return S.Scenario("toy", duration_s or 0.005, frame="mounted",
                      frame_motion=(S.FrameHalfSine("x", level * S.STANDARD_GRAVITY_M_S2,
                                                    0.004, 0.0),),
                      options={"level_g": level})


@pytest.fixture
def toy():
    sdef = registry.register(ScenarioDef(
        "toy", "a toy frame push (test only)", options=(LEVEL, S.DURATION),
        build=lambda o, cfg: _toy(o["level"], duration_s=o["duration"]),
        sweep_metric="pes_peak_tracks"))
    yield sdef
    registry.unregister("toy")


def test_a_registered_scenario_appears_in_simulate_and_sweep(toy, capsys, tmp_path):
    # the sweep sees its options, parses its factors and builds its rows
    assert sweep_spec.SCENARIO_OPTIONS["toy"] == {"level": (float, 0.25),
                                                  "duration": (float, None)}
    assert "toy" in sweep_spec.SWEEP_SCENARIOS
    name, values = sweep_spec.parse_grid("level=0.1,0.2", "toy")
    assert (name, values) == ("level", (0.1, 0.2))
    spec = sweep_spec.SweepSpec("toy", config_to_dict(CFG),
                                grid=((name, values),))
    assert spec.metric == "pes_peak_tracks"
    sweep_spec.validate_rows(spec, sweep_spec.plan_rows(spec))
    assert sweep_spec.build_scenario("toy", {"level": 0.1}, CFG).options == {"level_g": 0.1}
    # the sweep's command line offers it and its factor
    code, cap = _cli(["sweep", "--help"], capsys)
    assert code == 0 and "toy: level, duration" in cap.out
    code, cap = _cli(["sweep", "--scenario", "toy", "--grid", "level=-1",
                      "--out", str(tmp_path / "s"), "--quiet"], capsys)
    assert code == 2 and re.search(r"--level = -1\.0 .*a level > 0 g", cap.err), cap.err
    # simulate runs it, with the schema's default and with an option
    code, cap = _cli(["simulate", "toy", "--level", "0.5", "--json", "--quiet"], capsys)
    assert code == 0, cap.err
    rec = json.loads(cap.out)
    assert rec["scenario"] == "toy" and rec["scenario_options"] == {"level_g": 0.5}
    assert tuple(k for k in rec if k in registry.metric_keys("toy")) == registry.COMMON_METRICS
    code, cap = _cli(["simulate", "toy", "--level", "0", "--quiet"], capsys)
    assert code == 2 and "--level = 0.0 is not allowed: expected a level > 0 g" in cap.err
    code, cap = _cli(["simulate", "toy", "--freq", "80"], capsys)
    assert code == 2 and "unrecognized arguments: --freq" in cap.err


def test_registering_twice_or_with_duplicate_options_is_refused(toy):
    with pytest.raises(ValueError, match="already registered"):
        registry.register(toy)
    with pytest.raises(ValueError, match="duplicate option"):
        registry.register(ScenarioDef("toy2", "", (LEVEL, LEVEL), build=lambda o, c: None))
    assert "toy2" not in registry.names()
