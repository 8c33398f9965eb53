"""Reading any supported input into a :class:`Source`: an arena file or a map.

Arena files (``.toml``, ``.json``, ``.yaml``) carry zones; maps (MovingAI
``.map``, ROS map YAML + image, PNG/BMP images) carry only obstacles, so a run
on a map needs explicit start and goal cells. :mod:`swarmpath.maps` adds the
map formats.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .arena import Arena
from .errors import InputError


@dataclass(frozen=True, eq=False)
class Source:
    """An input: obstacles as a grid, and the arena when the input was an arena file."""

    path: str
    kind: str  # "arena", "movingai", "ros", "image"
    blocked: np.ndarray  # (H, W) bool
    arena: Arena | None = None
    resolution: float = 1.0


def load_source(path: str | os.PathLike) -> Source:
    """Read an arena file or a map, chosen by extension (and content for YAML)."""
    from . import maps
    from .arena_file import load_arena
    from .grid import rasterise

    p = Path(path)
    if not p.exists():
        raise InputError("no such file", source=str(p))
    kind = maps.detect_kind(p)
    if kind != "arena":
        return maps.load_map_source(p, kind)
    arena = load_arena(p)
    blocked, _, _ = rasterise(arena)
    return Source(str(p), "arena", blocked, arena, arena.resolution)
