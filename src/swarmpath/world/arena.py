"""The arena: a configuration space of obstacles, a start zone and a goal zone, in 2 or 3 dimensions.

An :class:`Arena` is a frozen value in world units (see :mod:`swarmpath.cells`):
``width`` x ``height``, and a ``depth`` (along z) for a 3D arena. Obstacles may
overlap: superimposed circles, rectangles and triangles make the irregular obstacles
of the paper (section 3); a 3D arena's obstacles are the solids of
:mod:`swarmpath.world.shapes` and its zones boxes or spheres. The boundary is a wall.
An arena may also declare moving obstacles (:mod:`swarmpath.world.movers`: discs
and rectangles on waypoints, in 3D spheres and boxes, in units), which :meth:`Arena.mover_specs` turns into cells.
Build one with :class:`ArenaBuilder`, or read one with
:func:`swarmpath.arena_file.load_arena`.

>>> arena = (ArenaBuilder(20, 10).circle(10, 5, 2).rectangle(3, 1, 2, 2)
...          .start_rect(0, 0, 3, 3).goal_circle(18, 8, 1).build())
>>> arena.grid_shape
(10, 20)
>>> ArenaBuilder(20, 20, 10).sphere(10, 10, 5, 3).start_box(0, 0, 0, 3, 3, 3).goal_sphere(18, 18, 8, 1).build().grid_shape
(10, 20, 20)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..cells import grid_shape
from ..errors import InputError
from .movers import ArenaMover, MovingDisc, MovingRectangle
from .shapes import (
    Box,
    Circle,
    Cone,
    Cylinder,
    Polygon,
    Raster,
    Rectangle,
    Shape,
    Shape3D,
    Sphere,
    Tetrahedron,
    Triangle,
    Voxels,
)

#: Largest grid an arena may rasterise to, in cells (4096 x 4096).
MAX_CELLS = 4096 * 4096
#: Largest side of a grid, in cells.
MAX_SIDE = 16384
#: Largest voxel count of a 3D arena's volume (512^3), and its side.
MAX_VOXELS = 512**3
MAX_VOXEL_SIDE = 4096
#: The default gap between separate obstacles, units: 2 in 2D, 1 in 3D.
DEFAULT_MIN_GAP = {2: 2.0, 3: 1.0}
_TOL = 1e-9

Zone = Circle | Rectangle | Box | Sphere


@dataclass(frozen=True)
class Arena:
    """A configuration space, in 2 dimensions or (with a ``depth``) in 3.

    Parameters
    ----------
    width, height : float
        Size in units (along x and y).
    start, goal : zone
        The start (green) and goal (red) zones, in units: a circle or an axis-aligned
        rectangle; in 3D an axis-aligned box or a sphere.
    obstacles : tuple of shapes
        Circles, rectangles, triangles, polygons and raster layers, in units; in 3D
        spheres, boxes, cylinders, cones, tetrahedra and voxel lists.
    resolution : float
        Cells (voxels) per unit (default 1).
    min_gap : float or None
        Smallest gap, in units, allowed between two separate obstacles (the
        paper's minimum gap, section 3). 0 turns the check off; None: 2 in 2D, 1 in 3D.
    name : str
        A label for figures and reports.
    movers : tuple of MovingDisc or MovingRectangle
        Moving obstacles, in units (their waypoints inside the arena; in 3D spheres and boxes); empty: a static arena.
    depth : float or None
        Size along z in units: a 3D arena; None: a 2D one.
    """

    width: float
    height: float
    start: Zone
    goal: Zone
    obstacles: tuple[Shape, ...] = ()
    resolution: float = 1.0
    min_gap: float | None = None
    name: str = ""
    movers: tuple[ArenaMover, ...] = ()
    depth: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "movers", tuple(self.movers))
        if self.min_gap is None:
            object.__setattr__(self, "min_gap", DEFAULT_MIN_GAP[self.dims])
        if self.depth is None:
            self._check2()
        else:
            self._check3()

    def _check2(self) -> None:
        for name in ("width", "height", "resolution"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"must be a positive number, got {v!r}", field=name)
        if not (isinstance(self.min_gap, (int, float)) and math.isfinite(self.min_gap) and self.min_gap >= 0):
            raise InputError(f"must be a number >= 0, got {self.min_gap!r}", field="min_gap")
        sides = (self.width * self.resolution, self.height * self.resolution)  # inf when the product overflows
        if max(sides) > MAX_SIDE:
            raise InputError(f"the grid would have {sides[0]:.6g} x {sides[1]:.6g} cells; at most {MAX_CELLS} cells "
                             f"and {MAX_SIDE} per side are allowed", field="resolution")
        h, w = self.grid_shape
        if w < 1 or h < 1:
            raise InputError(f"the grid would have {w} x {h} cells; it needs at least 1 x 1", field="resolution")
        if w > MAX_SIDE or h > MAX_SIDE or w * h > MAX_CELLS:
            raise InputError(
                f"the grid would have {w} x {h} = {w * h} cells; at most {MAX_CELLS} cells "
                f"and {MAX_SIDE} per side are allowed",
                field="resolution",
            )
        for name in ("start", "goal"):
            z = getattr(self, name)
            if not isinstance(z, (Circle, Rectangle)):
                raise InputError(f"must be a circle or a rectangle, got {type(z).__name__}", field=name)
            if isinstance(z, Rectangle) and z.rotation % 360 != 0:
                raise InputError(f"a zone rectangle is axis-aligned; got rotation {z.rotation:g}", field=f"{name}.rotation")
            self._check_inside(z, name)
        for i, ob in enumerate(self.obstacles):
            if not isinstance(ob, (Circle, Rectangle, Triangle, Polygon, Raster)):
                raise InputError(f"unknown obstacle {ob!r}", field=f"obstacles[{i}]")
            if isinstance(ob, Raster):
                if (len(ob.rows), len(ob.rows[0])) != self.grid_shape:
                    raise InputError(
                        f"raster is {len(ob.rows[0])} x {len(ob.rows)} cells but the grid is {w} x {h}",
                        field=f"obstacles[{i}].rows",
                    )
            else:
                self._check_inside(ob, f"obstacles[{i}]")
        self._check_movers(2, self._check_inside)

    def _check3(self) -> None:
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
        x, y, z = self.grid_size
        if min(x, y, z) < 1:
            raise InputError(f"the volume would have {x} x {y} x {z} voxels; it needs at least 1 x 1 x 1",
                             field="resolution")
        if max(x, y, z) > MAX_VOXEL_SIDE or x * y * z > MAX_VOXELS:
            raise InputError(f"the volume has {x} x {y} x {z} = {x * y * z} voxels; at most {MAX_VOXELS} voxels "
                             f"and {MAX_VOXEL_SIDE} per side are allowed", field="resolution")
        for name, zone in (("start", self.start), ("goal", self.goal)):
            if not isinstance(zone, (Box, Sphere)) or (isinstance(zone, Box) and zone.rotation):
                raise InputError("a zone is an axis-aligned box or a sphere", field=name)
            self._inside3(zone, name)
        for i, ob in enumerate(self.obstacles):
            if not isinstance(ob, (Sphere, Box, Cylinder, Cone, Tetrahedron, Voxels)):
                raise InputError(f"unknown obstacle {ob!r}", field=f"obstacles[{i}]")
            if not isinstance(ob, Voxels):
                self._inside3(ob, f"obstacles[{i}]")
        self._check_movers(3, self._inside3)

    def _check_movers(self, dims: int, inside) -> None:
        """Every mover a moving disc or rectangle (a sphere or box in 3D) whose waypoints are points of
        ``dims`` coordinates, its shape ``inside`` the arena at each."""
        kinds, axes = ("disc or rectangle", "x, y") if dims == 2 else ("sphere or box", "x, y, z")
        for i, mv in enumerate(self.movers):
            if not isinstance(mv, (MovingDisc, MovingRectangle)):
                raise InputError(f"must be a moving {kinds}, got {type(mv).__name__}", field=f"movers[{i}]")
            for j, point in enumerate(mv.waypoints):
                if len(point) != dims:
                    raise InputError(f"a {dims}D arena's waypoints are points {axes}; got {list(point)}",
                                     field=f"movers[{i}].waypoints[{j}]")
                inside(mv.shape_at(point), f"movers[{i}].waypoints[{j}]")

    def _inside3(self, shape: Shape3D, field: str) -> None:
        lo, hi = shape.bounds()
        size = (self.width, self.height, self.depth)
        if any(a < -1e-9 for a in lo) or any(b > s + 1e-9 for b, s in zip(hi, size)):
            raise InputError(f"the shape reaches outside the arena (0..{self.width:g}, 0..{self.height:g}, "
                             f"0..{self.depth:g} units)", field=field)

    def _check_inside(self, shape: Shape, where: str) -> None:
        xmin, ymin, xmax, ymax = shape.bounds()
        if xmin < -_TOL or ymin < -_TOL or xmax > self.width + _TOL or ymax > self.height + _TOL:
            raise InputError(
                f"lies outside the arena: spans x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g}; "
                f"allowed x 0..{self.width:g}, y 0..{self.height:g}",
                field=where,
            )

    @property
    def dims(self) -> int:
        """The dimension of the arena: 2, or 3 with a depth."""
        return 2 if self.depth is None else 3

    @property
    def grid_size(self) -> tuple[int, ...]:
        """``(W, H)`` cells, or ``(X, Y, Z)`` voxels."""
        if self.depth is None:
            return self.grid_shape[::-1]
        r = self.resolution
        return int(round(self.width * r)), int(round(self.height * r)), int(round(self.depth * r))

    @property
    def grid_shape(self) -> tuple[int, ...]:
        """``(H, W)`` of the occupancy grid, or ``(Z, Y, X)`` of the volume."""
        if self.depth is None:
            return grid_shape(self.width, self.height, self.resolution)
        return self.grid_size[::-1]

    def mover_specs(self) -> tuple:
        """The moving obstacles in cells (:meth:`~swarmpath.world.movers.MovingDisc.in_cells` at the resolution)."""
        return tuple(m.in_cells(self.resolution) for m in self.movers)

    def with_changes(self, **changes) -> "Arena":
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)


class ArenaBuilder:
    """A fluent builder for :class:`Arena` (all coordinates in units); a ``depth`` makes a 3D arena,
    built of the 3D solids (:meth:`sphere`, :meth:`box`, :meth:`cylinder`, :meth:`cone`,
    :meth:`tetrahedron`) with box or sphere zones.

    Every method returns the builder; :meth:`build` validates and returns the arena.
    """

    def __init__(self, width: float, height: float, depth: float | None = None, *, resolution: float = 1.0,
                 min_gap: float | None = None, name: str = ""):
        self._kw = dict(width=width, height=height, depth=depth, resolution=resolution, min_gap=min_gap, name=name)
        self._obstacles: list[Shape] = []
        self._start: Zone | None = None
        self._goal: Zone | None = None
        self._movers: list[ArenaMover] = []

    def circle(self, cx: float, cy: float, radius: float) -> "ArenaBuilder":
        self._obstacles.append(Circle(cx, cy, radius))
        return self

    def rectangle(self, x: float, y: float, width: float, height: float, rotation: float = 0.0) -> "ArenaBuilder":
        self._obstacles.append(Rectangle(x, y, width, height, rotation))
        return self

    def triangle(self, a: tuple[float, float], b: tuple[float, float], c: tuple[float, float]) -> "ArenaBuilder":
        self._obstacles.append(Triangle((a, b, c)))
        return self

    def polygon(self, *vertices: tuple[float, float]) -> "ArenaBuilder":
        self._obstacles.append(Polygon(tuple(vertices)))
        return self

    def raster(self, blocked) -> "ArenaBuilder":
        """Add a cell-by-cell obstacle layer from a boolean ``(H, W)`` array."""
        self._obstacles.append(Raster.from_mask(blocked))
        return self

    def start_rect(self, x: float, y: float, width: float, height: float) -> "ArenaBuilder":
        self._start = Rectangle(x, y, width, height)
        return self

    def start_circle(self, cx: float, cy: float, radius: float) -> "ArenaBuilder":
        self._start = Circle(cx, cy, radius)
        return self

    def goal_rect(self, x: float, y: float, width: float, height: float) -> "ArenaBuilder":
        self._goal = Rectangle(x, y, width, height)
        return self

    def goal_circle(self, cx: float, cy: float, radius: float) -> "ArenaBuilder":
        self._goal = Circle(cx, cy, radius)
        return self

    def moving_disc(self, radius: float, waypoints, speed: float = 1.0, mode: str = "loop") -> ArenaBuilder:
        """Add a disc of ``radius`` units whose centre follows ``waypoints`` (units) at ``speed`` cells per step."""
        self._movers.append(MovingDisc(radius, tuple(tuple(p) for p in waypoints), speed, mode))
        return self

    def moving_rectangle(self, width: float, height: float, waypoints, speed: float = 1.0,
                         mode: str = "loop", depth: float | None = None) -> ArenaBuilder:
        """Add a ``width x height`` rectangle (units; ``x depth``: a box) whose top-left (lowest) corner
        follows ``waypoints`` (units)."""
        self._movers.append(MovingRectangle(width, height, tuple(tuple(p) for p in waypoints), speed, mode, depth))
        return self

    def sphere(self, cx, cy, cz, radius) -> ArenaBuilder:
        self._obstacles.append(Sphere(cx, cy, cz, radius))
        return self

    def box(self, x, y, z, width, height, depth, rotation=0.0) -> ArenaBuilder:
        self._obstacles.append(Box(x, y, z, width, height, depth, rotation))
        return self

    def cylinder(self, cx, cy, cz, radius, length, axis="z") -> ArenaBuilder:
        self._obstacles.append(Cylinder(cx, cy, cz, radius, length, axis))
        return self

    def cone(self, cx, cy, cz, radius, height, axis="z") -> ArenaBuilder:
        self._obstacles.append(Cone(cx, cy, cz, radius, height, axis))
        return self

    def tetrahedron(self, *vertices) -> ArenaBuilder:
        self._obstacles.append(Tetrahedron(tuple(tuple(v) for v in vertices)))
        return self

    def start_box(self, x, y, z, width, height, depth) -> ArenaBuilder:
        self._start = Box(x, y, z, width, height, depth)
        return self

    def start_sphere(self, cx, cy, cz, radius) -> ArenaBuilder:
        self._start = Sphere(cx, cy, cz, radius)
        return self

    def goal_box(self, x, y, z, width, height, depth) -> ArenaBuilder:
        self._goal = Box(x, y, z, width, height, depth)
        return self

    def goal_sphere(self, cx, cy, cz, radius) -> ArenaBuilder:
        self._goal = Sphere(cx, cy, cz, radius)
        return self

    def build(self) -> Arena:
        three = self._kw["depth"] is not None
        if self._start is None:
            raise InputError(f"no start zone; call {'start_box() or start_sphere()' if three else 'start_rect() or start_circle()'}",
                             field="start")
        if self._goal is None:
            raise InputError(f"no goal zone; call {'goal_box() or goal_sphere()' if three else 'goal_rect() or goal_circle()'}",
                             field="goal")
        return Arena(start=self._start, goal=self._goal, obstacles=tuple(self._obstacles), movers=tuple(self._movers),
                     **self._kw)
