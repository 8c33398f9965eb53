"""The colours of every figure and frame, the palette frames are drawn in, and the layer images.

One table, :data:`COLOURS`, gives the paper's colours (obstacles blue, the
vicinity cyan, the start zone green, the goal zone red) and those of the
swarm; the figures, the animation and the web page use them all. Frames are
palette images: :data:`PALETTE` holds the named colours first (their index in
:data:`IDX`), then ramps between them for anti-aliased text and downsampled
maps, and :func:`to_palette` maps any RGB image onto it.
"""

from __future__ import annotations

import numpy as np

from ..world.grid import Grid

#: RGB colours (0..255) of the layers, as in the paper, and of the swarm, the text and the axes.
COLOURS = {
    "free": (255, 255, 255),
    "obstacle": (40, 70, 200),  # blue
    "vicinity": (0, 220, 230),  # cyan
    "start": (40, 170, 60),  # green
    "goal": (220, 40, 40),  # red
    "trail": (120, 120, 120),
    "path": (255, 140, 0),
    "robot": (20, 20, 20),
    "leader": (230, 0, 200),
    "ink": (0, 0, 0),  # text, axes, marker edges
    "border": (204, 204, 204),  # legend box
    "grid": (232, 232, 232),  # chart grid lines
    # local planning (:mod:`.fog`): cells not known yet, and the moving obstacles
    "fog": (200, 200, 204),  # a free cell not known yet
    "unseen": (128, 141, 202),  # an obstacle never seen (the obstacle blue under the fog)
    "fog_start": (128, 187, 139),
    "fog_goal": (209, 128, 130),
    "mover": (140, 80, 20),  # brown
}


def _ramp(a: str, b: str, levels: int) -> list[tuple[int, int, int]]:
    """``levels`` colours strictly between ``a`` and ``b``."""
    ca, cb = np.array(COLOURS[a], float), np.array(COLOURS[b], float)
    return [tuple(round(v) for v in ca + (cb - ca) * t) for t in np.linspace(0, 1, levels + 2)[1:-1]]


def _palette() -> np.ndarray:
    colours = list(COLOURS.values())
    colours += _ramp("free", "ink", 30)  # anti-aliased text
    for other, levels in (("obstacle", 14), ("start", 8), ("goal", 8), ("vicinity", 6), ("path", 6),
                          ("leader", 6), ("trail", 4)):
        colours += _ramp("free", other, levels)  # a downsampled map, soft edges
    for a, b, levels in (("obstacle", "start", 5), ("obstacle", "goal", 5), ("start", "goal", 3),
                         ("obstacle", "ink", 4), ("path", "ink", 4), ("leader", "ink", 3), ("start", "ink", 3),
                         ("goal", "ink", 3), ("free", "fog", 3), ("fog", "unseen", 6), ("unseen", "obstacle", 3),
                         ("fog", "fog_start", 3), ("fog", "fog_goal", 3), ("free", "mover", 4)):
        colours += _ramp(a, b, levels)
    return np.array(colours, dtype=np.uint8)


_BASE = _palette()
#: Palette indices from here on are free for a figure's own colour ramp (:func:`with_ramp`).
RAMP_START = len(_BASE)
#: Levels of a figure's colour ramp.
RAMP_LEVELS = 256 - RAMP_START
#: The 256 RGB colours of every frame; the named colours come first, at :data:`IDX`.
PALETTE = np.vstack([_BASE, np.full((RAMP_LEVELS, 3), 255, dtype=np.uint8)])
#: Palette index of each named colour.
IDX = {name: i for i, name in enumerate(COLOURS)}


def with_ramp(colours: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(palette, indices)``: :data:`PALETTE` with RGB ``colours`` ``(n, 3)`` (n at most
    :data:`RAMP_LEVELS`, low to high) in its free slots, and their indices."""
    colours = np.clip(np.round(np.asarray(colours, dtype=float)), 0, 255).astype(np.uint8)
    palette = PALETTE.copy()
    palette[RAMP_START:RAMP_START + len(colours)] = colours
    return palette, np.arange(RAMP_START, RAMP_START + len(colours), dtype=np.uint8)


def to_palette(rgb: np.ndarray) -> np.ndarray:
    """Palette indices ``(H, W)`` uint8 of the nearest :data:`PALETTE` colour (ramps included, a
    figure's own ramp not) of every pixel of ``rgb`` ``(H, W, 3)`` uint8, each channel taken to
    6 bits; the named colours map onto themselves exactly."""
    r, g, b = (rgb[:, :, ch].astype(np.uint32) for ch in range(3))
    key = ((r >> 2) << 12) | ((g >> 2) << 6) | (b >> 2)
    seen = np.zeros(1 << 18, dtype=bool)
    seen[key] = True
    keys = np.flatnonzero(seen)
    centres = np.stack([(keys >> 12) << 2, ((keys >> 6) & 63) << 2, (keys & 63) << 2], axis=1).astype(np.int32) + 2
    table = np.zeros(1 << 18, dtype=np.uint8)
    pal = _BASE.astype(np.int32)
    for i in range(0, len(keys), 2048):  # bounded memory: 2048 x 256 distances at a time
        d = ((centres[i:i + 2048, None, :] - pal[None, :, :]) ** 2).sum(axis=2)
        table[keys[i:i + 2048]] = d.argmin(axis=1)
    out = table[key]
    packed = (r << 16) | (g << 8) | b
    for i, c in enumerate(COLOURS.values()):
        out[packed == ((c[0] << 16) | (c[1] << 8) | c[2])] = i
    return out


def layer_image(grid: Grid, *, vicinity: bool = True) -> np.ndarray:
    """RGB ``(H, W, 3)`` uint8 image of the obstacle matrix layers."""
    img = np.empty((*grid.shape, 3), dtype=np.uint8)
    img[:] = COLOURS["free"]
    if vicinity:
        img[grid.vicinity] = COLOURS["vicinity"]
    img[grid.start] = COLOURS["start"]
    img[grid.goal] = COLOURS["goal"]
    img[grid.blocked] = COLOURS["obstacle"]
    return img


def power_image(power: np.ndarray, grid: Grid) -> np.ndarray:
    """RGB image where green intensity is proportional to power on powered cells (figure 3)."""
    img = layer_image(grid)
    powered = powered_cells(power, grid)
    if powered.any():
        img[powered] = power_colour(power_levels(power[powered])).astype(np.uint8)
    return img


def powered_cells(power: np.ndarray, grid: Grid) -> np.ndarray:
    """bool ``(H, W)``: the cells :func:`power_image` colours by their power."""
    powered = (power > 0) & ~grid.blocked & ~grid.goal & ~grid.start
    if grid.values.vicinity != 0:
        powered &= ~((grid.matrix == grid.values.vicinity) & (power == grid.values.vicinity))
    return powered


def power_levels(p: np.ndarray) -> np.ndarray:
    """Powers ``p`` > 0 as 0..1 on a log scale (the inverse square law spans decades)."""
    lp = np.log10(p)
    return (lp - lp.min()) / max(float(np.ptp(lp)), 1e-12)


def power_colour(t: np.ndarray) -> np.ndarray:
    """RGB 0..255 float ``(..., 3)`` of power levels ``t`` in 0..1 (white to green)."""
    t = np.asarray(t, dtype=float)
    return np.stack([255 * (1 - t), 255 - 100 * t, 255 * (1 - t)], axis=-1)


#: Anchors of matplotlib's ``magma`` colour map (at 0, 1/8, ..., 1), interpolated linearly.
_MAGMA = np.array([(0, 0, 4), (28, 16, 68), (79, 18, 123), (129, 37, 129), (181, 54, 122), (229, 80, 100),
                   (251, 135, 97), (254, 194, 135), (252, 253, 191)], dtype=float)


def magma_r(t: np.ndarray) -> np.ndarray:
    """RGB 0..255 float ``(..., 3)`` of the reversed ``magma`` map at ``t`` in 0..1 (light to dark)."""
    t = np.clip(1.0 - np.asarray(t, dtype=float), 0.0, 1.0) * (len(_MAGMA) - 1)
    i = np.minimum(t.astype(int), len(_MAGMA) - 2)
    f = (t - i)[..., None]
    return _MAGMA[i] * (1 - f) + _MAGMA[i + 1] * f


#: Colours of a planner's search layers drawn over the arena (:func:`search_overlay`).
SEARCH_COLOURS = {"expanded": (120, 60, 220), "pheromone": (0, 150, 110), "visits": (150, 110, 40)}


def search_overlay(layer: np.ndarray, name: str) -> np.ndarray:
    """RGBA ``(H, W, 4)`` uint8 image of a planner's layer ``name`` (``expanded``, ``pheromone``...)
    for drawing over the arena: transparent where the layer is NaN or not above 0 (``expanded``:
    where NaN), else the layer's colour of :data:`SEARCH_COLOURS`, more opaque for larger values
    on a log scale (``expanded``: one opacity, every expanded cell alike)."""
    values = np.asarray(layer, dtype=np.float64)
    img = np.zeros((*values.shape, 4), dtype=np.uint8)
    img[..., :3] = SEARCH_COLOURS.get(name, COLOURS["trail"])
    finite = np.isfinite(values)
    if name == "expanded":
        img[..., 3] = np.where(finite, 110, 0)
        return img
    on = finite & (values > 0)
    if on.any():
        lv = np.log10(values[on])
        lo, span = float(lv.min()), float(np.ptp(lv))
        t = (lv - lo) / span if span > 1e-12 else np.zeros_like(lv)  # uniform: faint everywhere
        alpha = np.zeros(values.shape)
        alpha[on] = 25 + 200 * t
        img[..., 3] = alpha.astype(np.uint8)
    return img
