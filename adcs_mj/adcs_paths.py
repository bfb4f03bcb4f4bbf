"""The registry of ADCS paths: ``adcs.path`` name -> the strategy that runs it.

An ADCS path is how the measured HDA angular acceleration reaches the coil (digital,
decoupled, analog; ``docs/compensators.md``). Each is one class (a subclass of
:class:`adcs_mj.controllers.adcs.AdcsPath`, see ``docs/architecture.md``, "The ADCS
path"); this table is the one place that names them, so that the configuration's
choices for ``adcs.path``, the command line's ``--adcs-path``, sweeps over
``adcs.path``, the analytic limits and the comparison study all list the same paths.

The table lives in the foundation layer because the configuration (which validates
``adcs.path``) may not import the controllers: a built-in path is entered here as the
dotted name of its class and imported on first use (:func:`path_strategy`), the way a
plug-in's entry point is; a path defined elsewhere (a user's, a test's) is entered as
the class itself with :func:`register_path`.
"""

from __future__ import annotations

import importlib

__all__ = ["register_path", "unregister_path", "path_names", "path_strategy", "PATH_NAMES"]

#: The built-in paths, in the order the CLI, the analyses and the report list them.
_BUILTIN = {
    "digital": "adcs_mj.controllers.paths.digital:DigitalPath",
    "decoupled": "adcs_mj.controllers.paths.decoupled:DecoupledPath",
    "analog": "adcs_mj.controllers.paths.analog:AnalogPath",
}
_PATHS: dict[str, object] = dict(_BUILTIN)


def path_names() -> tuple[str, ...]:
    """The registered ``adcs.path`` names, built-ins first, then in registration order."""
    return tuple(_PATHS)


class _Names:
    """A live view of :func:`path_names` (a tuple taken at import would miss a path
    registered later): ``in``, iteration, ``len`` and ``list()`` read the table."""

    def __contains__(self, name) -> bool:
        return isinstance(name, str) and name in _PATHS

    def __iter__(self):
        return iter(tuple(_PATHS))

    def __len__(self) -> int:
        return len(_PATHS)

    def __repr__(self) -> str:
        return repr(path_names())


#: ``adcs.path``'s allowed values, always the current table (for the configuration).
PATH_NAMES = _Names()


def path_strategy(name: str):
    """The class that runs ADCS path ``name``.

    Parameters
    ----------
    name : str
        An ``adcs.path`` value.

    Returns
    -------
    type
        The path's class (built-ins are imported on first use).

    Raises
    ------
    ValueError
        If no path of that name is registered.
    """
    try:
        entry = _PATHS[name]
    except (KeyError, TypeError):
        raise ValueError(f"adcs.path = {name!r}: allowed are {list(_PATHS)}") from None
    if isinstance(entry, str):
        module, attr = entry.split(":")
        entry = getattr(importlib.import_module(module), attr)
        _PATHS[name] = entry
    return entry


def register_path(strategy, *, replace: bool = False):
    """Enter an ADCS path class under its ``name`` attribute.

    Parameters
    ----------
    strategy : type
        A subclass of :class:`adcs_mj.controllers.adcs.AdcsPath` with a class attribute
        ``name`` (str, a valid identifier: it becomes an ``adcs.path`` value).
    replace : bool
        Allow replacing a registered path of another class (never a built-in).

    Returns
    -------
    type
        ``strategy`` (so that this works as a class decorator).

    Raises
    ------
    ValueError
        If the name is not an identifier, is a built-in's, or is taken and ``replace``
        is false.
    """
    name = getattr(strategy, "name", None)
    if not (isinstance(name, str) and name.isidentifier()):
        raise ValueError(f"ADCS path name = {name!r}: allowed is an identifier "
                         "(a class attribute `name` of the path)")
    if name in _BUILTIN and _PATHS.get(name) is not strategy:
        raise ValueError(f"ADCS path name = {name!r}: allowed is a name other than the "
                         f"built-ins {list(_BUILTIN)}")
    if name in _PATHS and _PATHS[name] is not strategy and not replace:
        raise ValueError(f"ADCS path name = {name!r}: allowed is a name not yet "
                         f"registered ({path_names()}), or replace=True")
    _PATHS[name] = strategy
    return strategy


def unregister_path(name: str) -> None:
    """Remove a path :func:`register_path` entered (the built-ins stay).

    Raises
    ------
    ValueError
        If ``name`` is a built-in or not registered.
    """
    if name in _BUILTIN or name not in _PATHS:
        raise ValueError(f"ADCS path name = {name!r}: allowed is a registered path other "
                         f"than the built-ins ({[n for n in _PATHS if n not in _BUILTIN]})")
    del _PATHS[name]
