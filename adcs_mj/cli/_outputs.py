"""Every file and folder a command will write, checked before any work.

A subcommand module lists its targets in ``outputs(args) -> list[Output]`` (the
option, the path, file or folder, and the sidecars written beside it). :func:`check`
refuses -- with one :class:`~adcs_mj.errors.OptionError` naming the option, the path
and why -- a target that could not be written: a path under an existing file, a folder
where a file is wanted (or the reverse), a folder that does not accept new files
(``/proc``, a read-only mount, no permission). The check probes the nearest existing
folder by creating and removing a temporary file there, so it tells the truth for
root and on read-only file systems, where ``os.access`` does not.

:class:`Guard` then keeps the promise of the command contract for the run itself: a
failure at write time (disk full) becomes one line naming the option, and folders the
command created but left empty (it failed or was interrupted before writing into
them) are removed again. Files themselves are written atomically
(:func:`adcs_mj.simulation.results.atomic_write`), so none is ever left half-written.
"""

from __future__ import annotations

import errno
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from adcs_mj.errors import OptionError

__all__ = ["Output", "check", "Guard", "file_output", "dir_output"]


@dataclass(frozen=True)
class Output:
    """One target of a command.

    Attributes
    ----------
    option : str
        The flag it came from (``"--out"``).
    path : str
        The path as the user typed it.
    kind : {"file", "dir"}
        A file to (over)write, or a folder to write files into.
    inside : tuple of str
        Names of the files and folders the command writes in a ``"dir"`` target, or the
        sidecars beside a ``"file"`` target (``"run.json"`` beside ``run.mp4``), checked
        like the target itself.
    """

    option: str
    path: str
    kind: str = "file"
    inside: tuple = field(default_factory=tuple)


def file_output(option: str, path, *sidecar_suffixes: str) -> Output:
    """A file target and its sidecars (the same name with ``sidecar_suffixes``)."""
    p = Path(path)
    return Output(option, str(path), "file",
                  tuple(p.with_suffix(s).name for s in sidecar_suffixes))


def dir_output(option: str, path, *inside: str) -> Output:
    """A folder target and the names the command writes in it."""
    return Output(option, str(path), "dir", tuple(inside))


def _refuse(out: Output, why: str) -> OptionError:
    return OptionError(out.option, out.path, f"a path that can be written ({why})")


def _existing_ancestor(path: Path) -> Path:
    p = path
    while not os.path.lexists(p):
        if p.parent == p:
            break
        p = p.parent
    return p


def _probe_folder(folder: Path) -> str | None:
    """Why no new file can be created in ``folder``, or ``None`` if one can."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".adcs-mj-probe.", dir=folder)
    except OSError as exc:
        return exc.strerror or str(exc)
    os.close(fd)
    os.unlink(tmp)
    return None


def _check_path(out: Output, path: Path, kind: str) -> None:
    from adcs_mj.infile import name_too_long

    shown = str(path)
    long = name_too_long(shown)  # the input files' check: refused now, not after the run
    if long is not None:
        raise _refuse(out, long)
    if os.path.lexists(path):
        if kind == "file":
            if path.is_dir():
                raise _refuse(out, f"{shown} is a folder, a file is to be written there")
            if not path.is_file():  # a device or a socket would be replaced by the rename
                raise _refuse(out, f"{shown} exists and is not a regular file")
            folder = path.parent
        else:
            if not path.is_dir():
                raise _refuse(out, f"{shown} exists and is not a folder")
            folder = path
    else:
        folder = _existing_ancestor(path.parent if kind == "file" else path)
        if not folder.is_dir():
            raise _refuse(out, f"{folder} is a file, not a folder")
    why = _probe_folder(folder)
    if why is not None:
        raise _refuse(out, f"cannot create files in {folder}: {why}")


def check(outputs: list[Output]) -> None:
    """Refuse the first target (or sidecar) that could not be written.

    Raises
    ------
    OptionError
        ``OPTION = 'PATH' is not allowed: expected a path that can be written (WHY)``.
    """
    for out in outputs:
        if not out.path:
            raise _refuse(out, "the path is empty")
        path = Path(out.path)
        _check_path(out, path, out.kind)
        for name in out.inside:
            inner = path / name if out.kind == "dir" else path.parent / name
            # a sidecar or member is a file unless it is named as a folder ("plots/")
            _check_path(out, inner, "dir" if name.endswith("/") else "file")


class Guard:
    """Around a command's run: name write-time failures, remove folders left empty.

    Parameters
    ----------
    outputs : list of Output
        The command's targets (already :func:`check` ed).
    """

    def __init__(self, outputs: list[Output]):
        self.outputs = outputs
        # the topmost folder each target needs that does not exist yet: created by us
        self._created: list[Path] = []
        for out in outputs:
            path = Path(out.path)
            start = path if out.kind == "dir" else path.parent
            top = None
            p = start
            while not os.path.lexists(p) and p.parent != p:
                top = p
                p = p.parent
            if top is not None:
                self._created.append(top)

    def remove_empty(self) -> None:
        """Remove the folders this run created and left without any file in them."""
        for top in self._created:
            if not top.is_dir():
                continue
            if any(p.is_file() or p.is_symlink() for p in top.rglob("*")):
                continue
            for sub in sorted(top.rglob("*"), key=lambda p: len(p.parts), reverse=True):
                sub.rmdir()
            top.rmdir()

    def option_of(self, filename) -> Output | None:
        """The target a failing file belongs to (by path), if any."""
        if not filename:
            return None
        failed = Path(os.path.abspath(filename))
        best = None
        for out in self.outputs:
            target = Path(os.path.abspath(out.path))
            base = target if out.kind == "dir" else target.parent
            if failed == target or base in failed.parents or failed == base:
                best = out
        return best

    def describe(self, exc: OSError) -> str:
        """One line for an error at write time."""
        why = exc.strerror or str(exc)
        if exc.errno == errno.ENOSPC:
            why = "no space left on the device"
        out = self.option_of(exc.filename)
        if out is None and not exc.filename and len(self.outputs) == 1:
            out = self.outputs[0]  # the one target this command writes
        where = exc.filename if exc.filename else "an output"
        if out is None:
            return f"could not write {where}: {why}"
        return f"{out.option} = {out.path!r} could not be written: {why}"
