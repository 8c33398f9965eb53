"""The path operators on flat padded cells, in 2D and 3D: every operator maps legal paths (free
cells, one move of the move table a step, every cell of its box free) between two cells to legal
paths between them, without loops; pulling taut never lengthens; the octile distance is the
distance of the empty grid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from swarmpath.cells import move_table, octile_distance, octile_length
from swarmpath.kernels import flat_path_moves as kf
from swarmpath.kernels.grids import legal_move_bits
from swarmpath.planners.path_moves import Stream
from swarmpath.search.geodesic import geodesic_distance, padded_cells, padded_index

SHAPES = {2: (7, 9), 3: (5, 6, 7)}


def _legal(blocked: np.ndarray, cells: np.ndarray) -> bool:
    """Whether ``cells`` ``(k, dims)`` are free and each step is a legal move (no corner cut)."""
    dims = blocked.ndim
    bits = legal_move_bits(blocked)
    index = {tuple(m): k for k, m in enumerate(move_table(dims)[0].tolist())}
    if blocked[tuple(cells[:, ::-1].T)].any():
        return False
    for a, b in zip(cells[:-1], cells[1:]):
        m = index.get(tuple((b - a).tolist()))
        if not m or not int(bits[tuple(a[::-1])]) >> m & 1:
            return False
    return True


def _task(seed: int, dims: int, density: float):
    """A random world of ``dims`` axes, its scratch (region: the cells connected to the start) and
    the flat start and goal (opposite corners), or None when they are not connected."""
    shape = SHAPES[dims]
    b = np.random.default_rng(seed).random(shape) < density
    start, goal = (0,) * dims, tuple(s - 1 for s in shape[::-1])
    b[start[::-1]] = b[goal[::-1]] = False
    labels, _ = ndimage.label(~b)
    if labels[start[::-1]] != labels[goal[::-1]]:
        return None
    scr = kf.make_scratch(b, labels == labels[start[::-1]])
    return b, scr, padded_index(start, shape[::-1]), padded_index(goal, shape[::-1]), start, goal


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([2, 3]), st.integers(0, 2**31), st.floats(0.0, 0.35), st.integers(0, 3))
def test_operators_keep_paths_legal(dims, seed, density, which):
    made = _task(seed, dims, density)
    if made is None:
        return
    b, scr, s, g, start, goal = made
    with Stream(np.random.default_rng(seed)) as rs:
        a = kf.construct(scr, rs, s, g, 1.0, 0.5, 0.5, 16)
        c = kf.construct(scr, rs, s, g, 1.0, 0.5, 0.5, 16)
        if which == 0:
            out = kf.reroute(scr, rs, a, 16, False, 2, 0.0, 1.0, 8, 16)
        elif which == 1:
            out = kf.reroute(scr, rs, a, 16, True, 1, 0.5, 1.0, 4, 16)
        elif which == 2:
            out = kf.crossover(scr, rs, a, c, 8)
        else:
            raw = kf.greedy_route(scr, rs, s, g, np.zeros(dims, np.int64), scr.size - 1, 2.0)
            out = kf.shortcut(scr, raw, 8, 4)
            assert kf.path_length(scr, out) <= kf.path_length(scr, raw) + 1e-9
    best = geodesic_distance(b, start)[goal[::-1]]
    for p in (a, c, out):
        cells = padded_cells(p, b.shape[::-1])
        assert cells.shape[1] == dims
        assert tuple(cells[0]) == start and tuple(cells[-1]) == goal
        assert len(set(p.tolist())) == len(p)  # no loops
        assert _legal(b, cells) and kf.legal_path(scr, p)
        assert math.isclose(kf.path_length(scr, p), octile_length(cells), abs_tol=1e-9)
        assert kf.path_length(scr, p) >= best - 1e-9


@pytest.mark.parametrize("dims", [2, 3])
def test_legal_path_rejects_cut_corners_and_jumps(dims):
    shape = SHAPES[dims]
    b = np.zeros(shape, dtype=bool)
    b[(0,) * (dims - 1) + (1,)] = True  # the cell x = 1 beside the origin
    scr = kf.make_scratch(b)
    f = lambda *c: padded_index(c, shape[::-1])  # noqa: E731
    o = (0,) * dims
    diag = (1, 1) + (0,) * (dims - 2)
    assert kf.legal_path(scr, np.array([f(*o), f(*((0, 1) + o[2:]))]))
    assert not kf.legal_path(scr, np.array([f(*o), f(*diag)]))  # its box holds the blocked cell
    assert not kf.legal_path(scr, np.array([f(*o), f(*((0, 2) + o[2:]))]))  # two cells at once
    assert not kf.legal_path(scr, np.array([f(*o), f(*o)]))  # staying is no move


@given(st.sampled_from([2, 3]), st.lists(st.integers(0, 6), min_size=3, max_size=3))
def test_octile_is_the_empty_grids_distance(dims, c):
    shape = SHAPES[dims]
    cell = tuple(min(v, s - 1) for v, s in zip(c, shape[::-1]))
    empty = np.zeros(shape, dtype=bool)
    want = geodesic_distance(empty, (0,) * dims)[cell[::-1]]
    got = kf.octile(np.array(cell[:dims], dtype=np.int64))
    assert math.isclose(got, want, abs_tol=1e-9)
    if dims == 2:
        assert math.isclose(got, float(octile_distance(np.zeros(2), np.array(cell))), abs_tol=1e-12)
