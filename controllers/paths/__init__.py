"""The ADCS paths, one module each, and their registry.

- :mod:`.digital` -- the servo's sampled path, ``v = C(z) F(z) [L Q theta_dd_meas]``.
- :mod:`.decoupled` -- the digital path that removes the coil's own reaction from the
  reading (the servo solves the sample's algebraic loop); the designed ``C(z)`` of
  ``adcs-mj design`` runs on it.
- :mod:`.analog` -- the accelerometer signal added in the amplifier, continuously.

A compensator ``C(z)`` (``adcs.compensator_num`` / ``compensator_den``) is a stage every
sampled path runs; the adaptive gain (:mod:`adcs_mj.controllers.adaptive`) wraps the
digital and decoupled paths. A new path is a subclass of
:class:`~adcs_mj.controllers.adcs.AdcsPath` entered with :func:`register_path`
(``docs/compensators.md``, "Writing an ADCS path").
"""

from adcs_mj.adcs_paths import path_names, path_strategy, register_path, unregister_path

from .analog import AnalogPath
from .decoupled import DecoupledPath
from .digital import DigitalPath

__all__ = ["DigitalPath", "DecoupledPath", "AnalogPath", "register_path",
           "unregister_path", "path_names", "path_strategy", "make_path",
           "sampled_path_names"]


def sampled_path_names() -> tuple[str, ...]:
    """The registered paths the servo samples (all but those in the amplifier), in the
    registry's order: those the sampled analytic loop (:mod:`adcs_mj.analytic.discrete`)
    models and ``analyze`` lists."""
    return tuple(n for n in path_names() if not path_strategy(n).runs_in_amplifier)


def make_path(cfg, *, gain="opt", filter=None):
    """The ADCS path ``cfg.adcs.path`` names, built for ``cfg``.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (its ``adcs.path`` picks the class).
    gain, filter
        As for :class:`~adcs_mj.controllers.adcs.AdcsPath`.

    Returns
    -------
    AdcsPath
        An instance of the registered class.
    """
    return path_strategy(cfg.adcs.path)(cfg, gain=gain, filter=filter)
