"""``adcs-mj reproduce --quick``: every section and figure, and the numbers in its tables
against independent computations (analytic model, python-control, physical laws)."""

from __future__ import annotations

import base64
import contextlib
import io
import json
import math
import re

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from adcs_mj.analytic import (
    closed_loop_poles,
    hda_modes,
    improvement_at_lopt,
    sampled_closed_loop_poles,
    sampled_track_error_response,
    stability_limit,
)
from adcs_mj.cli import main
from adcs_mj.config import DriveConfig
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator
from adcs_mj.studies import references
from adcs_mj.studies import report as rp

CFG = DriveConfig()
FILTER_NAME = {"unfiltered": "none", "200 Hz low-pass": "lp200", "400 Hz low-pass": "lp400"}


def _strict(text: str):
    def bad(token):
        raise ValueError(f"non-strict JSON token {token}")

    return json.loads(text, parse_constant=bad)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """One quick report through the console entry point, with --json."""
    out = tmp_path_factory.mktemp("report")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(["reproduce", "--out", str(out), "--quick", "--quiet", "--json"])
    assert status == 0
    rec = _strict(buf.getvalue())
    doc = _strict((out / "results.json").read_text())
    return out, rec, doc


def _table(doc, n, title_start):
    for t in doc["sections"][str(n)]["tables"]:
        if t["title"].startswith(title_start):
            return t
    raise AssertionError(f"section {n}: no table titled {title_start!r}")


def _col(table, name):
    return table["columns"].index(name)


# -- structure -------------------------------------------------------------------------
def test_every_section_and_heading(quick):
    out, rec, doc = quick
    assert sorted(int(k) for k in doc["sections"]) == sorted(rp.ANALYSES)
    md = (out / "index.md").read_text()
    page = (out / "index.html").read_text()
    for n, (_, title) in rp.ANALYSES.items():
        assert f"## {n}. {title}" in md, f"index.md lacks section {n}"
        assert re.search(rf"<h2 id=\"s{n}-[a-z_]+\">{n}\. {re.escape(title)}</h2>",
                         page.replace("&#x27;", "'")), f"index.html lacks section {n}"
        sec = doc["sections"][str(n)]
        assert sec["figures"] and sec["tables"], f"section {n} has no figure or table"
        assert sec["command"].endswith(f"--only {n}") and "--quick" in sec["command"]
        assert f"    {sec['command']}" in md
    assert rec["regenerated"] == sorted(rp.ANALYSES)
    assert rec["n_analyses"] == len(rp.ANALYSES)
    assert "## Configuration, seed and versions" in md


def test_every_figure_exists_and_is_embedded(quick):
    out, rec, doc = quick
    page = (out / "index.html").read_text()
    files = [fg["file"] for s in doc["sections"].values() for fg in s["figures"]]
    assert len(files) == len(set(files)) >= 9
    assert sorted(files) == sorted(p.rsplit("/", 1)[-1] for p in rec["figures"])
    for name in files:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, name
        assert f"data:image/png;base64,{base64.b64encode(data).decode()}" in page, name
    assert "<img" in page and 'src="s0' not in page, "the HTML must not link files"


def test_markdown_links_resolve(quick):
    out, _, _ = quick
    md = (out / "index.md").read_text()
    links = re.findall(r"\]\(([^)]+)\)", md)
    anchors = set(re.findall(r'<a id="([^"]+)"></a>', md))
    assert len(links) > 9
    for link in links:
        if link.startswith("#"):
            assert link[1:] in anchors, link
        else:
            assert (out / link).is_file(), link


def test_provenance_recorded(quick):
    _, _, doc = quick
    assert doc["settings"] == {"quick": True, "seed": 0}
    assert doc["config"]["hda"]["mass_kg"] == CFG.hda.mass_kg
    assert {"mujoco", "numpy", "matplotlib", "python"} <= set(doc["versions"])
    assert doc["l_opt"] == CFG.l_opt


# -- numbers against independent computations ------------------------------------------
def test_s1_impact_identification_matches_modes(quick):
    t = _table(quick[2], 1, "Identified")
    modes = hda_modes(CFG)
    rot = [m for m in modes if m.kind == "rotation"][0]
    row = [r for r in t["rows"] if r[0] == "rotation"][0]
    assert_allclose(row[2], rot.damped_freq_hz, rtol=0.01, err_msg="rotation f_d")
    assert_allclose(row[4], rot.damping_ratio, rtol=0.03, err_msg="rotation zeta")
    tr = [m for m in modes if m.kind == "translation"]
    row = [r for r in t["rows"] if r[0] == "translation (pair average)"][0]
    assert_allclose(row[2], np.mean([m.damped_freq_hz for m in tr]), rtol=0.01)
    assert_allclose(row[4], np.mean([m.damping_ratio for m in tr]), rtol=0.03)


def test_s2_windup_mujoco_equals_analytic(quick):
    t = _table(quick[2], 2, "Wind-up")
    for row in t["rows"]:
        assert_allclose(row[2], row[1], rtol=1e-4, err_msg=row[0])
    # independent of both: the response scales with the torque; a 14 ms seek winds the
    # HDA by about (2 / (I w_r^2)) per unit torque at most (step response overshoot bound)
    peak = t["rows"][0][1]
    k_r = CFG.hda.rotation_stiffness_n_m_per_rad
    assert 0.5 / k_r < peak < 4.0 / k_r, peak


def test_s3_frf_agreement(quick):
    t = _table(quick[2], 3, "Peaks")
    for row in t["rows"]:
        assert row[_col(t, "max |error|, dB")] < 0.05, row
        assert row[_col(t, "max |error|, deg")] < 0.5, row
    m = _table(quick[2], 3, "Mount modes")
    assert_allclose([r[2] for r in m["rows"]], [x.damped_freq_hz for x in hda_modes(CFG)],
                    rtol=1e-9, err_msg="analytic modes")
    assert_allclose([r[3] for r in m["rows"]], [r[2] for r in m["rows"]], rtol=1e-4,
                    err_msg="MuJoCo modes")


def test_s4_margins_match_python_control(quick):
    t = _table(quick[2], 4, "Detent")
    a, sv = CFG.actuator, CFG.servo
    loop = control.tf([a.amplifier_a_per_v * a.torque_constant_n_m_per_a * sv.tracks_per_rad
                       * sv.detent_gain], [a.inertia_kg_m2, 0, 0]) * control.tf(
        list(sv.detent_lead_num), list(sv.detent_lead_den))
    _, pm, _, wcp = control.margin(loop)
    assert_allclose(t["rows"][0][1], wcp / (2 * np.pi), rtol=1e-6, err_msg="crossover")
    assert_allclose(t["rows"][1][1], pm, atol=1e-4, err_msg="phase margin")


def test_s5_improvement_table_and_mujoco(quick):
    t = _table(quick[2], 5, "Analytic")
    hz = [r[0] for r in t["rows"]]
    for name, col in (("lp200", 2), ("lp400", 3)):
        assert_allclose([r[col] for r in t["rows"]], improvement_at_lopt(CFG, name, hz),
                        rtol=1e-12, err_msg=name)
    assert all(r[1] is None for r in t["rows"]), "unfiltered cancels exactly"
    m = _table(quick[2], 5, "Track error")
    for row in m["rows"]:
        assert abs(row[_col(m, "MuJoCo vs sampled")]) < 1e-3, row
    # the 400 Hz filter at L_opt at 80 Hz: independent sampled-loop evaluation
    row = [r for r in m["rows"] if r[0] == 80.0 and "400" in r[1]][0]
    ref = abs(sampled_track_error_response(CFG, CFG.l_opt, "lp400", [80.0])[0])
    assert_allclose(row[_col(m, "MuJoCo")], ref, rtol=1e-3)


def test_s6_stability_limits(quick):
    t = _table(quick[2], 6, "Stability limit")
    for row in t["rows"]:
        name = FILTER_NAME[row[0]]
        lim = stability_limit(CFG, name)
        assert_allclose(row[1], lim, rtol=1e-9, err_msg=name)
        assert_allclose(row[2], lim / CFG.l_opt, rtol=1e-9, err_msg=name)
        # the digital limit: stable just below, unstable just above (|z| = 1)
        dig = row[3]
        assert np.abs(sampled_closed_loop_poles(CFG, 0.999 * dig, name)).max() < 1.0, name
        assert np.abs(sampled_closed_loop_poles(CFG, 1.001 * dig, name)).max() > 1.0, name
    p = _table(quick[2], 6, "Closed-loop poles")
    p0 = closed_loop_poles(CFG, 0.0, "none")
    top = p0[p0.imag > 0][np.argmax(p0[p0.imag > 0].imag)]
    assert f"{top.real:.1f} \u00b1 {top.imag:.1f}j" in p["rows"][0][1]
    probes = _table(quick[2], 6, "MuJoCo check")
    verdict = {r[1]: r[3] for r in probes["rows"]}
    assert verdict[0.9] == "stable" and verdict[1.1] != "stable", verdict


def test_s7_gain_error_law(quick):
    t = _table(quick[2], 7, "Analytic")
    e = np.array([r[0] for r in t["rows"]])
    assert_allclose(e, np.arange(1, 11) * 0.05, atol=1e-12)
    # a gain error e leaves an error proportional to e: factor ~ 1/e
    assert_allclose([r[1] for r in t["rows"]], 1 / e, rtol=0.01, err_msg="1/e law")
    m = _table(quick[2], 7, "At 80")
    for row in m["rows"]:
        assert abs(row[4]) < 1e-3, row


def test_s8_seek_and_vibration(quick):
    doc = quick[2]
    t = _table(doc, 8, f"{rp.SEEK_15MS_TRACKS}-track seek")
    settle = {r[0]: r[2] for r in t["rows"]}
    assert settle["without ADCS"] > settle["ADCS unfiltered"], settle
    assert settle["without ADCS"] > settle["ADCS 400 Hz filter"], settle
    arrival = t["rows"][0][1]
    assert 13.0 < arrival < 17.0, "about a 15 ms seek"
    v = _table(doc, 8, "80 Hz")
    amp = rp.VIB_AMP_G * 9.80665
    ref = [amp * abs(sampled_track_error_response(CFG, g, f, [80.0])[0])
           for g, f in ((0.0, "none"), (CFG.l_opt, "lp400"))]
    assert_allclose([v["rows"][0][3], v["rows"][1][3]], ref, rtol=1e-3, err_msg="MuJoCo")
    assert_allclose(v["rows"][2][3], ref[0] / ref[1], rtol=2e-3, err_msg="reduction")


def test_s9_seeks_mix_and_impulse(quick):
    doc = quick[2]
    t = _table(doc, 9, "Seeks")
    rows = {r[0]: r for r in t["rows"]}
    for n in (400, 440, 1300):
        assert rows[f"{n} tracks, without ADCS"][2] > rows[f"{n} tracks, with ADCS"][2], n
    res = doc["sections"]["9"]["results"]["seek_mix"]
    for k in ("without", "with"):
        assert_allclose(res["mean_settle_ms"][k], np.mean(res["settle_ms"][k]), rtol=1e-12)
    assert res["mean_settle_ms"]["with"] < res["mean_settle_ms"]["without"]
    i = _table(doc, 9, "Hammer")
    for row in i["rows"]:
        assert_allclose(row[2], row[1], rtol=1e-6, err_msg=f"{row[0]}: peak")
        assert_allclose(row[4], row[3], rtol=1e-6, err_msg=f"{row[0]}: rms")
    rows = {r[0]: r for r in i["rows"]}
    # a 0.5 ms contact is seen and cancelled (analytic: 8.9x); an ideal impulse is not
    assert rows["0.5 ms contact, improvement factor"][2] > 8.0
    assert rows["ideal impulse, improvement factor"][2] < 1.0


# -- helpers, --only, determinism, errors ----------------------------------------------
def test_windup_analytic_matches_an_independent_simulation():
    scn = scenarios.windup(14.0, duration_s=0.03)
    res = Simulator(CFG, scn, gain=0.0).run()
    th = references.windup_analytic(CFG, scn, res.signals["time_s"])
    assert_allclose(th, res.signals["hda_theta_rad"],
                    atol=1e-5 * np.abs(th).max(), err_msg="MuJoCo vs ZOH analytic")


def test_hda_impulse_analytic_matches_mujoco():
    scn = scenarios.impulse("theta", 1e-4, duration_s=0.03, contact_ms=0.0)  # the ideal tap
    res = Simulator(CFG, scn, gain="opt").run()
    k0 = int(math.ceil(scn.impulses[0].time_s / CFG.servo.sample_period_s - 1e-9))
    an = references.hda_impulse_analytic(CFG, CFG.l_opt, "none", 1e-4, k0,
                                         len(res.signals["time_s"]))
    assert_allclose(an, res.signals["pes_tracks"], atol=1e-6 * np.abs(an).max())


def test_only_keeps_the_other_sections_and_is_deterministic(quick, tmp_path):
    out, _, doc = quick
    before = (out / "results.json").read_text()
    assert main(["reproduce", "--out", str(out), "--quick", "--quiet", "--only", "2"]) == 0
    after = _strict((out / "results.json").read_text())
    assert sorted(int(k) for k in after["sections"]) == sorted(rp.ANALYSES)
    # section 2 regenerated bit for bit; the others carried over untouched
    assert after["sections"]["2"]["results"] == doc["sections"]["2"]["results"]
    assert after["sections"]["5"] == _strict(before)["sections"]["5"]
    assert "--only 2" in after["command"]
    # another seed (or drive) does not mix with the existing sections: only the new one
    seeded = tmp_path / "seeded"
    seeded.mkdir()
    (seeded / "results.json").write_text((out / "results.json").read_text())
    assert main(["reproduce", "--out", str(seeded), "--quick", "--quiet", "--only", "4",
                 "--seed", "1"]) == 0
    assert list(_strict((seeded / "results.json").read_text())["sections"]) == ["4"]
    # into a fresh directory --only writes only that section
    fresh = tmp_path / "fresh"
    assert main(["reproduce", "--out", str(fresh), "--quick", "--quiet", "--only", "4"]) == 0
    one = _strict((fresh / "results.json").read_text())
    assert list(one["sections"]) == ["4"]
    assert "## 4. " in (fresh / "index.md").read_text()


@pytest.mark.parametrize("only", ["0", "99", "x", "2,,a", ","])
def test_bad_only_exits_2(only, tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", only]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--only" in err[0] and "from 1 to 16" in err[0], err


def test_summary_is_readable(quick):
    from adcs_mj.cli import reproduce

    text = reproduce.summary(quick[1])
    assert "index.html" in text and "9. Seeks" in text


def test_s11_sensor_chain_rows_against_the_sampled_loop(quick):
    """The ideal pair's and the delayed pair's factors are those of the closed-form sampled
    loop; a mismatched pair and the whole sheet cost compensation."""
    from adcs_mj.analytic.discrete import sampled_track_error_response
    from adcs_mj.config import with_overrides

    _, _, doc = quick
    res = doc["sections"]["11"]["results"]
    (axis, hz), = res["cases"]
    rows = res["rows"]

    def factor(cfg):
        h0 = sampled_track_error_response(cfg, 0.0, "none", [hz])[0]
        h1 = sampled_track_error_response(cfg, cfg.l_opt, "none", [hz])[0]
        return abs(h0) / abs(h1)

    assert axis == "x"
    assert_allclose(rows["ideal"][0], factor(CFG), rtol=0.02)
    assert_allclose(rows["delay 10 us"][0], factor(with_overrides(CFG, {"sensor.delay_s": 1e-5})),
                    rtol=0.02)
    assert rows["mismatch 5 %"][0] < 0.5 * rows["ideal"][0]
    assert rows["all together"][0] < rows["ideal"][0]
    table = _table(doc, 11, "ADCS improvement factor")
    assert [r[0] for r in table["rows"]] == list(rows)


def test_section10_flexible_modes_numbers(quick):
    """Section 10: limits and improvements equal the sampled loop of the flexible drive."""
    from adcs_mj.analytic import sampled_stability_limit
    from adcs_mj.config import with_overrides

    _, _, doc = quick
    flex = with_overrides(CFG, {"hda.flexible.enabled": True})
    res = doc["sections"]["10"]["results"]["filters"]
    for name in ("none", "lp200", "lp400"):
        lim = sampled_stability_limit(flex, name)
        assert_allclose(res[name]["sampled_stability_limit_flexible"], lim, rtol=1e-9)
        e0 = abs(sampled_track_error_response(flex, 0.0, name, [rp.VIB_FREQ_HZ])[0])
        e1 = abs(sampled_track_error_response(flex, flex.l_opt, name, [rp.VIB_FREQ_HZ])[0])
        assert_allclose(res[name]["improvement_80hz_flexible"], e0 / e1, rtol=1e-9)
        # MuJoCo's 80 Hz improvement within 2 % of the sampled loop's (closed-loop tolerance)
        assert_allclose(res[name]["improvement_80hz_mujoco_flexible"], e0 / e1, rtol=0.02)
    # the rigid drive's unfiltered limit is the one of section 6
    assert_allclose(res["none"]["sampled_stability_limit_rigid"],
                    sampled_stability_limit(CFG, "none"), rtol=1e-9)
    modes = _table(doc, 10, "HDA modes")
    flexible = [r for r in modes["rows"] if r[0] == "flexible"]
    assert len(flexible) == 3 and abs(flexible[0][3] - 540.0) < 1e-6


def test_s12_compensators_rows_against_the_sampled_loop(quick):
    """Section 12: the static rows are the sampled loop's improvement, the decoupled margin
    is section 6's decoupled limit, and the designed and adaptive rows beat the static
    ones where the issue asks them to."""
    from adcs_mj.config import with_overrides

    _, _, doc = quick
    res = doc["sections"]["12"]["results"]
    rows = res["rows"]
    lp400 = with_overrides(CFG, {"sensor.filter": "lp400"})
    e0 = abs(sampled_track_error_response(lp400, 0.0, "lp400", [80.0])[0])
    e1 = abs(sampled_track_error_response(lp400, CFG.l_opt, "lp400", [80.0])[0])
    assert_allclose(rows["static L, lp400"][2], e0 / e1, rtol=1e-9)
    assert rows["designed C(z), lp400"][2] >= 10.0 > rows["static L, lp400"][2]
    assert rows["decoupled, none"][6] > 3 * rows["static L, none"][6]
    assert rows["adaptive L (MuJoCo)"][7] > 5 * rows["static L, none"][7]
    # the analog path behind its 10 kHz current loop: the loop's lag is the residual,
    # |Xe / Xe0| ~ 1 / |1 + w_b / (j w)|, and its margin is its hybrid loop's limit
    from adcs_mj.analytic import sampled_stability_limit

    analog = rows["analog, 10 kHz amplifier, none"]
    for k, f in enumerate((20.0, 40.0, 80.0)):  # above, the position loop's share grows
        assert_allclose(analog[k], np.hypot(1.0, 1e4 / f), rtol=0.01)
    assert analog[0] > analog[1] > analog[2] > analog[3] > analog[4] > 1.0
    ana = with_overrides(CFG, {"adcs.path": "analog",
                               "actuator.current_loop_bandwidth_hz": 1e4})
    assert_allclose(analog[6], sampled_stability_limit(ana, "none") / CFG.l_opt, rtol=1e-9)
    assert analog[6] > 3 * rows["static L, none"][6]


def test_s12_a_drive_with_its_own_cz_gets_its_row_and_clean_static_rows():
    """A configuration carrying a C(z): the static, decoupled and analog rows are those of
    the drive without it (they diverged with it once), and it has its own row, which is
    the designed row when it is that design."""
    from adcs_mj.analytic.design import design_compensator
    from adcs_mj.studies.compare import compare_compensators

    plain = compare_compensators(CFG, quick=True)["rows"]
    designed = design_compensator(CFG, filter="lp400").cfg
    assert designed.adcs.has_compensator
    own = compare_compensators(designed, quick=True)["rows"]
    assert own["configured C(z), lp400"] == own["designed C(z), lp400"]
    # the static rows' entries depend on the drive only; the adaptive row's MuJoCo run too
    assert {k: v for k, v in own.items() if k != "configured C(z), lp400"} == plain
    assert "configured C(z), lp400" not in plain


def test_s13_rack_points_are_rack_runs(quick):
    """Section 13: a lone victim is exactly on track; each point is the rack run it
    names (the N = 2 point rerun directly); the requests are the workload's; ADCS
    cuts the victim's sigma and lets the queued neighbours finish more seeks."""
    from adcs_mj.physics.rack import RackConfig
    from adcs_mj.simulation.rack import rack_metrics, run_rack, workload_targets

    _, _, doc = quick
    res = doc["sections"]["13"]["results"]
    dur = res["duration_s"]
    by_n = {p["drives"]: p for p in res["by_drives"]}
    assert by_n[1]["without"]["victim_pes_sigma_tracks"] == 0.0
    assert by_n[1]["with"]["seeks_requested"] == 0
    sched = workload_targets("idle-victim", 2, seek_rate_hz=res["seek_rate_hz"],
                             max_tracks=res["max_tracks"], duration_s=dur,
                             sample_rate_hz=CFG.servo.sample_rate_hz, seed=res["seed"])
    out = run_rack(CFG, RackConfig(drives=2), duration_s=dur, targets=sched, gain="opt",
                   seed=res["seed"])
    ms = [rack_metrics(r, s) for r, s in zip(out, sched, strict=True)]
    assert by_n[2]["with"]["victim_pes_sigma_tracks"] == ms[0]["pes_sigma_tracks"]
    assert by_n[2]["with"]["seeks_completed"] == ms[1]["seeks_completed"]
    assert by_n[2]["with"]["seeks_requested"] == len(sched[1])
    for p in res["by_drives"][1:] + res["by_cage"]:
        w, a = p["without"], p["with"]
        assert w["victim_pes_sigma_tracks"] > 10 * a["victim_pes_sigma_tracks"]
        assert a["seeks_completed"] >= w["seeks_completed"]
        assert w["seeks_requested"] == a["seeks_requested"]  # the same requests
    t = _table(doc, 13, "Against the number of drives")
    assert [r[0] for r in t["rows"]] == [f"N = {n}" for n in res["drives"]]
