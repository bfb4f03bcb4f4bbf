"""FITTED.toml: the base drive file with the identified values written into its ``[hda]``.

The base file's text is edited line by line, so its comments, its other sections and
its layout stay as the user wrote them: a ``key = value`` line of ``[hda]`` gets the
fitted value (its comment replaced by the standard error), a field the file did not
set is added at the end of the table, and a file without ``[hda]`` gets one. The
result is parsed back and compared with the fitted values; a layout the line editor
cannot follow (``hda.x = ...`` dotted keys, an inline table) falls back to the whole
configuration written out (:func:`adcs_mj.tomlio.config_toml`, the project's config
writer).
"""

from __future__ import annotations

import math
import re
import sys

from adcs_mj.config import DriveConfig, config_from_dict

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["fitted_toml", "format_value"]

_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\- ]+?)\s*\]\s*(#.*)?$")
_TABLE_ARRAY = re.compile(r"^\s*\[\[")


def format_value(v: float) -> str:
    """A float as TOML, ten significant digits (the fit's values are not exact)."""
    return repr(float(f"{float(v):.10g}"))


def _key_line(key: str) -> re.Pattern:
    return re.compile(rf"^(\s*{re.escape(key)}\s*=\s*)([^#]*?)(\s*#.*)?$")


def _edit(text: str, values: dict, notes: dict) -> str:
    lines = text.splitlines()
    start = end = None
    for i, ln in enumerate(lines):
        m = _HEADER.match(ln)
        is_header = bool(m) or bool(_TABLE_ARRAY.match(ln))
        if start is None and m and m.group(1) == "hda":
            start = i
        elif start is not None and is_header:
            end = i
            break
    if start is None:
        block = ["", "[hda]                                 # identified by adcs-mj identify"]
        block += [f"{k} = {format_value(v)}  # {notes[k]}" for k, v in values.items()]
        return "\n".join(lines + block) + "\n"
    end = len(lines) if end is None else end
    todo = dict(values)
    last_key = start
    for i in range(start + 1, end):
        for key in list(todo):
            m = _key_line(key).match(lines[i])
            if m:
                lines[i] = f"{m.group(1)}{format_value(todo.pop(key))}  # {notes[key]}"
                break
        if re.match(r"^\s*[A-Za-z0-9_]+\s*=", lines[i]):
            last_key = i
    added = [f"{k} = {format_value(v)}  # {notes[k]}" for k, v in todo.items()]
    lines[last_key + 1:last_key + 1] = added
    return "\n".join(lines) + "\n"


def fitted_toml(base_text: str, base: DriveConfig, values: dict, std: dict,
                header: list[str]) -> str:
    """The base file's text with ``[hda]`` set to ``values``.

    Parameters
    ----------
    base_text : str
        The base drive file (TOML).
    base : DriveConfig
        That file loaded (for the fall-back writer).
    values, std : dict
        Fitted fields of ``[hda]`` and their standard errors.
    header : list of str
        Comment lines put at the top (what made the file).

    Returns
    -------
    str
        TOML whose ``[hda]`` holds ``values`` (checked by parsing it back).
    """
    notes = {k: ("identified, std " + (f"{std[k]:.3g}" if math.isfinite(std[k])
                                       else "undetermined")) for k in values}
    top = "".join(f"# {h}\n" for h in header)
    text = top + _edit(base_text, values, notes)
    try:
        got = tomllib.loads(text).get("hda", {})
        same = all(math.isclose(got.get(k, math.nan), float(format_value(v)), rel_tol=0,
                                abs_tol=0) for k, v in values.items())
    except tomllib.TOMLDecodeError:
        same = False
    if same:
        return text
    from adcs_mj.tomlio import config_toml

    cfg = config_from_dict({"hda": {k: float(format_value(v)) for k, v in values.items()}},
                           base=base)
    return config_toml(cfg, header)
