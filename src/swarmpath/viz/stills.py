"""The PNG figures of a run (paper figures 1-3, 7 and 8 a-d, and the convergence).

Each ``*_figure`` function takes data and returns a :class:`~.canvas.Canvas`;
:func:`save_figures` writes the standard set. Grids are drawn as images at
their native resolution (a cell a pixel, or a whole number of pixels for small
grids), so a 1024 x 1024 map is 1024 x 1024 pixels of figure and nothing of
it is resampled away; text, ticks and legends are those of matplotlib's style.
No matplotlib: a figure takes milliseconds (:mod:`swarmpath.viz.figures` has
the same figures on matplotlib axes, for notebooks).

*Voxel worlds* (:func:`save_voxel_figures`): :func:`draw_view3d` draws obstacles (as points,
thinned to at most ``max_points`` surface voxels), the start and goal, the path and the final
swarm into a matplotlib 3D axes; :func:`draw_slices` draws ``z`` slices of a volume ``(Z, Y, X)``;
:func:`view_html` writes one self-contained HTML file (plotly with its JavaScript embedded, so it
opens offline) with the obstacles, the path and the swarm's motion as animation frames with a
slider; plotly is the ``3d`` extra. Voxels are ``(x, y, z)``, arrays ``[z, y, x]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..outputs import atomic_write_text, atomic_write_with
from ..stop import NEVER, Stop
from ..world.arena import Arena
from ..world.grid import Grid
from .canvas import (
    Axis,
    Box,
    Canvas,
    Entry,
    axes_margins,
    dashed_circle,
    disc_offsets,
    draw_axes,
    draw_colourbar,
    draw_legend,
    legend_size,
    marker,
    nice_ticks,
    stamp,
    text_width,
    tick_labels,
)
from .colours import (
    IDX,
    PALETTE,
    RAMP_LEVELS,
    magma_r,
    power_colour,
    powered_cells,
    with_ramp,
)
from .fog import belief_indices, mover_stencil
from .layout import MapLayout, draw_map_axes, map_layout, whole_scale
from .raster import has_shapes, layer_indices, scaled_indices, shape_indices
from .series import leader_changes, path_distance, straight_distance, swarm_spread
from .words import mover_name, path_label, run_title, trail_name

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_ZONES = [Entry("box", "start", "start zone"), Entry("box", "goal", "goal zone")]


def figure_font(panel_px: int) -> int:
    """The base font size, pixels, of a figure whose map panel is ``panel_px`` pixels on its longer side."""
    return max(14, min(40, round(panel_px / 52)))


def _map_canvas(grid: Grid, legend: Sequence[Entry], *, side: int = 0,
                palette: np.ndarray = PALETTE) -> tuple[Canvas, MapLayout]:
    cells = (grid.shape[1], grid.shape[0])
    k = whole_scale(cells)
    fs = figure_font(max(cells) * k)
    layout = map_layout(cells, k, fs, legend, side=side * fs // 14)
    return Canvas(*layout.size, fs=fs, palette=palette), layout


def _blit_panel(c: Canvas, layout: MapLayout, indices: np.ndarray) -> None:
    x0, y0, x1, y1 = layout.panel
    c.blit(scaled_indices(indices, c.palette, layout.scale, (x1 - x0, y1 - y0)), x0, y0)


def _superscript_decade(k: int) -> str:
    return "10" + str(k).translate(_SUPERSCRIPT)


# --------------------------------------------------------------------------- the arena


def arena_figure(arena: Arena | None, grid: Grid) -> Canvas:
    """The configuration space (figure 1 / 8a): the shapes, in world units, anti-aliased; a map's cells."""
    legend = [Entry("box", "obstacle", "obstacle"), *_ZONES]
    c, layout = _map_canvas(grid, legend)
    x0, y0, x1, y1 = layout.panel
    if has_shapes(arena):
        c.blit(shape_indices(arena, (x1 - x0, y1 - y0), grid.resolution * layout.scale), x0, y0)
    else:
        _blit_panel(c, layout, layer_indices(grid))
    name = f": {arena.name}" if arena is not None and arena.name else ""
    draw_map_axes(c, layout, f"Configuration space{name}", legend)
    return c


def obstacle_matrix_figure(grid: Grid) -> Canvas:
    """The obstacle matrix (figure 2 / 8b), the vicinity layers in cyan."""
    depth = grid.values.vicinity_depth
    legend = [Entry("box", "obstacle", "obstacle"), Entry("box", "vicinity", f"vicinity ({depth} cells)"), *_ZONES]
    c, layout = _map_canvas(grid, legend)
    _blit_panel(c, layout, layer_indices(grid, vicinity=True))
    draw_map_axes(c, layout, f"Obstacle matrix (vicinity {depth} cells in cyan)", legend)
    return c


# --------------------------------------------------------------------------- power and other layers


def _colourbar_space(fs: int, labels: Sequence[str]) -> int:
    return round(1.2 * fs) + 1 + round(0.35 * fs) + round(0.3 * fs) + max((text_width(t, fs) for t in labels), default=0)


def power_matrix_figure(power: np.ndarray, grid: Grid) -> Canvas:
    """The power matrix (figure 3 / 8c): green intensity proportional to (log) power, with its colour bar."""
    powered = powered_cells(power, grid)
    palette, ramp = with_ramp(power_colour(np.linspace(0, 1, RAMP_LEVELS)))
    lo = hi = 0.0
    if powered.any():
        lp = np.log10(power[powered])
        lo, hi = float(lp.min()), float(lp.max())
        t = (lp - lo) / max(hi - lo, 1e-12)  # as power_levels
    decades = np.arange(math.ceil(lo - 1e-9), math.floor(hi + 1e-9) + 1) if hi > lo else np.zeros(0)
    labels = [_superscript_decade(int(k)) for k in decades]
    legend = [Entry("box", "obstacle", "obstacle"), Entry("box", "vicinity", "vicinity"), *_ZONES]
    probe = Canvas(1, 1)
    c, layout = _map_canvas(grid, legend, palette=palette, side=_colourbar_space(probe.fs, labels or ["10⁰"]))
    idx = layer_indices(grid, vicinity=True)
    if powered.any():
        idx[powered] = ramp[np.minimum((t * (len(ramp) - 1) + 0.5).astype(np.int64), len(ramp) - 1)]
    _blit_panel(c, layout, idx)
    draw_map_axes(c, layout, "Power matrix (green: power, log scale)", legend)
    sx0, sy0, _, sy1 = layout.side
    if powered.any() and sy1 - sy0 > 3 * c.fs:
        box = (sx0, sy0 + c.fs, sx0 + round(1.2 * c.fs), sy1)
        draw_colourbar(c, box, ramp, decades, labels, Axis(lo, hi if hi > lo else lo + 1, box[3] - 1, box[1]), "power")
    return c


def layer_figure(layer: np.ndarray, grid: Grid, name: str, path: np.ndarray | None = None) -> Canvas:
    """A planner's grid ``layer`` ``(H, W)`` (pheromone, visits, ...) as a heat map over the
    obstacles, on a log scale when it spans more than two decades, with the path on top."""
    values = np.where(grid.blocked, np.nan, np.asarray(layer, dtype=float))
    finite = values[np.isfinite(values)]
    positive = finite[finite > 0]
    log = bool(len(positive) and positive.max() > 100 * positive.min())
    if log:
        vlo, vhi = float(positive.min()), float(positive.max())
        t = np.where(values > 0, np.log(np.maximum(values, vlo) / vlo) / math.log(vhi / vlo), np.nan)
        ticks = 10.0 ** np.arange(math.ceil(math.log10(vlo) - 1e-9), math.floor(math.log10(vhi) + 1e-9) + 1)
        labels = [_superscript_decade(round(math.log10(v))) for v in ticks]
        axis_v = np.log10(ticks)
        axis = (math.log10(vlo), math.log10(vhi))
    else:
        vlo = float(finite.min()) if len(finite) else 0.0
        vhi = float(finite.max()) if len(finite) else 1.0
        span = (vhi - vlo) or 1.0
        t = (values - vlo) / span
        ticks = nice_ticks(vlo, vhi, 5) if vhi > vlo else np.array([vlo])
        labels = tick_labels(ticks)
        axis_v, axis = ticks, (vlo, vlo + span)
    colours = 0.85 * magma_r(np.linspace(0, 1, RAMP_LEVELS)) + 0.15 * 255
    palette, ramp = with_ramp(colours)
    legend = [Entry("box", "obstacle", "obstacle"), *_ZONES] + ([Entry("line", "path", "path")] if path is not None and len(path) else [])
    c, layout = _map_canvas(grid, legend, palette=palette, side=_colourbar_space(14, labels))
    idx = layer_indices(grid)
    shown = np.isfinite(t)
    idx[shown] = ramp[np.clip((t[shown] * (len(ramp) - 1) + 0.5).astype(int), 0, len(ramp) - 1)]
    _blit_panel(c, layout, idx)
    if path is not None and len(path):
        _polyline(c, layout, path, "path", max(2, round(0.25 * layout.scale)))
    draw_map_axes(c, layout, name.capitalize(), legend)
    sx0, sy0, _, sy1 = layout.side
    if sy1 - sy0 > 3 * c.fs:
        box = (sx0, sy0 + c.fs, sx0 + round(1.2 * c.fs), sy1)
        draw_colourbar(c, box, ramp, axis_v, labels, Axis(axis[0], axis[1], box[3] - 1, box[1]), name)
    return c


# --------------------------------------------------------------------------- the path


def _polyline(c: Canvas, layout: MapLayout, cells: np.ndarray, colour: str, width: int) -> None:
    pts = layout.to_px(cells)
    with c.drawing() as d:
        if len(pts) == 1:
            d.point([tuple(pts[0])], fill=IDX[colour])
        else:
            d.line([tuple(p) for p in pts], fill=IDX[colour], width=width, joint="curve" if width > 2 else None)


def path_figure(grid: Grid, path: np.ndarray, trail: np.ndarray | None = None, *, leader: np.ndarray | None = None,
                final: np.ndarray | None = None, goal_tolerance: float | None = None,
                title: str = "Path planning solution", movers: np.ndarray | None = None,
                mover_count: int | None = None, robots: int | None = None,
                trail_is_path: bool = False) -> Canvas:
    """The solution (figure 7 / 8d): the path, the leaders' trail, the final swarm (``final``
    ``(n, 2)``), the leader at the end, a cross where the leader changed (from ``leader``,
    the leader index at every step of ``trail``) and the cells ``movers`` ``(m, 2)`` the moving
    obstacles cover at the end (``mover_count`` of them). ``robots`` and ``trail_is_path`` choose
    the words (:mod:`.words`; None: a swarm's); a trail that is the path is not drawn twice."""
    path = np.asarray(path).reshape(-1, 2)
    n = robots if robots is not None else (len(final) if final is not None else 2)
    if trail_is_path:
        trail, leader = None, None
    end = None if trail is None else trail
    end = end if end is not None else (path if trail_is_path and len(path) else None)
    changes = leader_changes(leader) if leader is not None and trail is not None and len(leader) == len(trail) else np.zeros(0, int)
    legend = [Entry("line", "path", _path_words(path))]
    if trail is not None and len(trail):
        legend.append(Entry("dots", "trail", trail_name(n)))
    if final is not None and len(final) > 1:
        legend.append(Entry("disc", "robot", f"final swarm ({len(final)} robots)"))
    if end is not None and len(end):
        legend.append(Entry("leader", "leader", f"{mover_name(n)} at the end"))
    if len(changes):
        legend.append(Entry("cross", "leader", f"leader changed ({len(changes)}x)"))
    legend += [Entry("disc", "start", "start"), Entry("star", "goal", "goal"), Entry("box", "obstacle", "obstacle")]
    if movers is not None:
        legend.append(_mover_entry(mover_count if mover_count is not None else len(movers), "at the end"))
    if goal_tolerance:
        legend.append(Entry("ring", "goal", "goal tolerance"))
    c, layout = _map_canvas(grid, legend)
    _blit_panel(c, layout, layer_indices(grid))
    if movers is not None:
        draw_movers(c, layout, movers)
    k, box, fs = layout.scale, layout.panel, c.fs
    if goal_tolerance and goal_tolerance * k >= 3:
        dashed_circle(c, layout.to_px([grid.goal_cell])[0], goal_tolerance * k, "goal", box, 1.0 if fs >= 18 else 0.5)
    if trail is not None and len(trail):
        cells = np.unique(np.asarray(trail).reshape(-1, 2), axis=0)
        pts = np.round(layout.to_px(cells)).astype(int)
        stamp(c.px, pts[:, 1], pts[:, 0], disc_offsets(max(0.0, 0.12 * k)), IDX["trail"], box)
    if len(path):
        _polyline(c, layout, path, "path", max(2, round(0.3 * k), round(fs / 7)))
    r = max(1.5, 0.38 * k, fs / 6)  # robots stay discs a reader sees, whatever the grid
    if len(changes):
        for p in layout.to_px(np.asarray(trail)[changes]):
            marker(c, "cross", p[0], p[1], max(3, 0.45 * k, fs / 4), IDX["leader"], None, box)
    if final is not None and len(final) > 1:
        pts = np.round(layout.to_px(final)).astype(int)
        stamp(c.px, pts[:, 1], pts[:, 0], disc_offsets(r), IDX["robot"], box)
    if end is not None and len(end):
        p = layout.to_px(np.asarray(end)[-1:])[0]
        marker(c, "leader", p[0], p[1], r + 1, IDX["leader"], box=box)
    if len(path):
        p = layout.to_px(path[:1])[0]
        marker(c, "disc", p[0], p[1], max(3.5, 0.45 * k, fs / 3.5), IDX["start"], box=box)
    g = layout.to_px([grid.goal_cell])[0]
    marker(c, "star", g[0], g[1], max(4, 0.5 * k, fs / 3), IDX["goal"], box=box)
    draw_map_axes(c, layout, title, legend)
    return c


def _mover_entry(count: int, when: str) -> Entry:
    return Entry("box", "mover", f"moving obstacle{'s' if count != 1 else ''} ({count}), {when}")


def draw_movers(c: Canvas, layout: MapLayout, cells: np.ndarray) -> None:
    """The cells ``(m, 2)`` moving obstacles cover, as squares of a cell (at least 3 pixels)."""
    cells = np.asarray(cells).reshape(-1, 2)
    if len(cells):
        pts = layout.to_pixel(cells)
        stamp(c.px, pts[:, 1], pts[:, 0], mover_stencil(layout.scale), IDX["mover"], layout.panel)


def belief_figure(grid: Grid, known_at: np.ndarray, path: np.ndarray | None = None, *,
                  movers: np.ndarray | None = None, mover_count: int | None = None,
                  final: np.ndarray | None = None, title: str = "") -> Canvas:
    """What the robots knew at the end of a run with sensing: the cells never known shaded
    (``known_at < 0``, :mod:`.fog`), the obstacles discovered (true obstacles that became
    known) in the obstacle blue, those never seen paler, the zones, the path, the final swarm
    (``final`` ``(n, 2)``) and the cells ``movers`` ``(m, 2)`` cover at the end."""
    known_at = np.asarray(known_at)
    known = known_at >= 0
    found = int((grid.blocked & known).sum())
    unseen = int((grid.blocked & ~known).sum())
    legend = [Entry("box", "obstacle", f"obstacle discovered ({found} cells)"),
              Entry("box", "unseen", f"obstacle never seen ({unseen} cells)"),
              Entry("box", "fog", f"not known ({int((~known & ~grid.blocked).sum())} free cells)"),
              *_ZONES]
    path = None if path is None else np.asarray(path).reshape(-1, 2)
    if path is not None and len(path):
        legend.append(Entry("line", "path", _path_words(path)))
    if final is not None and len(final) > 1:
        legend.append(Entry("disc", "robot", f"final swarm ({len(final)} robots)"))
    if movers is not None:
        legend.append(_mover_entry(mover_count if mover_count is not None else len(movers), "at the end"))
    c, layout = _map_canvas(grid, legend)
    _blit_panel(c, layout, belief_indices(known_at, grid.blocked, grid.start, grid.goal))
    k, fs = layout.scale, c.fs
    if movers is not None:
        draw_movers(c, layout, movers)
    if path is not None and len(path):
        _polyline(c, layout, path, "path", max(2, round(0.3 * k), round(fs / 7)))
    if final is not None and len(final) > 1:
        pts = np.round(layout.to_px(final)).astype(int)
        stamp(c.px, pts[:, 1], pts[:, 0], disc_offsets(max(1.5, 0.38 * k, fs / 6)), IDX["robot"], layout.panel)
    share = float(known.mean()) if known.size else 0.0
    draw_map_axes(c, layout, title or f"What the robots knew at the end: {100 * share:.1f}% of the cells", legend)
    return c


def _path_words(path: np.ndarray) -> str:
    from ..cells import octile_length

    return path_label(len(path), octile_length(path))


# --------------------------------------------------------------------------- convergence


@dataclass(frozen=True)
class Series:
    """One line of a chart: ``x``, ``y`` (NaN breaks it), colour, label, width in pixels."""

    x: np.ndarray
    y: np.ndarray
    colour: str
    label: str
    width: int = 2


@dataclass(frozen=True)
class Chart:
    """A panel of line charts: series, axis labels, horizontal lines ``(y, colour, label)``, and
    ``events`` (x values marked by short ticks along the bottom, with their label)."""

    series: tuple[Series, ...]
    xlabel: str
    ylabel: str
    hlines: tuple[tuple[float, str, str], ...] = ()
    events: tuple[np.ndarray, str, str] | None = None

    def legend(self) -> list[Entry]:
        out = [Entry("line", s.colour, s.label) for s in self.series]
        out += [Entry("line", colour, label) for _, colour, label in self.hlines]
        if self.events is not None and len(self.events[0]):
            out.append(Entry("box", self.events[1], self.events[2]))
        return out


def _limits(values: list[np.ndarray], margin: float = 0.05) -> tuple[float, float]:
    v = np.concatenate([np.asarray(a, dtype=float).ravel() for a in values]) if values else np.zeros(0)
    v = v[np.isfinite(v)]
    if not len(v):
        return 0.0, 1.0
    lo, hi = float(v.min()), float(v.max())
    if hi == lo:
        return lo - 1.0, hi + 1.0
    pad = (hi - lo) * margin
    return lo - pad, hi + pad


def draw_chart(c: Canvas, box: Box, chart: Chart) -> None:
    """``chart`` in ``box`` (the plotting area), with ticks, labels and grid lines; its legend right of ``box``."""
    x0, y0, x1, y1 = box
    xlo, xhi = _limits([s.x for s in chart.series], 0.0)
    ylo, yhi = _limits([s.y for s in chart.series] + [np.array([h[0] for h in chart.hlines])])
    X, Y = Axis(xlo, xhi, x0, x1 - 1), Axis(ylo, yhi, y1 - 1, y0)
    xt = nice_ticks(xlo, xhi, max(2, (x1 - x0) // (5 * c.fs)))
    yt = nice_ticks(ylo, yhi, max(2, (y1 - y0) // (3 * c.fs)))
    draw_axes(c, box, X, Y, xticks=xt, yticks=yt, xlabel=chart.xlabel, ylabel=chart.ylabel, grid=True)
    for yv, colour, _ in chart.hlines:
        p = round(float(Y(yv)))
        for xa in range(x0, x1, 10):
            c.fill((xa, p - 1, min(xa + 6, x1), p + 1), colour)
    if chart.events is not None:
        for xv in chart.events[0]:
            p = round(float(X(xv)))
            c.fill((p, y1 - max(4, c.fs // 2), p + 1, y1), chart.events[1])
    with c.drawing() as d:
        for s in chart.series:
            x, y = np.asarray(s.x, dtype=float), np.asarray(s.y, dtype=float)
            ok = np.isfinite(x) & np.isfinite(y)
            runs = np.split(np.arange(len(x)), np.flatnonzero(np.diff(ok.astype(int)) != 0) + 1)
            for run in runs:
                if not len(run) or not ok[run[0]]:
                    continue
                pts = [(float(X(x[i])), float(Y(y[i]))) for i in run]
                if len(pts) == 1:
                    px, py = pts[0]
                    d.ellipse((px - 3, py - 3, px + 3, py + 3), fill=IDX[s.colour])
                else:
                    d.line(pts, fill=IDX[s.colour], width=s.width, joint="curve" if s.width > 2 else None)
    draw_legend(c, x1 + round(0.8 * c.fs), y0, chart.legend())


def swarm_charts(trail: np.ndarray, goal_cell: tuple[int, int], *, leader: np.ndarray | None = None,
                 frames: np.ndarray | None = None, frame_steps: np.ndarray | None = None,
                 goal_tolerance: float | None = None, goal_distance: np.ndarray | None = None) -> list[Chart]:
    """The swarm's panels: the leader's distance to the goal against the step (with where the
    leader changed), and the swarm's spread (when frames were recorded)."""
    steps = np.arange(len(trail))
    series = []
    if goal_distance is not None:
        series.append(Series(steps, path_distance(trail, goal_distance), "leader", "leader, along free cells"))
    series.append(Series(steps, straight_distance(trail, goal_cell), "trail" if series else "leader",
                         "leader, straight line", 1 if series else 2))
    hlines = ((float(goal_tolerance), "goal", "goal tolerance"),) if goal_tolerance else ()
    changes = leader_changes(leader) if leader is not None and len(leader) == len(trail) else np.zeros(0, int)
    events = (changes, "leader", f"leader changed ({len(changes)}x)") if len(changes) else None
    charts = [Chart(tuple(series), "step", "distance to the goal (cells)", hlines, events)]
    if frames is not None and len(frames) and frames.shape[1] > 1:
        charts.append(Chart((Series(np.asarray(frame_steps), swarm_spread(frames), "robot",
                                    "RMS distance to the centroid"),), "step", "spread of the swarm (cells)"))
    return charts


def history_chart(history: Sequence) -> Chart:
    """The planner's best path length against the iteration (None before there is one)."""
    h = np.array([np.nan if v is None else v for v in history], dtype=float)
    return Chart((Series(np.arange(len(h)), h, "path", "best path length"),), "iteration", "best path length (cells)")


def convergence_figure(charts: Sequence[Chart], title: str = "Convergence") -> Canvas:
    """The charts stacked, one under the other, under one title."""
    fs = 14
    plot_w, plot_h = 600, 230
    left = max(axes_margins(fs, "00000.0")[0], 0) + round(0.8 * fs)
    _, bottom = axes_margins(fs, "0")
    legend_w = max(legend_size(fs, ch.legend())[0] for ch in charts)
    top = round(3 * fs)
    w = left + plot_w + round(0.8 * fs) + legend_w + round(0.8 * fs)
    h = top + len(charts) * (plot_h + bottom + fs) + round(0.5 * fs)
    c = Canvas(w, h, fs=fs)
    c.text(left + plot_w / 2, round(0.8 * fs), title, size=round(1.2 * fs), anchor="ma")
    for i, chart in enumerate(charts):
        y0 = top + i * (plot_h + bottom + fs)
        draw_chart(c, (left, y0, left + plot_w, y0 + plot_h), chart)
    return c


# --------------------------------------------------------------------------- the standard set


def save_figures(out: str | Path, grid: Grid, power: np.ndarray | None, path: np.ndarray,
                 trail: np.ndarray | None, arena: Arena | None = None, title: str = "",
                 layers: dict[str, np.ndarray] | None = None, history=None, *, leader: np.ndarray | None = None,
                 frames: np.ndarray | None = None, frame_steps: np.ndarray | None = None, robots: int = 1,
                 goal_tolerance: float | None = None, goal_distance: np.ndarray | None = None,
                 known_at: np.ndarray | None = None, movers: np.ndarray | None = None,
                 mover_count: int | None = None, trail_is_path: bool = False, stop: Stop = NEVER) -> list[Path]:
    """Write ``arena.png``, ``obstacle_matrix.png``, ``power_matrix.png`` (when there is a
    power matrix), ``path.png``, a ``<name>.png`` for every other grid layer of the planner
    (``pheromone.png``...), ``convergence.png``: the planner's ``history`` when it has one,
    and, for more than one robot, the leader's distance to the goal and the swarm's spread;
    and ``belief.png`` when the run sensed (``known_at`` ``(H, W)``: the step each cell became
    known, -1 never). ``movers`` ``(m, 2)``: the cells ``mover_count`` moving obstacles cover
    at the end, drawn in ``path.png`` and ``belief.png``. ``trail_is_path``: the trail is the
    path (one robot walking it), drawn and named once. ``stop`` (:mod:`swarmpath.stop`) is
    checked before every figure."""
    out = Path(out)
    stop.check()
    files = [arena_figure(arena, grid).save(out / "arena.png")]
    stop.check()
    files.append(obstacle_matrix_figure(grid).save(out / "obstacle_matrix.png"))
    stop.check()
    if power is not None:
        files.append(power_matrix_figure(power, grid).save(out / "power_matrix.png"))
        stop.check()
    steps = len(trail) - 1 if trail is not None else -1
    final = None
    if frames is not None and len(frames) and frame_steps is not None and int(frame_steps[-1]) == steps:
        final = frames[-1]
    files.append(path_figure(grid, path, trail, leader=leader, final=final, goal_tolerance=goal_tolerance,
                             title=title or "Path planning solution", movers=movers,
                             mover_count=mover_count, robots=robots,
                             trail_is_path=trail_is_path).save(out / "path.png"))
    stop.check()
    if known_at is not None and np.shape(known_at) == grid.shape:
        files.append(belief_figure(grid, known_at, path, movers=movers, mover_count=mover_count, final=final)
                     .save(out / "belief.png"))
    for name, layer in (layers or {}).items():
        if name != "power" and np.shape(layer) == grid.shape:
            stop.check()
            files.append(layer_figure(layer, grid, name, path).save(out / f"{name}.png"))
    charts = []
    if history is not None and any(v is not None and np.isfinite(v) for v in history):
        charts.append(history_chart(history))
    if robots > 1 and trail is not None and len(trail):
        charts += swarm_charts(trail, grid.goal_cell, leader=leader, frames=frames, frame_steps=frame_steps,
                               goal_tolerance=goal_tolerance, goal_distance=goal_distance)
    if charts:
        stop.check()
        files.append(convergence_figure(charts, f"Convergence: {title}" if title else "Convergence")
                     .save(out / "convergence.png"))
    return files


# --------------------------------------------------------------------------- voxel worlds

#: Surface voxels drawn at most in a static view or the HTML view.
MAX_POINTS = 20000


def surface_voxels(blocked: np.ndarray, max_points: int = MAX_POINTS, seed: int = 0) -> np.ndarray:
    """Blocked voxels ``(k, 3)`` ``(x, y, z)`` with a free 6-neighbour (the visible shell), at most
    ``max_points`` of them (an even subsample, fixed by ``seed``)."""
    b = np.asarray(blocked, dtype=bool)
    pad = np.pad(b, 1, constant_values=False)
    inner = pad[1:-1, 1:-1, 1:-1]
    hidden = inner.copy()
    for axis in range(3):
        for d in (-1, 1):
            hidden &= np.roll(pad, d, axis=axis)[1:-1, 1:-1, 1:-1]
    z, y, x = np.nonzero(b & ~hidden)
    pts = np.stack([x, y, z], axis=1)
    if len(pts) > max_points:
        idx = np.sort(np.random.default_rng(seed).choice(len(pts), max_points, replace=False))
        pts = pts[idx]
    return pts


def draw_view3d(blocked: np.ndarray, *, path=None, swarm=None, start=None, goal=None, ax=None,
                max_points: int = MAX_POINTS, title: str = ""):
    """The static 3D view into ``ax`` (a matplotlib 3D axes; made when None); returns it."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    obs = surface_voxels(blocked, max_points)
    if len(obs):
        ax.scatter(obs[:, 0], obs[:, 1], obs[:, 2], s=4, c="0.35", alpha=0.35, depthshade=True, label="obstacle")
    if path is not None and len(path):
        p = np.asarray(path)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:red", lw=2, label="path")
    if swarm is not None and len(swarm):
        s = np.asarray(swarm)
        ax.scatter(s[:, 0], s[:, 1], s[:, 2], s=14, c="tab:blue", label=f"final swarm ({len(s)} robots)")
    for cell, colour, name in ((start, "tab:green", "start"), (goal, "gold", "goal")):
        if cell is not None:
            ax.scatter([cell[0]], [cell[1]], [cell[2]], s=80, c=colour, edgecolors="k", label=name)
    zs, ys, xs = np.shape(blocked)
    ax.set_xlim(0, xs)
    ax.set_ylim(0, ys)  # a right-handed frame, z up (a 2D map's rows downwards would mirror it)
    ax.set_zlim(0, zs)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    return ax


def draw_slices(volume: np.ndarray, *, count: int = 6, axes=None, cmap: str = "viridis", title: str = "",
                log: bool = False):
    """``count`` evenly spaced ``z`` slices of ``volume`` ``(Z, Y, X)`` into ``axes`` (made when None)."""
    import matplotlib.pyplot as plt

    v = np.asarray(volume, dtype=np.float64)
    zs = v.shape[0]
    ks = np.unique(np.linspace(0, zs - 1, min(count, zs)).round().astype(int))
    if axes is None:
        cols = min(len(ks), 3)
        rows = -(-len(ks) // cols)
        fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3 * rows), squeeze=False)
    flat = np.ravel(axes)
    shown = np.sign(v) * np.log10(1 + np.abs(v)) if log else v
    lo, hi = float(np.nanmin(shown)), float(np.nanmax(shown))
    for a, k in zip(flat, ks):
        im = a.imshow(shown[k], cmap=cmap, vmin=lo, vmax=hi, interpolation="nearest")
        a.set_title(f"z = {k}", fontsize=9)
        a.set_xticks([])
        a.set_yticks([])
    for a in flat[len(ks):]:
        a.axis("off")
    fig = flat[0].figure
    fig.colorbar(im, ax=list(flat), shrink=0.8, label=("sign(v) log10(1 + |v|)" if log else "value"))
    if title:
        fig.suptitle(title)
    return axes


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    def writer(tmp: Path) -> None:
        fig.savefig(tmp, format="png", dpi=100)

    try:
        return atomic_write_with(path, writer)
    finally:
        plt.close(fig)


def save_voxel_figures(out: Path, problem, result) -> list[Path]:
    """``view3d.png``, the slices of the obstacle matrix, of the power (a field's run) and of each of
    the result's layers (``expanded_slices.png`` for ``astar``), and ``view.html`` of a 3D run."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    frames = result.frames if result.frames is not None and len(result.frames) else None
    swarm = frames[-1] if frames is not None else None
    title = run_title(result.success, result.reason, result.steps, result.path_length)
    ax = draw_view3d(problem.grid.blocked, path=result.path, swarm=swarm, start=problem.start_point,
                     goal=problem.goal_cell, title=title)
    files = [_save(ax.figure, out / "view3d.png")]
    axes = draw_slices(problem.grid.matrix, title="obstacle matrix (z slices)", log=True, cmap="magma")
    files.append(_save(np.ravel(axes)[0].figure, out / "obstacles_slices.png"))
    if result.power is not None:
        axes = draw_slices(np.where(problem.grid.blocked, np.nan, result.power), title="power (z slices)", log=True)
        files.append(_save(np.ravel(axes)[0].figure, out / "power_slices.png"))
    for name, layer in result.layers.items():  # astar: the path length of the voxels reached
        if name == "power":
            continue
        axes = draw_slices(np.where(problem.grid.blocked, np.nan, layer), title=f"{name} (z slices)", log=False)
        files.append(_save(np.ravel(axes)[0].figure, out / f"{name}_slices.png"))
    if plotly_available():
        files.append(view_html(out / "view.html", problem.grid.blocked, path=result.path, frames=frames,
                               frame_steps=None if frames is None else result.frame_steps, start=problem.start_point,
                               goal=problem.goal_cell, title=title))
    return files


def plotly_available() -> bool:
    try:
        import plotly  # noqa: F401
    except ImportError:
        return False
    return True


def view_html(out: str | Path, blocked: np.ndarray, *, path=None, frames=None, frame_steps=None,
              start=None, goal=None, title: str = "", max_frames: int = 200, max_points: int = MAX_POINTS) -> Path:
    """Write the interactive HTML view (self-contained: plotly's JavaScript embedded) to ``out``.

    ``frames`` ``(F, n, 3)`` become animation frames (at most ``max_frames``, evenly chosen,
    the last kept) with a play button and a slider over ``frame_steps``.
    """
    try:
        import plotly.graph_objects as go
    except ImportError:
        raise InputError("the HTML view needs plotly: pip install 'swarmpath[3d]'", field="html") from None
    cells = path
    obs = surface_voxels(blocked, max_points)
    data = [go.Scatter3d(x=obs[:, 0], y=obs[:, 1], z=obs[:, 2], mode="markers", name="obstacle",
                         marker={"size": 2, "color": "grey", "opacity": 0.3})]
    if cells is not None and len(cells):
        c = np.asarray(cells)
        data.append(go.Scatter3d(x=c[:, 0], y=c[:, 1], z=c[:, 2], mode="lines", name="path",
                                 line={"color": "red", "width": 6}))
    for cell, colour, name in ((start, "green", "start"), (goal, "gold", "goal")):
        if cell is not None:
            data.append(go.Scatter3d(x=[cell[0]], y=[cell[1]], z=[cell[2]], mode="markers", name=name,
                                     marker={"size": 8, "color": colour}))
    plot_frames, sliders, menus = [], [], []
    if frames is not None and len(frames):
        f = np.asarray(frames)
        steps = np.arange(len(f)) if frame_steps is None else np.asarray(frame_steps)
        pick = np.unique(np.r_[np.linspace(0, len(f) - 1, min(max_frames, len(f))).round().astype(int), len(f) - 1])
        swarm_at = len(data)
        data.append(go.Scatter3d(x=f[0, :, 0], y=f[0, :, 1], z=f[0, :, 2], mode="markers",
                                 name=f"robots ({f.shape[1]})", marker={"size": 4, "color": "blue"}))
        for k in pick:
            plot_frames.append(go.Frame(name=str(int(steps[k])), traces=[swarm_at],
                                        data=[go.Scatter3d(x=f[k, :, 0], y=f[k, :, 1], z=f[k, :, 2])]))
        sliders = [{"steps": [{"label": str(int(steps[k])), "method": "animate",
                               "args": [[str(int(steps[k]))], {"mode": "immediate", "frame": {"duration": 0}}]}
                              for k in pick], "currentvalue": {"prefix": "step "}}]
        menus = [{"type": "buttons", "buttons": [
            {"label": "play", "method": "animate", "args": [None, {"frame": {"duration": 60}, "fromcurrent": True}]},
            {"label": "pause", "method": "animate", "args": [[None], {"mode": "immediate"}]}]}]
    zs, ys, xs = np.shape(blocked)
    fig = go.Figure(data=data, frames=plot_frames)
    fig.update_layout(title=title, sliders=sliders, updatemenus=menus, scene={
        "xaxis": {"range": [0, xs], "title": "x"}, "yaxis": {"range": [0, ys], "title": "y"},
        "zaxis": {"range": [0, zs], "title": "z"}, "aspectmode": "data"})
    return atomic_write_text(out, fig.to_html(include_plotlyjs=True, full_html=True))
