"""The arena: a 2D configuration space of obstacles, a start zone and a goal zone.

An :class:`Arena` is a frozen value in world units (see :mod:`swarmpath.cells`).
Obstacles may overlap: superimposed circles, rectangles and triangles make the
irregular obstacles of the paper (section 3). The boundary of the arena is a wall.
An arena may also declare moving obstacles (:mod:`swarmpath.world.movers`: discs
and rectangles on waypoints, in units), which :meth:`Arena.mover_specs` turns into cells.
Build one with :class:`ArenaBuilder`, or read one with
:func:`swarmpath.arena_file.load_arena`.

>>> arena = (ArenaBuilder(20, 10).circle(10, 5, 2).rectangle(3, 1, 2, 2)
...          .start_rect(0, 0, 3, 3).goal_circle(18, 8, 1).build())
>>> arena.grid_shape
(10, 20)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..cells import grid_shape
from ..errors import InputError
from .movers import ArenaMover, MovingDisc, MovingRectangle
from .shapes import Circle, Polygon, Raster, Rectangle, Shape, Triangle

#: Largest grid an arena may rasterise to, in cells (4096 x 4096).
MAX_CELLS = 4096 * 4096
#: Largest side of a grid, in cells.
MAX_SIDE = 16384
_TOL = 1e-9

Zone = Circle | Rectangle


@dataclass(frozen=True)
class Arena:
    """A configuration space.

    Parameters
    ----------
    width, height : float
        Size in units.
    start, goal : Circle or Rectangle
        The start (green) and goal (red) zones, in units.
    obstacles : tuple of shapes
        Circles, rectangles, triangles, polygons and raster layers, in units.
    resolution : float
        Cells per unit (default 1).
    min_gap : float
        Smallest gap, in units, allowed between two separate obstacles (the
        paper's minimum gap, section 3). 0 turns the check off.
    name : str
        A label for figures and reports.
    movers : tuple of MovingDisc or MovingRectangle
        Moving obstacles, in units (their waypoints inside the arena); empty: a static arena.
    """

    width: float
    height: float
    start: Zone
    goal: Zone
    obstacles: tuple[Shape, ...] = ()
    resolution: float = 1.0
    min_gap: float = 2.0
    name: str = ""
    movers: tuple[ArenaMover, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "movers", tuple(self.movers))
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
        for i, mv in enumerate(self.movers):
            if not isinstance(mv, (MovingDisc, MovingRectangle)):
                raise InputError(f"must be a moving disc or rectangle, got {type(mv).__name__}", field=f"movers[{i}]")
            for j, point in enumerate(mv.waypoints):
                self._check_inside(mv.shape_at(point), f"movers[{i}].waypoints[{j}]")

    def _check_inside(self, shape: Shape, where: str) -> None:
        xmin, ymin, xmax, ymax = shape.bounds()
        if xmin < -_TOL or ymin < -_TOL or xmax > self.width + _TOL or ymax > self.height + _TOL:
            raise InputError(
                f"lies outside the arena: spans x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g}; "
                f"allowed x 0..{self.width:g}, y 0..{self.height:g}",
                field=where,
            )

    @property
    def grid_shape(self) -> tuple[int, int]:
        """``(H, W)`` of the occupancy grid."""
        return grid_shape(self.width, self.height, self.resolution)

    @property
    def dims(self) -> int:
        """The dimension of the arena: 2."""
        return 2

    def mover_specs(self) -> tuple:
        """The moving obstacles in cells (:meth:`~swarmpath.world.movers.MovingDisc.in_cells` at the resolution)."""
        return tuple(m.in_cells(self.resolution) for m in self.movers)

    def with_changes(self, **changes) -> "Arena":
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)


class ArenaBuilder:
    """A fluent builder for :class:`Arena` (all coordinates in units).

    Every method returns the builder; :meth:`build` validates and returns the arena.
    """

    def __init__(self, width: float, height: float, *, resolution: float = 1.0, min_gap: float = 2.0, name: str = ""):
        self._kw = dict(width=width, height=height, resolution=resolution, min_gap=min_gap, name=name)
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
                         mode: str = "loop") -> ArenaBuilder:
        """Add a ``width x height`` rectangle (units) whose top-left corner follows ``waypoints`` (units)."""
        self._movers.append(MovingRectangle(width, height, tuple(tuple(p) for p in waypoints), speed, mode))
        return self

    def build(self) -> Arena:
        if self._start is None:
            raise InputError("no start zone; call start_rect() or start_circle()", field="start")
        if self._goal is None:
            raise InputError("no goal zone; call goal_rect() or goal_circle()", field="goal")
        return Arena(start=self._start, goal=self._goal, obstacles=tuple(self._obstacles), movers=tuple(self._movers),
                     **self._kw)
