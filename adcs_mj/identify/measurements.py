"""Measured frequency responses in: CSV tables, time records (H1 by Welch), UFF dataset 58.

A shaker test drives the frame along one axis and measures the HDA's accelerations at
the mount centre; its frequency response is the model's own ``T`` column
(:func:`adcs_mj.analytic.hda_transfer_matrix`), outputs named as in the files:

- ``hda_x_dd``, ``hda_y_dd``: HDA translational acceleration, (m/s^2) per (m/s^2)
  of frame acceleration (per rad/s^2 for a frame driven about theta);
- ``hda_theta_dd``: HDA angular acceleration, (rad/s^2) per (m/s^2).

Every reader returns a :class:`MeasuredFRF` (or raises :class:`~adcs_mj.errors.OptionError`
naming the option, the file, what arrived and what is allowed), so the fit never sees
an unchecked number. The formats are in ``docs/identify.md``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adcs_mj.errors import OptionError

__all__ = [
    "SHAKER_AXES", "SHAKER_OUTPUTS", "MODEL_OUTPUT", "LOW_COHERENCE",
    "MeasuredFRF", "read_table", "read_frf_csv", "write_frf_csv", "frf_from_time", "read_time_csv",
    "read_uff58", "parse_axis_spec",
]

#: Frame axes a shaker can drive (the model's frame inputs ``xs_dd, ys_dd, thetas_dd``).
SHAKER_AXES = ("x", "y", "theta")
#: Output names in measurement files, in the order of every response array.
SHAKER_OUTPUTS = ("hda_x_dd", "hda_y_dd", "hda_theta_dd")
#: Each file output's name among :data:`adcs_mj.analytic.HDA_OUTPUTS`.
MODEL_OUTPUT = {"hda_x_dd": "x_dd", "hda_y_dd": "y_dd", "hda_theta_dd": "theta_dd"}
#: Magnitude-squared coherence below which an H1 point counts as low (reported, marked).
LOW_COHERENCE = 0.9


@dataclass(frozen=True)
class MeasuredFRF:
    """One shaker test: frame acceleration on ``axis`` to some of the HDA's accelerations.

    Attributes
    ----------
    axis : str
        Driven frame axis, one of :data:`SHAKER_AXES`.
    freqs_hz : ndarray, shape (n,)
        Strictly increasing frequencies > 0, Hz.
    outputs : tuple of str
        The measured outputs (a subset of :data:`SHAKER_OUTPUTS`, in that order).
    response : ndarray of complex, shape (n, len(outputs))
        Output per frame acceleration (units in the module docstring).
    coherence : ndarray, shape (n, len(outputs)), or None
        Magnitude-squared coherence of an H1 estimate (``None`` for a given FRF).
    source : str
        Where it came from (the option and file), for messages and the record.
    averages : int
        Welch segments averaged (0 for a given FRF).
    """

    axis: str
    freqs_hz: np.ndarray
    outputs: tuple
    response: np.ndarray
    coherence: np.ndarray | None = None
    source: str = ""
    averages: int = 0

    @property
    def weights(self) -> np.ndarray:
        """Least-squares weight of each point, shape (n, len(outputs)).

        1 for a given FRF. For an H1 estimate, the inverse of its relative variance
        ``(1 - g) / (2 n_avg g)`` (Bendat and Piersol), normalised to a largest weight
        of 1, so points of low coherence ``g`` count for less.
        """
        if self.coherence is None:
            return np.ones(self.response.shape)
        g = np.clip(self.coherence, 1e-12, 1.0 - 1e-12)
        w = g / (1.0 - g)
        return w / w.max()


def parse_axis_spec(option: str, text: str) -> tuple[str, str]:
    """``"x=FILE"`` -> ``("x", "FILE")``; an :class:`OptionError` naming ``option`` else."""
    axis, sep, path = str(text).partition("=")
    if not sep or axis not in SHAKER_AXES or not path:
        raise OptionError(option, text, f"AXIS=FILE with AXIS one of {list(SHAKER_AXES)}")
    return axis, path


def _bad(source: str, what: str, value, allowed: str) -> OptionError:
    return OptionError(f"{source}: {what}" if what else source, value, allowed)


def read_table(path: str | Path, source: str) -> tuple[list[str], np.ndarray]:
    """A numeric CSV table: ``#`` comment lines, one header row, then rows of numbers.

    Returns
    -------
    header : list of str
        Column names (stripped).
    data : ndarray, shape (rows, columns)

    Raises
    ------
    OptionError
        Unreadable file, no header, a duplicate column, a ragged row, a non-number,
        NaN or infinity (named with its row and column).
    """
    try:
        # utf-8-sig: a spreadsheet's "CSV UTF-8" starts with a byte-order mark
        text = Path(path).read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        why = getattr(exc, "strerror", None) or str(exc)
        raise _bad(source, "", str(path), f"a readable UTF-8 CSV file ({why})") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise _bad(source, "", str(path), "a header row and rows of numbers")
    rows = list(csv.reader(lines))
    header = [h.strip() for h in rows[0]]
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise _bad(source, "column", dup[0], "each column named once")
    data = np.empty((len(rows) - 1, len(header)))
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise _bad(source, f"data row {i - 1}", ",".join(row),
                       f"{len(header)} comma-separated values, as in the header")
        for j, cell in enumerate(row):
            try:
                v = float(cell)
            except ValueError:
                raise _bad(source, f"data row {i - 1}, column {header[j]}", cell.strip(),
                           "a number") from None
            if not math.isfinite(v):
                raise _bad(source, f"data row {i - 1}, column {header[j]}", cell.strip(),
                           "a finite number (no NaN or infinity)")
            data[i - 2, j] = v
    return header, data


def _check_freqs(source: str, freqs: np.ndarray) -> None:
    if freqs.size == 0:
        raise _bad(source, "freq_hz", "no rows", "at least one frequency")
    if not np.all(freqs > 0):
        raise _bad(source, "freq_hz", float(freqs[np.argmin(freqs)]), "frequencies > 0 Hz")
    step = np.diff(freqs)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0])
        what = "a duplicate" if step[k] == 0 else "a decreasing"
        raise _bad(source, "freq_hz", float(freqs[k + 1]),
                   f"strictly increasing frequencies ({what} value follows {freqs[k]:g} Hz)")


def read_frf_csv(path: str | Path, axis: str, *, option: str = "--shaker") -> MeasuredFRF:
    """A shaker FRF from CSV: ``freq_hz`` and per output ``_re,_im`` or ``_mag_db,_phase_deg``.

    Parameters
    ----------
    path : str or Path
    axis : str
        The driven frame axis, one of :data:`SHAKER_AXES`.
    option : str
        The option the file came with, for messages.

    Returns
    -------
    MeasuredFRF

    Raises
    ------
    OptionError
        No ``freq_hz`` column, an unknown or unpaired column, no output, frequencies
        that are not strictly increasing and > 0, or a bad number.
    """
    source = f"{option} {axis}={path}"
    header, data = read_table(path, source)
    if "freq_hz" not in header:
        raise _bad(source, "columns", ",".join(header), "a column freq_hz")
    cols = {h: data[:, j] for j, h in enumerate(header)}
    pairs = {"re": "im", "mag_db": "phase_deg"}
    known = {"freq_hz"} | {f"{o}_{p}" for o in SHAKER_OUTPUTS for kv in pairs.items()
                           for p in kv}
    for h in header:
        if h not in known:
            raise _bad(source, "column", h,
                       "freq_hz or <output>_re/_im or <output>_mag_db/_phase_deg with "
                       f"<output> one of {list(SHAKER_OUTPUTS)}")
    outputs, resp = [], []
    for out in SHAKER_OUTPUTS:
        forms = [(a, b) for a, b in pairs.items() if f"{out}_{a}" in cols or f"{out}_{b}" in cols]
        if not forms:
            continue
        if len(forms) > 1:
            raise _bad(source, "columns", f"{out}_re/_im and {out}_mag_db/_phase_deg",
                       "one form per output")
        a, b = forms[0]
        for c in (f"{out}_{a}", f"{out}_{b}"):
            if c not in cols:
                raise _bad(source, "columns", ",".join(header), f"a column {c} (the pair of "
                           f"{out}_{b if c.endswith(a) else a})")
        x, y = cols[f"{out}_{a}"], cols[f"{out}_{b}"]
        resp.append(x + 1j * y if a == "re" else 10.0 ** (x / 20.0) * np.exp(1j * np.radians(y)))
        outputs.append(out)
    if not outputs:
        raise _bad(source, "columns", ",".join(header),
                   f"at least one measured output among {list(SHAKER_OUTPUTS)}")
    freqs = cols["freq_hz"]
    _check_freqs(source, freqs)
    return MeasuredFRF(axis=axis, freqs_hz=freqs.copy(), outputs=tuple(outputs),
                       response=np.column_stack(resp), source=source)


def write_frf_csv(meas: MeasuredFRF, path: str | Path, *, comment: str = "") -> Path:
    """Write a shaker FRF in the CSV form :func:`read_frf_csv` reads (``_re``/``_im``).

    Parameters
    ----------
    meas : MeasuredFRF
    path : str or Path
        Written atomically.
    comment : str
        Put on ``#`` lines above the header (default: the measurement's source).

    Returns
    -------
    Path
    """
    from adcs_mj.simulation.results import atomic_write

    lines = [f"# {c}" for c in (comment or meas.source or "").splitlines() if c]
    lines.append("# frame " + meas.axis + " acceleration to the HDA's accelerations at the "
                 "mount centre, (m/s^2 or rad/s^2) per frame acceleration")
    lines.append(",".join(["freq_hz"] + [f"{o}_{p}" for o in meas.outputs for p in ("re", "im")]))
    for k, f in enumerate(meas.freqs_hz):
        vals = [repr(float(f))]
        for h in meas.response[k]:
            vals += [repr(float(h.real)), repr(float(h.imag))]
        lines.append(",".join(vals))
    text = "\n".join(lines) + "\n"
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def frf_from_time(t_s, frame_acc, outputs: dict, axis: str, *, source: str = "",
                  nperseg: int | None = None, band_hz: tuple | None = None) -> MeasuredFRF:
    """H1 estimate and coherence from time records by Welch averaging (``scipy.signal``).

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Sample times, s: uniform (to 1e-6 of the step) and increasing.
    frame_acc : array_like, shape (n,)
        The frame's measured acceleration along ``axis`` (the reference), m/s^2 or rad/s^2.
    outputs : dict
        ``{"hda_x_dd": array, ...}``: measured outputs, same length.
    axis : str
        One of :data:`SHAKER_AXES`.
    nperseg : int, optional
        Welch segment length; default the power of two giving at least 16 segments
        (Hann window, half overlap).
    band_hz : (float, float), optional
        Keep frequencies in ``[lo, hi]``; default: every frequency > 0 where the
        reference's power spectral density exceeds 1e-6 of its peak (where the shaker
        put energy).

    Returns
    -------
    MeasuredFRF
        ``H1 = G_xy / G_xx`` and ``coherence = |G_xy|^2 / (G_xx G_yy)`` per output.
    """
    from scipy import signal

    t = np.asarray(t_s, dtype=float)
    x = np.asarray(frame_acc, dtype=float)
    if t.size < 64:
        raise _bad(source, "t_s", f"{t.size} samples", "at least 64 samples")
    dt = np.diff(t)
    h = float(np.median(dt))
    if not h > 0 or np.max(np.abs(dt - h)) > 1e-6 * h:
        raise _bad(source, "t_s", f"steps {dt.min():g} to {dt.max():g} s",
                   "uniformly spaced, increasing sample times")
    fs = 1.0 / h
    if nperseg is not None and nperseg > t.size // 2:
        raise OptionError("nperseg", nperseg,
                          f"at most half the {t.size} samples of {source} (two segments)")
    if nperseg is None:
        nperseg = int(2 ** math.floor(math.log2(max(t.size / 8.5, 16))))
    kw = dict(fs=fs, window="hann", nperseg=nperseg, noverlap=nperseg // 2, detrend="constant")
    f, gxx = signal.welch(x, **kw)
    if band_hz is None:
        keep = (f > 0) & (gxx > 1e-6 * gxx.max())
    else:
        keep = (f >= band_hz[0]) & (f <= band_hz[1]) & (f > 0)
    names = [o for o in SHAKER_OUTPUTS if o in outputs]
    resp, coh = [], []
    for name in names:
        y = np.asarray(outputs[name], dtype=float)
        _, gxy = signal.csd(x, y, **kw)
        _, gyy = signal.welch(y, **kw)
        resp.append(gxy / gxx)
        with np.errstate(divide="ignore", invalid="ignore"):
            coh.append(np.nan_to_num(np.abs(gxy) ** 2 / (gxx * gyy)))
    averages = 1 + (t.size - nperseg) // (nperseg - nperseg // 2)
    if not np.any(keep):
        raise _bad(source, "frame_" + axis + "_dd", "no excitation",
                   "a frame acceleration with power at some frequency > 0")
    return MeasuredFRF(axis=axis, freqs_hz=f[keep], outputs=tuple(names),
                       response=np.column_stack(resp)[keep],
                       coherence=np.clip(np.column_stack(coh)[keep], 0.0, 1.0),
                       source=source, averages=int(averages))


def read_time_csv(path: str | Path, axis: str, *, option: str = "--shaker-time",
                  nperseg: int | None = None) -> MeasuredFRF:
    """Time records from CSV (``t_s``, ``frame_<axis>_dd``, outputs) as an H1 estimate.

    See :func:`frf_from_time`; the columns are ``t_s`` (s), ``frame_x_dd`` (or
    ``frame_y_dd``, ``frame_theta_dd``: the reference) and any of :data:`SHAKER_OUTPUTS`.
    """
    source = f"{option} {axis}={path}"
    header, data = read_table(path, source)
    ref = f"frame_{axis}_dd"
    for need in ("t_s", ref):
        if need not in header:
            raise _bad(source, "columns", ",".join(header), f"a column {need}")
    for h in header:
        if h not in ("t_s", ref, *SHAKER_OUTPUTS):
            raise _bad(source, "column", h, f"t_s, {ref} or one of {list(SHAKER_OUTPUTS)}")
    cols = {h: data[:, j] for j, h in enumerate(header)}
    outs = {o: cols[o] for o in SHAKER_OUTPUTS if o in cols}
    if not outs:
        raise _bad(source, "columns", ",".join(header),
                   f"at least one measured output among {list(SHAKER_OUTPUTS)}")
    return frf_from_time(cols["t_s"], cols[ref], outs, axis, source=source, nperseg=nperseg)


#: UFF response direction codes of the outputs: +x, +y, rotation about +z.
_UFF_DIRECTIONS = {1: "hda_x_dd", 2: "hda_y_dd", 6: "hda_theta_dd"}


def read_uff58(path: str | Path, axis: str, *, option: str = "--shaker") -> MeasuredFRF:
    """A shaker FRF from a Universal File Format file of dataset-58 records (``pyuff``).

    Each record is one output: complex ordinate data (``ord_data_type`` 5 or 6) on a
    frequency abscissa (``abscissa_spec_data_type`` 18, Hz, or 0 unspecified), the
    output named by the record's ``id1`` (the first line of its header) as one of
    :data:`SHAKER_OUTPUTS`, or else by its response direction ``rsp_dir`` (1: x, 2: y,
    6: rotation about z, the codes a modal-test system writes). Records of other
    types, and other names, are refused.
    """
    source = f"{option} {axis}={path}"
    try:
        import pyuff
    except ImportError:  # pragma: no cover - a dependency of the package
        raise _bad(source, "", str(path), "a CSV file (pyuff, which reads UFF, is not "
                   "installed)") from None
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions on a malformed file
        raise _bad(source, "", str(path), f"a readable UFF file ({exc})") from None
    if isinstance(sets, dict):
        sets = [sets]
    freqs, outputs, resp = None, [], []
    for i, s in enumerate(sets):
        if s.get("type") != 58:
            raise _bad(source, f"record {i + 1}", f"dataset {s.get('type')}",
                       "dataset 58 records only")
        name = str(s.get("id1", "")).strip()
        if name not in SHAKER_OUTPUTS:  # else the response direction names it
            name = _UFF_DIRECTIONS.get(int(s.get("rsp_dir", 0) or 0), name)
        if name not in SHAKER_OUTPUTS:
            raise _bad(source, f"record {i + 1} id1", name,
                       f"the output's name, one of {list(SHAKER_OUTPUTS)} (or a response "
                       "direction 1, 2 or 6: x, y, rotation about z)")
        if int(s.get("abscissa_spec_data_type", 18) or 0) not in (0, 18):
            raise _bad(source, f"record {i + 1} abscissa_spec_data_type",
                       s.get("abscissa_spec_data_type"), "18 (frequency, Hz) or 0")
        if name in outputs:
            raise _bad(source, f"record {i + 1} id1", name, "each output in one record")
        data = np.asarray(s["data"])
        if not np.iscomplexobj(data):
            raise _bad(source, f"record {i + 1} data", "real", "complex ordinates (an FRF)")
        x = np.asarray(s["x"], dtype=float)
        if freqs is None:
            freqs = x
        elif x.shape != freqs.shape or np.any(x != freqs):
            raise _bad(source, f"record {i + 1} abscissa", f"{x.size} points",
                       "the same frequencies in every record")
        if not np.all(np.isfinite(data.real) & np.isfinite(data.imag)):
            raise _bad(source, f"record {i + 1} data", "NaN", "finite numbers")
        outputs.append(name)
        resp.append(data.astype(complex))
    if freqs is None:
        raise _bad(source, "", str(path), "at least one dataset 58 record")
    _check_freqs(source, freqs)
    order = [SHAKER_OUTPUTS.index(o) for o in outputs]
    idx = np.argsort(order)
    return MeasuredFRF(axis=axis, freqs_hz=freqs.copy(),
                       outputs=tuple(outputs[i] for i in idx),
                       response=np.column_stack([resp[i] for i in idx]), source=source)
