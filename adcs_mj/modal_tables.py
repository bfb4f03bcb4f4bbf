"""Modal tables of a drive file: ``[[actuator.modes]]`` and ``[[microactuator.modes]]``.

A modal table lists a transfer function's second-order terms,
``P(s) = sum_i residue_i / (s^2 + 2 damping_ratio_i w_i s + w_i^2)``, ``w_i = 2 pi
freq_hz_i``, one TOML table per row. The actuator's table starts with its rigid-body
term (``freq_hz = 0``, ``damping_ratio = 0``); a micro-actuator's has none (its static
gain is finite). Parsing and validation live here, apart from :mod:`adcs_mj.config`, so
every reader of a drive file (the benchmark, identification) checks a table the same way.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from adcs_mj.errors import ConfigError

__all__ = ["Mode", "parse_modes", "check_number", "check_int", "check_keys", "MODE_FIELDS"]

@dataclass(frozen=True)
class Mode:
    """One row of a modal table.

    Attributes
    ----------
    freq_hz : float
        Natural frequency, Hz (0 for the rigid-body term).
    damping_ratio : float
        Damping ratio, >= 0.
    residue : float
        Numerator r_i, output units s^-2 per unit input (m s^-2 for a head position).
    """

    freq_hz: float
    damping_ratio: float
    residue: float


#: The fields of one row, all required.
MODE_FIELDS = ("freq_hz", "damping_ratio", "residue")


def check_number(field: str, value: Any, *, low: float | None = None,
                 low_open: bool = False, allowed: str | None = None) -> float:
    """``value`` as a finite float, >= ``low`` (> ``low`` if ``low_open``), else ConfigError."""
    what = allowed or ("a finite number" + ("" if low is None else
                                            f" {'>' if low_open else '>='} {low:g}"))
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(field, value, what)
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(field, value, what)
    if low is not None and (x < low or (low_open and x == low)):
        raise ConfigError(field, value, what)
    return x


def check_int(field: str, value: Any, *, low: int = 0, high: int | None = None) -> int:
    """``value`` as an int in [low, high], else ConfigError."""
    what = f"an integer >= {low}" + ("" if high is None else f" and <= {high}")
    if isinstance(value, bool) or not isinstance(value, int) or value < low \
            or (high is not None and value > high):
        raise ConfigError(field, value, what)
    return int(value)


def check_keys(field: str, table: Any, allowed: Sequence[str],
               required: Sequence[str] = ()) -> Mapping[str, Any]:
    """Refuse a non-table, an unknown key or a missing required key of ``[field]``."""
    if not isinstance(table, Mapping):
        raise ConfigError(field, table, "a TOML table")
    for key in table:
        if key not in allowed:
            raise ConfigError(f"{field}.{key}", table[key],
                              f"a known field of [{field}], one of {sorted(allowed)}")
    for key in required:
        if key not in table:
            raise ConfigError(f"{field}.{key}", None, f"a value (required in [{field}])")
    return table


def parse_modes(field: str, rows: Any, *, rigid_body: bool) -> tuple[Mode, ...]:
    """Parse and validate a modal table.

    Parameters
    ----------
    field : str
        Dotted name of the table, e.g. ``"actuator.modes"`` (for messages).
    rows : list of dict
        The TOML array of tables.
    rigid_body : bool
        ``True``: the first row must be the rigid-body term (``freq_hz = 0``,
        ``damping_ratio = 0``) and no other row may have ``freq_hz = 0``.
        ``False``: every ``freq_hz`` must be > 0 (a finite static gain).

    Returns
    -------
    tuple of Mode

    Raises
    ------
    ConfigError
        Naming the row's field (``actuator.modes[3].damping_ratio``), the value and
        what is allowed.
    """
    if not isinstance(rows, list) or not rows:
        raise ConfigError(field, rows, "a non-empty array of tables [[...]] with "
                          f"{', '.join(MODE_FIELDS)}")
    modes = []
    for i, row in enumerate(rows):
        name = f"{field}[{i}]"
        check_keys(name, row, MODE_FIELDS, MODE_FIELDS)
        f = check_number(f"{name}.freq_hz", row["freq_hz"], low=0.0)
        z = check_number(f"{name}.damping_ratio", row["damping_ratio"], low=0.0,
                         allowed="a finite number >= 0 (a damping ratio)")
        r = check_number(f"{name}.residue", row["residue"])
        if r == 0.0:
            raise ConfigError(f"{name}.residue", row["residue"], "a finite number != 0 "
                              "(a row of zero residue contributes nothing: leave it out)")
        if rigid_body and i == 0 and (f != 0.0 or z != 0.0):
            raise ConfigError(f"{name}.freq_hz", row["freq_hz"],
                              "0 (the first row is the rigid-body term: freq_hz = 0, "
                              "damping_ratio = 0)")
        if f == 0.0 and (not rigid_body or i > 0):
            raise ConfigError(f"{name}.freq_hz", row["freq_hz"],
                              "a finite number > 0 (" + ("only the first row is the "
                                                         "rigid-body term" if rigid_body
                                                         else "this actuator has no "
                                                         "rigid-body term") + ")")
        modes.append(Mode(f, z, r))
    return tuple(modes)
