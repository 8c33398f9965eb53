"""Uploaded files: an arena file, a map read as the obstacle layer of a new arena, a MovingAI
scenario file (``.scen``: its rows, the start and goal cells of problems on a map), or a MovingAI
voxel map (``.3dmap``: a 3D arena of one ``voxels`` obstacle, with a start and a goal voxel).

Arena files (``.toml``, ``.json``, ``.yaml``) are parsed from their text and
come back whole. Maps (MovingAI ``.map``, ROS map YAML + image, PNG and other
images) are read with :func:`swarmpath.sources.load_source` from a temporary
folder of the server's own data area, and come back as a raster obstacle layer
with suggested start and goal zones in free space (a map has no zones).

Only plain file names are kept; a ROS YAML may refer only to an image uploaded
with it, so no file outside the upload folder is ever read.
"""

from __future__ import annotations

import math
import re
import shutil
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import ndimage

from ..errors import InputError
from ..outputs import atomic_write_bytes
from ..world.arena_file import FORMATS, arena_to_dict, parse_arena_text
from ..world.shapes import Raster

#: Image extensions a map may come as (alone, or as the image of a ROS YAML).
#: Image extensions of maps when :mod:`swarmpath.maps` does not list its own.
IMAGE_EXTENSIONS = (".png", ".pgm", ".bmp")
#: The extension of MovingAI scenario files.
SCEN_EXTENSION = ".scen"
#: The extension of MovingAI voxel maps.
VOXEL_EXTENSION = ".3dmap"
_SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._ -]{0,99}$")


def map_extensions() -> tuple[str, ...]:
    """Extensions of maps: those :mod:`swarmpath.maps` reads (``.map``, ROS YAML, images)."""
    try:
        from ..world import maps
    except ImportError:  # pragma: no cover - maps is part of the package
        maps = None
    listed = tuple(getattr(maps, "MAP_EXTENSIONS", ())) or (".map", *IMAGE_EXTENSIONS)
    return tuple(dict.fromkeys((".map", *listed)))


def upload_extensions() -> tuple[str, ...]:
    """Every extension an upload may have."""
    return tuple(dict.fromkeys((*FORMATS, *map_extensions(), SCEN_EXTENSION, VOXEL_EXTENSION)))


def safe_name(name: str, index: int) -> str:
    """A plain file name for an uploaded file (no folders, no leading dot)."""
    base = Path(str(name).replace("\\", "/")).name
    ext = Path(base).suffix.lower()
    if ext not in upload_extensions():
        raise InputError(f"unsupported file type {ext or '(none)'!r}; allowed: {', '.join(upload_extensions())}",
                         source=base or None, field=f"files[{index}]")
    return base if _SAFE_NAME.match(base) else f"upload{index}{ext}"


def _pick_primary(names: list[str]) -> str:
    """The file to read: an arena file or ROS YAML first, then a ``.map``, then an image."""
    for group in (tuple(FORMATS), (".map",), map_extensions()):
        for n in names:
            if Path(n).suffix.lower() in group:
                return n
    return names[0]


def _text(data: bytes, name: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError("the file is not UTF-8 text", source=name) from None


def _ros_image(doc: Any, names: list[str], name: str) -> bool:
    """Whether ``doc`` is a ROS map YAML; check that its image is one of the uploaded files."""
    if not (isinstance(doc, dict) and "image" in doc):
        return False
    image = doc["image"]
    if not isinstance(image, str) or Path(image).name != image or image not in names:
        raise InputError(
            f"the ROS map refers to the image {image!r}; upload that image together with the YAML "
            "(select both files) and keep the plain file name in the YAML",
            source=name, field="image",
        )
    return True


def read_upload(files: list[tuple[str, bytes]], folder: Path, *, max_cells: int) -> dict[str, Any]:
    """Read uploaded ``(file name, bytes)`` pairs into an arena document or an obstacle layer.

    Parameters
    ----------
    files : list of (str, bytes)
        The uploaded files; a ROS map is its YAML and its image.
    folder : Path
        A folder of the server's data area; a fresh subfolder holds the files
        while they are read and is removed afterwards.
    max_cells : int
        Largest grid allowed, cells.

    Returns
    -------
    dict
        ``{"kind": "arena", "name", "arena"}`` for an arena file, or
        ``{"kind": <map kind>, "name", "layer": {"width", "height", "resolution",
        "raster", "start", "goal"}}`` for a map (width and height in units, the
        zones suggested in free space, or None when the map has no free cell),
        :func:`read_scen_upload`'s document for a ``.scen`` file, or
        :func:`read_voxel_upload`'s for a ``.3dmap``.
    """
    if not files:
        raise InputError("no file was uploaded", field="files")
    names = [safe_name(n, i) for i, (n, _) in enumerate(files)]
    if len(set(names)) != len(names):
        raise InputError("two uploaded files have the same name", field="files")
    data = dict(zip(names, (d for _, d in files)))
    scen = [n for n in names if n.lower().endswith(SCEN_EXTENSION)]
    if scen:
        if len(names) > 1:
            raise InputError("upload a .scen file on its own, once its map is loaded", field="files")
        return read_scen_upload(data[scen[0]], scen[0])
    voxels = [n for n in names if n.lower().endswith(VOXEL_EXTENSION)]
    if voxels:
        if len(names) > 1:
            raise InputError("upload a .3dmap file on its own", field="files")
        return read_voxel_upload(data[voxels[0]], voxels[0], max_cells=max_cells)
    primary = _pick_primary(names)
    ext = Path(primary).suffix.lower()
    if ext in FORMATS:
        text = _text(data[primary], primary)
        if FORMATS[ext] == "yaml":
            try:
                doc = yaml.safe_load(text)
            except yaml.YAMLError:
                doc = None  # parse_arena_text reports where
            if _ros_image(doc, names, primary):
                return _read_map(data, primary, folder, max_cells)
        arena = parse_arena_text(text, FORMATS[ext], source=primary)
        return {"kind": "arena", "name": primary, "arena": arena_to_dict(arena)}
    return _read_map(data, primary, folder, max_cells)


def read_scen_upload(data: bytes, name: str) -> dict[str, Any]:
    """The rows of a MovingAI ``.scen`` file: ``{"kind": "scen", "name", "scenarios": [{"row",
    "bucket", "map", "width", "height", "start", "goal", "optimal"}, ...]}`` (cells ``[x, y]``,
    the optimal length in cells)."""
    from ..world.maps import parse_scen

    rows = parse_scen(_text(data, name), source=name)
    return {"kind": "scen", "name": name, "scenarios": [
        {"row": s.row, "bucket": s.bucket, "map": s.map_name, "width": s.width, "height": s.height,
         "start": list(s.start), "goal": list(s.goal), "optimal": s.optimal} for s in rows]}


def read_voxel_upload(data: bytes, name: str, *, max_cells: int) -> dict[str, Any]:
    """A MovingAI ``.3dmap`` as ``{"kind": "voxelmap", "name", "arena", "start", "goal"}``: the 3D
    arena document of one ``voxels`` obstacle (one-voxel zones at the suggested voxels) and the
    start and goal voxels ``[x, y, z]`` :func:`suggest_voxels` suggests. The volume's voxels
    count against ``max_cells``."""
    from ..world.convert import arena_from_blocked
    from ..world.maps.voxel import parse_3dmap

    text = _text(data, name)
    head = text.split("\n", 1)[0].split()
    if len(head) == 4 and all(w.isdigit() for w in head[1:]):  # refuse a huge volume before building it
        x, y, z = (int(w) for w in head[1:])
        _check_voxel_count(x, y, z, max_cells, name)
    blocked = parse_3dmap(text, source=name)
    z, y, x = blocked.shape
    _check_voxel_count(x, y, z, max_cells, name)
    start, goal = suggest_voxels(blocked)
    if start is None:
        raise InputError("the voxel map has no free voxel", source=name)
    arena = arena_from_blocked(blocked, start, goal, name=Path(name).stem)
    return {"kind": "voxelmap", "name": name, "arena": arena_to_dict(arena), "start": list(start),
            "goal": list(goal)}


def _check_voxel_count(x: int, y: int, z: int, max_cells: int, name: str) -> None:
    if x * y * z > max_cells:
        raise InputError(f"the voxel map has {x} x {y} x {z} = {x * y * z} voxels; this server allows at most "
                         f"{max_cells}", source=name)


def suggest_voxels(blocked: np.ndarray) -> tuple[tuple[int, int, int] | None, tuple[int, int, int] | None]:
    """A start and a goal voxel ``(x, y, z)`` in a blocked volume ``(Z, Y, X)``: in its largest
    6-connected free region, the voxel nearest the corner ``(0, 0, 0)`` and the one nearest the
    opposite corner. ``(None, None)`` when no voxel is free."""
    free = ~np.asarray(blocked, dtype=bool)
    if not free.any():
        return None, None
    labels, _ = ndimage.label(free)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    region = labels == int(np.argmax(sizes))
    zs, ys, xs = np.nonzero(region)
    z, y, x = free.shape
    near = int(np.argmin(xs + ys + zs))
    far = int(np.argmin((x - 1 - xs) + (y - 1 - ys) + (z - 1 - zs)))
    return ((int(xs[near]), int(ys[near]), int(zs[near])), (int(xs[far]), int(ys[far]), int(zs[far])))


def _read_map(data: dict[str, bytes], primary: str, folder: Path, max_cells: int) -> dict[str, Any]:
    from ..world.sources import load_source

    where = folder / f"upload-{uuid.uuid4().hex}"
    where.mkdir(parents=True)
    try:
        for n, b in data.items():
            atomic_write_bytes(where / n, b)
        try:
            source = load_source(where / primary)
        except InputError as e:
            raise InputError(e.message.replace(f"{where}/", ""), source=primary, field=e.field) from None
        except Exception as e:  # a reader that chokes on a malformed file
            raise InputError(f"cannot read this map: {type(e).__name__}: {e}".replace(f"{where}/", ""),
                             source=primary) from None
    finally:
        shutil.rmtree(where, ignore_errors=True)
    blocked = np.asarray(source.blocked, dtype=bool)
    h, w = blocked.shape
    if w * h > max_cells:
        raise InputError(f"the map has {w} x {h} = {w * h} cells; this server allows at most {max_cells}",
                         source=primary)
    if source.arena is not None:
        return {"kind": "arena", "name": primary, "arena": arena_to_dict(source.arena)}
    r = float(source.resolution)
    start, goal = suggest_zones(blocked, r)
    return {
        "kind": source.kind, "name": primary,
        "layer": {"width": w / r, "height": h / r, "resolution": r, "cells": [w, h],
                  "raster": {"type": "raster", "rows": list(Raster.from_mask(blocked).rows)},
                  "start": start, "goal": goal},
    }


def suggest_zones(blocked: np.ndarray, resolution: float, robots: int = 30) -> tuple[dict | None, dict | None]:
    """A start and a goal zone in free space for a map ``(H, W)`` bool, in units.

    The start is the largest free square up to ``ceil(sqrt(robots))`` cells a side
    nearest the top-left corner, the goal a free square up to 3 cells a side
    nearest the bottom-right corner, both in the largest 4-connected free region.
    ``(None, None)`` when the map has no free cell.
    """
    free = ~np.asarray(blocked, dtype=bool)
    if not free.any():
        return None, None
    labels, n = ndimage.label(free)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    region = labels == int(np.argmax(sizes))
    # chessboard distance to the nearest blocked cell or the border: a free square of side 2 d - 1
    clear = ndimage.distance_transform_cdt(np.pad(free, 1), metric="chessboard")[1:-1, 1:-1]
    clear = np.where(region, clear, 0)
    h, w = free.shape
    ys, xs = np.mgrid[0:h, 0:w]

    def zone(want_half: int, corner_cost: np.ndarray) -> dict:
        half = min(want_half, int(clear.max()) - 1)
        ok = clear >= half + 1
        i = int(np.argmin(np.where(ok, corner_cost, np.inf)))
        cy, cx = divmod(i, w)
        side = (2 * half + 1) / resolution
        return {"type": "rectangle", "x": (cx - half) / resolution, "y": (cy - half) / resolution,
                "width": side, "height": side}

    start = zone(math.ceil((math.sqrt(robots) - 1) / 2), (xs + ys).astype(float))
    goal = zone(1, ((w - 1 - xs) + (h - 1 - ys)).astype(float))
    return start, goal
