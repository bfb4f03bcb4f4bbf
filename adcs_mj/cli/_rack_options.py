"""The rack's layout and workload options, declared once for ``rack`` and ``render rack``.

Its own module so that ``cli.rack`` (whose ``--render`` calls ``render rack``'s video)
and ``cli.render`` (which declares the rack's options) do not import each other.
"""

from __future__ import annotations

from adcs_mj.physics.rack import CAGE_MODES, MAX_DRIVES

__all__ = ["add_workload_arguments"]


def add_workload_arguments(p, *, prefix: str = "",
                           victim_help: str = "the track-following drive (idle-victim, "
                                              "sync-seeks)") -> None:
    """The rack's layout and workload options, shared by ``rack`` and ``render rack``
    (whose help says ``prefix`` before each)."""
    from adcs_mj.simulation.rack import WORKLOADS

    p.add_argument("--drives", type=int, default=None, metavar="N",
                   help=f"{prefix}number of drives, 1-{MAX_DRIVES} (default: [rack].drives)")
    p.add_argument("--workload", default="idle-victim", choices=WORKLOADS,
                   help=f"{prefix}the seek requests (default idle-victim)")
    p.add_argument("--victim", type=int, default=0, metavar="I", help=prefix + victim_help)
    p.add_argument("--seek-rate", type=float, default=100.0, metavar="HZ",
                   help=f"{prefix}Poisson arrival rate of seeks per drive, Hz")
    p.add_argument("--max-tracks", type=int, default=1000, metavar="T",
                   help=f"{prefix}seek lengths uniform in 1..T tracks")
    p.add_argument("--cage", default=None, choices=CAGE_MODES,
                   help=f"{prefix}the cage on its mounts or welded (default: [rack].cage)")
