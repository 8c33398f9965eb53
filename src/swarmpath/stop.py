"""A cooperative stop signal: cancel a run from any thread, or give it a time limit.

Long work (a search, an ant colony's tours, a generation, a swarm step, a
figure's frames) is done in bounded chunks, and between two chunks it calls
:meth:`Stop.check`, which raises :class:`~swarmpath.errors.Stopped` once the
run is cancelled or past its time limit. A chunk is kept well under a second
of work, so a stop takes effect within a second wherever the run is.

>>> stop = Stop()
>>> stop.check()            # nothing asked: returns
>>> stop.cancel()
>>> stop.check()
Traceback (most recent call last):
...
swarmpath.errors.Stopped: the run was cancelled

:data:`NEVER` is a stop that is never asked for, the default of every hook.

The stop of the run in progress is also the context's (:func:`active`, set by
:func:`swarmpath.planners.solve.solve`): a search called deep below a planner,
such as a problem's goal distance, reads it with :func:`current_stop` and goes
in chunks too, without a stop argument through every layer between.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import threading
import time
from typing import Iterator

from .errors import InputError, Stopped

#: Seconds of work a chunk between two checks aims at (well under the one second a stop may take).
CHUNK_SECONDS = 0.05


class Stop:
    """Cancel from any thread, and an optional limit on the running time.

    Parameters
    ----------
    time_limit : float or None
        Seconds of running time after which :meth:`check` raises (None: no limit).
        The clock starts when the stop is made; :meth:`exclude` takes time off it
        (a paused run's pause).
    """

    def __init__(self, time_limit: float | None = None):
        if time_limit is not None and not (isinstance(time_limit, (int, float)) and not isinstance(time_limit, bool)
                                           and math.isfinite(time_limit) and time_limit > 0):
            raise InputError(f"must be a number of seconds > 0, got {time_limit!r}", field="time_limit")
        self.time_limit = None if time_limit is None else float(time_limit)
        self._event = threading.Event()
        self._start = time.monotonic()
        self._excluded = 0.0

    def cancel(self) -> None:
        """Ask the run to stop (safe from any thread)."""
        self._event.set()

    @property
    def cancelled(self) -> bool:
        return self._event.is_set()

    def elapsed(self) -> float:
        """Running time so far, seconds (excluded time left out)."""
        return time.monotonic() - self._start - self._excluded

    def exclude(self, seconds: float) -> None:
        """Leave ``seconds`` out of the running time (time the run was paused)."""
        self._excluded += float(seconds)

    def reason(self) -> str | None:
        """``"cancelled"``, ``"time_limit"`` or None while the run may go on."""
        if self._event.is_set():
            return "cancelled"
        if self.time_limit is not None and self.elapsed() > self.time_limit:
            return "time_limit"
        return None

    def check(self) -> None:
        """Raise :class:`~swarmpath.errors.Stopped` when the run is to stop; else return at once."""
        if self._event.is_set():
            raise Stopped("cancelled", "the run was cancelled")
        if self.time_limit is not None and self.elapsed() > self.time_limit:
            raise Stopped("time_limit", f"the run reached its time limit of {self.time_limit:g} s")

    def wait(self, seconds: float) -> None:
        """Sleep ``seconds``, or less when the run is cancelled meanwhile; then :meth:`check`."""
        self._event.wait(seconds)
        self.check()


class _Never(Stop):
    """A stop nobody can ask for."""

    def cancel(self) -> None:
        raise TypeError("NEVER cannot be cancelled; make a Stop()")

    def check(self) -> None:
        return None


#: The stop that never comes: the default of :class:`~swarmpath.planners.base.PlanHooks`.
NEVER = _Never()


class Chunks:
    """How many units of work (steps, iterations, expansions) to do before the next check, so that
    each chunk takes about :data:`CHUNK_SECONDS`: the count adapts to the time full chunks take.

    Parameters
    ----------
    first : int
        Units of the first chunk.
    cap : int
        Units of a chunk at most.

    >>> chunks = Chunks(first=10, cap=1000)
    >>> chunks.size
    10
    >>> chunks.done(10, seconds=1e-4)   # fast: grow (at most fourfold a chunk)
    40
    >>> chunks.done(40, seconds=1.0)    # slow: shrink to a twentieth of a second's worth
    2
    """

    def __init__(self, first: int = 1, cap: int = 1 << 30):
        self.cap = max(1, int(cap))
        self.size = max(1, min(int(first), self.cap))

    def done(self, units: int, seconds: float) -> int:
        """Say that a chunk did ``units`` units in ``seconds``; returns the size of the next chunk.
        Only full chunks (``units >= size``) change the size."""
        if units >= self.size:
            rate = units / max(seconds, 1e-6)
            self.size = int(min(self.cap, max(1, min(4 * self.size, rate * CHUNK_SECONDS))))
        return self.size


_CURRENT: contextvars.ContextVar[Stop] = contextvars.ContextVar("swarmpath_stop", default=NEVER)


def current_stop() -> Stop:
    """The stop of the run in progress in this thread (:func:`active`), :data:`NEVER` outside one."""
    return _CURRENT.get()


@contextlib.contextmanager
def active(stop: Stop) -> Iterator[Stop]:
    """Make ``stop`` the :func:`current_stop` inside the block (in this thread)."""
    token = _CURRENT.set(stop)
    try:
        yield stop
    finally:
        _CURRENT.reset(token)
