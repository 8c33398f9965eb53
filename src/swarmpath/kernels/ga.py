"""One generation of the genetic algorithm over paths, compiled (see :mod:`swarmpath.planners.ga`).

The population is a :class:`numba.typed.List` of valid paths (int64 ``(k, 2)``
cells, loops cut) from the start to the goal, with their octile lengths up to
the goal (:func:`~swarmpath.kernels.path_moves.goal_length`: the fitness,
smaller is better). :func:`next_generation` keeps the ``elites`` shortest, then
fills the population with children: a parent by tournament selection, with
probability ``crossover_rate`` crossed at a shared cell with a second one
(:func:`~swarmpath.kernels.path_moves.crossover`), with probability
``mutation_rate`` re-routed on a segment
(:func:`~swarmpath.kernels.path_moves.reroute`). Compiled as one call a
generation so that a generation costs no Python per child. A volume's
population (flat voxels, :mod:`swarmpath.kernels.flat_path_moves`) takes the
same loops: the operators are those of the scratch's dimension
(:mod:`swarmpath.kernels.path_ops`).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.typed import List

from .path_moves import below, construct, uniform
from .path_ops import crossover, goal_length, reroute


@njit(cache=True, nogil=True)
def first_generation(scr, rs, size, count, sx, sy, gx, gy, noise, waypoint_rate, spread, tries):
    """The first ``count`` (>= 1) of the ``size`` paths from ``s`` to ``g`` of the first generation, by
    :func:`~swarmpath.kernels.path_moves.construct`, and the lengths array ``(size,)`` (the first
    ``count`` set); the first path is made without a waypoint. :func:`more_paths` makes the rest.
    No lengths when no route exists."""
    pop = List()
    lengths = np.empty(size, dtype=np.float64)
    path = construct(scr, rs, sx, sy, gx, gy, noise, 0.0, spread, tries)
    pop.append(path)
    if path.shape[0] == 0:  # the list keeps its type; no lengths say no route
        return pop, lengths[:0].copy()
    lengths[0] = goal_length(scr, path)
    if not more_paths(scr, rs, pop, lengths, 1, min(count, size), sx, sy, gx, gy, noise, waypoint_rate, spread,
                      tries):
        return pop, lengths[:0].copy()
    return pop, lengths


@njit(cache=True, nogil=True)
def more_paths(scr, rs, pop, lengths, lo, hi, sx, sy, gx, gy, noise, waypoint_rate, spread, tries):
    """Paths ``lo`` to ``hi - 1`` (``lo >= 1``) of the first generation appended to ``pop``, their
    lengths into ``lengths[lo:hi]``; False when no route exists. Made in pieces, the paths are the
    ones :func:`first_generation` makes in one call."""
    for i in range(lo, hi):
        path = construct(scr, rs, sx, sy, gx, gy, noise, waypoint_rate, spread, tries)
        pop.append(path)
        if path.shape[0] == 0:
            return False
        lengths[i] = goal_length(scr, path)
    return True


@njit(cache=True, nogil=True)
def tournament(rs, lengths, size):
    """The index of the shortest of ``size`` individuals drawn uniformly with replacement
    (Goldberg & Deb 1991); the first drawn wins a tie."""
    best = below(rs, lengths.shape[0])
    for _ in range(size - 1):
        c = below(rs, lengths.shape[0])
        if lengths[c] < lengths[best]:
            best = c
    return best


@njit(cache=True, nogil=True)
def next_generation(scr, rs, pop, lengths, elites, count, tsize, crossover_rate, mutation_rate, window, log_spans,
                    margin, margin_per_step, noise, tidy_window, tries):
    """The next population begun: the elites and ``count`` children, the lengths array, and the
    number of children evaluated (see the module docstring); :func:`more_children` adds the rest.

    Parameters
    ----------
    scr : Scratch
    rs : uint64 array ``(4,)`` or np.random.Generator
    pop : typed List of int64 ``(k, 2)``
        The population (every path from the start to the goal, loops cut).
    lengths : float64 ``(P,)``
        Their lengths up to the goal (:func:`~swarmpath.kernels.path_moves.goal_length`), cells.
    elites : int
        The shortest ones copied unchanged (ties: the earlier first).
    count : int
        Children made in this call (at most the ``P - elites`` there are).
    tsize : int
        Tournament size.
    crossover_rate, mutation_rate : float
        Probabilities, per child, of a crossover and of a mutation.
    window, margin, noise, tidy_window, tries
        Of :func:`~swarmpath.kernels.path_moves.reroute`.
    """
    size = len(pop)
    order = np.argsort(lengths, kind="mergesort")
    new = List()
    new_len = np.empty(size, dtype=np.float64)
    keep = min(elites, size)
    for e in range(keep):
        new.append(pop[order[e]])
        new_len[e] = lengths[order[e]]
    hi = min(size, keep + count)
    for n in range(keep, hi):
        child = _child(scr, rs, pop, lengths, tsize, crossover_rate, mutation_rate, window, log_spans, margin,
                       margin_per_step, noise, tidy_window, tries)
        new.append(child)
        new_len[n] = goal_length(scr, child)
    return new, new_len, hi - keep


@njit(cache=True, nogil=True)
def more_children(scr, rs, pop, lengths, new, new_len, count, tsize, crossover_rate, mutation_rate, window,
                  log_spans, margin, margin_per_step, noise, tidy_window, tries):
    """Up to ``count`` more children of ``pop`` appended to ``new`` (begun by :func:`next_generation`),
    their lengths into ``new_len``; returns the children made. Made in pieces, the generation is the
    one a single call makes."""
    lo = len(new)
    hi = min(len(pop), lo + count)
    for n in range(lo, hi):
        child = _child(scr, rs, pop, lengths, tsize, crossover_rate, mutation_rate, window, log_spans, margin,
                       margin_per_step, noise, tidy_window, tries)
        new.append(child)
        new_len[n] = goal_length(scr, child)
    return hi - lo


@njit(cache=True, nogil=True)
def _child(scr, rs, pop, lengths, tsize, crossover_rate, mutation_rate, window, log_spans, margin, margin_per_step,
           noise, tidy_window, tries):
    """One child: a parent by tournament, maybe crossed with a second, maybe re-routed."""
    a = tournament(rs, lengths, tsize)
    child = pop[a]
    if uniform(rs) < crossover_rate:
        b = tournament(rs, lengths, tsize)
        if b != a:
            child = crossover(scr, rs, pop[a], pop[b], tidy_window)
    if uniform(rs) < mutation_rate:
        child = reroute(scr, rs, child, window, log_spans, margin, margin_per_step, noise, tidy_window, tries)
    return child
