"""The README's Python example runs, and prints what its comments say it prints."""

from __future__ import annotations

import contextlib
import io
import math
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _python_block() -> str:
    text = README.read_text()
    block = re.search(r"### From Python\s+```python\n(.*?)```", text, re.S)
    assert block, "README has a 'From Python' example"
    return block.group(1)


def _agrees(shown: str, value: float) -> bool:
    """``value`` rounds to ``shown`` (to the digits the README gives)."""
    mant = shown.lower().split("e")[0].lstrip("+-")
    digits = len(mant.replace(".", "").lstrip("0")) or 1
    return math.isclose(float(shown), value, rel_tol=0.6 * 10 ** (1 - digits))


def test_readme_python_example_prints_what_it_says(tmp_path, monkeypatch):
    code = _python_block()
    monkeypatch.chdir(tmp_path)  # the example saves a file
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    printed = out.getvalue().splitlines()
    claims = [line.split("#", 1)[1] for line in code.splitlines()
              if line.startswith("print(") and "#" in line]
    assert claims and len(printed) >= len(claims)
    for line, claim in zip(printed, claims, strict=False):  # the last print: no claim
        values = [float(v) for v in line.split()]
        shown = NUMBER.findall(claim)[:len(values)]
        assert len(shown) == len(values), (line, claim)
        for s, v in zip(shown, values, strict=True):
            assert _agrees(s, v), f"README says {s}, the code prints {v} ({claim.strip()})"
    assert (tmp_path / "seek400.npz").exists()
