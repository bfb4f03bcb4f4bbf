"""The ADCS sensor filter as a typed value: ``Filter.resolve`` is its one reader.

The resolver's cases and errors are checked against the named table and the drive's
Nyquist frequency; the consumers (the servo's path, the analytic loop) are checked to
give what they gave before through it; and an ``ast`` scan of the package checks that no
other module reads the filter table or compares a value with a filter's name.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from adcs_mj.analytic.loop import resolve_filter
from adcs_mj.config import default_config, with_overrides
from adcs_mj.constants import FILTER_CORNERS_HZ
from adcs_mj.controllers.adcs import AdcsPath, resolve_filter_corners
from adcs_mj.errors import OptionError, ScenarioError
from adcs_mj.filter_value import FILTER_KINDS, FILTER_NAMES, Filter

ROOT = Path(__file__).resolve().parents[1]

CFG = default_config()


def test_names_resolve_to_the_table_corners():
    for name, corner in (("none", None), ("lp200", 200.0), ("lp400", 400.0)):
        f = Filter.resolve(CFG, name)
        assert (f.corners, f.given, f.kind, f.default) == (corner, name, "name", False)
    assert FILTER_NAMES == ("none", "lp200", "lp400")
    assert set(FILTER_KINDS) == {"name", "corner", "per_world"}


def test_nothing_given_takes_the_drives_sensor_filter():
    f = Filter.resolve(with_overrides(CFG, {"sensor.filter": "lp400"}))
    assert (f.corners, f.given, f.kind, f.default) == (400.0, "lp400", "name", True)
    g = Filter.resolve(with_overrides(CFG, {"sensor.filter": "none"}))
    assert (g.corners, g.given, g.default) == (None, "none", True)


def test_a_corner_and_one_per_world():
    f = Filter.resolve(CFG, 123)
    assert (f.corners, f.kind) == (123.0, "corner") and isinstance(f.corners, float)
    w = Filter.resolve(CFG, ["lp200", 123.0, "none"])
    assert (w.corners, w.kind, w.per_world) == ([200.0, 123.0, None], "per_world", True)
    assert Filter.resolve(CFG, np.array([150.0, 250.0])).corners == [150.0, 250.0]


def test_a_resolved_filter_is_returned_as_it_is():
    f = Filter.resolve(CFG, "lp200")
    assert Filter.resolve(CFG, f) is f
    assert Filter.resolve(None, f, continuous=True) is f


def test_frozen():
    f = Filter.resolve(CFG, "lp200")
    with pytest.raises(AttributeError):
        f.corners = 1.0


@pytest.mark.parametrize("bad", ["lp300", "", 0.0, -5.0, float("nan"), float("inf"), True,
                                 10000.0, 10001.0, [], ["lp200", ["none"]],
                                 np.zeros((2, 2)), {"lp200": 1}])
def test_sampled_errors_name_the_field_value_and_the_allowed(bad):
    nyq = 0.5 * CFG.servo.sample_rate_hz
    assert nyq == 10000.0  # 10000.0 is the first corner refused: 0 < f < Nyquist
    with pytest.raises(ScenarioError) as err:
        Filter.resolve(CFG, bad)
    assert err.value.option == "filter"
    msg = str(err.value)
    assert msg.startswith("filter = ") and "is not allowed" in msg
    assert "['none', 'lp200', 'lp400']" in msg and f"0 < f < {nyq:g}" in msg


def test_just_below_nyquist_is_a_corner():
    f = Filter.resolve(CFG, math.nextafter(10000.0, 0.0))
    assert f.corners < 10000.0


def test_continuous_allows_any_positive_corner_but_no_sequence():
    assert Filter.resolve(None, 20000.0, continuous=True).corners == 20000.0
    for bad, words in ((-5.0, "finite and > 0"), (float("inf"), "finite and > 0"),
                       ("lp300", "continuous SISO"), (["lp200"], "continuous SISO")):
        with pytest.raises(ScenarioError, match=words):
            Filter.resolve(None, bad, continuous=True)


def test_named_refuses_corners_with_the_error_asked_for():
    assert Filter.named("lp200").corners == 200.0
    for bad in (200.0, "lp300", None):
        with pytest.raises(OptionError, match=r"filter = .* one of \['none', 'lp200', 'lp400'\]"):
            Filter.named(bad, error=OptionError)


def test_resolve_filter_corners_is_the_resolvers_corners():
    for given in (None, "none", "lp200", 321.0, ["lp400", 50.0]):
        assert resolve_filter_corners(CFG, given) == Filter.resolve(CFG, given).corners


def test_the_path_holds_the_resolved_filter():
    f = Filter.resolve(CFG, "lp200")
    path = AdcsPath(CFG, gain="opt", filter=f)
    assert path.filter is f and path.corner_hz == 200.0
    by_name = AdcsPath(CFG, gain="opt", filter="lp200")
    np.testing.assert_array_equal(path.filter_b, by_name.filter_b)
    np.testing.assert_array_equal(path.filter_a, by_name.filter_a)
    assert AdcsPath(CFG).filter.default


def test_analytic_filter_is_the_closed_form_two_pole_lowpass():
    zeta = CFG.sensor.filter_damping_ratio
    for given, label, corner in (("lp200", "lp200", 200.0), (250.0, "lp250hz", 250.0)):
        sf = resolve_filter(given, damping_ratio=zeta)
        wc = 2.0 * math.pi * corner
        assert sf.label == label
        assert sf.num == (wc * wc,) and sf.den == (1.0, 2.0 * zeta * wc, wc * wc)
    assert resolve_filter("none").label == "none"


# -- no module but the resolver reads the filter table or compares with a filter name --

#: Modules that may name the table: where it is defined, its re-export, the resolver.
_TABLE_OK = {"adcs_mj/constants.py", "adcs_mj/config/__init__.py", "adcs_mj/filter_value.py"}


def _package_files():
    for top in ("adcs_mj", "controllers"):
        yield from sorted((ROOT / top).rglob("*.py"))


def _filter_name_literals(node) -> bool:
    """Whether an expression is a filter name, or a tuple/list/set holding one."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, str) and node.value in FILTER_CORNERS_HZ and (
            node.value != "none")
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return any(_filter_name_literals(e) for e in node.elts)
    return False


def test_no_module_but_the_resolver_parses_a_filter_spec():
    table, compared = [], []
    for path in _package_files():
        rel = path.relative_to(ROOT).as_posix()
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Name) and node.id == "FILTER_CORNERS_HZ"
                    or isinstance(node, ast.Attribute) and node.attr == "FILTER_CORNERS_HZ"
                    or isinstance(node, ast.alias) and node.name == "FILTER_CORNERS_HZ"):
                if rel not in _TABLE_OK:
                    table.append(f"{rel}:{getattr(node, 'lineno', '?')}")
            if isinstance(node, ast.Compare) and any(
                    _filter_name_literals(x) for x in [node.left, *node.comparators]):
                compared.append(f"{rel}:{node.lineno}")
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "startswith" and node.args
                    and isinstance(node.args[0], ast.Constant) and node.args[0].value == "lp"):
                compared.append(f"{rel}:{node.lineno}")
    assert table == [], f"modules reading FILTER_CORNERS_HZ besides the resolver: {table}"
    assert compared == [], f"comparisons with a filter name outside the resolver: {compared}"


def test_the_scan_sees_a_forbidden_reader():
    bad = ast.parse("if spec == 'lp400' or spec in ('lp200', 'x'): c = FILTER_CORNERS_HZ[spec]")
    cmps = [n for n in ast.walk(bad) if isinstance(n, ast.Compare)]
    assert len(cmps) == 2 and all(
        any(_filter_name_literals(x) for x in [c.left, *c.comparators]) for c in cmps)
    assert any(isinstance(n, ast.Name) and n.id == "FILTER_CORNERS_HZ" for n in ast.walk(bad))
