"""Reading any supported input into a :class:`Source`: an arena file or a map.

Arena files (``.toml``, ``.json``, ``.yaml``) carry zones; maps (MovingAI
``.map``, ROS map YAML + image, PNG/BMP images) carry only obstacles, so a run
on a map needs explicit start and goal cells. :mod:`swarmpath.world.maps` reads the
map formats.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from . import maps
from .arena import Arena
from .arena_file import load_arena
from .grid import rasterise


@dataclass(frozen=True, eq=False)
class Source:
    """An input: obstacles as a grid, and the arena when the input was an arena file."""

    path: str
    kind: str  # "arena", "movingai", "ros", "image"; 3D: "arena3d", "voxelmap", "volume"
    blocked: np.ndarray  # (H, W) bool; (Z, Y, X) for a 3D source
    arena: Arena | None = None
    resolution: float = 1.0


def load_source(path: str | os.PathLike) -> Source:
    """Read an arena file or a map, chosen by extension (and content for YAML)."""
    p = Path(path)
    if not p.exists():
        raise InputError("no such file", source=str(p))
    kind = maps.detect_kind(p)
    if kind != "arena":
        return load_map_source(p, kind)
    arena = load_arena(p)
    if arena.dims == 3:
        return Source(str(p), "arena3d", rasterise(arena)[0], arena, arena.resolution)
    blocked, _, _ = rasterise(arena)
    return Source(str(p), "arena", blocked, arena, arena.resolution)


def load_map_source(path: str | os.PathLike, kind: str) -> Source:
    """A :class:`Source` of a map (``kind`` ``movingai``, ``ros``, ``image``, or the 3D
    ``voxelmap`` / ``volume``, whose ``blocked`` is ``(Z, Y, X)``).

    The source has no arena (maps carry no zones). Its ``resolution`` is in
    cells per unit: 1 for MovingAI maps and images, ``1 / resolution`` cells
    per metre for ROS maps.
    """
    p = Path(path)
    if kind == "movingai":
        return Source(str(p), kind, maps.read_movingai(p), None, 1.0)
    if kind == "ros":
        m = maps.read_ros(p)
        return Source(str(p), kind, m.blocked, None, 1.0 / m.resolution)
    if kind == "image":
        return Source(str(p), kind, maps.read_image(p), None, 1.0)
    if kind in ("voxelmap", "volume"):
        return Source(str(p), kind, maps.read_voxels(p), None, 1.0)
    raise InputError(f"unknown map kind {kind!r}; allowed: movingai, ros, image, voxelmap, volume", source=str(p))
