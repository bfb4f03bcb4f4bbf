"""The report as a registry of sections: one module each, prose in Markdown templates.

The registry (adcs_mj/studies/report/registry.py) is the one list of sections; every
section module declares its number, key, title, run and template once; every template
ships as package data and every block in it is one its section renders (and the other
way round); the template language (blocks, Markdown joining, str.format_map fields, the
``cell`` spec) is checked against str.format and format_cell; and a section added in a
package of its own (a module, a template, one line of a list) runs through build_report.
"""

from __future__ import annotations

import ast
import json
import math
import string
import sys
import textwrap
from importlib import resources
from pathlib import Path

import pytest

from adcs_mj.config import DriveConfig
from adcs_mj.errors import OptionError
from adcs_mj.studies import report as rp
from adcs_mj.studies.report import registry
from adcs_mj.studies.report.core import Prose, Section, load_prose
from adcs_mj.viz.report import format_cell

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PKG = "adcs_mj.studies.report"


def test_analyses_are_the_registry_in_order():
    secs = registry.SECTIONS
    assert list(secs) == list(range(1, len(registry.SECTION_MODULES) + 1))
    assert rp.ANALYSES == {n: (s.key, s.title) for n, s in secs.items()}
    for name, (n, sec) in zip(registry.SECTION_MODULES, secs.items(), strict=True):
        # the file names carry the number and the key: sNN_key.py beside sNN_key.md
        assert name == f"s{n:02d}_{sec.key}", name
        assert sec.template == f"{name}.md"
        assert sec.run.__module__ == f"{PKG}.{name}"
        assert sec.package == PKG
    assert rp.parse_only(None) == list(secs)
    with pytest.raises(OptionError, match=f"from 1 to {len(secs)}"):
        rp.parse_only(str(len(secs) + 1))


def test_templates_are_package_data():
    """pyproject.toml lists the package and its *.md, so an installed wheel finds them."""
    setup = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert PKG in setup["packages"]
    assert "*.md" in setup["package-data"][PKG]
    for sec in registry.SECTIONS.values():
        assert resources.files(PKG).joinpath(sec.template).is_file(), sec.template


def _calls(tree: ast.AST, attr: str) -> list[ast.Call]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
            if name == attr:
                out.append(node)
    return out


def _first_literal(call: ast.Call) -> str | None:
    if call.args and isinstance(call.args[0], ast.Constant) and isinstance(call.args[0].value,
                                                                           str):
        return call.args[0].value
    return None


@pytest.mark.parametrize("name", registry.SECTION_MODULES)
def test_every_block_is_rendered_and_every_rendered_block_exists(name):
    """Read the section's source (ast): the blocks it asks for are in its template, and
    its template has no block nobody renders."""
    sec = next(s for s in registry.SECTIONS.values() if s.template == f"{name}.md")
    prose = load_prose(sec.template)
    tree = ast.parse((ROOT / "adcs_mj/studies/report" / f"{name}.py").read_text())
    wanted = set()
    for call in _calls(tree, "figure"):
        wanted.add(f"caption.{_first_literal(call)}")
    for call in _calls(tree, "table"):
        t = _first_literal(call)
        wanted.add(f"table.{t}.title")
        notes = [k.value.value for k in call.keywords if k.arg == "note_block"]
        wanted.update(notes or ([f"table.{t}.note"] if f"table.{t}.note" in prose else []))
    for call in _calls(tree, "prose"):
        wanted.add(_first_literal(call))
    assert None not in wanted and "caption.None" not in wanted, "block names are literals"
    assert wanted - set(prose.blocks) == set(), f"{name}: blocks missing from its template"
    assert set(prose.blocks) - wanted == set(), f"{name}: blocks no code renders"
    assert "text" in prose
    for block, body in prose.blocks.items():
        list(string.Formatter().parse(body))  # raises on an unbalanced brace
        assert "\n" not in body or "\n\n" in body, block


def test_template_language():
    src = textwrap.dedent("""\
        A comment before the first block is not part of any.
        ## text

        Two lines of a paragraph
        join with one space: {x:.3g} and {y:cell}.

        A second paragraph, {name!r}, {{braces}}.
        ## table.t.title
        Only {n} items
        """)
    prose = Prose.parse(src, "toy.md")
    assert set(prose.blocks) == {"text", "table.t.title"}
    x, y = 2.0 / 3.0, 12345.678
    assert prose("text", x=x, y=y, name="lp400") == (
        f"Two lines of a paragraph join with one space: {x:.3g} and {format_cell(y)}.\n\n"
        "A second paragraph, 'lp400', {braces}.")
    assert prose("text", x=1.0, y=None, name="").split(" and ")[1].startswith("-.")
    assert prose("text", x=1.0, y=math.nan, name="").split(" and ")[1].startswith("-.")
    assert prose("table.t.title", n=3) == "Only 3 items"
    with pytest.raises(KeyError, match=r"toy.md, block 'table.t.title': no value for field 'n'"):
        prose("table.t.title")
    with pytest.raises(KeyError, match="no block 'caption.x'"):
        prose("caption.x")
    with pytest.raises(ValueError, match=r"toy.md:3: block 'a' appears twice"):
        Prose.parse("## a\nx\n## a\n", "toy.md")
    with pytest.raises(ValueError, match=r"block name 'Table X' is not allowed"):
        Prose.parse("## Table X\n", "toy.md")


def test_the_registry_rejects_a_bad_list():
    with pytest.raises(ValueError, match="number 1 does not follow 2"):
        registry.load_sections(("s02_windup", "s01_impact"))
    with pytest.raises(ValueError, match="number 1 does not follow 1"):
        registry.load_sections(("s01_impact", "s01_impact"))
    with pytest.raises(ValueError, match="'core' declares no SECTION"):
        registry.load_sections(("core",))


TOY_PY = '''
from adcs_mj.studies.report.core import Section


def run(ctx):
    import matplotlib.figure

    fig = matplotlib.figure.Figure(figsize=(2, 2))
    fig.add_subplot().plot([0, 1], [0, ctx.cfg.l_opt])
    tables = [ctx.table("gain", ["quantity", "value"], [["L_opt", ctx.cfg.l_opt]],
                        seed=ctx.settings.seed)]
    return {"text": ctx.prose("text", l_opt=ctx.cfg.l_opt), "tables": tables,
            "figures": [ctx.figure("line", fig)], "results": {"l_opt": ctx.cfg.l_opt}}


SECTION = Section(1, "toy", "A toy section", run, "s01_toy.md")
'''

TOY_MD = '''
## text

The optimal gain is
{l_opt:.6g} V/V.

## caption.line

A line to L_opt.

## table.gain.title

The gain

## table.gain.note

seed {seed}
'''


def test_a_section_is_a_module_a_template_and_one_line(tmp_path, monkeypatch):
    """A section in a package of its own: its module, its template, one entry of a list;
    build_report runs it and writes its text, table, figure and command."""
    pkg = tmp_path / "toyreport"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "s01_toy.py").write_text(TOY_PY)
    (pkg / "s01_toy.md").write_text(TOY_MD)
    monkeypatch.syspath_prepend(str(tmp_path))
    secs = registry.load_sections(("s01_toy",), package="toyreport")
    assert isinstance(secs[1], Section) and secs[1].package == "toyreport"
    cfg = DriveConfig()
    out = tmp_path / "out"
    rep = rp.build_report(cfg, out, quick=True, seed=3, quiet=True, sections=secs)
    sec = json.loads((out / "results.json").read_text())["sections"]["1"]
    assert sec["text"] == f"The optimal gain is {cfg.l_opt:.6g} V/V."
    assert sec["tables"][0] == {"title": "The gain", "columns": ["quantity", "value"],
                                "rows": [["L_opt", cfg.l_opt]], "note": "seed 3"}
    assert sec["figures"] == [{"file": "s01_line.png", "caption": "A line to L_opt."}]
    assert (out / "s01_line.png").read_bytes()[:4] == b"\x89PNG"
    assert sec["command"] == f"adcs-mj reproduce --out {out} --quick --seed 3 --only 1"
    assert rep["sections"]["1"]["results"] == {"l_opt": cfg.l_opt}
    assert "## 1. A toy section" in (out / "index.md").read_text()
    with pytest.raises(OptionError, match="from 1 to 1"):
        rp.build_report(cfg, out, only=[2], quiet=True, sections=secs)
