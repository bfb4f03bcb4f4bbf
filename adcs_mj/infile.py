"""Every input file is checked as a file, in one place, before it is parsed.

:func:`read_input` is what every loader of a user's file calls (``--config`` drive and
rack files, and any table a new command reads): it refuses, with one
:class:`~adcs_mj.errors.ConfigError` naming the option and the path,

- a path whose name (or one of its parts) is too long for the file system;
- anything but a regular file (a folder, a FIFO, which would block the read forever,
  ``/dev/zero``, which would be read until memory runs out, a socket);
- a file larger than its limit (:data:`MAX_CONFIG_BYTES` for a configuration);

and :func:`load_toml` adds the TOML checks: UTF-8, valid TOML, and at most
:data:`MAX_TOML_DEPTH` levels of nested tables and arrays (a 2000-level table ended in
a ``RecursionError`` inside the parser).
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path
from typing import Any

from adcs_mj.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["MAX_CONFIG_BYTES", "MAX_TOML_DEPTH", "read_input", "load_toml", "toml_depth",
           "name_too_long"]

#: Largest configuration file read, bytes. The shipped files are ~10 KiB; a drive file
#: with a long compensator or a rack stays far below 1 MiB.
MAX_CONFIG_BYTES = 1 << 20
#: Deepest nesting of tables and arrays in a TOML input (the shipped files nest 3 deep:
#: ``[hda.flexible]``, ``[adcs.compensator]`` with its lists, ``[[actuator.modes]]``).
MAX_TOML_DEPTH = 16


def name_too_long(path: str) -> str | None:
    """Why ``path`` cannot be a name on this file system, or ``None``."""
    try:
        name_max = os.pathconf(_nearest_folder(path), "PC_NAME_MAX")
        path_max = os.pathconf(_nearest_folder(path), "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    if len(os.fsencode(path)) >= path_max:
        return (f"the path is {len(os.fsencode(path))} bytes long, at most "
                f"{path_max - 1} are allowed")
    for part in Path(path).parts:
        if len(os.fsencode(part)) > name_max:
            return (f"a name in it is {len(os.fsencode(part))} bytes long, at most "
                    f"{name_max} are allowed")
    return None


def _nearest_folder(path: str) -> str:
    p = Path(path).parent
    while not p.is_dir() and p != p.parent:
        p = p.parent
    return str(p) if p.is_dir() else "."


def read_input(path: str | os.PathLike, option: str = "--config", *,
               what: str = "a readable TOML file",
               max_bytes: int = MAX_CONFIG_BYTES) -> bytes:
    """The bytes of the user's input file ``path``, checked as a file first.

    Parameters
    ----------
    path : str or PathLike
        The file as the user gave it.
    option : str
        The option or field it came from, named in the refusal.
    what : str
        What the file should be, for the message (``"a readable TOML file"``).
    max_bytes : int
        The largest file accepted, bytes.

    Returns
    -------
    bytes

    Raises
    ------
    ConfigError
        ``OPTION = 'PATH' is not allowed: expected WHAT (WHY)``.
    """
    shown = os.fspath(path)
    if not isinstance(shown, str):
        shown = os.fsdecode(shown)

    def refuse(why: str) -> ConfigError:
        return ConfigError(option, shown, f"{what} ({why})")

    if not shown:
        raise refuse("the path is empty")
    if "\x00" in shown:
        raise refuse("the path contains a NUL character")
    why = name_too_long(shown)
    if why is not None:
        raise refuse(why)
    try:
        st = os.stat(shown)
    except OSError as exc:
        raise refuse(exc.strerror or str(exc)) from None
    if stat.S_ISDIR(st.st_mode):
        raise refuse("it is a folder")
    if not stat.S_ISREG(st.st_mode):  # a FIFO blocks, /dev/zero never ends
        kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else
                "a character device" if stat.S_ISCHR(st.st_mode) else
                "a block device" if stat.S_ISBLK(st.st_mode) else
                "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise refuse(f"it is {kind}, not a regular file")
    if st.st_size > max_bytes:
        raise refuse(f"it is {st.st_size} bytes, at most {max_bytes} are read")
    try:
        # O_NONBLOCK: should the file have been swapped for a FIFO since the stat
        fd = os.open(shown, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise refuse(exc.strerror or str(exc)) from None
    if len(data) > max_bytes:
        raise refuse(f"it is more than {max_bytes} bytes")
    return data


def toml_depth(value: Any) -> int:
    """Nesting depth of parsed TOML: 0 for a scalar, 1 for a flat table or array."""
    depth, stack = 0, [(value, 0)]
    while stack:  # iterative: the depth itself is what is being checked
        node, level = stack.pop()
        if isinstance(node, dict):
            children = node.values()
        elif isinstance(node, list):
            children = node
        else:
            continue
        depth = max(depth, level + 1)
        stack.extend((c, level + 1) for c in children)
    return depth


def load_toml(path: str | os.PathLike, option: str = "--config", *,
              max_bytes: int = MAX_CONFIG_BYTES,
              max_depth: int = MAX_TOML_DEPTH) -> dict:
    """Read and parse the user's TOML file, checked as a file (:func:`read_input`).

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    ConfigError
        Naming ``option`` and the path: not a readable regular file, too large, not
        UTF-8, not valid TOML, or nested deeper than ``max_depth``.
    """
    shown = os.fsdecode(os.fspath(path))
    data = read_input(path, option, max_bytes=max_bytes)
    try:
        # utf-8-sig: an editor's byte-order mark is not a TOML statement
        doc = tomllib.loads(data.decode("utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(option, shown, f"valid TOML ({exc})") from None
    except RecursionError:
        raise ConfigError(option, shown, f"valid TOML nested at most {max_depth} levels "
                          "deep (it nests too deep to parse)") from None
    depth = toml_depth(doc)
    if depth > max_depth:
        raise ConfigError(option, shown, f"TOML nested at most {max_depth} levels deep "
                          f"(it nests {depth})")
    return doc
