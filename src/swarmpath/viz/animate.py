"""Animations of the swarm (paper figures 6-7): robots, the leader, the growing path.

Frames are palette images painted with numpy (:mod:`.frames`), never redrawn by
matplotlib, and streamed to the writers (:mod:`.video`) as they are painted:
a GIF of changed boxes and, with the ``video`` extra, an H.264 MP4, from one
painting. Every frame shows the obstacles, the start and goal zones, the
robots as discs, the ringed leader, the path behind it, a title with the step
and a legend, in the colours of the PNG figures (with sensing, the fog over the
cells not known yet, and the moving obstacles); a map larger than the frame
is shrunk to it (see :mod:`.frames` for why it is not followed instead).

*Voxel worlds* (:func:`write_voxel_animation`): ``swarm.gif`` / ``swarm.mp4``, each frame the swarm
over the obstacles seen from above (x right, y down), each voxel's colour its height ``z``, drawn
on a palette canvas with PIL.
"""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..stop import NEVER, Stop
from ..world.arena import Arena
from ..world.grid import Grid
from .colours import IDX, PALETTE  # noqa: F401  (the frames' palette, re-exported)
from .frames import PANEL_SIDE, FramePainter, paint_all, render_frames  # noqa: F401
from .video import GifWriter, Mp4Writer, video_extra, write_gif, write_mp4  # noqa: F401

#: The formats an animation can be written in, by file extension.
FORMATS = ("gif", "mp4")
#: Frames of an animation at most (spread over the run, the last always kept).
MAX_FRAMES = 200
#: Smallest and largest side of a frame, pixels.
FRAME_SIDES = (160, 4096)


def pick_frames(n_frames: int, max_frames: int) -> np.ndarray:
    """Indices of at most ``max_frames`` frames spread evenly, always the last."""
    if n_frames <= max_frames:
        return np.arange(n_frames)
    return np.unique(np.linspace(0, n_frames - 1, max_frames).round().astype(int))


def video_formats(video: str | None) -> tuple[str, ...]:
    """The formats of ``--video``: ``gif``, ``mp4`` or ``both`` (None: none)."""
    if video is None:
        return ()
    v = str(video).strip().lower()
    if v == "both":
        return FORMATS
    if v in FORMATS:
        return (v,)
    raise InputError(f"must be gif, mp4 or both, got {video!r}", field="video")


def parse_frame_size(text: str | Sequence[int] | None) -> tuple[int, int] | None:
    """A frame size ``"WxH"`` (or ``(w, h)``) in pixels, each side in :data:`FRAME_SIDES`; None or
    ``"auto"``: sized to the map."""
    if text is None or (isinstance(text, str) and text.strip().lower() in ("", "auto")):
        return None
    try:
        if isinstance(text, str):
            w, h = (int(v) for v in text.lower().replace(" ", "").split("x"))
        else:
            w, h = (int(v) for v in text)
    except (TypeError, ValueError):
        raise InputError(f"must be WIDTHxHEIGHT in pixels (such as 800x600) or auto, got {text!r}",
                         field="frame_size") from None
    lo, hi = FRAME_SIDES
    if not (lo <= w <= hi and lo <= h <= hi):
        raise InputError(f"each side must be {lo}..{hi} pixels, got {w}x{h}", field="frame_size")
    return w, h


def write_animation(paths: Sequence[str | Path], grid: Grid, frames: np.ndarray, frame_steps: np.ndarray,
                    trail: np.ndarray, leader: np.ndarray | None = None, *, obstacles: bool = True,
                    max_frames: int = MAX_FRAMES, fps: float = 20.0, frame_size: tuple[int, int] | None = None,
                    title: str = "", goal_tolerance: float | None = None, size: int = PANEL_SIDE,
                    arena: Arena | None = None, known_at: np.ndarray | None = None,
                    movers: np.ndarray | None = None, mover_offsets=None, trail_is_path: bool = False,
                    stop: Stop = NEVER) -> list[Path]:
    """Paint the recorded ``frames`` ``(F, n, 2)`` (at steps ``frame_steps``) once and write them to
    every one of ``paths`` (``.gif`` or ``.mp4``); ``stop`` (:mod:`swarmpath.stop`) is checked
    before every frame, and a stopped animation leaves no file.

    Parameters
    ----------
    trail : int array ``(steps + 1, 2)``
        The leader's cell at every step.
    leader : int array ``(steps + 1,)``, optional
        The leader's index at every step (the leader is drawn at ``trail``; kept for callers).
    max_frames : int
        Frames at most, spread over the run, the last always kept.
    frame_size : ``(width, height)`` or None
        Pixels of a frame; None sizes the frame to the map (a panel of about ``size`` pixels).
    title : str
        The title before the step number.
    goal_tolerance : float, optional
        Radius of the goal region, cells (a dashed ring).
    arena : Arena, optional
        The arena of the grid: its shapes are drawn as in ``arena.png``.
    known_at : int array ``(H, W)``, optional
        Local planning: the step each cell became known (-1 never); the cells not known at a
        frame's step are shaded, so the fog lifts as the robots move (:mod:`.fog`).
    movers, mover_offsets : int array ``(steps + 1, K, 2)``, list of ``(c, 2)``, optional
        The moving obstacles' anchor cells at every step, and each one's footprint as offsets
        from its anchor (None: one cell); drawn in every frame.
    trail_is_path : bool
        The trail is the planner's path (one robot walking it), for the legend's words.
    """
    if not 0 < fps <= 100:
        raise InputError(f"must be in (0, 100] frames a second, got {fps!r}", field="fps")
    paths = [Path(p) for p in paths]
    kinds = [p.suffix.lower().lstrip(".") for p in paths]
    for p, kind in zip(paths, kinds):
        if kind not in FORMATS:
            raise InputError(f"an animation is a .gif or an .mp4 file, got {p.name}", source=str(p))
        if kind == "mp4":
            video_extra(p)  # a missing extra is said before any painting
    pick = pick_frames(len(frames), max_frames)
    painter = FramePainter(grid, trail, title=title, total=len(trail) - 1, frame_size=frame_size,
                           obstacles=obstacles, goal_tolerance=goal_tolerance, robots=int(frames.shape[1]),
                           panel_side=size, arena=arena, known_at=known_at, movers=movers,
                           mover_offsets=mover_offsets, trail_is_path=trail_is_path)
    with ExitStack() as stack:
        writers = []
        for p, kind in zip(paths, kinds):
            if kind == "mp4":
                writers.append(stack.enter_context(Mp4Writer(p, painter.size, fps=fps)))
            else:
                writers.append(GifWriter(p, painter.size, fps=fps))
        for frame, box in paint_all(painter, frames[pick], np.asarray(frame_steps)[pick]):
            stop.check()
            for w in writers:
                w.add(frame, box)
        for w in writers:
            if isinstance(w, GifWriter):
                w.close()
    return paths


def animate(path: str | Path, grid: Grid, frames: np.ndarray, frame_steps: np.ndarray, trail: np.ndarray,
            leader: np.ndarray | None = None, **options) -> Path:
    """Render the recorded frames to ``path`` (``.gif`` or ``.mp4``); ``options`` as :func:`write_animation`."""
    return write_animation([path], grid, frames, frame_steps, trail, leader, **options)[0]


# --------------------------------------------------------------------------- voxel worlds

#: Levels of the height ramps of the animation (obstacles in greys, robots blue to red).
_LEVELS = 48


def animation_palette() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(palette, obstacle_levels, robot_levels)``: the shared palette with two height ramps."""
    from .colours import with_ramp

    t = np.linspace(0, 1, _LEVELS)[:, None]
    greys = 200 - 150 * t * np.ones((1, 3))  # low obstacles light, high ones dark
    robots = (1 - t) * np.array([40, 90, 220]) + t * np.array([220, 40, 40])
    palette, idx = with_ramp(np.vstack([greys, robots]))
    return palette, idx[:_LEVELS], idx[_LEVELS:]


def voxel_frames(blocked: np.ndarray, frames: np.ndarray, *, path=None, scale: int | None = None) -> np.ndarray:
    """Palette-index images ``(F, Y * s, X * s)``: the world seen from above (x right, y down), each
    column shaded by the height of its highest obstacle, the path, and the robots coloured by ``z``."""
    from .colours import IDX

    _, obs_lv, bot_lv = animation_palette()
    zs, ys, xs = np.shape(blocked)
    s = scale or max(1, min(8, 512 // max(xs, ys)))
    top = np.where(np.asarray(blocked).any(axis=0), zs - 1 - np.argmax(np.asarray(blocked)[::-1], axis=0), -1)
    base = np.full((ys, xs), IDX["free"], dtype=np.uint8)
    has = top >= 0
    base[has] = obs_lv[(top[has] * (_LEVELS - 1)) // max(zs - 1, 1)]
    if path is not None and len(path):
        p = np.asarray(path)
        base[p[:, 1], p[:, 0]] = IDX["path"]
    f = np.asarray(frames)
    out = np.repeat(base[None], len(f), axis=0)
    k = np.repeat(np.arange(len(f)), f.shape[1])
    pts = f.reshape(-1, 3)
    # higher robots drawn last (on top)
    order = np.lexsort((pts[:, 2], k))
    pts, k = pts[order], k[order]
    out[k, pts[:, 1], pts[:, 0]] = bot_lv[(pts[:, 2] * (_LEVELS - 1)) // max(zs - 1, 1)]
    return np.repeat(np.repeat(out, s, axis=1), s, axis=2)


def write_voxel_animation(paths, blocked: np.ndarray, frames: np.ndarray, *, path=None, fps: float = 20.0,
                          max_frames: int = 400) -> list[Path]:
    """Write the animation (module notes) to each of ``paths`` (``.gif`` or ``.mp4``), at most
    ``max_frames`` frames evenly chosen, the last kept."""
    from .video import GifWriter, Mp4Writer

    palette, _, _ = animation_palette()
    f = np.asarray(frames)
    pick = np.unique(np.r_[np.linspace(0, len(f) - 1, min(max_frames, len(f))).round().astype(int), len(f) - 1])
    images = voxel_frames(blocked, f[pick], path=path)
    _, h, w = images.shape
    written = []
    for target in map(Path, paths):
        if target.suffix.lower() == ".gif":
            gif = GifWriter(target, (w, h), fps=fps, palette=palette)
            for im in images:
                gif.add(im, (0, 0, w, h))
            written.append(gif.close())
        elif target.suffix.lower() == ".mp4":
            with Mp4Writer(target, (w, h), fps=fps, palette=palette) as mp4:
                for im in images:
                    mp4.add(im, (0, 0, w, h))
            written.append(target)
        else:
            raise InputError(f"an animation is .gif or .mp4, got {target.suffix!r}", source=str(target))
    return written
