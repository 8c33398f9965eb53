"""Converting between arena files and maps: ``swarmpath convert IN OUT``.

Four kinds of file (see :mod:`swarmpath.maps` for the map formats):

========  ==============================  ===================================
kind      extensions                      holds
========  ==============================  ===================================
arena     ``.toml`` ``.json`` ``.yaml``   shapes and start/goal zones, units
movingai  ``.map``                        a grid of cells
ros       ``.yaml`` + ``.pgm``            a grid, metres per cell, an origin
image     ``.png`` ``.bmp`` ``.pgm``      a grid, dark pixels blocked
voxelmap  ``.3dmap``                      a volume of voxels (MovingAI 3D)
volume    ``.npy``                        a volume, bool ``[z, y, x]``
========  ==============================  ===================================

The 3D kinds, voxel maps (:mod:`swarmpath.world.maps.voxel`) and 3D arena files
(an arena file with a ``depth``), convert into each
other as the 2D ones do, with voxels ``X,Y,Z`` for the zones; 2D and 3D do not mix.

**Input kind**: :func:`swarmpath.maps.detect_kind` (a ``.yaml`` whose top level
has an ``image`` key is a ROS map, any other one an arena file).

**Output kind**: ``to`` when given, otherwise the output extension: ``.map``
movingai, ``.png``/``.bmp`` image, ``.pgm`` ros (the ``.yaml`` is written
beside it with the same name), ``.toml``/``.json``/``.yaml``/``.yml`` arena.
A ``.yaml`` output is a ROS map only with ``to="ros"`` (``--to ros``), which
writes ``NAME.yaml`` and ``NAME.pgm``; a plain PGM image needs ``to="image"``.
The output kind never depends on the input kind.

**Arena -> map** rasterises the arena (:func:`swarmpath.grid.rasterise`);
zones are dropped. **Map -> arena** makes an arena of one
:class:`~swarmpath.shapes.Raster` obstacle with ``min_gap = 0``. A map has no
zones, so ``start`` and ``goal`` cells are required; each becomes a one-cell
rectangle zone at that cell (corner ``cell / resolution``, side ``1 /
resolution`` units). Given for an arena input they replace its zones the same
way; for a map output they are refused (a map cannot hold them).

**Resolution** is in cells per unit throughout (the arena convention). It
defaults to the input's: the arena's ``resolution``, ``1 / resolution`` (cells
per metre) for a ROS map, 1 for MovingAI maps and images. Given for an arena
input, the arena is rasterised at that resolution; for a map input it sets the
units of the written arena (or the metres per cell, ``1 / resolution``, of a
written ROS map); a cell grid stays the same grid. A ROS map written from a
ROS map keeps its origin; otherwise the origin is ``(0, 0, 0)``.
``threshold`` applies to image inputs only (luminance below it is blocked).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..errors import InputError
from . import maps
from .arena import Arena
from .arena_file import FORMATS, load_arena, save_arena
from .grid import check_cell, rasterise
from .shapes import Box, Raster, Rectangle, Voxels

#: Output kinds and their allowed extensions.
OUTPUT_EXTENSIONS = {
    "arena": tuple(FORMATS),
    "movingai": (".map",),
    "ros": (".yaml", ".yml", ".pgm"),
    "image": (".png", ".bmp", ".pgm"),
    "voxelmap": (".3dmap",),
    "volume": (".npy",),
}
_DEFAULT_KIND = {".map": "movingai", ".png": "image", ".bmp": "image", ".pgm": "ros",
                 ".3dmap": "voxelmap", ".npy": "volume", **{ext: "arena" for ext in FORMATS}}
#: The 3D kinds: MovingAI voxel maps and NumPy volumes, bool ``(Z, Y, X)``.
VOXEL_KINDS = ("voxelmap", "volume")


def output_kind(out_path: str | os.PathLike, to: str | None = None) -> str:
    """The kind written to ``out_path``: ``to``, or the default of the extension (module notes)."""
    p = Path(out_path)
    ext = p.suffix.lower()
    if to is not None:
        if to not in OUTPUT_EXTENSIONS:
            raise InputError(f"unknown output kind {to!r}; allowed: {', '.join(OUTPUT_EXTENSIONS)}", field="to")
        if ext not in OUTPUT_EXTENSIONS[to]:
            raise InputError(f"a {to} output needs the extension {' or '.join(OUTPUT_EXTENSIONS[to])}, "
                             f"got {p.suffix!r}", source=str(p), field="to")
        return to
    if ext not in _DEFAULT_KIND:
        raise InputError(f"unknown output extension {p.suffix!r}; allowed: {', '.join(_DEFAULT_KIND)}",
                         source=str(p))
    return _DEFAULT_KIND[ext]


def _check_resolution(resolution: float | None) -> float | None:
    if resolution is None:
        return None
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float)) or not (
        math.isfinite(resolution) and resolution > 0
    ):
        raise InputError(f"must be a number > 0 (cells per unit), got {resolution!r}", field="resolution")
    return float(resolution)


def cell_zone(cell: tuple[int, ...], resolution: float) -> Rectangle | Box:
    """The one-cell zone of ``cell`` ``(x, y)`` (a rectangle) or voxel ``(x, y, z)`` (a box) at
    ``resolution`` cells per unit (units)."""
    r = resolution
    if len(cell) == 3:
        return Box(cell[0] / r, cell[1] / r, cell[2] / r, 1 / r, 1 / r, 1 / r)
    x, y = cell
    return Rectangle(x / r, y / r, 1 / r, 1 / r)


def arena_from_blocked(blocked: np.ndarray, start: tuple[int, ...], goal: tuple[int, ...], *,
                       resolution: float = 1.0, name: str = "", source: str = "map") -> Arena:
    """An arena of one raster obstacle over ``blocked`` ``(H, W)`` (a ``voxels`` obstacle over
    ``(Z, Y, X)``) with one-cell start and goal zones.

    Parameters
    ----------
    blocked : numpy.ndarray
        ``(H, W)`` or ``(Z, Y, X)`` bool, True where blocked.
    start, goal : tuple of int
        Free cells ``(x, y)`` or voxels ``(x, y, z)``.
    resolution : float
        Cells per unit of the arena; its size is ``W / resolution`` by ``H / resolution`` units.
    """
    b = np.asarray(blocked, dtype=bool)
    s = check_cell(start, b, "start", source)
    g = check_cell(goal, b, "goal", source)
    size = [n / resolution for n in b.shape[::-1]]
    layer = Voxels.from_mask(b) if b.ndim == 3 else Raster.from_mask(b)
    return Arena(size[0], size[1], cell_zone(s, resolution), cell_zone(g, resolution), (layer,), resolution,
                 0.0, name, depth=size[2] if b.ndim == 3 else None)


def _convert_voxels(src: Path, dst: Path, kind_in: str, kind_out: str, arena_in, start, goal,
                    res: float | None) -> Path:
    """Between the 3D kinds: voxel maps (``.3dmap``, ``.npy``) and 3D arena files.

    A 3D arena is rasterised (at ``res`` voxels per unit when given); a voxel map becomes an
    arena of one ``voxels`` obstacle with one-voxel box zones at ``start`` and ``goal``
    (required, ``X,Y,Z``). 2D and 3D kinds do not mix.
    """
    three_in = kind_in in VOXEL_KINDS or (arena_in is not None and arena_in.dims == 3)
    three_out = kind_out in VOXEL_KINDS or (kind_out == "arena" and three_in)
    if not (three_in and three_out):
        k2, k3 = (kind_in, kind_out) if not three_in else (kind_out, kind_in if kind_in != "arena" else "3D arena")
        raise InputError(f"a {k2} file is 2D and a {k3} file 3D; convert between .3dmap, .npy and 3D arena files, "
                         "or between the 2D kinds", source=str(src))
    for name, cell in (("start", start), ("goal", goal)):
        if cell is not None and len(cell) != 3:
            raise InputError(f"a voxel world needs a voxel X,Y,Z, got {','.join(str(v) for v in cell)}", field=name)
    if start is not None and kind_out != "arena":
        raise InputError("a voxel map has no zones; --start and --goal apply only when writing an arena file",
                         source=str(dst), field="start")
    if (arena_in is not None and arena_in.dims == 3):
        arena = arena_in if res is None else arena_in.with_changes(resolution=res)
        blocked = rasterise(arena)[0]
    else:
        arena, blocked = None, maps.read_voxels(src)
    if kind_out in VOXEL_KINDS:
        return maps.write_voxels(dst, blocked)
    if arena is None:
        if start is None or goal is None:
            raise InputError("a voxel map has no start or goal zone; give both --start X,Y,Z and --goal X,Y,Z "
                             "(voxels) to write an arena file", source=str(src), field="start")
        for name, cell in (("start", start), ("goal", goal)):
            check_cell(cell, blocked, name, str(src))
        arena = arena_from_blocked(blocked, start, goal, resolution=res or 1.0, name=src.stem, source=str(src))
    elif start is not None or goal is not None:
        r = arena.resolution
        zones = {}
        for name, cell in (("start", start), ("goal", goal)):
            if cell is not None:
                x, y, z = check_cell(cell, blocked, name, str(src))
                zones[name] = Box(x / r, y / r, z / r, 1 / r, 1 / r, 1 / r)
        arena = arena.with_changes(**zones)
    return save_arena(arena, dst)


def convert(
    in_path: str | os.PathLike,
    out_path: str | os.PathLike,
    *,
    start: tuple[int, int] | None = None,
    goal: tuple[int, int] | None = None,
    resolution: float | None = None,
    threshold: float = 128,
    to: str | None = None,
) -> list[Path]:
    """Convert an arena file or a map into another format (rules in the module notes).

    Parameters
    ----------
    in_path, out_path : path-like
        The input and the output; the output kind follows ``to`` or the output extension.
    start, goal : tuple of int, optional
        Cells ``(x, y)`` of one-cell start and goal zones; required to write an arena from a map.
    resolution : float, optional
        Cells per unit of the output (default: the input's).
    threshold : float
        Image inputs: pixels with luminance (0..255) below it are blocked.
    to : str, optional
        ``arena``, ``movingai``, ``ros`` or ``image``.

    Returns
    -------
    list of pathlib.Path
        The files written (two for a ROS map: the YAML and its PGM).
    """
    src = Path(in_path)
    dst = Path(out_path)
    if not src.exists():
        raise InputError("no such file", source=str(src))
    kind_out = output_kind(dst, to)
    res = _check_resolution(resolution)
    if (start is None) != (goal is None):
        missing = "goal" if goal is None else "start"
        raise InputError(f"give both --start X,Y and --goal X,Y (the {missing} is missing)", field=missing)
    if start is not None and kind_out != "arena":
        raise InputError(f"a {kind_out} map has no zones; --start and --goal apply only when writing an arena file",
                         source=str(dst), field="start")
    kind_in = maps.detect_kind(src)
    arena_in = load_arena(src) if kind_in == "arena" else None
    if kind_in in VOXEL_KINDS or kind_out in VOXEL_KINDS or (arena_in is not None and arena_in.dims == 3):
        return [_convert_voxels(src, dst, kind_in, kind_out, arena_in, start, goal, res)]
    origin = (0.0, 0.0, 0.0)
    arena: Arena | None = None
    if kind_in == "arena":
        arena = arena_in
        if res is not None:
            try:
                arena = arena.with_changes(resolution=res)
            except InputError as e:
                raise e.with_source(str(src)) from None
        blocked = rasterise(arena)[0]
        res_in = arena.resolution
    elif kind_in == "image":
        blocked = maps.read_image(src, threshold)
        res_in = 1.0
    elif kind_in == "ros":
        ros = maps.read_ros(src)
        blocked, res_in, origin = ros.blocked, 1.0 / ros.resolution, ros.origin
    else:
        blocked, res_in = maps.read_movingai(src), 1.0
    res_out = res if res is not None else res_in

    if kind_out == "arena":
        if arena is None:
            if start is None:
                raise InputError(
                    f"a {kind_in} map has no start or goal zone; give both --start X,Y and --goal X,Y "
                    "(cells) to write an arena file", source=str(src), field="start",
                )
            try:
                arena = arena_from_blocked(blocked, start, goal, resolution=res_out, name=src.stem, source=str(src))
            except InputError as e:
                raise e.with_source(str(src)) from None
        elif start is not None:
            s = check_cell(start, blocked, "start", str(src))
            g = check_cell(goal, blocked, "goal", str(src))
            arena = arena.with_changes(start=cell_zone(s, arena.resolution), goal=cell_zone(g, arena.resolution))
        return [save_arena(arena, dst)]
    if kind_out == "movingai":
        return [maps.write_movingai(dst, blocked)]
    if kind_out == "image":
        return [maps.write_image(dst, blocked)]
    yaml_path = dst.with_suffix(".yaml") if dst.suffix.lower() == ".pgm" else dst
    metres = ros.resolution if kind_in == "ros" and res is None else 1.0 / res_out
    written = maps.write_ros(yaml_path, blocked, resolution=metres, origin=origin)
    return [written, written.with_suffix(".pgm")]
