"""The bucket-queue grid search against scipy's general Dijkstra (the oracle)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.cells import MOVES, SQRT2, octile_length
from swarmpath.kernels import grids as kgrids
from swarmpath.kernels import search as ksearch
from swarmpath.path import is_valid_path, retrace
from swarmpath.search.geodesic import (
    geodesic_ball,
    geodesic_ball_cells,
    geodesic_distance,
    shortest_path,
)
from swarmpath.search.oracle import scipy_geodesic_distance, scipy_shortest_path


@st.composite
def grids(draw, max_side=16):
    w, h = draw(st.integers(1, max_side)), draw(st.integers(1, max_side))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    blocked = rng.random((h, w)) < draw(st.floats(0.0, 0.5))
    cell = lambda: (int(rng.integers(w)), int(rng.integers(h)))  # noqa: E731
    return blocked, cell(), cell(), rng


def same_distances(a, b):
    assert a.shape == b.shape
    assert np.array_equal(np.isinf(a), np.isinf(b))
    f = np.isfinite(b)
    assert np.allclose(a[f], b[f], rtol=0, atol=1e-9)


@given(grids())
def test_distances_are_scipys(g):
    blocked, source, _, _ = g
    same_distances(geodesic_distance(blocked, source), scipy_geodesic_distance(blocked, source))


@given(grids(), st.sampled_from([0.25, 1.0, 3.0, 40.0]), st.floats(0.0, 0.6))
def test_distances_with_vicinity_costs_are_scipys(g, cost, density):
    # 40 per vicinity end is past the bucket queue's range: the heap takes over
    blocked, source, _, rng = g
    vicinity = rng.random(blocked.shape) < density
    same_distances(geodesic_distance(blocked, source, vicinity=vicinity, vicinity_cost=cost),
                   scipy_geodesic_distance(blocked, source, vicinity=vicinity, vicinity_cost=cost))


@given(grids(max_side=8), st.sampled_from([13.5, 13.6, 1e19, 1e300]))
def test_huge_vicinity_costs_take_the_heap(g, cost):
    # at the bucket/heap boundary, and costs whose bucket count overflows int64
    blocked, source, _, rng = g
    vicinity = rng.random(blocked.shape) < 0.3
    a = geodesic_distance(blocked, source, vicinity=vicinity, vicinity_cost=cost)
    b = scipy_geodesic_distance(blocked, source, vicinity=vicinity, vicinity_cost=cost)
    assert np.array_equal(np.isinf(a), np.isinf(b))
    assert np.allclose(a[np.isfinite(b)], b[np.isfinite(b)], rtol=1e-12, atol=1e-9)


@given(grids(), st.booleans())
def test_shortest_paths_are_optimal_and_legal(g, restrict):
    blocked, a, b, rng = g
    passable = ~blocked & (rng.random(blocked.shape) < 0.85) if restrict else ~blocked
    corners = ~blocked if restrict else None
    got = shortest_path(passable, a, b, corners=corners)
    want = scipy_shortest_path(passable, a, b, corners=corners)
    assert (got is None) == (want is None)
    if got is None:
        return
    assert got.dtype == np.int64 and tuple(got[0]) == a and tuple(got[-1]) == b
    assert passable[got[:, 1], got[:, 0]].all()
    assert is_valid_path(got, blocked)
    assert octile_length(got) == pytest.approx(octile_length(want), abs=1e-9)


@given(grids(), st.integers(1, 80))
def test_ball_is_exact_on_the_nearest_cells(g, count):
    blocked, source, _, _ = g
    full = geodesic_distance(blocked, source)
    ball = geodesic_ball(blocked, source, count)
    f = np.isfinite(ball)
    assert np.array_equal(ball[f], full[f])
    reach = np.sort(full[np.isfinite(full)])
    assert f.sum() >= min(count, len(reach))
    if f.any() and f.sum() < len(reach):
        # every cell nearer than the farthest one searched was searched
        assert (np.isfinite(ball) | (full > ball[f].max() - 1e-12)).all()


@given(grids(), st.integers(1, 80))
def test_ball_cells_are_the_balls_finite_cells(g, count):
    blocked, source, _, _ = g
    ball = geodesic_ball(blocked, source, count)
    xs, ys, d = geodesic_ball_cells(blocked, source, count)
    ey, ex = np.nonzero(np.isfinite(ball))
    assert np.array_equal(xs, ex) and np.array_equal(ys, ey)  # both in row-major order
    assert np.array_equal(d, ball[ey, ex])


def test_equal_lengths_are_equal_floats():
    # counted moves, rounded once: the two mirror halves of a symmetric grid agree exactly
    blocked = np.zeros((41, 41), bool)
    blocked[10:31, 20] = True
    blocked[20, 5:36] = True
    blocked[20, 20] = False
    d = geodesic_distance(blocked, (20, 2))
    assert np.array_equal(d, d[:, ::-1])
    assert d[2, 25] == 5.0 and d[3, 21] == SQRT2 and d[4, 23] == 1.0 + 2.0 * SQRT2  # 1 straight, 2 diagonal


def test_blocked_source_and_doctest_value():
    b = np.zeros((3, 3), bool)
    b[1, 1] = True
    assert np.isinf(geodesic_distance(b, (1, 1))).all()
    assert geodesic_distance(b, (0, 0))[2, 2] == 4.0
    with pytest.raises(IndexError):
        geodesic_distance(b, (3, 0))


def test_bucket_overflow_is_reported_and_retried():
    passable = np.ones((60, 60), bool)
    dist = ksearch.search_grid(passable)
    diag = np.empty(dist.shape, dtype=np.int32)
    cor = kgrids.padded(passable).reshape(-1)
    assert ksearch.octile_search(dist, cor, 62, 62 * 30 + 30, -1, 0, diag, 16) == -1
    d, k, _ = ksearch.run_octile_search(passable, 62 * 30 + 30)
    out = ksearch.octile_distances(d, k, (60, 60))
    same_distances(out, scipy_geodesic_distance(~passable, (29, 29)))


def test_retrace_on_a_big_map_stays_local():
    # a short retrace on a 2000 x 2000 map searches only near the path
    visited = np.zeros((2000, 2000), bool)
    visited[1000, 100:200] = True
    path = retrace(visited, (100, 1000), (199, 1000), np.zeros((2000, 2000), bool))
    assert len(path) == 100 and octile_length(path) == 99


@st.composite
def walks(draw):
    """A random grid and a random legal walk on it (loops and detours included)."""
    from swarmpath.world.grid import MatrixValues  # noqa: F401  (the package loaded)

    w, h = draw(st.integers(3, 18)), draw(st.integers(3, 18))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    blocked = rng.random((h, w)) < draw(st.floats(0, 0.3))
    free = np.argwhere(~blocked)
    if len(free) == 0:
        blocked[0, 0] = False
        free = np.array([[0, 0]])
    y, x = free[rng.integers(len(free))]
    walk = [(int(x), int(y))]
    for _ in range(draw(st.integers(0, 80))):
        x, y = walk[-1]
        options = [(x + dx, y + dy) for dx, dy in MOVES[1:]
                   if 0 <= x + dx < w and 0 <= y + dy < h and not blocked[y + dy, x + dx]
                   and not blocked[y, x + dx] and not blocked[y + dy, x]]
        if not options:
            break
        walk.append(options[rng.integers(len(options))])
    return blocked, np.array(walk, dtype=np.int64)


@given(walks())
def test_tidy_keeps_the_ends_never_lengthens_and_stays_legal(case):
    from swarmpath.path import remove_loops, tidy

    blocked, walk = case
    assert is_valid_path(walk, blocked)
    plain = remove_loops(walk, blocked.shape)
    assert len({tuple(c) for c in plain.tolist()}) == len(plain)  # no cell twice
    assert is_valid_path(plain, blocked) and octile_length(plain) <= octile_length(walk) + 1e-9
    out = tidy(walk, blocked)
    assert is_valid_path(out, blocked)
    assert tuple(out[0]) == tuple(walk[0]) and tuple(out[-1]) == tuple(walk[-1])
    assert octile_length(out) <= octile_length(plain) + 1e-9
    # never shorter than the shortest path: it only shortcuts
    best = geodesic_distance(blocked, tuple(walk[0]))[walk[-1][1], walk[-1][0]]
    assert octile_length(out) >= best - 1e-9


def test_shortcut_pulls_a_detour_around_a_wall_taut():
    from swarmpath.path import tidy

    blocked = np.zeros((9, 12), bool)
    blocked[2:9, 5] = True  # a wall open at the top
    # a wasteful path: up to the top row far to the left, across, down
    path = [(1, 7)] + [(1, y) for y in range(6, -1, -1)] + [(x, 0) for x in range(2, 11)] + \
           [(10, y) for y in range(1, 8)]
    out = tidy(np.array(path), blocked)
    best = geodesic_distance(blocked, (1, 7))[7, 10]
    assert is_valid_path(out, blocked) and octile_length(out) == pytest.approx(best)
