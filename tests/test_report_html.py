"""The HTML report as browsers and printers expect it, and factor plots that do not
mislead (issue 21). ``scripts/check_report_browser.py`` opens a real report in
headless Chromium; these tests check the same structure without a browser."""

from __future__ import annotations

import math
import re
from html.parser import HTMLParser

import numpy as np

from adcs_mj.viz.plots import plot_chain_improvements
from adcs_mj.viz.report import render_html


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.stack, self.tables, self.theads, self.meta, self.links = [], 0, 0, [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self.tables += 1
        if tag == "thead" and self.stack and self.stack[-1] == "table":
            self.theads += 1
        if tag == "meta":
            self.meta.append(a)
        if tag == "a":
            self.links.append(a.get("href"))
        if tag not in ("meta", "img", "br"):
            self.stack.append(tag)

    def handle_endtag(self, tag):
        while self.stack and self.stack.pop() != tag:
            pass


def _report(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    fig.savefig(tmp_path / "f.png")
    plt.close(fig)
    section = {"number": 1, "key": "impact", "title": "Impact", "text": "t",
               "figures": [{"file": "f.png", "caption": "a figure"}],
               "tables": [{"title": "T", "columns": ["a", "b"], "rows": [[1, 2.5]]},
                          {"title": "U", "columns": ["c"], "rows": [[None]], "note": "n"}],
               "command": "adcs-mj reproduce --only 1", "wall_time_s": 0.1}
    return {"command": "adcs-mj reproduce", "sections": {"1": section},
            "settings": {"seed": 0, "quick": True}, "config_sha256": "0" * 64,
            "l_opt": 3.8e-4, "versions": {"adcs-mj": "0.1.0"}, "machine": {"cpus": 2}}


def test_html_has_thead_viewport_print_css_and_results_link(tmp_path):
    page = render_html(_report(tmp_path), tmp_path)
    tags = _Tags()
    tags.feed(page)
    assert tags.tables == 3 and tags.theads == 3  # two section tables + provenance
    assert any(m.get("name") == "viewport" and "width=device-width" in m.get("content", "")
               for m in tags.meta)
    assert "results.json" in tags.links
    css = re.search(r"<style>(.*?)</style>", page, re.S).group(1)
    printed = css[css.index("@media print"):]
    assert "thead{display:table-header-group}" in printed  # repeated on each page
    assert re.search(r"figure[^{]*\{[^}]*break-inside:avoid", printed)  # caption kept
    assert "figcaption" in printed


def test_factor_bars_start_at_1x_on_a_log_axis_with_a_reference_line():
    res = {"cases": [["x", 80.0], ["random", "rv-enterprise"]],
           "rows": {"ideal": [89.9, 25.0], "mismatch": [0.6, 24.0], "cancelled": [math.inf, 3.0]}}
    fig = plot_chain_improvements(res)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"
    bars = ax.patches
    assert len(bars) == 6
    lefts = [b.get_x() for b in bars]
    rights = sorted(b.get_x() + b.get_width() for b in bars)
    assert all(x == 1.0 for x in lefts)  # from 1x, not from the axis' edge
    # a factor below 1 points left of the 1x line; 25x reaches 25
    ends = {round(b.get_x() + b.get_width(), 6) for b in bars}
    assert {0.6, 89.9, 25.0, 24.0, 3.0} <= ends
    lo, hi = ax.get_xlim()
    assert lo < 0.6 and hi > max(rights)  # no bar end is off the axis
    assert any(np.allclose(ln.get_xdata(), 1.0) for ln in ax.get_lines())  # the 1x line
    assert any("unbounded" in t.get_text() for t in ax.texts)  # inf is shown, not lost
    assert "x" in ax.get_xlabel() and "1x" in ax.get_xlabel()


def test_gain_error_plot_keeps_an_unbounded_factor_on_the_axis():
    from adcs_mj.viz.plots import plot_gain_error

    fig = plot_gain_error([0.0, 0.1, 0.2], [math.inf, 10.0, 5.0], reference=False)
    ax = fig.axes[0]
    marks = [ln for ln in ax.get_lines() if "unbounded" in ln.get_label()]
    assert len(marks) == 1
    x, y = marks[0].get_data()
    assert list(x) == [0.0] and y[0] == ax.get_ylim()[1]  # at e = 0, on the top edge
    assert ax.get_yscale() == "log"
