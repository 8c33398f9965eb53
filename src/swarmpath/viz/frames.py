"""The animation's frames: the figure drawn once, the swarm drawn over it frame by frame.

A frame is a palette image (:data:`~swarmpath.viz.colours.PALETTE`) laid out as
the PNG figures are (:mod:`.layout`): the title with the step number, the
whole map in a framed panel with ticks in cells, and the legend. The title,
the axes, the legend and the map are drawn once into a background; each frame
then restores the pixels the robots covered in the frame before, draws the
path's new segments into the background (the path only grows), stamps the
robots as discs from a precomputed stencil, the leader larger and ringed,
and writes the step's digits from pre-rendered glyphs. :meth:`FramePainter.paint`
returns the frame and the box of the pixels that changed, which the GIF
writer encodes alone.

Large maps are shrunk to the frame, not followed: every frame shows the whole
map, so the start, the goal, the path so far and the swarm are all in sight at
once, and only the swarm's surroundings change from frame to frame (cheap to
encode). The robots are drawn in frame pixels, so they stay discs at least
3 pixels across whatever the map's size; on a big map a dense swarm merges
into one dark patch around the ringed leader.

*Local planning* (:mod:`.fog`). Given ``known_at``, the cells not known yet at
a frame's step are fogged; the fog only lifts, so the painter keeps the map
without fog (with the path) beside the fogged one and, each frame, copies
back only the pixels whose step has come. Moving obstacles are stamped like
the robots, under them, and their pixels restored the next frame.
"""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np

from ..world.arena import Arena
from ..world.grid import Grid
from .canvas import (
    INK_RAMP,
    Box,
    Canvas,
    Entry,
    dashed_circle,
    disc_offsets,
    leader_stencils,
    marker,
    stamp,
    text_mask,
    text_width,
)
from .colours import IDX
from .fog import FOG_LUT, FogLifter, mover_cells, mover_stencil, pixel_known_at
from .layout import MapLayout, draw_map_axes, fit_layout, map_layout
from .raster import has_shapes, layer_indices, scaled_indices, shape_indices
from .words import mover_name, trail_name

#: The longer side, pixels, of the map panel of an animation whose frame size is not given.
PANEL_SIDE = 640


def frame_font(size: tuple[int, int]) -> int:
    """The base font size, pixels, of frames ``size`` pixels big."""
    return max(11, min(24, round(min(size) / 40)))


def _even(v: int) -> int:
    return v + (v % 2)


def _union(a: Box | None, b: Box | None) -> Box | None:
    if a is None:
        return b
    if b is None:
        return a
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def _glyphs(size: int) -> tuple[dict[str, np.ndarray], int]:
    """Palette images of the digits and the space, ink on white, all of one width."""
    out = {}
    for ch in "0123456789 ":
        mask = text_mask(ch if ch != " " else "0", size)
        levels = (mask.astype(np.uint16) * (len(INK_RAMP) - 1) + 127) // 255
        out[ch] = INK_RAMP[levels] if ch != " " else np.full_like(levels, IDX["free"], dtype=np.uint8)
    return out, out["0"].shape[1]


class FramePainter:
    """Draws the frames of one run.

    Parameters
    ----------
    grid : Grid
    trail : int array ``(steps + 1, 2)``
        The leader's cell at every step (the path drawn behind it).
    title : str
        What the title says before the step number (the planner, the robots...).
    total : int or None
        The last step, shown after the step number (default: the trail's).
    frame_size : ``(width, height)`` or None
        Pixels of every frame; None: the map panel about :data:`PANEL_SIDE` pixels.
    obstacles : bool
        Draw the obstacles.
    goal_tolerance : float or None
        Radius of the goal region, cells, drawn as a dashed ring.
    robots : int
        Robots in a frame, for the legend.
    arena : Arena or None
        The arena the grid came from: its shapes are drawn, anti-aliased, as in ``arena.png``
        (when the map is not shrunk); None: the grid's cells.
    known_at : int array ``(H, W)`` or None
        Local planning: the step at which each cell became known (-1 never); the cells not
        known at a frame's step are fogged. None: no fog.
    movers : int array ``(T + 1, K, 2)`` or None
        The moving obstacles' anchor cells at every step; ``mover_offsets`` each one's
        footprint (offsets ``(c, 2)`` from its anchor; None: one cell).
    trail_is_path : bool
        The trail is the planner's path (one robot walking it): the legend calls the growing
        line the path so far, else the leaders' (or the robot's) trail so far (:mod:`.words`).
    """

    def __init__(self, grid: Grid, trail: np.ndarray, *, title: str = "", total: int | None = None,
                 frame_size: tuple[int, int] | None = None, obstacles: bool = True,
                 goal_tolerance: float | None = None, robots: int = 1, panel_side: int = PANEL_SIDE,
                 arena: Arena | None = None, known_at: np.ndarray | None = None,
                 movers: np.ndarray | None = None, mover_offsets=None, trail_is_path: bool = False):
        cells = (grid.shape[1], grid.shape[0])
        legend = [Entry("box", "obstacle", "obstacle"), Entry("box", "start", "start zone"),
                  Entry("box", "goal", "goal zone"), Entry("disc", "robot", "robot" if robots == 1 else f"robots ({robots})"),
                  Entry("leader", "leader", mover_name(robots)),
                  Entry("line", "path", f"{trail_name(robots, trail_is_path)} so far")]
        if known_at is not None:
            legend += [Entry("box", "unseen", "obstacle not seen yet"), Entry("box", "fog", "not known yet")]
        if movers is not None and np.shape(movers)[1]:
            k = int(np.shape(movers)[1])
            legend.append(Entry("box", "mover", f"moving obstacle{'s' if k != 1 else ''} ({k})"))
        else:
            movers = None
        if frame_size is None:
            fs = 14
            s = panel_side / max(cells)
            layout = map_layout(cells, math.floor(s) if s >= 1 else s, fs, legend)
            layout = map_layout(cells, layout.scale, fs, legend, size=(_even(layout.size[0]), _even(layout.size[1])))
        else:
            fs = frame_font(frame_size)
            layout = fit_layout(cells, frame_size, fs, legend)
        self.layout: MapLayout = layout
        self._take_trail(trail)
        c = Canvas(*layout.size, fs=fs)
        x0, y0, x1, y1 = layout.panel
        if has_shapes(arena) and layout.scale >= 1:
            c.blit(shape_indices(arena, (x1 - x0, y1 - y0), grid.resolution * layout.scale, obstacles=obstacles), x0, y0)
        else:
            c.blit(scaled_indices(layer_indices(grid, obstacles=obstacles), c.palette, layout.scale,
                                  (x1 - x0, y1 - y0)), x0, y0)
        cell_px = layout.scale
        self._zone_markers(c, grid, cell_px)
        if goal_tolerance and goal_tolerance * cell_px >= 4:
            dashed_circle(c, layout.to_px([grid.goal_cell])[0], goal_tolerance * cell_px, "goal", layout.panel, 1.0)
        draw_map_axes(c, layout, "", legend)
        self._title(c, title, self.trail.shape[0] - 1 if total is None else int(total))
        self.background = c.px
        self.grid_shape = grid.shape
        self.fog: FogLifter | None = None if known_at is None else self._fog_lifter(known_at)
        self.movers = None if movers is None else np.asarray(movers, dtype=np.int64)
        self.mover_offsets = mover_offsets
        self.mover_mark = mover_stencil(layout.scale, 5)  # in sight beside the robots' discs on a shrunk map
        # below a few pixels a cell a mover's square is edged in ink, as the robots' discs stand out
        self.mover_edge = mover_stencil(layout.scale + 2, 7) if layout.scale < 5 else None
        self.mover_box: Box | None = None
        self._reset()
        # sizes: robots are discs of at least 3 pixels, the leader larger and ringed
        self.robot_radius = max(2.0 if cell_px < 1 else 1.5, min(0.4 * cell_px, 8.0))
        self.robot = disc_offsets(self.robot_radius)
        # the leader: a ring (the robots inside stay visible) about a disc a little larger than a robot's
        lr = max(4.5 if cell_px < 1 else 3.5, min(0.7 * cell_px, 12.0))
        self.leader_marks = leader_stencils(lr, self.robot_radius + 0.5)
        self.reach = math.ceil(lr + 2)
        self.path_dot = disc_offsets(max(1.0, min(0.18 * cell_px, 3.0)))
        self.samples = max(2, math.ceil(cell_px * 1.5) + 1)
        self.drawn = -1  # the last step whose path is in `base`
        self.last_box: Box | None = None

    def follow(self, trail: np.ndarray, known_at: np.ndarray | None = None, movers: np.ndarray | None = None
               ) -> None:
        """Go on drawing one run as it grows: its ``trail`` so far (the one given before, and more),
        the cells known so far and the movers' track so far (each as for the constructor; None:
        unchanged). The background, the layout and the path drawn so far are kept, so that a
        frame costs its changes only (the environments' ``rgb_array``); the frames are those a
        painter made from the longer inputs would paint."""
        self._take_trail(trail)
        if known_at is not None and self.fog is not None:
            self.fog = self._fog_lifter(known_at)
        if movers is not None and self.movers is not None:
            self.movers = np.asarray(movers, dtype=np.int64)

    def _take_trail(self, trail: np.ndarray) -> None:
        """The leader's ``trail`` ``(k, 2)``, its pixels, and which of its segments are one move."""
        self.trail = np.asarray(trail, dtype=np.int64).reshape(-1, 2)
        self.trail_px = self.layout.to_pixel(self.trail)
        jumps = np.abs(np.diff(self.trail, axis=0)).max(axis=1) > 1 if len(self.trail) > 1 else np.zeros(0, bool)
        self.joined = ~jumps  # segment j (trail j -> j + 1) is one move

    def _fog_lifter(self, known_at: np.ndarray) -> FogLifter:
        """The fog of the cells' ``known_at`` steps over the map panel."""
        x0, y0, x1, y1 = self.layout.panel
        return FogLifter(pixel_known_at(known_at, (x1 - x0, y1 - y0), self.layout.scale), (x0, y0))

    def _reset(self) -> None:
        """Start again: the background (fogged all over when there is fog), no path."""
        self.base = self.background.copy()  # the background with the path (and the fog) so far
        self.clear = self.background.copy() if self.fog is not None else self.base  # the same without fog
        if self.fog is not None:
            x0, y0, x1, y1 = self.layout.panel
            region = self.base[y0:y1, x0:x1]
            region[...] = FOG_LUT[region]
        self.fog_step = -1
        self.frame = self.base.copy()

    @property
    def size(self) -> tuple[int, int]:
        return self.layout.size

    def _zone_markers(self, c: Canvas, grid: Grid, cell_px: float) -> None:
        """A marker on a zone too small to see at this scale (a one-cell start on a big map)."""
        r = max(3.0, c.fs / 3.5)
        for name, mask, kind in (("start", grid.start, "square"), ("goal", grid.goal, "disc")):
            ys, xs = np.nonzero(mask)
            if not len(xs):
                continue
            extent = max(xs.max() - xs.min() + 1, ys.max() - ys.min() + 1) * cell_px
            if extent < 2 * r + 2:
                p = self.layout.to_px([[(xs.min() + xs.max()) / 2, (ys.min() + ys.max()) / 2]])[0]
                marker(c, kind, p[0], p[1], r, IDX[name], box=self.layout.panel)

    def _title(self, c: Canvas, title: str, total: int) -> None:
        size = round(1.2 * c.fs)
        prefix = f"{title}  ·  step " if title else "step "
        suffix = f" of {total}"
        self.glyphs, dw = _glyphs(size)
        self.digits = len(str(max(total, 0)))
        wp, ws = text_width(prefix, size), text_width(suffix, size)
        x0, _, x1, _ = self.layout.panel
        left = round((x0 + x1) / 2 - (wp + self.digits * dw + ws) / 2)
        left = max(2, min(left, c.size[0] - (wp + self.digits * dw + ws) - 2))
        y = self.layout.title_y
        c.text(left, y, prefix, size=size)
        c.text(left + wp + self.digits * dw, y, suffix, size=size)
        h = self.glyphs["0"].shape[0]
        self.digit_box = (left + wp, y, left + wp + self.digits * dw, y + h)

    def _path_to(self, step: int) -> Box | None:
        """Draw the path up to ``step`` into the background; the box it touched."""
        reset = None
        if step < self.drawn:  # frames went back in time: start the path (and the fog) again
            self._reset()
            self.drawn = -1
            self.mover_box = None
            self.last_box = reset = (0, 0, *self.size)  # the whole frame changed
        if step <= self.drawn:
            return reset
        lo = max(self.drawn, 0)
        segs = np.arange(lo, step)
        p = self.trail_px[segs]
        q = self.trail_px[segs + 1]
        t = np.linspace(0.0, 1.0, self.samples)[None, :, None]
        joined = self.joined[segs][:, None, None]
        pts = np.where(joined, p[:, None, :] + (q - p)[:, None, :] * t, q[:, None, :]).reshape(-1, 2)
        if self.drawn < 0:
            pts = np.vstack([pts, self.trail_px[:1]])
        pts = np.round(pts).astype(np.int64)
        self.drawn = step
        box = self.layout.panel
        for img in (self.base, self.frame) if self.clear is self.base else (self.base, self.frame, self.clear):
            stamp(img, pts[:, 1], pts[:, 0], self.path_dot, IDX["path"], box)
        r = math.ceil(np.abs(self.path_dot[0]).max()) + 1
        return _union(reset, (int(pts[:, 0].min()) - r, int(pts[:, 1].min()) - r, int(pts[:, 0].max()) + r + 1,
                              int(pts[:, 1].max()) + r + 1))

    def paint(self, positions: np.ndarray, step: int) -> tuple[np.ndarray, Box]:
        """The frame of ``positions`` ``(n, 2)`` cells at ``step``, and the box of the pixels that
        changed since the frame before (the first frame: all of it). The frame array is reused."""
        first = self.drawn < 0
        pts = self.layout.to_pixel(positions)
        lx, ly = self.trail_px[min(int(step), len(self.trail_px) - 1)]
        panel = self.layout.panel
        rr = max(self.reach, int(np.abs(self.robot[0]).max()) + 1)
        xs, ys = np.append(pts[:, 0], lx), np.append(pts[:, 1], ly)
        robots = (max(int(xs.min()) - rr, panel[0]), max(int(ys.min()) - rr, panel[1]),
                  min(int(xs.max()) + rr + 1, panel[2]), min(int(ys.max()) + rr + 1, panel[3]))
        # what may change: the robots before and now, the path's new part (drawn into both images)
        region = _union(self.last_box, robots)
        x0, y0, x1, y1 = region
        before = self.frame[y0:y1, x0:x1].copy()
        if self.last_box is not None:
            a0, b0, a1, b1 = self.last_box
            self.frame[b0:b1, a0:a1] = self.base[b0:b1, a0:a1]
        path_box = self._path_to(int(step))
        more = _union(self._lift_fog(int(step)), self._movers_at(int(step)))
        stamp(self.frame, pts[:, 1], pts[:, 0], self.robot, IDX["robot"], panel)
        for offsets, colour in self.leader_marks:
            stamp(self.frame, [ly], [lx], offsets, colour, panel)
        self.last_box = robots
        self._digits(int(step))
        box = _union(_changed(before, self.frame[y0:y1, x0:x1], x0, y0), self.digit_box)
        box = _union(_union(box, path_box), more)
        if first:
            box = (0, 0, *self.size)
        W, H = self.size
        box = (max(box[0], 0), max(box[1], 0), min(box[2], W), min(box[3], H))
        return self.frame, box

    def _lift_fog(self, step: int) -> Box | None:
        """Uncover the pixels whose cells became known up to ``step``; the box they span."""
        if self.fog is None or step <= self.fog_step:
            return None
        ys, xs = self.fog.lifted(self.fog_step, step)
        self.fog_step = step
        if not len(ys):
            return None
        self.base[ys, xs] = self.clear[ys, xs]
        self.frame[ys, xs] = self.clear[ys, xs]
        return (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)

    def _movers_at(self, step: int) -> Box | None:
        """Restore the movers' pixels of the frame before, stamp them at ``step``; the box of both."""
        if self.movers is None:
            return None
        before = self.mover_box
        if before is not None:
            a0, b0, a1, b1 = before
            self.frame[b0:b1, a0:a1] = self.base[b0:b1, a0:a1]
        cells = mover_cells(self.movers, step, self.mover_offsets, self.grid_shape)
        now = None
        if len(cells):
            pts = self.layout.to_pixel(cells)
            if self.mover_edge is not None:
                stamp(self.frame, pts[:, 1], pts[:, 0], self.mover_edge, IDX["ink"], self.layout.panel)
            stamp(self.frame, pts[:, 1], pts[:, 0], self.mover_mark, IDX["mover"], self.layout.panel)
            r = int(np.abs((self.mover_edge or self.mover_mark)[0]).max()) + 1
            x0, y0, x1, y1 = self.layout.panel
            now = (max(int(pts[:, 0].min()) - r, x0), max(int(pts[:, 1].min()) - r, y0),
                   min(int(pts[:, 0].max()) + r + 1, x1), min(int(pts[:, 1].max()) + r + 1, y1))
        self.mover_box = now
        return _union(before, now)

    def _digits(self, step: int) -> None:
        text = str(step).rjust(self.digits)[-self.digits:]
        x0, y0, _, y1 = self.digit_box
        for i, ch in enumerate(text):
            g = self.glyphs[ch]
            self.frame[y0:y1, x0 + i * g.shape[1]:x0 + (i + 1) * g.shape[1]] = g


def _changed(a: np.ndarray, b: np.ndarray, x0: int, y0: int) -> Box | None:
    """The box, offset by ``(x0, y0)``, of the pixels where ``a`` and ``b`` differ (None: none)."""
    diff = a != b
    rows = np.flatnonzero(diff.any(axis=1))
    if not len(rows):
        return None
    cols = np.flatnonzero(diff[rows[0]:rows[-1] + 1].any(axis=0))
    return (x0 + int(cols[0]), y0 + int(rows[0]), x0 + int(cols[-1]) + 1, y0 + int(rows[-1]) + 1)


def paint_all(painter: FramePainter, frames: np.ndarray, frame_steps: np.ndarray) -> Iterator[tuple[np.ndarray, Box]]:
    """Every frame in turn: ``(frame, changed box)`` (the frame array is reused: copy to keep it)."""
    for pos, k in zip(frames, frame_steps):
        yield painter.paint(pos, int(k))


def render_frames(grid: Grid, frames: np.ndarray, frame_steps: np.ndarray, trail: np.ndarray,
                  leader: np.ndarray | None = None, **options) -> np.ndarray:
    """All the frames as one array ``(F, H, W)`` uint8 of palette indices (for tests and small runs;
    :func:`~.animate.animate` streams them instead). ``options`` go to :class:`FramePainter`."""
    painter = FramePainter(grid, trail, **options)
    w, h = painter.size
    out = np.empty((len(frames), h, w), dtype=np.uint8)
    for i, (img, _) in enumerate(paint_all(painter, frames, frame_steps)):
        out[i] = img
    return out
