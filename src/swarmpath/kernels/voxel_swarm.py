"""One compiled step of the swarm in a voxel world: :func:`swarmpath.swarm.voxel.step3`, bit for bit.

Written once with the 3D move table (:data:`swarmpath.cells.MOVES3`): the 2D kernels
of :mod:`swarmpath.kernels.swarm_step` unroll the 8 moves and pack 2D blocks, which
does not carry over. The world is one named structure, :class:`VoxelWorld`; voxels
are tested on a padded volume (flat index ``((z + 1) * (Y + 2) + y + 1) * (X + 2) + x + 1``)
so that the border is a wall and needs no bounds test. A move is legal when every
voxel of its box is free (:func:`swarmpath.kernels.voxel_search.move_offsets`); two
moves meet when their doubled midpoints ``p + q`` coincide. A move that meets
``p -> q`` starts in the box ``p`` and ``q`` span (its midpoint is that of ``p -> q``,
so each of its coordinates is within 1/2 of it), so the test reads the at most 7
other voxels of the box: which robot left each this step (``left``, stamped with the
step's ``clock``), and where it went. It replaced a scan of every move made in the
step, which made a step quadratic in the swarm (3 000 robots: 39 ms a step).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..cells import MOVE_COST3, MOVES3
from .voxel_search import move_offsets

#: The world as the kernel reads it. ``free`` and ``occ`` (robot index or -1) are flat
#: padded volumes; ``power`` and ``dist`` are ``(Z, Y, X)``; ``guided`` says whether the
#: leader follows ``dist``; ``moves`` .. ``box_len`` the move table of :func:`move_offsets`;
#: ``left`` (flat padded, int64) ``clock << 32 | robot`` of the robot that left a voxel at step
#: ``clock`` (``clock``, int64 (1,), counts the steps).
VoxelWorld = namedtuple("VoxelWorld", "power free occ dist guided moves cost offset box box_len goal left clock")


def make_world(power: np.ndarray, blocked: np.ndarray, goal_cell, distance: np.ndarray | None) -> VoxelWorld:
    """The :class:`VoxelWorld` of a power ``(Z, Y, X)``, a blocked volume and an optional guide."""
    zs, ys, xs = blocked.shape
    free = np.zeros((zs + 2, ys + 2, xs + 2), dtype=np.uint8)
    free[1:-1, 1:-1, 1:-1] = ~np.asarray(blocked, dtype=bool)
    occ = np.full(free.size, -1, dtype=np.int32)
    offset, _, box, box_len = move_offsets((xs, ys, zs))
    # writeable copies where needed: a read-only array would be another type to compile for
    dist = np.require(distance, np.float64, ["C", "W"]) if distance is not None else np.zeros((1, 1, 1))
    return VoxelWorld(np.require(power, np.float64, ["C", "W"]), free.reshape(-1), occ, dist,
                      distance is not None, np.ascontiguousarray(MOVES3), np.ascontiguousarray(MOVE_COST3),
                      offset, box, box_len, np.asarray(goal_cell, dtype=np.int64),
                      np.full(free.size, -1, dtype=np.int64), np.zeros(1, dtype=np.int64))


@njit(cache=True, nogil=True)
def _flat(world, x, y, z):
    zs, ys, xs = world.power.shape
    return ((z + 1) * (ys + 2) + y + 1) * (xs + 2) + x + 1


@njit(cache=True, nogil=True)
def _legal(world, f, m):
    for j in range(world.box_len[m]):
        if world.free[f + world.box[m, j]] == 0:
            return False
    return True


@njit(cache=True, nogil=True)
def place(world, pos):
    """Mark robots ``pos`` ``(n, 3)`` in ``world.occ`` (after clearing it)."""
    world.occ[:] = -1
    for i in range(pos.shape[0]):
        world.occ[_flat(world, pos[i, 0], pos[i, 1], pos[i, 2])] = i


@njit(cache=True, nogil=True)
def _met(world, f, m, sx, sy, sz, pos, new):
    """Whether a move made before in this step has the doubled midpoint ``(sx, sy, sz)`` of the
    move ``m`` from flat voxel ``f``: one that left a voxel of ``m``'s box (module notes)."""
    stamp = world.clock[0]
    for j in range(world.box_len[m]):
        rec = world.left[f + world.box[m, j]]
        if rec >= 0 and (rec >> 32) == stamp:
            i = rec & 0xFFFFFFFF
            if (pos[i, 0] + new[i, 0] == sx and pos[i, 1] + new[i, 1] == sy
                    and pos[i, 2] + new[i, 2] == sz):
                return True
    return False


@njit(cache=True, nogil=True, inline="always")
def _record_left(world, f, i):
    world.left[f] = (world.clock[0] << 32) | i


@njit(cache=True, nogil=True)
def leader_index(world, pos, p):
    n = pos.shape[0]
    best = p[0]
    for i in range(1, n):
        best = max(best, p[i])
    lead = -1
    dmin = 0
    for i in range(n):
        if p[i] == best:
            d = 0
            for a in range(3):
                e = pos[i, a] - world.goal[a]
                d += e * e
            if lead < 0 or d < dmin:
                lead, dmin = i, d
    return lead


@njit(cache=True, nogil=True)
def step(world, pos, vel, pbest, pbest_power, inertia, c1, c2, v_max, rounds, u, r, new, new_vel):
    """One step; writes ``new`` and ``new_vel`` ``(n, 3)``, updates ``pbest``/``pbest_power`` in
    place and ``world.occ`` to the new positions; returns the leader of the step."""
    n = pos.shape[0]
    nm = world.moves.shape[0]
    p = np.empty(n)
    for i in range(n):
        p[i] = world.power[pos[i, 2], pos[i, 1], pos[i, 0]]
        if p[i] > pbest_power[i]:
            pbest_power[i] = p[i]
            for a in range(3):
                pbest[i, a] = pos[i, a]
    lead = leader_index(world, pos, p)
    new[:, :] = pos
    world.clock[0] += 1

    # the leader
    x, y, z = pos[lead, 0], pos[lead, 1], pos[lead, 2]
    f = _flat(world, x, y, z)
    own = p[lead]
    best = 0
    pow_max = 0.0
    cost_min = np.inf
    ok = np.empty(nm, dtype=np.int64)
    nok = 0
    for m in range(1, nm):
        if not _legal(world, f, m) or world.occ[f + world.offset[m]] >= 0:
            continue
        ok[nok] = m
        nok += 1
        tx, ty, tz = x + world.moves[m, 0], y + world.moves[m, 1], z + world.moves[m, 2]
        pt = world.power[tz, ty, tx]
        if world.guided:
            if pt > own:
                c = world.cost[m] + world.dist[tz, ty, tx]
                if c < cost_min:
                    cost_min, pow_max, best = c, pt, m
        elif pt > pow_max:
            pow_max, best = pt, m
    if not (best != 0 and pow_max > own):
        if nok > 0:
            best = ok[min(int(u * nok), nok - 1)]
        else:
            best = 0
    if best != 0:
        world.occ[f] = -1
        world.occ[f + world.offset[best]] = lead
        _record_left(world, f, lead)
        for a in range(3):
            new[lead, a] = pos[lead, a] + world.moves[best, a]

    # with a guide no follower overtakes the leader (swarm.voxel, step 5)
    cap = np.inf
    if world.guided:
        cap = world.power[new[lead, 2], new[lead, 1], new[lead, 0]]

    # velocities
    for i in range(n):
        for a in range(3):
            new_vel[i, a] = (inertia * vel[i, a] + c1 * r[0, i, a] * float(pbest[i, a] - pos[i, a])
                             + c2 * r[1, i, a] * float(new[lead, a] - pos[i, a]))
        speed = np.sqrt(new_vel[i, 0] * new_vel[i, 0] + new_vel[i, 1] * new_vel[i, 1]
                        + new_vel[i, 2] * new_vel[i, 2])
        if speed > v_max:
            fct = v_max / speed
            for a in range(3):
                new_vel[i, a] = new_vel[i, a] * fct
    for a in range(3):
        new_vel[lead, a] = float(new[lead, a] - pos[lead, a])

    # followers in rounds
    active = np.empty(n, dtype=np.int64)
    na = 0
    for i in range(n):
        if i != lead:
            active[na] = i
            na += 1
    waiting = np.empty(n, dtype=np.int64)
    for _ in range(rounds):
        moved_any = False
        nw = 0
        for q in range(na):
            i = active[q]
            x, y, z = pos[i, 0], pos[i, 1], pos[i, 2]
            f = _flat(world, x, y, z)
            wx, wy, wz = x + new_vel[i, 0], y + new_vel[i, 1], z + new_vel[i, 2]
            best_s = np.inf
            best_m = -1
            held_s = np.inf
            for m in range(nm):
                if m != 0 and not _legal(world, f, m):
                    continue
                tx, ty, tz = x + world.moves[m, 0], y + world.moves[m, 1], z + world.moves[m, 2]
                if m != 0 and world.power[tz, ty, tx] > cap:
                    continue
                dx, dy, dz = tx - wx, ty - wy, tz - wz
                s = dx * dx + dy * dy + dz * dz
                if m != 0 and (world.occ[f + world.offset[m]] >= 0 or _met(world, f, m, x + tx, y + ty, z + tz, pos,
                                                                            new)):
                    held_s = min(held_s, s)
                    continue
                if s < best_s:
                    best_s, best_m = s, m
            if best_m == 0:
                if held_s < best_s:
                    waiting[nw] = i
                    nw += 1
                continue
            world.occ[f] = -1
            world.occ[f + world.offset[best_m]] = i
            _record_left(world, f, i)
            for a in range(3):
                new[i, a] = pos[i, a] + world.moves[best_m, a]
            moved_any = True
        for q in range(nw):
            active[q] = waiting[q]
        na = nw
        if not moved_any or na == 0:
            break
    return lead
