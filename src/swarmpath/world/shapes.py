"""Obstacle and zone shapes: small frozen values in world units, and their rasterisation.

A cell belongs to a shape when its centre lies inside the shape (on the border
counts as inside). Coordinates follow :mod:`swarmpath.cells`: ``x`` right, ``y``
down, in arena units. The shapes of a 2D arena are circles, rectangles, triangles,
polygons and rasters (masks ``(H, W)``); the solids of a 3D arena are spheres, boxes
(an optional rotation about z), cylinders, cones, tetrahedra and voxel lists (masks
``(Z, Y, X)``), by the same rule.

>>> Circle(2, 2, 1).mask((4, 4), 1.0).astype(int).tolist()
[[0, 0, 0, 0], [0, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 0]]
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import ClassVar, Union

import numpy as np

from ..cells import centre_grid
from ..errors import InputError

_EPS = 1e-9


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InputError(f"must be a positive number, got {value!r}", field=name)


def _check_finite(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value)):
        raise InputError(f"must be a finite number, got {value!r}", field=name)


def _points_in_polygon(px: np.ndarray, py: np.ndarray, verts: np.ndarray) -> np.ndarray:
    """Even-odd test of points against a simple polygon, borders included."""
    inside = np.zeros(px.shape, dtype=bool)
    on_edge = np.zeros(px.shape, dtype=bool)
    n = len(verts)
    for i in range(n):
        x1, y1 = verts[i]
        x2, y2 = verts[(i + 1) % n]
        # crossing test
        cond = (y1 > py) != (y2 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xcross = (x2 - x1) * (py - y1) / (y2 - y1) + x1
        inside ^= cond & (px < xcross)
        # border test: distance from the segment below epsilon
        dx, dy = x2 - x1, y2 - y1
        seg2 = dx * dx + dy * dy
        t = np.clip(((px - x1) * dx + (py - y1) * dy) / seg2, 0.0, 1.0) if seg2 > 0 else 0.0
        ex, ey = x1 + t * dx - px, y1 + t * dy - py
        on_edge |= ex * ex + ey * ey <= _EPS
    return inside | on_edge


def polygon_area(vertices: np.ndarray) -> float:
    """Area of a simple polygon ``(n, 2)`` (shoelace formula), units squared.

    The vertices are scaled to at most 1 in magnitude first, so coordinates near the
    largest float give a finite area or ``inf``, never an overflow.

    >>> polygon_area(np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]]))
    6.0
    >>> polygon_area(np.array([[0.0, 0.0], [1e308, 0.0], [0.0, 1e308]]))
    inf
    """
    a = np.asarray(vertices, dtype=float)
    scale = float(np.abs(a).max(initial=0.0)) or 1.0
    b = a / scale
    twice = abs(float(np.dot(b[:, 0], np.roll(b[:, 1], -1)) - np.dot(b[:, 1], np.roll(b[:, 0], -1))))
    return 0.5 * twice * scale * scale


@dataclass(frozen=True)
class Circle:
    """A disc of centre ``(cx, cy)`` and ``radius``, in units."""

    cx: float
    cy: float
    radius: float
    kind: ClassVar[str] = "circle"

    def __post_init__(self) -> None:
        _check_finite("cx", self.cx)
        _check_finite("cy", self.cy)
        _check_positive("radius", self.radius)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` in units."""
        return (self.cx - self.radius, self.cy - self.radius, self.cx + self.radius, self.cy + self.radius)

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (x - self.cx) ** 2 + (y - self.cy) ** 2 <= self.radius**2 + _EPS

    def mask(self, shape: tuple[int, int], resolution: float) -> np.ndarray:
        """Boolean ``(H, W)`` mask of the cells whose centre is inside."""
        X, Y = centre_grid(shape, resolution)
        return self.contains(X, Y)

    def centre(self) -> tuple[float, float]:
        return (self.cx, self.cy)


@dataclass(frozen=True)
class Polygon:
    """A simple polygon given by its vertices ``((x, y), ...)`` in units."""

    vertices: tuple[tuple[float, float], ...]
    kind: ClassVar[str] = "polygon"
    min_vertices: ClassVar[int] = 3

    def __post_init__(self) -> None:
        verts = tuple(tuple(float(c) for c in v) for v in self.vertices)
        object.__setattr__(self, "vertices", verts)
        if len(verts) < self.min_vertices or any(len(v) != 2 for v in verts):
            raise InputError(
                f"needs at least {self.min_vertices} vertices, each two numbers x, y; got {len(verts)}", field="vertices"
            )
        for i, (x, y) in enumerate(verts):
            _check_finite(f"vertices[{i}][0]", x)
            _check_finite(f"vertices[{i}][1]", y)
        if polygon_area(np.asarray(verts)) <= _EPS:
            raise InputError("vertices enclose no area (they are collinear or repeated)", field="vertices")

    def polygon(self) -> np.ndarray:
        return np.asarray(self.vertices, dtype=float)

    def bounds(self) -> tuple[float, float, float, float]:
        a = self.polygon()
        return (a[:, 0].min(), a[:, 1].min(), a[:, 0].max(), a[:, 1].max())

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return _points_in_polygon(x, y, self.polygon())

    def mask(self, shape: tuple[int, int], resolution: float) -> np.ndarray:
        """Boolean ``(H, W)`` mask of the cells whose centre is inside."""
        X, Y = centre_grid(shape, resolution)
        xmin, ymin, xmax, ymax = self.bounds()
        box = (X >= xmin - _EPS) & (X <= xmax + _EPS) & (Y >= ymin - _EPS) & (Y <= ymax + _EPS)
        out = np.zeros(shape, dtype=bool)
        out[box] = self.contains(X[box], Y[box])
        return out

    def centre(self) -> tuple[float, float]:
        a = self.polygon()
        return (float(a[:, 0].mean()), float(a[:, 1].mean()))


@dataclass(frozen=True)
class Triangle(Polygon):
    """A triangle given by its three vertices in units."""

    kind: ClassVar[str] = "triangle"

    def __post_init__(self) -> None:
        super().__post_init__()
        if len(self.vertices) != 3:
            raise InputError(f"a triangle has exactly 3 vertices, got {len(self.vertices)}", field="vertices")


@dataclass(frozen=True)
class Rectangle:
    """An axis-aligned rectangle with top-left corner ``(x, y)``, rotated by
    ``rotation`` degrees (clockwise on screen) about its centre. Units."""

    x: float
    y: float
    width: float
    height: float
    rotation: float = 0.0
    kind: ClassVar[str] = "rectangle"

    def __post_init__(self) -> None:
        _check_finite("x", self.x)
        _check_finite("y", self.y)
        _check_positive("width", self.width)
        _check_positive("height", self.height)
        _check_finite("rotation", self.rotation)

    def polygon(self) -> np.ndarray:
        """The four corners ``(4, 2)`` after rotation."""
        cx, cy = self.x + self.width / 2, self.y + self.height / 2
        hw, hh = self.width / 2, self.height / 2
        corners = np.array([[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]])
        t = math.radians(self.rotation)
        rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
        return corners @ rot.T + [cx, cy]

    def bounds(self) -> tuple[float, float, float, float]:
        a = self.polygon()
        return (a[:, 0].min(), a[:, 1].min(), a[:, 0].max(), a[:, 1].max())

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        if self.rotation % 360 == 0:
            return (x >= self.x - _EPS) & (x <= self.x + self.width + _EPS) & (
                y >= self.y - _EPS
            ) & (y <= self.y + self.height + _EPS)
        return _points_in_polygon(x, y, self.polygon())

    def mask(self, shape: tuple[int, int], resolution: float) -> np.ndarray:
        """Boolean ``(H, W)`` mask of the cells whose centre is inside."""
        X, Y = centre_grid(shape, resolution)
        return self.contains(X, Y)

    def centre(self) -> tuple[float, float]:
        return (self.x + self.width / 2, self.y + self.height / 2)


@dataclass(frozen=True)
class Raster:
    """An obstacle layer given cell by cell, as read from a map or an image.

    ``rows`` holds one string per grid row (row 0 first), ``'@'`` for a blocked
    cell and ``'.'`` for a free one, at the arena's resolution.
    """

    rows: tuple[str, ...]
    kind: ClassVar[str] = "raster"

    def __post_init__(self) -> None:
        rows = tuple(self.rows)
        object.__setattr__(self, "rows", rows)
        if not rows or len({len(r) for r in rows}) != 1 or not rows[0]:
            raise InputError("rows must be non-empty strings of equal length", field="rows")
        bad = set("".join(rows)) - {"@", "."}
        if bad:
            raise InputError(f"rows may hold only '@' and '.', found {sorted(bad)}", field="rows")

    @classmethod
    def from_mask(cls, blocked: np.ndarray) -> "Raster":
        """The raster of a boolean ``(H, W)`` array, True where blocked."""
        b = np.asarray(blocked, dtype=bool)
        table = np.array([ord("."), ord("@")], dtype=np.uint8)
        return cls(tuple(table[row.astype(np.uint8)].tobytes().decode() for row in b))

    def to_mask(self) -> np.ndarray:
        return np.frombuffer("".join(self.rows).encode(), dtype=np.uint8).reshape(len(self.rows), -1) == ord("@")

    def mask(self, shape: tuple[int, int], resolution: float) -> np.ndarray:
        m = self.to_mask()
        if m.shape != tuple(shape):
            raise InputError(f"raster is {m.shape[1]} x {m.shape[0]} cells, the grid {shape[1]} x {shape[0]}", field="rows")
        return m

    def bounds(self) -> tuple[float, float, float, float]:
        return (0.0, 0.0, 0.0, 0.0)


Shape = Union[Circle, Rectangle, Triangle, Polygon, Raster]
SHAPE_KINDS: dict[str, type] = {c.kind: c for c in (Circle, Rectangle, Triangle, Polygon, Raster)}
ZONE_KINDS = ("circle", "rectangle")


def shape_to_dict(shape: Shape) -> dict:
    """A JSON-ready dict with a ``type`` key naming the shape kind."""
    d = asdict(shape)
    if "vertices" in d:
        d["vertices"] = [list(v) for v in d["vertices"]]
    if "rows" in d:
        d["rows"] = list(d["rows"])
    return {"type": shape.kind, **d}


def shape_from_dict(d: dict) -> Shape:
    """Inverse of :func:`shape_to_dict`."""
    d = dict(d)
    kind = d.pop("type", None)
    cls = SHAPE_KINDS.get(kind)
    if cls is None:
        raise InputError(f"unknown shape type {kind!r}; allowed: {', '.join(SHAPE_KINDS)}", field="type")
    if "vertices" in d:
        d["vertices"] = tuple(tuple(v) for v in d["vertices"])
    if "rows" in d:
        d["rows"] = tuple(d["rows"])
    return cls(**d)


# --------------------------------------------------------------------------- 3D solids

AXES = ("x", "y", "z")


def _centres(shape, resolution, lo, hi):
    """Index slices of the voxels whose centres may lie in ``[lo, hi]`` (units), and their centres."""
    zs, ys, xs = shape
    sl, cs = [], []
    for axis, n in zip(range(3), (xs, ys, zs)):
        a = max(int(math.floor(lo[axis] * resolution - 0.5)), 0)
        b = min(int(math.ceil(hi[axis] * resolution + 0.5)), n)
        sl.append(slice(a, max(a, b)))
        cs.append((np.arange(a, max(a, b)) + 0.5) / resolution)
    x = cs[0][None, None, :]
    y = cs[1][None, :, None]
    z = cs[2][:, None, None]
    return (sl[2], sl[1], sl[0]), x, y, z


class Shape3D:
    """Common behaviour: :meth:`bounds` (units) and :meth:`mask`."""

    kind = ""

    def bounds(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        raise NotImplementedError

    def contains(self, x, y, z):
        raise NotImplementedError

    def mask(self, shape: tuple[int, int, int], resolution: float) -> np.ndarray:
        out = np.zeros(shape, dtype=bool)
        lo, hi = self.bounds()
        sl, x, y, z = _centres(shape, resolution, lo, hi)
        if all(s.stop > s.start for s in sl):
            out[sl] = np.broadcast_to(self.contains(x, y, z), out[sl].shape)
        return out

    def centre(self) -> tuple[float, float, float]:
        lo, hi = self.bounds()
        return tuple((a + b) / 2 for a, b in zip(lo, hi))

    def to_dict(self) -> dict:
        return {"type": self.kind, **asdict(self)}


@dataclass(frozen=True)
class Sphere(Shape3D):
    """A ball of ``radius`` around ``(cx, cy, cz)``, units."""

    cx: float
    cy: float
    cz: float
    radius: float
    kind = "sphere"

    def bounds(self):
        r = self.radius
        return (self.cx - r, self.cy - r, self.cz - r), (self.cx + r, self.cy + r, self.cz + r)

    def contains(self, x, y, z):
        return (x - self.cx) ** 2 + (y - self.cy) ** 2 + (z - self.cz) ** 2 <= self.radius**2

    def centre(self):
        return (self.cx, self.cy, self.cz)


@dataclass(frozen=True)
class Box(Shape3D):
    """A box with corner ``(x, y, z)`` and sides ``width`` (x), ``height`` (y), ``depth`` (z), units;
    ``rotation`` degrees about the z axis through the box's centre (0: axis-aligned)."""

    x: float
    y: float
    z: float
    width: float
    height: float
    depth: float
    rotation: float = 0.0
    kind = "box"

    def bounds(self):
        cx, cy = self.x + self.width / 2, self.y + self.height / 2
        t = math.radians(self.rotation)
        hw = (abs(math.cos(t)) * self.width + abs(math.sin(t)) * self.height) / 2
        hh = (abs(math.sin(t)) * self.width + abs(math.cos(t)) * self.height) / 2
        return (cx - hw, cy - hh, self.z), (cx + hw, cy + hh, self.z + self.depth)

    def contains(self, x, y, z):
        cx, cy = self.x + self.width / 2, self.y + self.height / 2
        t = math.radians(self.rotation)
        u = (x - cx) * math.cos(t) + (y - cy) * math.sin(t)
        v = -(x - cx) * math.sin(t) + (y - cy) * math.cos(t)
        return ((np.abs(u) <= self.width / 2) & (np.abs(v) <= self.height / 2)
                & (z >= self.z) & (z <= self.z + self.depth))


def _axial(axis: str, x, y, z):
    """``(along, across1, across2)`` of points for an ``axis`` of x, y or z."""
    return {"x": (x, y, z), "y": (y, x, z), "z": (z, x, y)}[axis]


@dataclass(frozen=True)
class Cylinder(Shape3D):
    """A cylinder along ``axis`` (x, y or z) of ``radius`` and ``length``, centred on ``(cx, cy, cz)``, units."""

    cx: float
    cy: float
    cz: float
    radius: float
    length: float
    axis: str = "z"
    kind = "cylinder"

    def bounds(self):
        ext = [self.radius] * 3
        ext[AXES.index(self.axis)] = self.length / 2
        c = (self.cx, self.cy, self.cz)
        return tuple(a - e for a, e in zip(c, ext)), tuple(a + e for a, e in zip(c, ext))

    def contains(self, x, y, z):
        a, b, c = _axial(self.axis, x, y, z)
        a0, b0, c0 = _axial(self.axis, self.cx, self.cy, self.cz)
        return (np.abs(a - a0) <= self.length / 2) & ((b - b0) ** 2 + (c - c0) ** 2 <= self.radius**2)


@dataclass(frozen=True)
class Cone(Shape3D):
    """A cone whose base of ``radius`` is centred on ``(cx, cy, cz)`` and whose apex lies ``height``
    along ``axis`` (negative: the other way), units."""

    cx: float
    cy: float
    cz: float
    radius: float
    height: float
    axis: str = "z"
    kind = "cone"

    def bounds(self):
        i = AXES.index(self.axis)
        c = [self.cx, self.cy, self.cz]
        lo = [v - self.radius for v in c]
        hi = [v + self.radius for v in c]
        lo[i], hi[i] = min(c[i], c[i] + self.height), max(c[i], c[i] + self.height)
        return tuple(lo), tuple(hi)

    def contains(self, x, y, z):
        a, b, c = _axial(self.axis, x, y, z)
        a0, b0, c0 = _axial(self.axis, self.cx, self.cy, self.cz)
        t = (a - a0) / self.height
        r = self.radius * (1 - t)
        return (t >= 0) & (t <= 1) & ((b - b0) ** 2 + (c - c0) ** 2 <= r * r)


@dataclass(frozen=True)
class Tetrahedron(Shape3D):
    """The tetrahedron of four ``vertices`` ``((x, y, z), ...)``, units (not all in one plane)."""

    vertices: tuple[tuple[float, float, float], ...]
    kind = "tetrahedron"

    def __post_init__(self):
        v = np.asarray(self.vertices, dtype=float)
        if v.shape != (4, 3):
            raise InputError(f"needs four vertices, each three numbers x, y, z; got {v.shape[0]}", field="vertices")
        if abs(np.linalg.det(v[1:] - v[0])) < 1e-12:
            raise InputError("the four vertices lie in one plane", field="vertices")
        object.__setattr__(self, "vertices", tuple(tuple(float(c) for c in p) for p in v))

    def bounds(self):
        v = np.asarray(self.vertices)
        return tuple(v.min(axis=0)), tuple(v.max(axis=0))

    def contains(self, x, y, z):
        v = np.asarray(self.vertices)
        inside = np.ones(np.broadcast(x, y, z).shape, dtype=bool)
        for k in range(4):  # on the same side of each face as the opposite vertex
            a, b, c = (v[j] for j in range(4) if j != k)
            n = np.cross(b - a, c - a)
            ref = np.dot(v[k] - a, n)
            side = (x - a[0]) * n[0] + (y - a[1]) * n[1] + (z - a[2]) * n[2]
            inside &= side * np.sign(ref) >= -1e-12
        return inside

    def to_dict(self) -> dict:
        return {"type": self.kind, "vertices": [list(p) for p in self.vertices]}


@dataclass(frozen=True)
class Voxels(Shape3D):
    """Voxels ``cells`` ``((x, y, z), ...)`` of the arena's grid, blocked as they are (a map read
    into an arena file); a cell covers ``[x, x + 1) / r`` on each axis."""

    cells: tuple[tuple[int, int, int], ...]
    kind = "voxels"

    def bounds(self):
        c = np.asarray(self.cells, dtype=float).reshape(-1, 3)
        if not len(c):
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        return tuple(c.min(axis=0)), tuple(c.max(axis=0) + 1)  # in cells: see mask

    def mask(self, shape, resolution):
        out = np.zeros(shape, dtype=bool)
        c = np.asarray(self.cells, dtype=np.int64).reshape(-1, 3)
        zs, ys, xs = shape
        ok = (c >= 0).all(axis=1) & (c[:, 0] < xs) & (c[:, 1] < ys) & (c[:, 2] < zs)
        out[c[ok, 2], c[ok, 1], c[ok, 0]] = True
        return out

    @classmethod
    def from_mask(cls, blocked: np.ndarray) -> Voxels:
        z, y, x = np.nonzero(blocked)
        return cls(tuple((int(a), int(b), int(c)) for a, b, c in zip(x, y, z)))

    def to_dict(self) -> dict:
        return {"type": self.kind, "cells": [list(p) for p in self.cells]}


SHAPE3D_KINDS = {c.kind: c for c in (Sphere, Box, Cylinder, Cone, Tetrahedron, Voxels)}
ZONE3D_KINDS = ("box", "sphere")


def shape3d_from_dict(d: dict) -> Shape3D:
    """A shape from its arena-file form (validated by the 3D schema of :mod:`swarmpath.world.arena_file`)."""
    d = dict(d)
    kind = d.pop("type")
    cls = SHAPE3D_KINDS.get(kind)
    if cls is None:
        raise InputError(f"unknown shape type {kind!r}; allowed: {', '.join(SHAPE3D_KINDS)}", field="type")
    if kind == "tetrahedron":
        return Tetrahedron(tuple(tuple(p) for p in d["vertices"]))
    if kind == "voxels":
        return Voxels(tuple(tuple(int(v) for v in p) for p in d["cells"]))
    return cls(**d)
