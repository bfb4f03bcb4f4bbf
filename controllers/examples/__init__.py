"""Example controllers written against the protocol (see ``controllers/README.md``)."""

from .pd_controller import PDTrackFollower

__all__ = ["PDTrackFollower"]
