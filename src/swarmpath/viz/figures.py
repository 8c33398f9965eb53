"""Figures of each stage (paper figures 1-3, 7 and 8 a-d) on matplotlib axes, for notebooks.

Every function takes data and an optional matplotlib ``ax`` and returns the
axes. The PNG files of a run are drawn without matplotlib, much faster, by
:mod:`swarmpath.viz.stills` (:func:`save_figures`, re-exported here); the
colours are those of :mod:`swarmpath.viz.colours`. The core never imports this
module. Images are drawn with row 0 at the top, as the grid is indexed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import patches
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..outputs import atomic_write_with
from ..world.arena import Arena
from ..world.grid import Grid
from ..world.shapes import Circle, Raster
from .colours import COLOURS, PALETTE, layer_image, power_image
from .fog import belief_indices
from .series import leader_changes
from .stills import Chart, save_figures  # noqa: F401  (re-exported)


def _rgb(name: str) -> np.ndarray:
    return np.array(COLOURS[name]) / 255


def _new_ax(ax: Axes | None, shape: tuple[int, int]) -> Axes:
    if ax is not None:
        return ax
    h, w = shape
    scale = 8.0 / max(h, w)
    fig = Figure(figsize=(max(w * scale, 3), max(h * scale, 3) + 0.5), dpi=100, layout="constrained")
    return fig.add_subplot()


def _frame(ax: Axes, shape: tuple[int, int], title: str) -> None:
    h, w = shape
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")


def draw_arena(arena: Arena | None, grid: Grid, ax: Axes | None = None) -> Axes:
    """The configuration space (figure 1 / 8a): shapes in world units drawn over cells."""
    ax = _new_ax(ax, grid.shape)
    r = grid.resolution
    if arena is None or any(isinstance(o, Raster) for o in arena.obstacles):
        ax.imshow(layer_image(grid, vicinity=False), interpolation="nearest")
    else:
        ax.set_facecolor("white")
        blue = tuple(_rgb("obstacle"))

        def patch(shape, colour):
            if isinstance(shape, Circle):
                return patches.Circle((shape.cx * r - 0.5, shape.cy * r - 0.5), shape.radius * r, color=colour)
            pts = shape.polygon() * r - 0.5
            return patches.Polygon(pts, closed=True, color=colour)

        for ob in arena.obstacles:
            ax.add_patch(patch(ob, blue))
        ax.add_patch(patch(arena.start, tuple(_rgb("start"))))
        ax.add_patch(patch(arena.goal, tuple(_rgb("goal"))))
    _frame(ax, grid.shape, f"Configuration space{': ' + arena.name if arena and arena.name else ''}")
    return ax


def draw_obstacle_matrix(grid: Grid, ax: Axes | None = None) -> Axes:
    """The obstacle matrix (figure 2 / 8b), vicinity layers in cyan."""
    ax = _new_ax(ax, grid.shape)
    ax.imshow(layer_image(grid), interpolation="nearest")
    _frame(ax, grid.shape, f"Obstacle matrix (vicinity {grid.values.vicinity_depth} cells in cyan)")
    return ax


def draw_power_matrix(power: np.ndarray, grid: Grid, ax: Axes | None = None) -> Axes:
    """The power matrix (figure 3 / 8c): green intensity proportional to (log) power."""
    ax = _new_ax(ax, grid.shape)
    ax.imshow(power_image(power, grid), interpolation="nearest")
    _frame(ax, grid.shape, "Power matrix (green: power, log scale)")
    return ax


def draw_path(grid: Grid, path: np.ndarray, trail: np.ndarray | None = None, ax: Axes | None = None,
              title: str = "Path planning solution", *, final: np.ndarray | None = None,
              leader: np.ndarray | None = None) -> Axes:
    """The solution (figure 7 / 8d): the final path, the leaders' trail, the final swarm
    (``final`` ``(n, 2)``) and, from ``leader`` (the leader index at each step of ``trail``),
    crosses where the leader changed."""
    ax = _new_ax(ax, grid.shape)
    ax.imshow(layer_image(grid, vicinity=False), interpolation="nearest")
    if trail is not None and len(trail):
        ax.plot(trail[:, 0], trail[:, 1], ".", color=_rgb("trail"), ms=3, label="leaders' trail")
    if len(path):
        ax.plot(path[:, 0], path[:, 1], "-", color=_rgb("path"), lw=2, label="path")
        ax.plot(*path[0], "o", color=_rgb("start"), mec="k", ms=7)
        ax.plot(*grid.goal_cell, "*", color=_rgb("goal"), mec="k", ms=11)
    if trail is not None and leader is not None and len(leader) == len(trail):
        changes = leader_changes(leader)
        if len(changes):
            ax.plot(trail[changes, 0], trail[changes, 1], "x", color=_rgb("leader"), ms=6,
                    label=f"leader changed ({len(changes)}x)")
    if final is not None and len(final) > 1:
        ax.plot(final[:, 0], final[:, 1], "o", color=_rgb("robot"), ms=4, label=f"final swarm ({len(final)} robots)")
    if trail is not None and len(trail):
        ax.plot(*trail[-1], "o", color=_rgb("leader"), mec="w", ms=8, label="leader at the end")
    ax.legend(loc="upper right", fontsize=8)
    _frame(ax, grid.shape, title)
    return ax


def draw_belief(grid: Grid, known_at: np.ndarray, path: np.ndarray | None = None, ax: Axes | None = None, *,
                movers: np.ndarray | None = None) -> Axes:
    """What the robots knew at the end of a run with sensing (as ``belief.png``): the cells never
    known shaded, the obstacles discovered blue, those never seen paler, the path and the cells
    ``movers`` ``(m, 2)`` cover at the end."""
    ax = _new_ax(ax, grid.shape)
    known_at = np.asarray(known_at)
    ax.imshow(PALETTE[belief_indices(known_at, grid.blocked, grid.start, grid.goal)], interpolation="nearest")
    for name, label in (("obstacle", "obstacle discovered"), ("unseen", "obstacle never seen"), ("fog", "not known")):
        ax.add_patch(patches.Rectangle((0, 0), 0, 0, color=_rgb(name), label=label))  # legend entries
    if path is not None and len(path):
        ax.plot(path[:, 0], path[:, 1], "-", color=_rgb("path"), lw=2, label="path")
    if movers is not None and len(movers):
        ax.plot(movers[:, 0], movers[:, 1], "s", color=_rgb("mover"), ms=5, label="moving obstacles at the end")
    ax.legend(loc="upper right", fontsize=8)
    _frame(ax, grid.shape, f"What the robots knew at the end: {100 * float((known_at >= 0).mean()):.1f}% of the cells")
    return ax


def draw_layer(layer: np.ndarray, grid: Grid, name: str, path: np.ndarray | None = None,
               ax: Axes | None = None) -> Axes:
    """A planner's grid ``layer`` ``(H, W)`` (pheromone, visits, ...) as a heat map over the
    obstacles, on a log scale when it spans more than two decades, with the path on top."""
    from matplotlib import colormaps, colors

    ax = _new_ax(ax, grid.shape)
    ax.imshow(layer_image(grid, vicinity=False), interpolation="nearest")
    values = np.where(grid.blocked, np.nan, np.asarray(layer, dtype=float))
    finite = values[np.isfinite(values)]
    positive = finite[finite > 0]
    if len(positive) and positive.max() > 100 * positive.min():
        norm = colors.LogNorm(vmin=positive.min(), vmax=positive.max())
        values = np.where(values > 0, values, np.nan)
    else:
        norm = colors.Normalize(vmin=float(finite.min()) if len(finite) else 0.0,
                                vmax=float(finite.max()) if len(finite) else 1.0)
    image = ax.imshow(values, cmap=colormaps["magma_r"], norm=norm, interpolation="nearest", alpha=0.85)
    ax.figure.colorbar(image, ax=ax, shrink=0.8, label=name)
    if path is not None and len(path):
        ax.plot(path[:, 0], path[:, 1], "-", color=_rgb("path"), lw=1.5, label="path")
        ax.legend(loc="upper right", fontsize=8)
    _frame(ax, grid.shape, name.capitalize())
    return ax


def draw_convergence(history, ax: Axes | None = None, *, ylabel: str = "best path length (cells)",
                     xlabel: str = "iteration", title: str = "Convergence") -> Axes:
    """A planner's convergence: ``history`` (one value an iteration, NaN/None before any) against the iteration."""
    if ax is None:
        fig = Figure(figsize=(6, 3.5), dpi=100, layout="constrained")
        ax = fig.add_subplot()
    h = np.array([np.nan if v is None else v for v in history], dtype=float)
    ax.plot(np.arange(len(h)), h, "-", color=_rgb("path"), lw=1.8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    return ax


def draw_chart(chart: Chart, ax: Axes | None = None) -> Axes:
    """One panel of ``convergence.png`` (:func:`swarmpath.viz.stills.swarm_charts`,
    :func:`~swarmpath.viz.stills.history_chart`) on matplotlib axes."""
    if ax is None:
        fig = Figure(figsize=(6, 3.5), dpi=100, layout="constrained")
        ax = fig.add_subplot()
    for s in chart.series:
        ax.plot(s.x, s.y, "-", color=_rgb(s.colour), lw=s.width * 0.9, label=s.label)
    for y, colour, label in chart.hlines:
        ax.axhline(y, color=_rgb(colour), ls="--", lw=1.2, label=label)
    if chart.events is not None and len(chart.events[0]):
        xs, colour, label = chart.events
        ax.plot(xs, np.zeros(len(xs)), "|", color=_rgb(colour), ms=8, transform=ax.get_xaxis_transform(), label=label)
    ax.set_xlabel(chart.xlabel)
    ax.set_ylabel(chart.ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def save_figure(ax: Axes, path: str | Path) -> Path:
    """Write the figure of ``ax`` to a PNG file atomically."""
    fig = ax.figure
    return atomic_write_with(path, lambda tmp: fig.savefig(tmp, format="png"))
