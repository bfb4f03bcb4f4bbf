"""Messages in the command line's words: a library parameter name -> its ``--flag``.

The library names the parameter a bad value arrived in (``tracks``, ``vib_filter``,
``repeats``); a user of the command line typed a flag. :func:`in_flag_terms` rewrites
an error's option name into the flag whose ``dest`` it is, so every command reports
``--vib-filter = 'lp300' is not allowed: ...`` without the library knowing about
argparse. Names without a flag (``labels``, a scenario's internal ``k0``) stay as
they are.
"""

from __future__ import annotations

import argparse

__all__ = ["in_flag_terms"]


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser | None:
    for action in parser._actions:  # argparse keeps its sub-parsers only here
        if isinstance(action, argparse._SubParsersAction):
            return action.choices.get(command)
    return None


def _flag(parser: argparse.ArgumentParser, option: str) -> str | None:
    dest = option.replace("-", "_")
    for action in parser._actions:
        longs = [s for s in action.option_strings if s.startswith("--")]
        if action.dest == dest and longs:
            return max(longs, key=len)
    return None


def in_flag_terms(exc: Exception, parser: argparse.ArgumentParser, command: str) -> Exception:
    """``exc`` with its ``option`` renamed to the command's flag for it, if there is one.

    Parameters
    ----------
    exc : Exception
        A :class:`~adcs_mj.errors.ScenarioError` or :class:`~adcs_mj.errors.OptionError`
        (anything with ``option``, ``value`` and ``allowed``); other errors are returned
        unchanged.
    parser : argparse.ArgumentParser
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
    sub = _subparser(parser, command)
    flag = _flag(sub, option) if sub is not None else None
    if flag is None:
        return exc
    return type(exc)(flag, exc.value, exc.allowed)
