"""Average seek time over a seeded mix of seek lengths, without and with ADCS.

The study behind ``adcs-mj seek-stats`` and the seek mix of the report's section 9:
every seek length is run as an :class:`~adcs_mj.studies.pairs.AdcsPair` (frame rigid)
and its seek time is the settle time, ``settle_ms`` (the error stays below
``settle_tracks``).
"""

from __future__ import annotations

import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.progress import Progress
from adcs_mj.studies.pairs import run_pair

__all__ = ["seek_mix", "seek_stats"]


def seek_mix(mix: int, max_tracks: int, seed: int) -> list[int]:
    """``mix`` seek lengths drawn uniformly from 1 to ``max_tracks`` tracks (seeded).

    Parameters
    ----------
    mix : int
        Number of seek lengths (>= 1).
    max_tracks : int
        Longest seek, tracks (>= 1).
    seed : int
        Seed of the draw.

    Returns
    -------
    list of int
        Seek lengths, tracks.

    Raises
    ------
    ScenarioError
        If ``mix`` < 1 or ``max_tracks`` < 1.
    """
    if mix < 1:
        raise ScenarioError("mix", mix, "a number of seeks >= 1")
    if max_tracks < 1:
        raise ScenarioError("max_tracks", max_tracks, "a seek length >= 1 track")
    rng = np.random.default_rng(seed)
    return [int(v) for v in rng.integers(1, max_tracks, size=mix, endpoint=True)]


def seek_stats(cfg: DriveConfig, lengths, *, gain="opt", filter: str | None = "none",
               settle_tracks: float = 0.1, seed: int = 0, quiet: bool = True) -> dict:
    """Seek time (``settle_ms``) of each length without (L = 0) and with ADCS, frame rigid.

    Parameters
    ----------
    cfg : DriveConfig
    lengths : sequence of int
        Seek lengths, tracks (non-zero; negative seeks inwards).
    gain : "opt" or float
        ADCS gain of the "with" runs, V/V.
    filter : str or None
        Sensor filter (``None``: ``cfg.sensor.filter``).
    settle_tracks : float
        Settle band, tracks.
    seed : int
        Seed of the simulations.
    quiet : bool
        No progress on stderr.

    Returns
    -------
    dict
        ``lengths_tracks``, per-seek ``settle_ms`` lists (ms), ``mean_settle_ms`` with
        keys ``without`` and ``with`` (ms), and ``improvement_pct`` = 100 (without -
        with) / without.

    Raises
    ------
    ScenarioError
        Naming ``lengths``: a zero length, or a seek that does not settle in its run.
    """
    from adcs_mj.simulation import scenarios

    lengths = [int(v) for v in lengths]
    for v in lengths:
        if v == 0:
            raise ScenarioError("lengths", v, "non-zero seek lengths in tracks")
    per = {"without": [], "with": []}
    with Progress("seek-stats", total=2 * len(lengths), quiet=quiet) as prog:
        for n in lengths:
            scn = scenarios.seek(n, settle_tracks=settle_tracks)
            pair = run_pair(cfg, scn, gain=gain, filter=filter, seed=seed)
            for label, settle in zip(("without", "with"), pair.metric("settle_ms"),
                                     strict=True):
                if settle is None:
                    raise ScenarioError("lengths", n, "seeks that settle within the run "
                                        f"({scn.duration_s * 1e3:.0f} ms); this one did not")
                per[label].append(settle)
            prog.advance(2)
    mean = {k: float(np.mean(v)) for k, v in per.items()}
    return {
        "lengths_tracks": lengths,
        "settle_ms": per,
        "mean_settle_ms": mean,
        "improvement_pct": 100.0 * (mean["without"] - mean["with"]) / mean["without"],
    }
