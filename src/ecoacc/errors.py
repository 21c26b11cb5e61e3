"""Error hierarchy of ecoacc.

``ConfigError`` is raised for bad scenario files and options; its message names the field,
the offending value and what is allowed, in one line, so the CLI can print it and exit 2.
Solver outcomes are *not* exceptions: planners and controllers return result objects with a
status, and the closed loop decides the fallback.
"""

from __future__ import annotations


class EcoAccError(Exception):
    """Base class of all ecoacc errors."""


class ConfigError(EcoAccError, ValueError):
    """A scenario file, option or argument is invalid.

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"signals[2].red_s"``.
    value : object
        The value that was given.
    allowed : str
        What would have been accepted.
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: got {value!r}; allowed: {allowed}")

    def __reduce__(self):  # pickled by its fields (a worker process's error reaches its caller whole)
        return type(self), (self.field, self.value, self.allowed)


class InfeasibleError(EcoAccError):
    """Raised only on explicit request (``result.raise_for_status()``) for an infeasible plan."""


class SimulatorError(EcoAccError):
    """An environment (built-in or external simulator) failed; the message says why."""
