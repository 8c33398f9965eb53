"""The limits of the web app: what one request and one run may ask of the server.

Every cap is checked before any work starts and answers a clear 4xx error
(see :mod:`swarmpath.web.api`): a body over ``max_body_bytes`` gets 413, a grid,
robot count, step limit or delay over its cap 422 naming the field, one run
too many 429. A run that goes past ``max_run_seconds`` of running time (pauses
excluded) is stopped and reported as failed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError


@dataclass(frozen=True)
class WebSettings:
    """Limits and storage of one web app.

    Parameters
    ----------
    data_dir : Path or None
        The server-owned output area: one folder per run below it, uploads in a
        temporary folder below it. ``None`` makes a temporary directory that is
        removed when the app shuts down.
    max_body_bytes : int
        Largest request body (arena JSON or uploaded map), bytes.
    max_cells : int
        Largest grid, in cells (W x H).
    max_robots : int
        Largest number of robots in one run.
    max_movers : int
        Largest number of random walkers (``movers``) in one run.
    max_steps : int
        Largest step limit of one run.
    max_run_seconds : float
        Longest running time of one run, seconds (pauses do not count).
    max_pause_seconds : float
        A run paused longer than this is cancelled, seconds.
    max_delay_ms : float
        Largest viewing delay between two steps, milliseconds.
    max_run_memory : int
        Bytes a run may take: a run whose estimate passes it is refused (422, naming the
        option to change) and its recorded frames are held to it as it runs.
    max_concurrent_runs : int
        Runs that may be running, paused or writing their files at once.
    max_kept_runs : int
        Finished runs kept on disk; the oldest are deleted beyond this.
    max_upload_files : int
        Files in one map upload (a ROS map is a YAML and an image).
    figures : bool
        Write the PNG figures and ``swarm.gif`` of every run (``result.json``,
        ``trajectory.npz`` and ``arena.toml`` are always written).
    allowed_hosts : tuple of str or None
        Host names the ``Host`` header may carry (400 otherwise), which keeps a
        web page elsewhere from reaching a loopback server through DNS
        rebinding; ``None`` accepts any. ``swarmpath serve`` sets the loopback
        names when it binds a loopback address.
    """

    data_dir: Path | None = None
    max_body_bytes: int = 8 * 1024 * 1024
    max_cells: int = 1024 * 1024
    max_robots: int = 2000
    max_movers: int = 200
    max_steps: int = 20000
    max_run_seconds: float = 300.0
    max_pause_seconds: float = 900.0
    max_delay_ms: float = 1000.0
    max_concurrent_runs: int = 2
    max_run_memory: int = 1 << 30
    max_kept_runs: int = 50
    max_upload_files: int = 4
    figures: bool = True
    allowed_hosts: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.data_dir is not None:
            object.__setattr__(self, "data_dir", Path(self.data_dir))
        if self.allowed_hosts is not None:
            object.__setattr__(self, "allowed_hosts", tuple(self.allowed_hosts))
        for name in ("max_body_bytes", "max_cells", "max_robots", "max_movers", "max_steps", "max_concurrent_runs",
                     "max_kept_runs", "max_upload_files", "max_run_memory"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise InputError(f"must be an integer >= 1, got {v!r}", field=name)
        for name in ("max_run_seconds", "max_pause_seconds", "max_delay_ms"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"must be a number > 0, got {v!r}", field=name)

    def limits(self) -> dict:
        """The caps as a JSON-ready dict (shown by the page)."""
        return {
            "max_body_bytes": self.max_body_bytes, "max_cells": self.max_cells, "max_robots": self.max_robots,
            "max_movers": self.max_movers,
            "max_steps": self.max_steps, "max_run_seconds": self.max_run_seconds,
            "max_delay_ms": self.max_delay_ms, "max_concurrent_runs": self.max_concurrent_runs,
            "max_run_memory": self.max_run_memory,
        }

    def with_changes(self, **changes) -> "WebSettings":
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)
