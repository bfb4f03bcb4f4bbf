"""Exceptions of adcs-mj.

Every error a user can provoke subclasses a builtin, so ordinary ``except
ValueError`` code keeps working, and carries a message that names the offending
field, the value that arrived and what is allowed.
"""

from __future__ import annotations

__all__ = ["ConfigError", "ScenarioError", "OptionError", "SimulationDiverged",
           "RenderBackendError"]

#: Longest value a message quotes in full, characters: a whole table pasted into one
#: line (the benchmark drive's 16 modes given to the thesis loader) reads as noise.
_MAX_SHOWN = 120


def _shown(value: object) -> str:
    """``repr(value)``, or a short description of a list or table too long to quote."""
    text = repr(value)
    if len(text) <= _MAX_SHOWN:
        return text
    if isinstance(value, (list, tuple)):
        return f"<a {type(value).__name__} of {len(value)} items>"
    if isinstance(value, dict):
        return f"<a table of {len(value)} keys: {', '.join(map(str, list(value)[:5]))}...>"
    return text  # a path or a number the user typed is quoted whole


class ConfigError(ValueError):
    """A drive configuration field is missing, unknown, of the wrong type or out of range.

    Parameters
    ----------
    field : str
        Dotted TOML name of the field, e.g. ``"hda.mass_kg"``.
    value : object
        The value that arrived.
    allowed : str
        What is allowed, in words (``"a finite number > 0"``).
    related : tuple of str, optional
        For a check that ties fields together, the other fields it reads (dotted
        names).
    set_by : (str, object), optional
        The field among ``related`` that the user set, and its value, when ``field``
        itself is not one they set: the message then names it first (``[hda] mass_kg =
        1e-30`` trips the check of ``actuator.mass_kg``). Filled in by
        :func:`adcs_mj.config.config_from_dict`.
    """

    def __init__(self, field: str, value: object, allowed: str,
                 related: tuple[str, ...] = (), set_by: tuple[str, object] | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed
        self.related = tuple(related)
        self.set_by = set_by
        msg = f"{field} = {_shown(value)} is not allowed: expected {allowed}"
        if set_by is not None:
            msg = f"{set_by[0]} = {_shown(set_by[1])} conflicts with {field} (not set here): {msg}"
        super().__init__(msg)

    def __reduce__(self):  # picklable: a sweep's worker process sends it back
        return (type(self), (self.field, self.value, self.allowed, self.related, self.set_by))


class ScenarioError(ValueError):
    """A scenario option (what is simulated: seek length, vibration, tap, gain, filter,
    duration, seed) has a bad value; same message shape as :class:`ConfigError`.

    Parameters
    ----------
    option : str
        The parameter's name (the command line maps it to its flag).
    value : object
        The value that arrived.
    allowed : str
        What is allowed, in words.
    """

    def __init__(self, option: str, value: object, allowed: str):
        self.option = option
        self.value = value
        self.allowed = allowed
        super().__init__(f"{option} = {_shown(value)} is not allowed: expected {allowed}")

    def __reduce__(self):  # picklable: a sweep's worker process sends it back
        return (type(self), (self.option, self.value, self.allowed))


class OptionError(ValueError):
    """An option of a tool around the simulations -- a video's size or timing, a
    benchmark's repeats, an executor's workers, a report's sections -- has a bad value.

    Same message shape and attributes as :class:`ScenarioError`: ``option`` names the
    parameter, ``value`` is what arrived and ``allowed`` what is allowed, in words.
    """

    def __init__(self, option: str, value: object, allowed: str):
        self.option = option
        self.value = value
        self.allowed = allowed
        super().__init__(f"{option} = {_shown(value)} is not allowed: expected {allowed}")

    def __reduce__(self):  # picklable: a sweep's worker process sends it back
        return (type(self), (self.option, self.value, self.allowed))


class SimulationDiverged(RuntimeError):
    """A simulation left its physical range or produced non-finite numbers.

    Parameters
    ----------
    time_s : float
        Simulated time at which the divergence was detected, in seconds.
    cause : str
        The likely cause, in words (a gain beyond the stability limit, too large a
        timestep, ...).
    """

    def __init__(self, time_s: float, cause: str):
        self.time_s = float(time_s)
        self.cause = cause
        super().__init__(f"simulation diverged at t = {self.time_s:.6g} s: {cause}")

    def __reduce__(self):
        return (type(self), (self.time_s, self.cause))


class RenderBackendError(RuntimeError):
    """No headless OpenGL back-end (EGL or OSMesa) could be started."""
