"""One copy of a package under two names: ``controllers`` is ``adcs_mj.controllers``.

In a source checkout the folder ``controllers/`` is also importable as the top-level
package ``controllers``; imported so, Python would load its files a second time, and
``controllers.DriveServo`` would not be ``adcs_mj.controllers.DriveServo`` (an
``isinstance`` against one fails for the other). :func:`alias_package` makes the
top-level name and every submodule under it resolve to the installed modules instead.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

__all__ = ["alias_package"]


class _AliasFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Resolves ``ALIAS`` and ``ALIAS.x.y`` to the modules ``TARGET`` and ``TARGET.x.y``."""

    def __init__(self, alias: str, target: str):
        self.alias, self.target = alias, target

    def _real(self, fullname: str) -> str:
        return self.target + fullname[len(self.alias):]

    def find_spec(self, fullname, path=None, target=None):
        if fullname != self.alias and not fullname.startswith(self.alias + "."):
            return None
        real = importlib.util.find_spec(self._real(fullname))
        if real is None:
            return None
        return importlib.util.spec_from_loader(
            fullname, self, is_package=real.submodule_search_locations is not None)

    def create_module(self, spec):
        return importlib.import_module(self._real(spec.name))  # the one copy

    def exec_module(self, module):
        pass  # already executed under its real name


def same_folder(target: str, folder: str) -> bool:
    """Whether package ``target`` is installed from ``folder`` (an editable install of
    this checkout), not from another copy (a wheel, another worktree)."""
    import os

    try:
        spec = importlib.util.find_spec(target)
    except (ImportError, ValueError):
        return False
    where = list(getattr(spec, "submodule_search_locations", None) or [])
    return any(os.path.realpath(w) == os.path.realpath(folder) for w in where)


def alias_package(alias: str, target: str) -> None:
    """Make ``alias`` (and its submodules) the very modules of package ``target``.

    Called from the package's ``__init__`` when it finds itself imported under
    ``alias`` from the folder ``target`` is installed from: ``sys.modules[alias]``
    becomes ``target``, so the import statement that is running returns the real
    package. (A checkout whose folder is not the installed one -- a wheel installed
    beside it, another worktree -- is other code: it is left to load as itself.)
    """
    if not any(isinstance(f, _AliasFinder) and f.alias == alias for f in sys.meta_path):
        sys.meta_path.insert(0, _AliasFinder(alias, target))  # before the path finder
    sys.modules[alias] = importlib.import_module(target)
