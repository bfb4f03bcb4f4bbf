"""--fault and --supervisor on the command line, the fault factor of sweeps, the video's
feed-state marks and the report's small multiples."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from adcs_mj.cli import main
from adcs_mj.config import DriveConfig, config_to_dict, with_overrides
from adcs_mj.errors import ScenarioError
from adcs_mj.scale.spec import Row, SweepSpec, parse_grid, row_settings

CFG = DriveConfig()


def test_simulate_with_a_fault_and_the_supervisor_records_the_keys(capsys, tmp_path):
    out = tmp_path / "run.npz"
    assert main(["simulate", "vibration", "--duration", "0.03", "--fault", "stuck:a@0.01",
                 "--supervisor", "on", "--out", str(out), "--json", "--quiet"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["config"]["sensor"]["faults"] == [{"sensor": "a", "kind": "stuck",
                                                  "start_s": 0.01}]
    assert rec["config"]["adcs"]["supervisor"] == "on"
    assert rec["controller"] == "SupervisedDriveServo"
    ev = rec["supervisor_events"]
    assert ev[0]["state"] == "fading_out" and ev[0]["reason"] == "frozen_a"
    assert 0.01 <= rec["fault_detected_s"] <= 0.012
    assert 0.5 < rec["adcs_off_fraction"] < 0.7  # off from ~10.5 ms of 30
    with np.load(out) as npz:
        state, fade = npz["ctl_supervisor_state"], npz["ctl_adcs_fade"]
        assert state[0] == 0 and state[-1] == 2 and fade[-1] == 0.0
        t = npz["time_s"]
        after = t >= 0.01
        assert rec["pes_peak_after_fault_tracks"] == pytest.approx(
            np.abs(npz["pes_tracks"][after]).max(), rel=1e-12)


@pytest.mark.parametrize("argv,needle", [
    (["--fault", "stuck:c@0.01"], "--fault = 'stuck:c@0.01' is not allowed"),
    (["--fault", "stuck:a"], "KIND:SENSOR@START"),
    (["--supervisor", "maybe"], "--supervisor"),
])
def test_bad_flags_are_one_line_and_exit_2(argv, needle, capsys, tmp_path):
    out = tmp_path / "run.npz"
    try:
        code = main(["simulate", "vibration", "--duration", "0.02", *argv, "--out", str(out)])
    except SystemExit as exc:  # argparse's own refusal of a choice
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and needle in err[0], err
    assert not out.exists()


def test_the_fault_factor_of_a_sweep_sets_each_rows_fault_table():
    name, values = parse_grid("fault=none,stuck:a@0.05,gain_step:b@0.05-0.06+factor=3",
                              "vibration")
    assert name == "fault" and values[0] == "none"
    assert parse_grid("fault=stuck:a@0.05", "vibration") == ("fault", ("stuck:a@0.05",))
    spec = SweepSpec("vibration", config_to_dict(CFG), grid=((name, values),))
    faults = []
    for k, v in enumerate(values):
        cfg_over, _, _, _ = row_settings(spec, Row(k, k, 0, {"fault": v}, 0))
        faults.append(with_overrides(CFG, cfg_over).sensor.faults)
    assert faults[0] == ()
    assert faults[1][0].kind == "stuck" and faults[1][0].start_s == 0.05
    assert faults[2][0].param("factor") == 3.0 and faults[2][0].end_s == 0.06
    with pytest.raises(ScenarioError, match="^grid = "):
        parse_grid("fault=none,stuck:q@0.05", "vibration")


def test_the_video_strip_marks_the_fault_and_the_feed_state():
    from adcs_mj.viz.overlay import _FEED_COLOURS, _feed_spans

    cfg = with_overrides(CFG, {"sensor.faults": [{"sensor": "a", "kind": "dropout",
                                                  "start_s": 0.002}]})
    t = np.arange(100) * 5e-5
    state = np.zeros(100)
    state[40:50], state[50:80], state[80:90] = 1, 2, 3
    res = SimpleNamespace(config=cfg, signals={"time_s": t, "ctl_supervisor_state": state})
    spans = _feed_spans(res, 5.0)
    assert spans[0][0] == 2.0  # the fault's start, in ms
    got = [(round(a, 6), round(b, 6), c) for a, b, c in spans[1:]]
    assert got == [(2.0, 2.5, _FEED_COLOURS[1]), (2.5, 4.0, _FEED_COLOURS[2]),
                   (4.0, 4.5, _FEED_COLOURS[3])]
    healthy = SimpleNamespace(config=CFG, signals={"time_s": t})
    assert _feed_spans(healthy, 5.0) == []


def test_the_small_multiples_have_a_panel_per_kind():
    from adcs_mj.studies.report.s16_faults import plot_fault_multiples

    t = np.arange(200) * 5e-4
    pes = np.sin(2 * np.pi * 80 * t)
    traces = {"time_s": t, "start_s": 0.05,
              "kinds": {k: {"off": pes, "adcs": None if k == "rail" else 0.1 * pes,
                            "supervised": pes} for k in ("stuck", "rail", "drift")}}
    fig = plot_fault_multiples(traces)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in shown] == ["stuck", "rail", "drift"]
    assert len(shown[1].lines) == 3  # off, supervised and the fault's start


def test_report_section_16_quick(tmp_path):
    """The fault section on its own (quick): its table's ADCS-off peak is an independent
    run's, the census finds no false alarm, the figure is written and embedded."""
    from adcs_mj.simulation import scenarios
    from adcs_mj.simulation.simulator import Simulator
    from adcs_mj.studies.report import build_report
    from adcs_mj.studies.report.registry import load_sections

    build_report(CFG, tmp_path, quick=True, quiet=True,
                 sections=load_sections(("s16_faults",)))
    doc = json.loads((tmp_path / "results.json").read_text())
    sec = doc["sections"]["16"]
    assert (tmp_path / sec["figures"][0]["file"]).exists()
    assert sec["figures"][0]["file"] in (tmp_path / "index.md").read_text()
    study, census = sec["tables"][0], sec["results"]["summary"]
    row = next(r for r in study["rows"] if r[1] == "stuck")
    cfg = with_overrides(CFG, {"sensor.faults": [{"sensor": "a", "kind": "stuck",
                                                  "start_s": 0.05}]})
    sig = Simulator(cfg, scenarios.vibration("x", 80.0, 0.5, duration_s=0.1),
                    gain=0.0).run().signals
    peak = np.abs(sig["pes_tracks"][sig["time_s"] >= 0.05]).max()
    assert row[2] == pytest.approx(peak, rel=1e-12)
    assert census["census_false_alarms"] == 0 and census["census_runs"] > 0
    assert "{" not in sec["text"], "every field of the template filled"
