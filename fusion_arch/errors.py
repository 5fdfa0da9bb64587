"""User-facing errors: what the user asked for cannot be done, said in one line.

The command-line entry points turn a :class:`UserError` into one line on stderr,
``fusion-arch: error: <message>``, and exit status 2. Every other exception is a bug in
``fusion_arch`` (or in a library it calls) and keeps its traceback.

* :class:`ConfigError` — a configuration value is wrong: its message names the key, the value and
  what is allowed (``mc.runs must be a whole number from 1 to 1000000, got 1.5``).
* :class:`LogError` — a sensor log (simulated, recorded, on disk) is malformed or lacks what the
  job needs; :class:`fusion_arch.log.SensorLogError` is one.
* :class:`SchemeInputError` — a scheme cannot run on this log with these settings;
  :class:`fusion_arch.schemes.base.SchemeError` is one.
* :class:`SweepError` — a sweep folder cannot be used as asked (it holds a different sweep).

They derive from :class:`ValueError` as well, so code that caught the ``ValueError`` these
errors used to be keeps working.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "LogError",
    "SchemeInputError",
    "SweepError",
    "UserError",
    "one_line",
]


class UserError(ValueError):
    """Base of the user-facing errors: reported as one line, exit status 2."""


class ConfigError(UserError):
    """A configuration key has a value that is not allowed (the message names key, value, rule)."""


class LogError(UserError):
    """A sensor log is malformed or lacks what the job needs."""


class SchemeInputError(UserError):
    """A scheme cannot run on this log or with these settings."""


class SweepError(UserError):
    """A sweep folder cannot be used as asked."""


def one_line(exc: BaseException | str) -> str:
    """The message of ``exc`` with every run of whitespace (newlines included) made one space."""
    text = " ".join(str(exc).split())
    if not text and isinstance(exc, BaseException):
        return type(exc).__name__
    return text
