"""3D arenas: the arena file schema with a ``depth``, the builder, rasterising and the checks.

A 3D arena file is an arena file (TOML, JSON or YAML) with a ``depth``; the JSON
Schema is ``schema/arena3d.schema.json`` (``swarmpath schema --dims 3``)::

    width = 40                 # units along x, > 0
    height = 40                # units along y, > 0
    depth = 20                 # units along z, > 0
    resolution = 1             # voxels per unit (default 1)
    min_gap = 1                # units between separate obstacles, >= 0 (default 1)

    [start]                    # a zone: box or sphere
    type = "sphere"
    cx = 4
    cy = 4
    cz = 4
    radius = 2

    [goal]
    type = "box"
    x = 34
    y = 34
    z = 14
    width = 4
    height = 4
    depth = 4

    [[obstacles]]              # sphere, box, cylinder, cone, tetrahedron or voxels
    type = "cylinder"
    axis = "z"                 # x, y or z
    cx = 20
    cy = 20
    cz = 10
    radius = 4
    length = 20

Boxes take an optional ``rotation`` (degrees about z through their centre); a cone
is ``cx, cy, cz`` (the base centre), ``radius``, ``height`` (signed, along
``axis``); a tetrahedron is four ``vertices``; ``voxels`` is a list of grid ``cells``
``[x, y, z]`` (what ``swarmpath convert`` writes for a voxel map). Shapes may
overlap (one irregular obstacle); two separate obstacles closer than ``min_gap`` are
refused. Errors name the file and the field (``obstacles[1].radius``), one line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..errors import InputError, short_repr
from .grid import MatrixValues, check_zones, rasterise, too_close
from .shapes3d import (
    Box,
    Cone,
    Cylinder,
    Shape3D,
    Sphere,
    Tetrahedron,
    Voxels,
    shape3d_from_dict,
)
from .grid import MAX_VOXEL_SIDE, Grid, check_volume_size, make_grid, zone_cell_nearest

Number = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Point3 = Annotated[list[Number], Field(min_length=3, max_length=3)]
Axis = Literal["x", "y", "z"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False)


class SphereModel(_Strict):
    type: Literal["sphere"]
    cx: Number
    cy: Number
    cz: Number
    radius: Positive


class BoxModel(_Strict):
    type: Literal["box"]
    x: Number
    y: Number
    z: Number
    width: Positive
    height: Positive
    depth: Positive
    rotation: Number = 0.0


class ZoneBoxModel(_Strict):
    type: Literal["box"]
    x: Number
    y: Number
    z: Number
    width: Positive
    height: Positive
    depth: Positive


class CylinderModel(_Strict):
    type: Literal["cylinder"]
    cx: Number
    cy: Number
    cz: Number
    radius: Positive
    length: Positive
    axis: Axis = "z"


class ConeModel(_Strict):
    type: Literal["cone"]
    cx: Number
    cy: Number
    cz: Number
    radius: Positive
    height: Annotated[float, Field(allow_inf_nan=False, description="signed, along axis; not 0")]
    axis: Axis = "z"


class TetrahedronModel(_Strict):
    type: Literal["tetrahedron"]
    vertices: Annotated[list[Point3], Field(min_length=4, max_length=4)]


class VoxelsModel(_Strict):
    type: Literal["voxels"]
    cells: list[Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=3, max_length=3)]]


Obstacle3 = Annotated[SphereModel | BoxModel | CylinderModel | ConeModel | TetrahedronModel | VoxelsModel,
                      Field(discriminator="type")]
Zone3 = Annotated[SphereModel | ZoneBoxModel, Field(discriminator="type")]
_MODELS = {"sphere": SphereModel, "box": BoxModel, "cylinder": CylinderModel, "cone": ConeModel,
           "tetrahedron": TetrahedronModel, "voxels": VoxelsModel}


class Arena3DModel(_Strict):
    """The 3D arena file schema."""

    model_config = ConfigDict(extra="forbid", title="swarmpath 3D arena")
    version: Literal[1] = 1
    name: str = ""
    width: Positive
    height: Positive
    depth: Positive
    resolution: Positive = 1.0
    min_gap: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 1.0
    start: Zone3
    goal: Zone3
    obstacles: list[Obstacle3] = []


def json_schema3d() -> dict:
    """The JSON Schema of 3D arena files."""
    return Arena3DModel.model_json_schema()


@dataclass(frozen=True)
class Arena3D:
    """A 3D configuration space in units: ``width`` (x) x ``height`` (y) x ``depth`` (z),
    zones (box or sphere), obstacles (:mod:`swarmpath.world.shapes3d`), ``resolution``
    voxels per unit, ``min_gap`` units between separate obstacles (0: unchecked)."""

    width: float
    height: float
    depth: float
    start: Box | Sphere
    goal: Box | Sphere
    obstacles: tuple[Shape3D, ...] = ()
    resolution: float = 1.0
    min_gap: float = 1.0
    name: str = ""

    def __post_init__(self) -> None:
        for f in ("width", "height", "depth", "resolution"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"must be a number > 0, got {v!r}", field=f)
        if not (math.isfinite(self.min_gap) and self.min_gap >= 0):
            raise InputError(f"must be a number >= 0, got {self.min_gap!r}", field="min_gap")
        sides = tuple(v * self.resolution for v in (self.width, self.height, self.depth))
        if max(sides) > MAX_VOXEL_SIDE:  # inf when the product overflows
            raise InputError(f"the volume would have {' x '.join(f'{v:.6g}' for v in sides)} voxels; at most "
                             f"{MAX_VOXEL_SIDE} per side are allowed", field="resolution")
        x, y, z = self.grid_dims
        if min(x, y, z) < 1:
            raise InputError(f"the volume would have {x} x {y} x {z} voxels; it needs at least 1 x 1 x 1",
                             field="resolution")
        check_volume_size(x, y, z, None, "resolution")
        for name, zone in (("start", self.start), ("goal", self.goal)):
            if not isinstance(zone, (Box, Sphere)) or (isinstance(zone, Box) and zone.rotation):
                raise InputError("a zone is an axis-aligned box or a sphere", field=name)
            self._inside(zone, name)
        for i, ob in enumerate(self.obstacles):
            if not isinstance(ob, Voxels):
                self._inside(ob, f"obstacles[{i}]")

    def _inside(self, shape: Shape3D, field: str) -> None:
        lo, hi = shape.bounds()
        size = (self.width, self.height, self.depth)
        if any(a < -1e-9 for a in lo) or any(b > s + 1e-9 for b, s in zip(hi, size)):
            raise InputError(f"the shape reaches outside the arena (0..{self.width:g}, 0..{self.height:g}, "
                             f"0..{self.depth:g} units)", field=field)

    @property
    def grid_dims(self) -> tuple[int, int, int]:
        """``(X, Y, Z)`` voxels."""
        r = self.resolution
        return int(round(self.width * r)), int(round(self.height * r)), int(round(self.depth * r))

    @property
    def grid_shape(self) -> tuple[int, int, int]:
        """``(Z, Y, X)``, the shape of its arrays."""
        x, y, z = self.grid_dims
        return z, y, x

    @property
    def dims(self) -> int:
        """The dimension of the arena: 3."""
        return 3

    def with_changes(self, **kw) -> Arena3D:
        return replace(self, **kw)


class ArenaBuilder3D:
    """A fluent builder for :class:`Arena3D` (units); :meth:`build` validates.

    >>> a = (ArenaBuilder3D(20, 20, 10).sphere(10, 10, 5, 3).cylinder(4, 15, 5, 1, 10, axis="z")
    ...      .start_box(0, 0, 0, 3, 3, 3).goal_sphere(18, 18, 8, 1).build())
    >>> a.grid_shape
    (10, 20, 20)
    """

    def __init__(self, width: float, height: float, depth: float, *, resolution: float = 1.0,
                 min_gap: float = 1.0, name: str = ""):
        self._kw = dict(width=width, height=height, depth=depth, resolution=resolution, min_gap=min_gap, name=name)
        self._obstacles: list[Shape3D] = []
        self._start = self._goal = None

    def sphere(self, cx, cy, cz, radius):
        self._obstacles.append(Sphere(cx, cy, cz, radius))
        return self

    def box(self, x, y, z, width, height, depth, rotation=0.0):
        self._obstacles.append(Box(x, y, z, width, height, depth, rotation))
        return self

    def cylinder(self, cx, cy, cz, radius, length, axis="z"):
        self._obstacles.append(Cylinder(cx, cy, cz, radius, length, axis))
        return self

    def cone(self, cx, cy, cz, radius, height, axis="z"):
        self._obstacles.append(Cone(cx, cy, cz, radius, height, axis))
        return self

    def tetrahedron(self, *vertices):
        self._obstacles.append(Tetrahedron(tuple(tuple(v) for v in vertices)))
        return self

    def start_box(self, x, y, z, width, height, depth):
        self._start = Box(x, y, z, width, height, depth)
        return self

    def start_sphere(self, cx, cy, cz, radius):
        self._start = Sphere(cx, cy, cz, radius)
        return self

    def goal_box(self, x, y, z, width, height, depth):
        self._goal = Box(x, y, z, width, height, depth)
        return self

    def goal_sphere(self, cx, cy, cz, radius):
        self._goal = Sphere(cx, cy, cz, radius)
        return self

    def build(self) -> Arena3D:
        for name, zone in (("start", self._start), ("goal", self._goal)):
            if zone is None:
                raise InputError("the arena needs a zone (start_box/start_sphere, goal_box/goal_sphere)", field=name)
        return Arena3D(start=self._start, goal=self._goal, obstacles=tuple(self._obstacles), **self._kw)


# --------------------------------------------------------------------------- files


def _path(loc) -> str:
    out = ""
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _MODELS and i > 0 and (isinstance(loc[i - 1], int) or loc[i - 1] in ("start", "goal")):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _explain(err: dict) -> str:
    kind, loc = err["type"], tuple(err["loc"])
    if kind == "extra_forbidden":
        parent = loc[:-1]
        model = Arena3DModel if not parent else _MODELS.get(parent[-1]) if isinstance(parent[-1], str) else None
        if parent and parent[-1] == "box" and len(parent) >= 2 and parent[-2] in ("start", "goal"):
            model = ZoneBoxModel
        return "unknown field" + (f"; allowed: {', '.join(model.model_fields)}" if model else "")
    if kind == "missing":
        return "required field is missing"
    if kind == "union_tag_invalid":
        allowed = "box, sphere" if loc and loc[-1] in ("start", "goal") else ", ".join(_MODELS)
        got = err.get("input", {}).get("type") if isinstance(err.get("input"), dict) else None
        return f"unknown type {got!r}; allowed: {allowed}"
    if kind == "union_tag_not_found":
        return "needs a 'type' field"
    return f"{err['msg']} (got {short_repr(err.get('input'))})"


def arena3d_from_dict(data: Any, *, source: str = "arena") -> Arena3D:
    """Validate a parsed 3D arena document and build the :class:`Arena3D`."""
    if not isinstance(data, dict):
        raise InputError(f"the document must be a table/object, got {type(data).__name__}", source=source)
    try:
        m = Arena3DModel.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        raise InputError(_explain(err), source=source, field=_path(err["loc"])) from None

    def shape(field, model):
        try:
            return shape3d_from_dict(model.model_dump())
        except (InputError, ZeroDivisionError) as e:
            msg = e.message if isinstance(e, InputError) else "must not be 0"
            sub = e.field if isinstance(e, InputError) and e.field else ("height" if model.type == "cone" else "")
            raise InputError(msg, source=source, field=f"{field}.{sub}" if sub else field) from None

    if any(o.type == "cone" and o.height == 0 for o in m.obstacles):
        i = next(i for i, o in enumerate(m.obstacles) if o.type == "cone" and o.height == 0)
        raise InputError("must not be 0 (signed, along the axis)", source=source, field=f"obstacles[{i}].height")
    try:
        return Arena3D(m.width, m.height, m.depth, shape("start", m.start), shape("goal", m.goal),
                       tuple(shape(f"obstacles[{i}]", o) for i, o in enumerate(m.obstacles)), m.resolution,
                       m.min_gap, m.name)
    except InputError as e:
        raise e.with_source(source) from None


def arena3d_to_dict(arena: Arena3D) -> dict:
    """The arena as a document of the 3D schema."""
    def zone(z):
        d = z.to_dict()
        d.pop("rotation", None)
        return d

    return {"version": 1, "name": arena.name, "width": arena.width, "height": arena.height, "depth": arena.depth,
            "resolution": arena.resolution, "min_gap": arena.min_gap, "start": zone(arena.start),
            "goal": zone(arena.goal), "obstacles": [o.to_dict() for o in arena.obstacles]}


def arena3d_from_blocked(blocked: np.ndarray, start, goal, *, resolution: float = 1.0, name: str = "") -> Arena3D:
    """An arena of one ``voxels`` obstacle over ``blocked`` ``(Z, Y, X)``, with one-voxel box zones."""
    zs, ys, xs = blocked.shape
    r = resolution

    def cell(c):
        return Box(c[0] / r, c[1] / r, c[2] / r, 1 / r, 1 / r, 1 / r)

    return Arena3D(xs / r, ys / r, zs / r, cell(start), cell(goal), (Voxels.from_mask(blocked),), r, 0.0, name)


# --------------------------------------------------------------------------- voxels


def check_min_gap3(arena: Arena3D, blocked: np.ndarray) -> None:
    """Raise if two separate (26-connected) obstacles are closer than ``arena.min_gap``: the distance
    between their nearest voxel centres less one voxel, in units."""
    found = too_close(blocked, arena.min_gap * arena.resolution)
    if found is not None:
        gap, (x, y, z) = found
        raise InputError(f"two obstacles are {gap / arena.resolution:g} units apart near voxel "
                         f"({x}, {y}, {z}); min_gap requires at least {arena.min_gap:g} (overlap them, move "
                         "them apart, or lower min_gap)", field="obstacles")


def build_voxel_grid3(arena: Arena3D, values: MatrixValues = MatrixValues(), *, robots: int | None = None
                      ) -> Grid:
    """Rasterise and check a 3D arena into its obstacle matrix (zones on free voxels, enough start
    voxels for ``robots``, the minimum gap)."""
    blocked, start, goal = rasterise(arena)
    check_zones(blocked, start, goal, robots, "voxel")
    check_min_gap3(arena, blocked)
    r = arena.resolution
    gx, gy, gz = arena.goal.centre()
    goal_cell = zone_cell_nearest(goal, (gx * r, gy * r, gz * r))
    return make_grid(blocked, start, goal, goal_cell=goal_cell, values=values, resolution=r)


def zone_voxel(arena: Arena3D, which: str) -> tuple[int, int, int]:
    """The voxel of zone ``which`` (``start`` or ``goal``) nearest its centre."""
    blocked, start, goal = rasterise(arena)
    zone = getattr(arena, which)
    mask = (start if which == "start" else goal) & ~blocked
    if not mask.any():
        raise InputError("the zone covers no free voxel", field=which)
    cx, cy, cz = zone.centre()
    r = arena.resolution
    return zone_cell_nearest(mask, (cx * r, cy * r, cz * r))
