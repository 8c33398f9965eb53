"""The exception hierarchy of swarmpath.

Every error a user can cause derives from :class:`SwarmpathError`. The CLI turns
an :class:`InputError` into one line on stderr and exit status 2, without a
traceback.
"""

from __future__ import annotations

from typing import Any


class SwarmpathError(Exception):
    """Base class of every error raised on purpose by swarmpath."""


class InputError(SwarmpathError, ValueError):
    """Bad input: a file, a field or a value outside what is allowed.

    Parameters
    ----------
    message : str
        What is wrong and what is allowed.
    source : str, optional
        The file (or other origin, such as ``"--robots"``) the input came from.
    field : str, optional
        The dotted field path inside the source, such as ``"obstacles[2].radius"``.
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        self.message = message
        self.source = source
        self.field = field
        super().__init__(self.describe())

    def describe(self) -> str:
        """One line: ``source: field: message``, leaving out the parts not known."""
        parts = [p for p in (self.source, self.field) if p]
        return ": ".join([*parts, self.message])

    def with_source(self, source: str) -> "InputError":
        """A copy of this error that names ``source`` (kept if already set)."""
        return InputError(self.message, source=self.source or source, field=self.field)


class UnreachableGoalError(InputError):
    """The goal cannot be reached from the start on the grid."""


class PlannerNotFoundError(InputError):
    """No planner or field is registered under the requested name."""


class Stopped(SwarmpathError):
    """A run stopped before it finished: cancelled, or past its time limit (:class:`swarmpath.stop.Stop`).

    Parameters
    ----------
    reason : str
        ``"cancelled"`` or ``"time_limit"``.
    message : str
        One line saying why.
    """

    def __init__(self, reason: str, message: str):
        self.reason = reason
        super().__init__(message)


class KnowledgeError(SwarmpathError):
    """A planner asked for what it may not know (an exact distance, an unsensed cell)."""


def short_repr(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to about ``limit`` characters with ``...`` (for error messages).

    >>> short_repr("x" * 100, 10)
    "'xxxxxx..."
    """
    try:
        text = repr(value)
    except RecursionError:  # a structure that contains itself
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[:limit - 3] + "..."
