"""The geodesic power of a voxel world in one compiled pass: ``P0 / (1 + g)**2``, the goal and
obstacle values, 0 where the goal cannot be reached.

The numpy form (:func:`swarmpath.fields.geodesic.geodesic_field_reference`) makes about seven
passes over the volume for its temporaries; on 256^3 (134 MB a float array) that is a large
share of the field's time, so this kernel does it in one, and a test holds the two equal.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def geodesic_power3_planes(z0, z1, dist, goal, blocked, source_power, goal_value, obstacle_value, out):
    """:func:`geodesic_power3` for the planes ``z0 .. z1 - 1`` (threads share the pass by planes)."""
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
def geodesic_power3(dist, goal, blocked, source_power, goal_value, obstacle_value, out):
    """Fill ``out`` ``(Z, Y, X)`` with the geodesic power of distances ``dist`` (voxels)."""
    geodesic_power3_planes(0, dist.shape[0], dist, goal, blocked, source_power, goal_value, obstacle_value, out)
    return out


@njit(cache=True, nogil=True)
def touch_planes(z0, z1, out):
    """Write 0 to the planes ``z0 .. z1 - 1`` of ``out`` ``(Z, Y, X)``: its pages touched, by the
    threads that share the pass (:func:`swarmpath.kernels.rows.by_rows`)."""
    zs, ys, xs = out.shape
    for z in range(z0, z1):
        for y in range(ys):
            for x in range(xs):
                out[z, y, x] = 0.0

