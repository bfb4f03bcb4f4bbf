"""The reproduction report: every analysis of ``docs/analyses.md``, regenerated.

The studies (:mod:`adcs_mj.studies.report`) compute the report -- a JSON-able dict of
sections -- and this module turns it into files:

- :func:`render_markdown` -- ``index.md``, one section per analysis: its figures (PNG
  files next to it), its tables, the command that regenerates that section alone, and a
  closing section with the configuration, seed, settings and package versions;
- :func:`render_html` -- the same, self-contained (figures embedded as base64 PNG data
  URIs);
- :func:`write_report` -- ``results.json``, ``index.md`` and ``index.html``, atomically.

Sections are plain dicts (``number``, ``key``, ``title``, ``text``, ``figures``
[``{"file", "caption"}``], ``tables`` [``{"title", "columns", "rows", "note"}``],
``results``, ``command``, ``wall_time_s``), so a report can be re-rendered from
``results.json`` alone.
"""

from __future__ import annotations

import base64
import html
import math
import os
from pathlib import Path

from adcs_mj.jsonio import strict_json

__all__ = ["render_markdown", "render_html", "write_report", "format_cell"]


def format_cell(v) -> str:
    """A table cell as text: 4 significant digits, ``-`` for missing or non-finite."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-"
        return f"{v:.4g}"
    return str(v)


def _md_table(t: dict) -> str:
    lines = [f"**{t['title']}**", "",
             "| " + " | ".join(c.replace("|", "\\|") for c in t["columns"]) + " |",
             "|" + "|".join("---" for _ in t["columns"]) + "|"]
    for row in t["rows"]:
        lines.append("| " + " | ".join(format_cell(v).replace("|", "\\|") for v in row) + " |")
    if t.get("note"):
        lines += ["", f"*{t['note']}*"]
    return "\n".join(lines)


def _anchor(sec: dict) -> str:
    return f"s{sec['number']}-{sec['key']}"


def _provenance_rows(report: dict) -> list[list[str]]:
    st = report["settings"]
    rows = [["seed", str(st["seed"])], ["setting", "quick" if st["quick"] else "full"],
            ["configuration file", report.get("config_path") or "shipped thesis drive"],
            ["configuration hash (sha256 of the JSON)", report["config_sha256"][:16]],
            ["L_opt, V/V", f"{report['l_opt']:.6g}"]]
    rows += [[f"version: {k}", v] for k, v in report["versions"].items()]
    rows += [[f"machine: {k}", str(v)] for k, v in report["machine"].items()]
    return rows


def render_markdown(report: dict) -> str:
    """The report as Markdown (figures linked as PNG files next to ``index.md``)."""
    secs = [report["sections"][k] for k in sorted(report["sections"], key=int)]
    out = ["# adcs-mj reproduction report", "",
           "Every analysis of the source (docs/analyses.md), regenerated on the "
           "configured drive with the analytic model and the MuJoCo testbed.", "",
           f"Command: `{report['command']}`", ""]
    out += [f"{s['number']}. [{s['title']}](#{_anchor(s)})" for s in secs]
    out.append("")
    for s in secs:
        out += [f'<a id="{_anchor(s)}"></a>', "", f"## {s['number']}. {s['title']}", "",
                s["text"], ""]
        for fg in s["figures"]:
            out += [f"![{fg['caption']}]({fg['file']})", "", f"*{fg['caption']}*", ""]
        for t in s["tables"]:
            out += [_md_table(t), ""]
        out += ["Regenerate this section alone:", "", f"    {s['command']}", "",
                f"*Computed in {s.get('wall_time_s', 0.0):.1f} s.*", ""]
    out += ["## Configuration, seed and versions", "",
            "| item | value |", "|---|---|"]
    out += [f"| {a} | {b} |" for a, b in _provenance_rows(report)]
    out += ["", "The full configuration and every computed number: "
            "[results.json](results.json).", ""]
    return "\n".join(out)


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{border-bottom:2px solid #1f5fa8;padding-bottom:.2em}h2{margin-top:2em;color:#1f5fa8}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#eef3fa}td:first-child,th:first-child{text-align:left}
figure{margin:1em 0}img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#555}code,pre{background:#f4f4f4;padding:.1em .3em}
pre{padding:.5em;overflow-x:auto}.note{font-size:.85em;color:#555}
.table-wrap{overflow-x:auto}
@media print{body{max-width:none;margin:0;font-size:10pt}a{color:inherit}
figure,tr,img{break-inside:avoid;page-break-inside:avoid}
figcaption,h2,h3,.table-title{break-after:avoid;page-break-after:avoid}
thead{display:table-header-group}pre{white-space:pre-wrap}}
"""


def render_html(report: dict, out_dir: str | Path) -> str:
    """The report as one self-contained HTML page (figures embedded as base64 data URIs).

    Parameters
    ----------
    report : dict
        As written to ``results.json``.
    out_dir : path
        Directory holding the figure files to embed.
    """
    out_dir = Path(out_dir)
    esc = html.escape
    secs = [report["sections"][k] for k in sorted(report["sections"], key=int)]
    body = ["<h1>adcs-mj reproduction report</h1>",
            "<p>Every analysis of the source (docs/analyses.md), regenerated on the "
            "configured drive with the analytic model and the MuJoCo testbed.</p>",
            f"<p>Command: <code>{esc(report['command'])}</code></p>", "<ol>"]
    body += [f'<li><a href="#{_anchor(s)}">{esc(s["title"])}</a></li>' for s in secs]
    body.append("</ol>")
    for s in secs:
        body += [f'<h2 id="{_anchor(s)}">{s["number"]}. {esc(s["title"])}</h2>',
                 f"<p>{esc(s['text'])}</p>"]
        for fg in s["figures"]:
            data = base64.b64encode((out_dir / fg["file"]).read_bytes()).decode("ascii")
            body.append(f'<figure><img alt="{esc(fg["caption"])}" '
                        f'src="data:image/png;base64,{data}"><figcaption>{esc(fg["caption"])}'
                        "</figcaption></figure>")
        for t in s["tables"]:
            # a <thead> repeats on every printed page; the title stays with its table
            body.append(f'<p class="table-title"><strong>{esc(t["title"])}</strong></p>'
                        '<div class="table-wrap"><table><thead><tr>'
                        + "".join(f'<th scope="col">{esc(c)}</th>' for c in t["columns"])
                        + "</tr></thead><tbody>")
            for row in t["rows"]:
                cells = "".join(f"<td>{esc(format_cell(v))}</td>" for v in row)
                body.append(f"<tr>{cells}</tr>")
            body.append("</tbody></table></div>")
            if t.get("note"):
                body.append(f'<p class="note">{esc(t["note"])}</p>')
        body.append(f"<p>Regenerate this section alone:</p><pre>{esc(s['command'])}</pre>"
                    f'<p class="note">Computed in {s.get("wall_time_s", 0.0):.1f} s.</p>')
    body.append("<h2>Configuration, seed and versions</h2><table><thead><tr>"
                '<th scope="col">what</th><th scope="col">value</th></tr></thead><tbody>')
    body += [f"<tr><td>{esc(a)}</td><td>{esc(b)}</td></tr>" for a, b in _provenance_rows(report)]
    body.append('</tbody></table><p>The full configuration and every computed number: '
                '<a href="results.json">results.json</a>.</p>')
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            "<title>adcs-mj reproduction report</title><style>" + _CSS + "</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")


def write_report(report: dict, out_dir: str | Path) -> dict:
    """Write ``results.json``, ``index.md`` and ``index.html`` atomically; return their paths."""
    from adcs_mj.simulation.results import atomic_write

    out_dir = Path(out_dir)
    paths = {}
    for name, text in (("results.json", strict_json(report, indent=1)),
                       ("index.md", render_markdown(report)),
                       ("index.html", render_html(report, out_dir))):
        def write(tmp, text=text):
            Path(tmp).write_text(text, encoding="utf-8")
            os.chmod(tmp, 0o644)  # a report is for reading (mkstemp makes 0600)

        paths[name] = str(atomic_write(out_dir / name, write))
    return paths
