"""Tours and pheromone of the ant colony, compiled: a walk's end, its tidying, the iteration's update.

When an ant's walk ends (:func:`settle`, after the step that led there) a tour
is counted (:func:`end_tour`): its loops are cut and it is pulled taut over
free cells (:func:`tidy_path`: :func:`swarmpath.kernels.paths.shortcut_kernel` in 2D,
:func:`swarmpath.kernels.flat_path_moves.shortcut` in 3D),
kept when it is the best of the iteration or of the run, and (Ant System,
elitist AS) its pheromone is noted. Every ``per_iter`` tours,
:func:`end_iteration` evaporates and lays pheromone by the rule of the
scalars' ``variant`` (see :mod:`swarmpath.planners.aco`). Only the tour that
ends, or the iteration, is read: these kernels run once a tour, so they may
take the whole :class:`~.aco_state.Colony`.

numba's cache keys a kernel on its own file only: after editing :mod:`.paths`,
:mod:`.flat_path_moves` or :mod:`.aco_state`, clear this folder's ``__pycache__``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .aco_state import (
    ARRIVED,
    AVG_CHOICES,
    DONE_ITERS,
    ELITIST,
    EMPTY,
    GAVE_UP,
    MMAS,
    TIDY_PASSES,
    TO_GOAL,
    TO_START,
    cell_xyz,
    path_length,
)
from .paths import shortcut_kernel
from .flat_path_moves import shortcut as flat_shortcut


@njit(cache=True, nogil=True)
def new_walk(c, i, heading, counted):
    """Ant ``i`` starts a walk from its cell towards ``heading``, with an empty tabu list."""
    c.trip[i] += 1
    c.heading[i] = heading
    c.counted[i] = counted
    c.tsteps[i] = 0
    c.waited[i] = 0
    c.want[i] = EMPTY
    c.stack[i, 0] = c.pos[i]
    c.depth[i] = 1
    c.mark[i, c.pos[i]] = c.trip[i]


@njit(cache=True, nogil=True)
def walk_path(c, i, reverse):
    """Ant ``i``'s walk as flat cells ``(k,)`` int64 (reversed when ``reverse``)."""
    k = c.depth[i]
    out = np.empty(k, dtype=np.int64)
    for t in range(k):
        out[t] = c.stack[i, k - 1 - t] if reverse else c.stack[i, t]
    return out


@njit(cache=True, nogil=True)
def cut_loops(path, seen, token):
    """``path`` (flat cells) without loops (a cell met again drops what lay between), using
    ``seen`` (int64, a cell each) as scratch: a cell's index in the output, offset by ``token``
    (larger than any value ``seen`` held before)."""
    k = path.shape[0]
    out = np.empty(k, dtype=np.int64)
    n = 0
    for t in range(k):
        f = path[t]
        back = seen[f] - token
        if back >= 0 and back < n and out[back] == f:
            n = back + 1
            continue
        seen[f] = token + n
        out[n] = f
        n += 1
    return out[:n]


@njit(cache=True, nogil=True)
def pull_taut(c, p, window):
    """``p`` (flat cells) pulled taut over free cells looking ``window`` cells ahead: the 2D
    string pulling over ``(x, y)`` cells, or the voxel one over the flat cells themselves."""
    sv = c.scalars[0]
    if sv.dims == 3:
        return flat_shortcut(c.scr, p, window, TIDY_PASSES)
    sy = sv.stride_y
    k = p.shape[0]
    xy = np.empty((k, 2), dtype=np.int64)
    for t in range(k):
        x, y, _ = cell_xyz(sy, sv.stride_z, p[t])
        xy[t, 0] = x
        xy[t, 1] = y
    xy = shortcut_kernel(xy, c.free, sy, window, TIDY_PASSES)
    out = np.empty(xy.shape[0], dtype=np.int64)
    for t in range(xy.shape[0]):
        out[t] = (xy[t, 1] + 1) * sy + xy[t, 0] + 1
    return out


@njit(cache=True, nogil=True)
def tidy_path(c, path, window):
    """A tour without its loops (a walk that squeezed past other ants may cross itself), pulled
    taut over free cells looking ``window`` cells ahead (0: not pulled), its loops cut again."""
    sv = c.scalars[0]
    token = sv.seen_token
    sv.seen_token = token + path.shape[0] + 1  # above every entry this call writes
    p = cut_loops(path, c.seen, token)
    if window <= 0 or p.shape[0] < 3:
        return p
    p = pull_taut(c, p, window)
    token = sv.seen_token
    sv.seen_token = token + p.shape[0] + 1
    return cut_loops(p, c.seen, token)


@njit(cache=True, nogil=True)
def lay(c, grid, path, k, amount):
    """Lay ``amount`` once on each of the first ``k`` cells of ``path`` in ``grid`` (a cell met twice
    gets it once)."""
    sv = c.scalars[0]
    token = sv.seen_token
    sv.seen_token = token + 1
    seen = c.seen
    for t in range(k):
        f = path[t]
        if seen[f] != token:
            seen[f] = token
            grid[f] += amount


@njit(cache=True, nogil=True)
def end_tour(c, i, reached):
    """Ant ``i``'s tour ends (``reached``: at its target): count it, tidy it, keep it if best."""
    sv = c.scalars[0]
    sv.evals += 1
    if reached:
        sv.found += 1
        path = tidy_path(c, walk_path(c, i, c.heading[i] == TO_START), sv.window)
        k = path.shape[0]
        length = path_length(sv.stride_y, sv.stride_z, path, k)
        if sv.variant != MMAS:
            lay(c, c.dtau, path, k, sv.q / max(length, 1e-9))
        if length < sv.ibest_len:
            sv.ibest_len = length
            sv.ibest_n = k
            c.ibest[:k] = path
        if length < sv.best_len - 1e-9:
            if sv.best_window > sv.window:
                path = tidy_path(c, path, sv.best_window)
                k = path.shape[0]
                length = path_length(sv.stride_y, sv.stride_z, path, k)
            sv.best_len = length
            sv.best_n = k
            c.best[:k] = path
    if sv.evals % sv.per_iter == 0:
        end_iteration(c)


@njit(cache=True, nogil=True)
def end_iteration(c):
    """Evaporate and lay the iteration's pheromone (the rule of ``variant``), log the best length."""
    sv = c.scalars[0]
    p = c.tau.shape[0]
    if sv.found > 0:
        rho = sv.rho
        if sv.variant == MMAS:
            sv.tau_max = sv.q / (rho * sv.best_len)
            # Stützle and Hoos (2000), eq. 11: p_best of building the best tour again at convergence
            pdec = sv.p_best ** (1.0 / max(sv.best_n - 1, 1))
            sv.tau_min = min(sv.tau_max * (1.0 - pdec) / ((AVG_CHOICES - 1.0) * pdec), sv.tau_max)
            if not sv.seeded and sv.trail_start:  # the first best tour at tau_max, all else at tau_min
                c.tau[:] = sv.tau_min
                lay(c, c.tau, c.best, sv.best_n, sv.tau_max - sv.tau_min)
            else:
                if not sv.seeded:  # Stützle and Hoos: every trail at tau_max, then evaporation
                    c.tau[:] = sv.tau_max
                use_best = sv.ibest_n == 0 or (sv.best_every > 0 and (sv.iters + 1) % sv.best_every == 0)
                for f in range(p):
                    c.tau[f] *= 1.0 - rho
                if use_best:
                    lay(c, c.tau, c.best, sv.best_n, sv.q / sv.best_len)
                else:
                    lay(c, c.tau, c.ibest, sv.ibest_n, sv.q / sv.ibest_len)
                for f in range(p):
                    c.tau[f] = min(max(c.tau[f], sv.tau_min), sv.tau_max)
        else:
            if not sv.seeded:  # Dorigo and Stützle (2004): tau0 = m / (rho C) for AS
                c.tau[:] = sv.per_iter * sv.q / (rho * sv.best_len)
            if sv.variant == ELITIST:
                lay(c, c.dtau, c.best, sv.best_n, sv.elite * sv.q / sv.best_len)
            floor = 1e-12 * sv.q / sv.best_len
            for f in range(p):
                t = (1.0 - rho) * c.tau[f] + c.dtau[f]
                c.tau[f] = max(floor, t)
                c.dtau[f] = 0.0
        sv.seeded = True
        if sv.alpha == 1.0:
            c.taua[:] = c.tau
        elif sv.alpha == 2.0:
            for f in range(p):
                c.taua[f] = c.tau[f] * c.tau[f]
        else:
            for f in range(p):
                c.taua[f] = c.tau[f] ** sv.alpha
        if sv.iters < c.history.shape[0]:
            c.history[sv.iters] = sv.best_len
    else:
        c.dtau[:] = 0.0
    sv.ibest_len = np.inf
    sv.ibest_n = 0
    sv.iters += 1
    if sv.iters >= sv.iter_budget:
        sv.status = DONE_ITERS


# --- an ant's step -------------------------------------------------------------------------------


@njit(cache=True, nogil=True)
def settle(c, i, ev):
    """What follows an event of ant ``i``: a tour ends (counted, tidied), a new walk begins."""
    heading = c.heading[i]
    counted = c.counted[i]
    if ev == ARRIVED:
        if counted:
            end_tour(c, i, True)
        new_walk(c, i, TO_START if heading == TO_GOAL else TO_GOAL, True)
    elif ev == GAVE_UP:  # go on towards the same end with an empty tabu list; not a tour any more
        if counted:
            end_tour(c, i, False)
        new_walk(c, i, heading, False)
    else:  # EXHAUSTED: begin the walk again
        if counted:
            end_tour(c, i, False)
        new_walk(c, i, heading, counted)
