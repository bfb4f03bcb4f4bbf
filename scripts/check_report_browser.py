"""Open a ``reproduce`` report in a real headless browser: screenshots, a PDF, checks.

    adcs-mj reproduce --quick --only 11,12 --out renders/report
    python scripts/check_report_browser.py renders/report [--out renders/report-browser]

Chromium from the distribution's packages (``apt-get install chromium``) loads
``index.html`` as a reader would and writes, into ``--out``:

- ``desktop.png`` (1280 px wide) and ``phone.png`` (390 px, where the viewport tag
  matters), full-page screenshots to look at;
- ``print.pdf``, the page printed (the print CSS keeps captions with their figures and
  repeats table headers on each page);
- ``dom.html``, the document as the browser parsed it.

It checks, and exits 1 naming what fails: the page has a viewport tag; every table has a
``<thead>`` (so print repeats it); the print CSS keeps figures whole; the page links
``results.json``; the browser laid out every figure (``<img>`` with a non-zero natural
size) and the PDF has pages. Exit 2 when no Chromium is found.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "chrome")
#: run in the page after load: what the browser made of the figures and tables
_PROBE = """
<script>
window.addEventListener('load', () => {
  const imgs = [...document.images];
  const out = {
    images: imgs.length,
    images_laid_out: imgs.filter(
      i => i.naturalWidth > 0 && i.getBoundingClientRect().width > 0).length,
    tables: document.querySelectorAll('table').length,
    tables_with_thead: document.querySelectorAll('table > thead').length,
    viewport: !!document.querySelector('meta[name=viewport]'),
    results_link: !!document.querySelector('a[href="results.json"]'),
  };
  document.body.setAttribute('data-probe', JSON.stringify(out));
});
</script>
"""


def _browser() -> str | None:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


def _run(browser: str, *args: str, timeout: float = 180.0) -> subprocess.CompletedProcess:
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
           "--no-first-run", "--disable-dev-shm-usage", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def check(report_dir: Path, out: Path) -> list[str]:
    """Screenshots, PDF and DOM of ``report_dir/index.html`` into ``out``; the failures."""
    browser = _browser()
    if browser is None:
        raise FileNotFoundError("no Chromium found (apt-get install chromium)")
    page = report_dir / "index.html"
    text = page.read_text(encoding="utf-8")
    out.mkdir(parents=True, exist_ok=True)
    failures = []
    # a copy with the probe beside the original, so results.json resolves alike
    with tempfile.NamedTemporaryFile("w", suffix=".html", dir=report_dir, delete=False,
                                     encoding="utf-8") as fh:
        fh.write(text.replace("</body>", _PROBE + "</body>"))
        probed = Path(fh.name)
    try:
        url = probed.resolve().as_uri()
        dom = _run(browser, "--virtual-time-budget=10000", "--dump-dom", url)
        (out / "dom.html").write_text(dom.stdout, encoding="utf-8")
        m = re.search(r'data-probe="([^"]*)"', dom.stdout)
        if not m:
            failures.append("the page did not load in the browser (no probe result)")
        else:
            import html
            import json

            probe = json.loads(html.unescape(m.group(1)))
            print(f"browser: {probe}")
            if not probe["viewport"]:
                failures.append("no <meta name=viewport>")
            if probe["tables_with_thead"] != probe["tables"]:
                failures.append(f"{probe['tables'] - probe['tables_with_thead']} of "
                                f"{probe['tables']} tables have no <thead>")
            if probe["images_laid_out"] != probe["images"]:
                failures.append(f"{probe['images'] - probe['images_laid_out']} of "
                                f"{probe['images']} figures not laid out")
            if not probe["results_link"]:
                failures.append("no link to results.json")
        for name, size in (("desktop.png", "1280,2400"), ("phone.png", "390,2400")):
            shot = _run(browser, f"--window-size={size}", f"--screenshot={out / name}",
                        "--virtual-time-budget=10000", page.resolve().as_uri())
            if not (out / name).exists():
                failures.append(f"no screenshot {name}: {shot.stderr.strip()[-200:]}")
        pdf = _run(browser, f"--print-to-pdf={out / 'print.pdf'}", "--no-pdf-header-footer",
                   "--virtual-time-budget=10000", page.resolve().as_uri())
        data = (out / "print.pdf").read_bytes() if (out / "print.pdf").exists() else b""
        pages = len(re.findall(rb"/Type\s*/Page[^s]", data))
        print(f"print.pdf: {pages} pages")
        if pages == 0:
            failures.append(f"no printed PDF: {pdf.stderr.strip()[-200:]}")
    finally:
        probed.unlink()
    if "@media print" not in text or "break-inside:avoid" not in text:
        failures.append("no print CSS keeping figures whole")
    return failures


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("report", help="a folder written by adcs-mj reproduce")
    p.add_argument("--out", default=None, help="where the screenshots and the PDF go "
                   "(default: REPORT-browser beside the report)")
    args = p.parse_args(argv)
    report = Path(args.report)
    out = Path(args.out) if args.out else report.with_name(report.name + "-browser")
    try:
        failures = check(report, out)
    except FileNotFoundError as exc:
        print(f"check_report_browser: {exc}", file=sys.stderr)
        return 2
    for f in failures:
        print(f"FAIL: {f}")
    print(f"wrote {out}/desktop.png, phone.png, print.pdf, dom.html")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
