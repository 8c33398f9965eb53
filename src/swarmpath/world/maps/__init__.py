"""Map formats: MovingAI benchmarks (:mod:`.movingai`), ROS map_server / nav2 map
YAML (:mod:`.ros`), images (:mod:`.image`), and the 3D voxel maps (:mod:`.voxel`:
MovingAI ``.3dmap`` / ``.3dscen`` and ``.npy`` volumes, bool ``(Z, Y, X)``).

Every reader returns an obstacle grid: a boolean array of shape ``(H, W)``,
``True`` where a cell is blocked, indexed ``[y, x]`` with cell ``(x, y) =
(column, row)`` and row 0 the first (top) row, the convention of
:mod:`swarmpath.cells`. Every malformed or truncated file raises one
:class:`~swarmpath.errors.InputError` naming the file, the line or field and
what was expected. :func:`detect_kind` is what
:func:`swarmpath.world.sources.load_source` uses to tell a map from an arena file.
"""

from __future__ import annotations

import os
from pathlib import Path

from ...errors import InputError
from .image import read_image, write_image
from .movingai import (
    MOVINGAI_BLOCKED,
    MOVINGAI_PASSABLE,
    Scenario,
    dump_movingai,
    parse_movingai,
    parse_scen,
    read_movingai,
    dump_scen,
    read_scen,
    scen_map_path,
    write_scen,
    write_movingai,
)
from .voxel import (
    SCEN3D_SUFFIXES,
    VOXEL_EXTENSIONS,
    VoxelScenario,
    is_3dscen,
    read_3dmap,
    read_3dscen,
    read_voxels,
    write_3dmap,
    write_3dscen,
    write_voxels,
)
from .ros import (
    ROS_MODES,
    ROS_REQUIRED,
    RosMap,
    _load_yaml,
    read_ros,
    ros_occupancy,
    write_ros,
)

#: Map file extensions and the kind each holds (a ``.yaml`` is a ROS map when
#: its top level has an ``image`` key, otherwise an arena file).
MAP_EXTENSIONS = {".map": "movingai", ".yaml": "ros", ".yml": "ros", ".png": "image", ".bmp": "image",
                  ".pgm": "image"}
#: The kinds :func:`detect_kind` tells apart (``voxelmap`` and ``volume`` are 3D, :mod:`.voxel`).
KINDS = ("arena", "movingai", "ros", "image", "voxelmap", "volume")
_ARENA_EXTENSIONS = (".toml", ".json", ".yaml", ".yml")


def detect_kind(path: str | os.PathLike) -> str:
    """``"arena"``, ``"movingai"``, ``"ros"`` or ``"image"``, from the extension (and content for YAML).

    A ``.yaml``/``.yml`` file whose top level has an ``image`` key is a ROS
    map, any other one an arena file (a malformed one too: the arena reader
    reports it).
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext in (".yaml", ".yml"):
        try:
            doc = _load_yaml(p)
        except InputError:
            if not p.exists():
                raise
            return "arena"
        return "ros" if isinstance(doc, dict) and "image" in doc else "arena"
    if ext in _ARENA_EXTENSIONS:
        return "arena"
    if ext in MAP_EXTENSIONS:
        return MAP_EXTENSIONS[ext]
    if ext in VOXEL_EXTENSIONS:
        return VOXEL_EXTENSIONS[ext]
    raise InputError(
        f"unknown input extension {p.suffix!r}; allowed: arena files {', '.join(_ARENA_EXTENSIONS)}, "
        "MovingAI .map, ROS map .yaml/.yml, images .png .bmp .pgm, voxel maps .3dmap .npy",
        source=str(p),
    )


__all__ = ["MAP_EXTENSIONS", "KINDS", "detect_kind", "read_image", "write_image", "MOVINGAI_BLOCKED",
           "MOVINGAI_PASSABLE", "Scenario", "dump_movingai", "parse_movingai", "parse_scen", "read_movingai",
           "read_scen", "scen_map_path", "dump_scen", "write_scen", "write_movingai", "ROS_MODES", "ROS_REQUIRED", "RosMap", "read_ros",
           "ros_occupancy", "write_ros", "SCEN3D_SUFFIXES", "VOXEL_EXTENSIONS", "VoxelScenario", "is_3dscen",
           "read_3dmap", "read_3dscen", "read_voxels", "write_3dmap", "write_3dscen", "write_voxels"]
