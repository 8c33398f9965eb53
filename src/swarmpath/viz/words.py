"""The words of the figures' and animations' titles and legends: one vocabulary for all of them.

* **path**: the planner's solution, the cells of ``result.path`` from the start cell to the end
  (for a swarm, retraced through the cells its robots occupied); its length is the *path length*.
* **leaders' trail**: the cell of the momentary leader at every step (leadership passes between
  robots, so the trail can jump); with one robot, the **robot's trail**. When one robot walks the
  path (a path planner's record), its trail is the path and is called so.
* The animation draws the trail as it grows: "... so far".
"""

from __future__ import annotations

PATH = "path"


def trail_name(robots: int, trail_is_path: bool = False) -> str:
    """What the trail of a run of ``robots`` robots is called: ``path`` when it is the path (one
    robot walking a planner's path), else ``robot's trail`` (one robot) or ``leaders' trail``."""
    if trail_is_path:
        return PATH
    return "robot's trail" if robots == 1 else "leaders' trail"


def mover_name(robots: int) -> str:
    """What the robot at the trail's head is called: the ``leader`` of a swarm, else the ``robot``."""
    return "robot" if robots == 1 else "leader"


def path_label(cells: int, length: float) -> str:
    """The path's legend entry: its cells and its length, as the run's summary line gives them."""
    return f"{PATH} ({cells} cells, length {length:.1f})"


def run_title(success: bool, reason: str, steps: int, path_length: float) -> str:
    """The title of a run's figures: how it ended, its steps and its path length."""
    return f"{'goal reached' if success else reason}: {steps} steps, path length {path_length:.2f}"


__all__ = ["PATH", "mover_name", "path_label", "run_title", "trail_name"]
