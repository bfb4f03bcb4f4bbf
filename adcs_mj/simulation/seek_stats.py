"""Average seek time over a seeded mix of seek lengths, with and without ADCS."""

from __future__ import annotations

import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.errors import ScenarioError
from adcs_mj.progress import Progress
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.simulator import Simulator

__all__ = ["seek_mix", "seek_stats"]


def seek_mix(n: int, max_tracks: int, seed: int) -> list[int]:
    """``n`` seek lengths drawn uniformly from 1 to ``max_tracks`` tracks (seeded).

    Raises
    ------
    ScenarioError
        If ``n`` < 1 or ``max_tracks`` < 1.
    """
    if n < 1:
        raise ScenarioError("--mix", n, "a number of seeks >= 1")
    if max_tracks < 1:
        raise ScenarioError("--max-tracks", max_tracks, "a seek length >= 1 track")
    rng = np.random.default_rng(seed)
    return [int(v) for v in rng.integers(1, max_tracks, size=n, endpoint=True)]


def seek_stats(cfg: DriveConfig, lengths, *, gain="opt", filter: str = "none",
               settle_tracks: float = 0.1, quiet: bool = True) -> dict:
    """Seek time (``settle_ms``) of each length without (L = 0) and with ADCS, frame rigid.

    Returns
    -------
    dict
        ``lengths_tracks``, per-seek ``settle_ms`` lists, ``mean_settle_ms`` with keys
        ``without`` and ``with``, and ``improvement_pct`` = 100 (without - with)/without.
    """
    lengths = [int(v) for v in lengths]
    for v in lengths:
        if v == 0:
            raise ScenarioError("--lengths", v, "non-zero seek lengths in tracks")
    per = {"without": [], "with": []}
    with Progress("seek-stats", total=2 * len(lengths), quiet=quiet) as prog:
        for label, g in (("without", 0.0), ("with", gain)):
            for n in lengths:
                scn = scenarios.seek(n, settle_tracks=settle_tracks)
                res = Simulator(cfg, scn, gain=g, filter=filter).run()
                settle = res.metrics["settle_ms"]
                if settle is None:
                    raise ScenarioError("--lengths", n, "seeks that settle within the run "
                                        f"({scn.duration_s * 1e3:.0f} ms); this one did not")
                per[label].append(settle)
                prog.advance()
    mean = {k: float(np.mean(v)) for k, v in per.items()}
    return {
        "lengths_tracks": lengths,
        "settle_ms": per,
        "mean_settle_ms": mean,
        "improvement_pct": 100.0 * (mean["without"] - mean["with"]) / mean["without"],
    }
