"""The power fields in one compiled pass each (the same floats as the numpy formulas of
:mod:`swarmpath.fields`, bit for bit, and a test says so).

*Volumes.* The geodesic power of a voxel world, plane by plane:

The geodesic power of a voxel world in one compiled pass: ``P0 / (1 + g)**2``, the goal and
obstacle values, 0 where the goal cannot be reached.

The numpy form (:func:`swarmpath.fields.geodesic.geodesic_field_reference`) makes about seven
passes over the volume for its temporaries; on 256^3 (134 MB a float array) that is a large
share of the field's time, so this kernel does it in one, and a test holds the two equal.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .rows import by_rows


@njit(cache=True, nogil=True)
def _ring_rows(y0, y1, matrix, gx, gy, spacing, table, out):
    # the power of ring k, p0 / (k spacing)**2, is table[k] (the same floats), and
    # d / 1.0 is d: a square root and a floor per free cell (branch-free measured slower)
    w = matrix.shape[1]
    top = table.shape[0] - 1
    unit = spacing == 1.0
    for y in range(y0, y1):
        dy = (float(y) - gy) ** 2
        for x in range(w):
            m = matrix[y, x]
            if m == 0:
                d = math.sqrt(dy + (float(x) - gx) ** 2)
                k = math.floor(d) if unit else math.floor(d / spacing)
                out[y, x] = m + table[min(k, top)]
            else:
                out[y, x] = m


@njit(cache=True)
def _ring_table(kmax, p0, spacing):
    """``table[k]``: the ring power of :func:`swarmpath.field.ring_power` for ring ``k``
    (``p0`` for ring 0, else ``p0 / (k * spacing)**2``), ``k <= kmax``."""
    table = np.empty(kmax + 1, dtype=np.float64)
    table[0] = p0
    for k in range(1, kmax + 1):
        r = k * spacing
        table[k] = p0 / (r * r)
    return table


def ring_field(matrix: np.ndarray, goal_cell: tuple[int, int], source_power: float, spacing: float) -> np.ndarray:
    """The ``ring`` power matrix ``(H, W)`` of :func:`swarmpath.field.ring_field` in one pass.

    ``matrix`` is the obstacle matrix, ``goal_cell`` ``(x, y)``, ``spacing`` in cells.
    """
    matrix = np.ascontiguousarray(matrix, dtype=np.float64)
    h, w = matrix.shape
    gx, gy = float(goal_cell[0]), float(goal_cell[1])
    far = math.sqrt(max(gx, w - 1 - gx) ** 2 + max(gy, h - 1 - gy) ** 2)
    table = _ring_table(int(far / float(spacing)) + 2, float(source_power), float(spacing))
    out = np.empty((h, w), dtype=np.float64)
    by_rows(_ring_rows, h, h * w, matrix, gx, gy, float(spacing), table, out)
    return out


@njit(cache=True, nogil=True)
def _geodesic_rows(y0, y1, dist, goal, blocked, p0, goal_value, obstacle_value, out):
    w = dist.shape[1]
    for y in range(y0, y1):
        for x in range(w):
            if blocked[y, x]:
                out[y, x] = obstacle_value
            elif goal[y, x]:
                out[y, x] = goal_value
            else:
                g = dist[y, x]
                if math.isfinite(g):
                    out[y, x] = p0 / (1.0 + g) ** 2
                else:
                    out[y, x] = 0.0


def geodesic_field(dist: np.ndarray, goal: np.ndarray, blocked: np.ndarray, source_power: float,
                   goal_value: float, obstacle_value: float) -> np.ndarray:
    """The ``geodesic`` power matrix ``(H, W)`` of :func:`swarmpath.field.geodesic_field` from
    the distances ``dist`` (cells) in one pass: ``P0 / (1 + g)**2``, 0 where unreachable,
    ``goal_value`` on ``goal`` cells, ``obstacle_value`` on ``blocked`` cells."""
    h, w = dist.shape
    out = np.empty((h, w), dtype=np.float64)
    by_rows(_geodesic_rows, h, h * w, np.ascontiguousarray(dist, dtype=np.float64),
            np.ascontiguousarray(goal, dtype=bool), np.ascontiguousarray(blocked, dtype=bool),
            float(source_power), float(goal_value), float(obstacle_value), out)
    return out


# --------------------------------------------------------------------------- volumes


@njit(cache=True, nogil=True)
def geodesic_power3_planes(z0, z1, dist, goal, blocked, source_power, goal_value, obstacle_value, out):
    """Fill the planes ``z0 .. z1 - 1`` of ``out`` ``(Z, Y, X)`` with the geodesic power of the
    distances ``dist`` (threads share the pass by planes)."""
    zs, ys, xs = dist.shape
    for z in range(z0, z1):
        for y in range(ys):
            for x in range(xs):
                if blocked[z, y, x]:
                    out[z, y, x] = obstacle_value
                elif goal[z, y, x]:
                    out[z, y, x] = goal_value
                else:
                    g = dist[z, y, x]
                    if np.isfinite(g):
                        q = 1.0 + g
                        out[z, y, x] = source_power / (q * q)
                    else:
                        out[z, y, x] = 0.0


@njit(cache=True, nogil=True)
def touch_planes(z0, z1, out):
    """Write 0 to the planes ``z0 .. z1 - 1`` of ``out`` ``(Z, Y, X)``: its pages touched, by the
    threads that share the pass (:func:`swarmpath.kernels.rows.by_rows`)."""
    zs, ys, xs = out.shape
    for z in range(z0, z1):
        for y in range(ys):
            for x in range(xs):
                out[z, y, x] = 0.0
