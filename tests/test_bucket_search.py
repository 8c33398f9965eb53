"""The bucket Dijkstra of any dimension: in 3D against scipy's (26 neighbours), in 2D against the grid's
octile search (8 neighbours); its paths, its threads, its move tables; the legal move bits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmpath.cells import octile_length as voxel_path_length
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.cells import MOVES3, SQRT3, move_table
from swarmpath.search.geodesic import voxel_distance, voxel_path
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.kernels.grids import legal_move_bits
from swarmpath.swarm.motion import legal_move_bits_reference as legal_move_bits3


def _world(seed, shape, density):
    rng = np.random.default_rng(seed)
    b = rng.random(shape) < density
    b[0, 0, 0] = False
    return b


def test_move_table():
    m, c = move_table(3)
    assert len({tuple(r) for r in m.tolist()}) == 27 and m[0].tolist() == [0, 0, 0]
    assert sorted(np.round(c, 6).tolist()).count(1.0) == 6
    assert sorted(np.round(c, 6).tolist()).count(round(SQRT3, 6)) == 8


def test_open_cube_distances():
    d = voxel_distance(np.zeros((4, 4, 4), bool), (0, 0, 0))
    assert d[3, 3, 3] == 3 * SQRT3
    assert math.isclose(d[0, 1, 3], 2 + math.sqrt(2))
    assert d[0, 0, 3] == 3.0


def test_no_corner_cutting():
    b = np.zeros((2, 2, 2), bool)
    b[0, 0, 1] = True  # (x=1, y=0, z=0)
    d = voxel_distance(b, (0, 0, 0))
    # the face diagonal to (1, 1, 0) spans (1, 0, 0): blocked; two straight moves instead
    assert d[0, 1, 1] == 2.0
    # the space diagonal to (1, 1, 1) spans it too
    assert math.isclose(d[1, 1, 1], 1 + math.sqrt(2))


@given(st.integers(0, 2**31), st.floats(0.0, 0.45))
def test_kernel_equals_scipy(seed, density):
    b = _world(seed, (5, 6, 7), density)
    d = voxel_distance(b, (0, 0, 0))
    o = voxel_distance_oracle(b, (0, 0, 0))
    assert np.array_equal(np.isfinite(d), np.isfinite(o))
    f = np.isfinite(d)
    assert np.allclose(d[f], o[f], rtol=0, atol=1e-9)


@given(st.integers(0, 2**31), st.floats(0.0, 0.4))
def test_paths_are_shortest_and_legal(seed, density):
    b = _world(seed, (6, 5, 7), density)
    d = voxel_distance(b, (0, 0, 0))
    reach = np.argwhere(np.isfinite(d))
    z, y, x = reach[np.random.default_rng(seed).integers(len(reach))]
    p = voxel_path(b, (0, 0, 0), (x, y, z))
    assert p[0].tolist() == [0, 0, 0] and p[-1].tolist() == [x, y, z]
    assert math.isclose(voxel_path_length(p), d[z, y, x], abs_tol=1e-9)
    bits = legal_move_bits3(b)
    index = {tuple(m): k for k, m in enumerate(MOVES3.tolist())}
    for a, c in zip(p[:-1], p[1:]):
        m = index[tuple((c - a).tolist())]
        assert bits[a[2], a[1], a[0]] >> m & 1


def test_unreachable():
    b = np.zeros((3, 3, 3), bool)
    b[:, 1, :] = True  # a wall across y
    assert np.isinf(voxel_distance(b, (0, 0, 0))[0, 2, 0])
    assert voxel_path(b, (0, 0, 0), (0, 2, 0)) is None


def test_legal_bits_golden():
    b = np.zeros((1, 1, 2), bool)
    bits = legal_move_bits3(b)
    east = [k for k, m in enumerate(MOVES3.tolist()) if m == [1, 0, 0]][0]
    assert bits[0, 0, 0] == (1 | 1 << east)


@given(st.integers(0, 2**31), st.floats(0.0, 0.4))
def test_depth_one_volume_is_the_2d_grid(seed, density):
    """A 2D grid is a volume one voxel deep: the 26-neighbour search gives the 8-neighbour distances."""
    from swarmpath.search.geodesic import geodesic_distance

    rng = np.random.default_rng(seed)
    b = rng.random((9, 11)) < density
    b[0, 0] = False
    d2 = geodesic_distance(b, (0, 0))
    d3 = voxel_distance(b[None], (0, 0, 0))[0]
    assert np.array_equal(np.isfinite(d2), np.isfinite(d3))
    f = np.isfinite(d2)
    assert np.allclose(d2[f], d3[f], rtol=0, atol=1e-9)


@given(st.integers(0, 2**31), st.floats(0.0, 0.45), st.integers(2, 3), st.sampled_from([1, 3, 256]))
def test_team_search_equals_one_thread_and_scipy(seed, density, nt, chunk):
    """The threads' whole-volume search (issue 15's speed) gives the one-thread distances
    bit for bit, whatever the number of threads and the voxels they take at a time (1 and
    3 interleave the threads within every bucket), and scipy's within rounding."""
    import swarmpath.search.geodesic as sv
    from swarmpath.kernels.bucket_search import compact

    b = _world(seed, (6, 7, 9), density)
    src = (int(seed % 9), int(seed // 9 % 7), int(seed // 63 % 6))
    if b[src[2], src[1], src[0]]:
        return
    one = compact(sv._search(b, src)[2], b.shape[::-1])  # the one-thread kernel, bucket_search.search
    assert np.array_equal(voxel_distance(b, src, threads=1), one)
    sv.compile_team_search()
    team = sv._team_search(b, src, nt, chunk)
    assert team is not None
    out = compact(team, b.shape[::-1])
    assert out.shape == b.shape and out.flags.c_contiguous
    assert np.array_equal(out, one)
    o = voxel_distance_oracle(b, src)
    f = np.isfinite(o)
    assert np.array_equal(np.isfinite(out), f) and np.allclose(out[f], o[f], rtol=0, atol=1e-9)


def test_team_search_on_the_families(monkeypatch):
    """Through :func:`voxel_distance` with the team switched on at any size: the four
    generated families at 40^3 give the one-thread distances exactly."""
    import swarmpath.search.geodesic as sv
    from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels

    monkeypatch.setattr(sv, "PARALLEL_VOXELS", 1)
    for k, fam in enumerate(VOXEL_FAMILIES):
        b, _, g = generate_voxels(fam, 40, np.random.default_rng(k))
        assert np.array_equal(voxel_distance(b, g, threads=2), voxel_distance(b, g, threads=1))


def test_team_search_full_lists_fall_back(monkeypatch):
    """A thread whose bucket list runs full says so; :func:`voxel_distance` then searches on one thread."""
    import swarmpath.search.geodesic as sv

    b = np.zeros((12, 12, 12), bool)
    monkeypatch.setattr(sv, "_capacity", lambda dims: 8)
    sv.compile_team_search()
    assert sv._team_search(b, (0, 0, 0), 2) is None
    monkeypatch.setattr(sv, "PARALLEL_VOXELS", 1)
    assert np.allclose(voxel_distance(b, (0, 0, 0), threads=2), voxel_distance_oracle(b, (0, 0, 0)), rtol=0, atol=1e-9)


@pytest.mark.parametrize("dims", [(5, 6), (5, 6, 7)])
def test_box_moves_are_the_boxes(dims):
    """The threads' legality masks name, for every move, exactly the cells of the move table's
    box (the target included): the same cells, as neighbours of the start."""
    from swarmpath.kernels.bucket_search import box_moves, move_offsets

    offset, _, box, box_len = move_offsets(dims)
    need = box_moves(len(dims))
    assert len(need) == len(offset) == 3 ** len(dims)
    for m in range(len(offset)):
        named = {int(offset[j]) for j in range(len(offset)) if need[m] >> j & 1}
        assert named == {int(v) for v in box[m, : box_len[m]]}


# --------------------------------------------------------------------------- the same kernel on a 2D grid


def _grid(seed, shape, density):
    rng = np.random.default_rng(seed)
    b = rng.random(shape) < density
    src = (int(rng.integers(shape[1])), int(rng.integers(shape[0])))
    b[src[1], src[0]] = False
    return b, src


@given(st.integers(0, 2**31), st.floats(0.0, 0.45), st.integers(1, 12), st.integers(1, 12))
def test_2d_distances_are_the_grids_geodesic_distances(seed, density, h, w):
    """On a grid the bucket search (8 moves from the 2D move table, the 2D box rule) gives the
    grid's geodesic distances (the octile search of kernels/search.py), on one thread and on
    two, and its walk back is a legal path of that length."""
    import swarmpath.search.geodesic as sv
    from swarmpath.kernels.bucket_search import SETTLED, compact, walk_back
    from swarmpath.search.geodesic import geodesic_distance, padded_cells

    b, src = _grid(seed, (h, w), density)
    want = geodesic_distance(b, src)
    dims, state, dist, table, s, _, cor = sv._search(b, src)
    got = compact(dist.copy(), dims)
    assert got.shape == b.shape
    assert np.array_equal(np.isfinite(got), np.isfinite(want))
    f = np.isfinite(want)
    assert np.allclose(got[f], want[f], rtol=0, atol=1e-9)
    sv.compile_team_search()
    for nt in (1, 2):
        team = sv._team_search(b, src, nt, 3)
        assert team is not None and np.array_equal(compact(team, dims), compact(dist.copy(), dims))
    bits = legal_move_bits(b)
    index = {tuple(m): k for k, m in enumerate(move_table(2)[0].tolist())}
    for y, x in np.argwhere(f)[:: max(1, int(f.sum()) // 5)]:
        t = sv.padded_index((x, y), dims)
        assert state[t] == SETTLED
        path = padded_cells(walk_back(dist, cor, state, *table, s, t), dims)
        assert path[0].tolist() == list(src) and path[-1].tolist() == [x, y]
        assert math.isclose(voxel_path_length(path), want[y, x], abs_tol=1e-9)
        for a, c in zip(path[:-1], path[1:]):
            assert bits[a[1], a[0]] >> index[tuple((c - a).tolist())] & 1


def test_2d_move_table_offsets_golden():
    """The 2D table's flat steps and boxes on a padded 4 x 3 grid (padded width 6)."""
    from swarmpath.kernels.bucket_search import move_offsets

    offset, cost, box, box_len = move_offsets((4, 3))
    assert offset.tolist() == [0, -6, -5, 1, 7, 6, 5, -1, -7]  # stay, then clockwise from north
    assert np.allclose(cost, [0, 1, math.sqrt(2), 1, math.sqrt(2), 1, math.sqrt(2), 1, math.sqrt(2)])
    assert box_len.tolist() == [0, 1, 3, 1, 3, 1, 3, 1, 3]
    assert box[4, :3].tolist() == [1, 6, 7]  # south-east: east, south, then the target


@pytest.mark.parametrize("shape", [(3, 4), (2, 3, 4)])
def test_padded_index_round_trip(shape):
    from swarmpath.search.geodesic import padded_cells, padded_index

    dims = shape[::-1]
    cells = np.argwhere(np.ones(shape, bool))[:, ::-1]
    flat = np.array([padded_index(c, dims) for c in cells])
    assert len(set(flat.tolist())) == len(cells)
    assert np.array_equal(padded_cells(flat, dims), cells)
