"""Shapes of a 3D arena: sphere, box (optional rotation about z), cylinder, cone, tetrahedron, voxels.

Each shape is a small frozen value in arena units and rasterises with
:meth:`mask`: a voxel ``(x, y, z)`` is covered when its centre
``((x + 0.5) / r, (y + 0.5) / r, (z + 0.5) / r)`` lies in the shape (``r`` voxels per
unit), the rule of the 2D shapes. Masks are bool ``(Z, Y, X)``. Shapes may overlap:
superimposed shapes make one irregular obstacle. :func:`shape3d_from_dict` and
:meth:`to_dict` are the arena file's form of each.

>>> int(Sphere(2, 2, 2, 1).mask((4, 4, 4), 1.0).sum())
8
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import InputError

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
    """A shape from its arena-file form (validated by :mod:`swarmpath.world.arena3d`'s schema)."""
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
