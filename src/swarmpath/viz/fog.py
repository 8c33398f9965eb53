"""What local planning adds to a picture: the fog over cells not known yet, and the moving obstacles.

A run with sensing records ``known_at`` (int ``(H, W)``: the step at which each
cell became known to the robots, -1 never). At step ``t`` a cell is *fogged*
when it was not known yet: ``known_at < 0`` or ``known_at > t``
(:func:`fog_mask`). A figure shades fogged cells: a free cell takes the
``fog`` grey, an obstacle the paler ``unseen`` blue (the truth shows through,
faintly), anything else (a zone, a ramp colour of a shrunk map) a blend
towards the fog grey (:data:`FOG_LUT`, one palette index for another).

Frames draw the fog in panel pixels: :func:`pixel_known_at` samples
``known_at`` at the cell under every pixel's centre (nearest, so a one-cell
gap stays a pixel at any scale), and since the fog only ever lifts, a frame
only has to uncover the pixels whose step has come (:class:`FogLifter`, a
sort once, then a slice a frame).

Moving obstacles are recorded as their anchor cells at every step
``(T + 1, K, 2)``; :func:`mover_cells` adds each mover's footprint
(:meth:`swarmpath.world.movers.Movers.offsets`, one cell when not given).

>>> import numpy as np
>>> fog_mask(np.array([[-1, 0, 3]]), 2).tolist()
[[True, False, True]]
>>> mover_cells(np.array([[[1, 1], [5, 0]]]), 0, [np.array([[0, 0], [1, 0]]), None]).tolist()
[[1, 1], [2, 1], [5, 0]]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .colours import IDX, PALETTE

#: How much of the fog grey a fogged colour takes (0: none, 1: all grey).
FOG_WEIGHT = 0.55


def fog_mask(known_at: np.ndarray, step: int) -> np.ndarray:
    """bool ``(H, W)``: the cells not known at ``step`` (``known_at < 0`` or ``known_at > step``)."""
    k = np.asarray(known_at)
    return (k < 0) | (k > int(step))


def _fog_lut() -> np.ndarray:
    """uint8 ``(256,)``: the palette index a pixel of every palette index takes under the fog."""
    grey = np.array(PALETTE[IDX["fog"]], dtype=float)
    target = PALETTE.astype(float) * (1 - FOG_WEIGHT) + grey * FOG_WEIGHT
    named = np.array([IDX[n] for n in ("fog", "unseen", "fog_start", "fog_goal")])
    candidates = np.unique(np.concatenate([named, np.arange(len(IDX), 256)]))
    d = ((target[:, None, :] - PALETTE[candidates].astype(float)[None, :, :]) ** 2).sum(axis=2)
    lut = candidates[d.argmin(axis=1)].astype(np.uint8)
    for name, fogged in (("free", "fog"), ("obstacle", "unseen"), ("start", "fog_start"), ("goal", "fog_goal"),
                         ("fog", "fog"), ("unseen", "unseen"), ("fog_start", "fog_start"), ("fog_goal", "fog_goal")):
        lut[IDX[name]] = IDX[fogged]
    return lut


#: Palette index -> its fogged palette index (free -> ``fog``, obstacle -> ``unseen``, ...).
FOG_LUT = _fog_lut()


def belief_indices(known_at: np.ndarray, blocked: np.ndarray, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Palette indices ``(H, W)`` of what was known at the end: known free cells white, obstacles
    that became known ``obstacle`` blue, unknown free cells ``fog``, obstacles never seen ``unseen``,
    the zones in their colours (paler where unknown)."""
    unknown = np.asarray(known_at) < 0
    idx = np.full(unknown.shape, IDX["free"], dtype=np.uint8)
    idx[start] = IDX["start"]
    idx[goal] = IDX["goal"]
    idx[blocked] = IDX["obstacle"]
    idx[unknown] = FOG_LUT[idx[unknown]]
    return idx


def pixel_known_at(known_at: np.ndarray, panel_size: tuple[int, int], scale: float) -> np.ndarray:
    """int64 ``(h, w)``: for a panel ``panel_size`` ``(w, h)`` pixels showing the grid at ``scale``
    pixels a cell, the ``known_at`` of the cell under every pixel's centre, with "never" (-1) as
    the largest int64 (so a pixel is fogged at ``t`` exactly when its value is over ``t``)."""
    k = np.asarray(known_at, dtype=np.int64)
    k = np.where(k < 0, np.iinfo(np.int64).max, k)
    w, h = panel_size
    xs = np.minimum(((np.arange(w) + 0.5) / scale).astype(np.int64), k.shape[1] - 1)
    ys = np.minimum(((np.arange(h) + 0.5) / scale).astype(np.int64), k.shape[0] - 1)
    return k[ys[:, None], xs[None, :]]


class FogLifter:
    """The pixels of a panel that the fog uncovers from one step to a later one.

    Parameters
    ----------
    pixel_known : int ``(h, w)``
        :func:`pixel_known_at` of the panel.
    origin : ``(x0, y0)``
        The panel's top left pixel in the frame.
    """

    def __init__(self, pixel_known: np.ndarray, origin: tuple[int, int]):
        flat = pixel_known.reshape(-1)
        self.order = np.argsort(flat, kind="stable")
        self.when = flat[self.order]
        self.width = pixel_known.shape[1]
        self.origin = origin
        self.pixel_known = pixel_known

    def fogged(self, step: int) -> np.ndarray:
        """bool ``(h, w)``: the panel's pixels still fogged at ``step``."""
        return self.pixel_known > int(step)

    def lifted(self, after: int, upto: int) -> tuple[np.ndarray, np.ndarray]:
        """Frame pixels ``(ys, xs)`` uncovered after step ``after`` up to step ``upto`` (included)."""
        a, b = np.searchsorted(self.when, [int(after), int(upto)], side="right")
        flat = self.order[a:b]
        return flat // self.width + self.origin[1], flat % self.width + self.origin[0]


def mover_offsets(specs: Sequence) -> list[np.ndarray]:
    """Each mover's footprint ``(c, 2)`` as offsets from its anchor cell, from its spec
    (:mod:`swarmpath.world.movers`: anything with an ``offsets()`` method)."""
    return [np.asarray(s.offsets(), dtype=np.int64).reshape(-1, 2) for s in specs]


def mover_cells(track: np.ndarray, step: int, offsets: Sequence[np.ndarray | None] | None = None,
                shape: tuple[int, int] | None = None) -> np.ndarray:
    """int64 ``(m, 2)``: the cells every mover covers at ``step`` (the last recorded one past the
    end), from ``track`` ``(T + 1, K, 2)`` anchor cells and each mover's ``offsets`` (None: one
    cell); only the cells on a grid of ``shape`` ``(H, W)`` when given."""
    track = np.asarray(track, dtype=np.int64)
    if track.ndim != 3 or not track.shape[1]:
        return np.zeros((0, 2), dtype=np.int64)
    anchors = track[min(max(int(step), 0), len(track) - 1)]
    if offsets is None:
        cells = anchors
    else:
        cells = np.concatenate([anchors[i] + (np.zeros((1, 2), np.int64) if off is None else np.asarray(off))
                                for i, off in enumerate(offsets)] or [np.zeros((0, 2), np.int64)])
    if shape is not None:
        h, w = shape
        cells = cells[(cells[:, 0] >= 0) & (cells[:, 0] < w) & (cells[:, 1] >= 0) & (cells[:, 1] < h)]
    return cells


def mover_stencil(scale: float, least: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """``(dy, dx)`` of a square that covers one cell at ``scale`` pixels a cell about the pixel
    holding its centre (:meth:`~.layout.MapLayout.to_pixel`), at least ``least`` pixels a side."""
    side = max(int(least), round(scale))
    r = np.arange(-(side // 2), side - side // 2)
    dy, dx = np.meshgrid(r, r, indexing="ij")
    return dy.ravel(), dx.ravel()
