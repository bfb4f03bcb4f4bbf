"""Messages in the command line's words: the one place a library name becomes a ``--flag``.

The library names the parameter or configuration field a bad value arrived in
(``gain``, ``duration_s``, ``freq_hz``, ``vib_filter``, ``servo.sample_rate_hz``); a
user of the command line typed a flag. Every error a command reports passes through
here:

- :func:`in_flag_terms` renames an error's ``option``: a scenario parameter to the
  flag its registered option declares (``freq_hz`` -> ``--freq``, ``duration_s`` ->
  ``--duration``, :func:`adcs_mj.simulation.registry.flag_of`), any other parameter to
  the command's flag whose destination it is (``gain`` -> ``--gain``, ``vib_filter``
  -> ``--vib-filter``), as :class:`FlagParser` recorded them while the command's
  options were added. Names without a flag (``labels``, a scenario's internal
  ``k0``) stay as they are.
- :func:`config_in_flag_terms` names the run flag that set a configuration field
  (:data:`RUN_FLAG_FIELDS`: ``--sample-rate`` for ``servo.sample_rate_hz``) when the
  field's check fails on the flag's value.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from typing import Any

from adcs_mj.errors import ConfigError, ScenarioError

__all__ = ["FlagParser", "RUN_FLAG_FIELDS", "PARAMETER_DESTS", "flag_for", "in_flag_terms",
           "config_in_flag_terms"]

#: The configuration fields the run flags set, and the flag of each.
RUN_FLAG_FIELDS = {"servo.sample_rate_hz": "--sample-rate",
                   "simulation.timestep_s": "--timestep",
                   "adcs.path": "--adcs-path",
                   "sensor.faults": "--fault",
                   "adcs.supervisor": "--supervisor",
                   "rack.drives": "--drives"}


def _same(a, b) -> bool:
    """Whether a field's refused value is the one a flag gave (``nan`` is, though
    ``nan != nan``)."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and a != a and b != b)


#: Library parameters a command passes under another destination: (command, parameter)
#: -> the destination of the flag that gave it (the runner's ``sensor_file`` is
#: ``score --sensor-config``; the fit's ``measurements`` come from ``identify --shaker``;
#: a sweep's ``out_dir`` is ``sweep --out``).
PARAMETER_DESTS = {("score", "sensor_file"): "sensor_config",
                   ("identify", "measurements"): "shaker",
                   ("sweep", "out_dir"): "out"}


class FlagParser(argparse.ArgumentParser):
    """An argument parser that records its flags by destination, and its subcommands.

    ``flags`` maps each option's ``dest`` to its longest ``--`` spelling (the first
    option added with that destination wins), filled from what ``add_argument``
    returns; ``commands`` maps a subcommand's name to its parser
    (:func:`adcs_mj.cli.build_parser` enters them). Nobody reads argparse's internals.
    """

    def __init__(self, *args, **kwargs):
        self.flags: dict[str, str] = {}  # before __init__: it adds --help
        self.commands: dict[str, argparse.ArgumentParser] = {}
        super().__init__(*args, **kwargs)

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        longs = [s for s in action.option_strings if s.startswith("--")]
        if longs:
            self.flags.setdefault(action.dest, max(longs, key=len))
        return action


def flag_for(parser: argparse.ArgumentParser, command: str, name: str, *,
             scenario: bool = True) -> str | None:
    """The flag of ``command`` that passes the library parameter ``name``, if it has one.

    Parameters
    ----------
    parser : FlagParser
        The ``adcs-mj`` parser (:func:`adcs_mj.cli.build_parser`).
    command : str
        The subcommand that ran.
    name : str
        The parameter a library error names (``"gain"``, ``"duration_s"``).
    scenario : bool
        Whether a scenario parameter's registered flag counts (the errors of the run:
        :class:`~adcs_mj.errors.ScenarioError`).

    Returns
    -------
    str or None
        ``"--gain"``, or ``None`` for a name no flag of the command sets.
    """
    if scenario:
        from adcs_mj.simulation.registry import flag_of

        flag = flag_of(name)
        if flag is not None:
            return flag
    sub = getattr(parser, "commands", {}).get(command)
    flags = getattr(sub, "flags", {})
    dest = name.replace("-", "_")
    return flags.get(PARAMETER_DESTS.get((command, dest), dest))


def in_flag_terms(exc: Exception, parser: argparse.ArgumentParser, command: str) -> Exception:
    """``exc`` with its ``option`` renamed to the command's flag for it, if there is one.

    Parameters
    ----------
    exc : Exception
        A :class:`~adcs_mj.errors.ScenarioError` or :class:`~adcs_mj.errors.OptionError`
        (anything with ``option``, ``value`` and ``allowed``); other errors are returned
        unchanged.
    parser : FlagParser
        The ``adcs-mj`` parser.
    command : str
        The subcommand that ran.

    Returns
    -------
    Exception
        A new error of the same class naming the flag, or ``exc`` itself.
    """
    option = getattr(exc, "option", None)
    if not isinstance(option, str) or option.startswith("-") or not hasattr(exc, "allowed"):
        return exc
    flag = flag_for(parser, command, option, scenario=isinstance(exc, ScenarioError))
    if flag is None:
        return exc
    return type(exc)(flag, exc.value, exc.allowed)


def config_in_flag_terms(build: Callable[[], Any], over: Mapping[str, Any]):
    """``build()``, its :class:`~adcs_mj.errors.ConfigError` naming the run flag that set
    the field (a field no flag set is the file's own fault, named as the file has it).

    Parameters
    ----------
    build : callable
        Makes the configuration (loads the file with ``over``, or applies it).
    over : mapping
        The fields the run flags set, by dotted name (keys of :data:`RUN_FLAG_FIELDS`).

    Raises
    ------
    ScenarioError
        Naming the flag, when its value broke a field's check.
    ConfigError
        The file's own bad value, unchanged.
    """
    try:
        return build()
    except ConfigError as exc:
        option = RUN_FLAG_FIELDS.get(exc.field)
        if option == "--timestep" and "simulation.timestep_s" not in over \
                and "servo.sample_rate_hz" in over:
            # the configured timestep no longer fits the sample rate the user gave
            rate = over["servo.sample_rate_hz"]
            steps = 1.0 / (rate * exc.value)
            raise ScenarioError("--sample-rate", rate,
                                f"a rate whose sample period is a whole number of physics "
                                f"steps of {exc.value:g} s (it is {steps:.6g} steps), or "
                                "a --timestep dividing it") from None
        by = exc.set_by  # a check between fields that a flag's field broke
        if by is not None and by[0] in RUN_FLAG_FIELDS and by[0] in over:
            raise ScenarioError(RUN_FLAG_FIELDS[by[0]], over[by[0]],
                                f"a value for which {exc.field} = {exc.value!r} is "
                                f"{exc.allowed}") from None
        if option is None or exc.field not in over or not _same(exc.value, over[exc.field]):
            raise  # not the flag's value: the file's own
        raise ScenarioError(option, exc.value, exc.allowed) from None
