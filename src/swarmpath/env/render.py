"""Drawing an episode with the project's animation renderer (:class:`swarmpath.viz.frames.FramePainter`).

``render_mode="rgb_array"`` returns the frame as ``(H, W, 3)`` uint8: the map, the zones, the
robots, the ringed leader and the path its trail drew so far, as ``swarm.gif`` shows a run; with
sensing the cells not known yet under the fog, and the moving obstacles (:mod:`swarmpath.viz.fog`);
in the tasks with own goals every robot's goal cell as a hollow square in the goal colour.
``"human"`` shows the same frame in a matplotlib window; on a machine without a display
(a non-interactive backend) it draws nothing and does not fail.
"""

from __future__ import annotations

import numpy as np

from ..viz.colours import IDX, PALETTE
from ..viz.frames import FramePainter


class SwarmRenderer:
    """Frames of one environment's episodes; the leader's trail grows with every step."""

    def __init__(self, core, fps: float = 10.0):
        self.fps = float(fps)
        self._fig = None
        self._painter: FramePainter | None = None

    def reset(self, core) -> None:
        """A new episode: its first frame draws a new background (the leader's trail is the core's)."""
        self._painter = None

    def record(self, core) -> None:
        """After a step (nothing to keep: the core keeps the trail)."""

    def rgb(self, core) -> np.ndarray:
        """The frame of now, ``(H, W, 3)`` uint8."""
        trail = np.asarray(core.trail, dtype=np.int64).reshape(-1, 2)
        extra = {}
        local = core.local
        if local is not None:
            if local.sensor is not None:
                extra["known_at"] = np.asarray(local.known_at)
            if local.movers is not None:
                extra["movers"] = local.mover_track()
                extra["mover_offsets"] = [local.movers.offsets(i) for i in range(len(local.movers))]
        if self._painter is None:  # the episode's first frame: the map, zones, axes and legend drawn once
            self._painter = FramePainter(core.problem.grid, trail, title=f"{core.n} robots", total=core.step_limit,
                                         goal_tolerance=core.problem.goal_tolerance, robots=core.n, **extra)
        else:
            self._painter.follow(trail, extra.get("known_at"), extra.get("movers"))
        frame, _ = self._painter.paint(core.positions, core.t)
        rgb = np.take(PALETTE, frame, axis=0)  # the colours of the frame's indices; 3x faster than PALETTE[frame]
        if core.own_goals:
            self._mark_goals(rgb, core.goals)
        return rgb

    def _mark_goals(self, rgb: np.ndarray, goals: np.ndarray) -> None:
        """Every robot's goal cell (``mapf``, ``lifelong``) as a hollow square in the goal colour."""
        layout = self._painter.layout
        half = max(2, int(round(0.45 * layout.scale)))
        x0, y0, x1, y1 = layout.panel
        colour = PALETTE[IDX["goal"]]
        for px, py in np.asarray(layout.to_pixel(goals)).astype(np.int64).tolist():
            a, b = max(px - half, x0), min(px + half, x1 - 1)
            c, d = max(py - half, y0), min(py + half, y1 - 1)
            rgb[c, a:b + 1] = colour
            rgb[d, a:b + 1] = colour
            rgb[c:d + 1, a] = colour
            rgb[c:d + 1, b] = colour

    def show(self, core) -> None:
        """Show the frame in a matplotlib window (nothing without an interactive backend)."""
        import matplotlib
        import matplotlib.pyplot as plt

        if matplotlib.get_backend().lower() in ("agg", "pdf", "ps", "svg", "cairo", "template"):
            return
        img = self.rgb(core)
        if self._fig is None or not plt.fignum_exists(self._fig.number):
            self._fig, ax = plt.subplots()
            ax.set_axis_off()
            self._image = ax.imshow(img)
            plt.show(block=False)
        else:
            self._image.set_data(img)
        self._fig.canvas.draw_idle()
        plt.pause(1.0 / self.fps)

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None
