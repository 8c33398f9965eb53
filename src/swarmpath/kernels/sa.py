"""Steps of simulated annealing over one path, compiled (see :mod:`swarmpath.planners.sa`).

:func:`anneal` makes ``steps`` moves at one temperature ``T`` (cells): a
neighbour of the current path is a segment re-routed
(:func:`~swarmpath.kernels.path_moves.reroute`), accepted by the Metropolis
rule (Metropolis et al. 1953; Kirkpatrick, Gelatt & Vecchi 1983): always when
it is no longer, else with probability ``exp(-delta / T)``, ``delta`` the
increase of the octile length up to the goal
(:func:`~swarmpath.kernels.path_moves.goal_length`). The shortest path seen is kept.
:func:`probe` measures the increases of random neighbours, from which the
planner sets the initial temperature. Compiled as one call a temperature so
that a move costs no Python. A volume's path (flat padded cells,
:mod:`swarmpath.kernels.flat_path_moves`) takes the same loops: the operators are those
of the scratch's dimension (:mod:`swarmpath.kernels.path_ops`). numba's cache keys a kernel on
its own file only: after editing those modules, clear this folder's ``__pycache__``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .path_moves import uniform
from .path_ops import goal_length, reroute

#: Lengths closer than this (cells) are equal: sums of 1 and sqrt 2 in another order differ by rounding.
SAME = 1e-9


@njit(cache=True, nogil=True)
def probe(scr, rs, path, count, window, log_spans, margin, margin_per_step, noise, tidy_window, tries):
    """float64 ``(count,)``: the length change of ``count`` neighbours of ``path``, none accepted."""
    base = goal_length(scr, path)
    out = np.empty(count, dtype=np.float64)
    for i in range(count):
        moved = reroute(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries)
        out[i] = goal_length(scr, moved) - base
    return out


@njit(cache=True, nogil=True)
def anneal(scr, rs, current, best, temperature, steps, window, log_spans, margin, margin_per_step, noise, tidy_window,
           tries):
    """``steps`` Metropolis moves at ``temperature`` from ``current``.

    Returns
    -------
    current, best : int64 ``(k, 2)`` (a volume's: flat voxels)
        The path the chain ends on and the shortest seen (``best`` as given unless beaten).
    accepted : int
        Moves accepted that changed the length (by more than :data:`SAME`).
    """
    cur_len = goal_length(scr, current)
    best_len = goal_length(scr, best)
    accepted = 0
    for _ in range(steps):
        cand = reroute(scr, rs, current, window, log_spans, margin, margin_per_step, noise, tidy_window, tries)
        cand_len = goal_length(scr, cand)
        delta = cand_len - cur_len
        if delta <= SAME or (temperature > 0.0 and uniform(rs) < math.exp(-delta / temperature)):
            if abs(delta) > SAME:
                accepted += 1
            current = cand
            cur_len = cand_len
            if cur_len < best_len - 1e-9:
                best = current
                best_len = cur_len
    return current, best, accepted
