"""The obstacle matrix: layer values, vicinity depth, zone checks and the minimum gap."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.errors import InputError
from swarmpath.world.arena import ArenaBuilder
from swarmpath.world.grid import MatrixValues, build_grid, vicinity_mask


def arena(**kw):
    return (ArenaBuilder(12, 8, **kw).rectangle(5, 3, 2, 2)
            .start_rect(0, 0, 3, 3).goal_rect(10, 6, 2, 2).build())


def test_layer_values():
    v = MatrixValues(obstacle=-50, vicinity=-5, start=2, goal=99, vicinity_depth=1)
    g = build_grid(arena(), v)
    m = g.matrix
    assert (m[3:5, 5:7] == -50).all()                 # the obstacle
    assert (m[2:6, 4:8][g.vicinity[2:6, 4:8]] == -5).all()
    assert g.vicinity.sum() == 16 - 4                  # one ring of 12 cells around a 2x2 block
    assert (m[0:3, 0:3] == 2).all()                    # start zone
    assert (m[6:8, 10:12] == 99).all()                 # goal zone
    assert m[0, 11] == 0                               # free
    assert g.goal_cell in {(10, 6), (11, 6), (10, 7), (11, 7)}


@pytest.mark.parametrize("r", [0, 1, 2, 3])
def test_vicinity_depth_is_chebyshev(r):
    b = np.zeros((15, 15), bool)
    b[7, 7] = True
    v = vicinity_mask(b, r)
    assert v.sum() == (2 * r + 1) ** 2 - 1
    ys, xs = np.nonzero(v)
    assert np.maximum(abs(xs - 7), abs(ys - 7)).max(initial=0) == r


def test_vicinity_is_passable_obstacles_are_not():
    g = build_grid(arena(), MatrixValues(vicinity_depth=2))
    assert not (g.vicinity & g.blocked).any()
    assert g.blocked.sum() == 4


def test_bad_values():
    with pytest.raises(InputError, match="obstacle < vicinity"):
        MatrixValues(obstacle=1, vicinity=-1)
    with pytest.raises(InputError) as e:
        MatrixValues(vicinity_depth=-1)
    assert e.value.field == "vicinity_depth"


def test_sensor_range_is_the_deprecated_name_of_the_vicinity_depth():
    with pytest.warns(DeprecationWarning, match="vicinity_depth"):
        v = MatrixValues(sensor_range=3)
    assert v.vicinity_depth == 3
    with pytest.warns(DeprecationWarning), pytest.raises(InputError) as e:
        MatrixValues(sensor_range=99)
    assert e.value.field == "vicinity_depth"


def test_goal_zone_over_obstacle():
    a = ArenaBuilder(12, 8).rectangle(9, 5, 3, 3).start_rect(0, 0, 3, 3).goal_rect(10, 6, 2, 2).build()
    with pytest.raises(InputError, match="overlaps an obstacle") as e:
        build_grid(a)
    assert e.value.field == "goal"


def test_superimposed_shapes_are_one_obstacle():
    # overlapping shapes are one irregular obstacle: no min_gap complaint
    a = (ArenaBuilder(20, 20, min_gap=3).circle(10, 10, 3).rectangle(10, 9, 6, 2)
         .start_rect(0, 0, 3, 3).goal_rect(17, 17, 2, 2).build())
    assert build_grid(a).blocked.sum() > 0


def test_min_gap_measured_in_units():
    # two 2x2 blocks with 3 free cells between them
    b = ArenaBuilder(20, 10, min_gap=3).rectangle(4, 4, 2, 2).rectangle(9, 4, 2, 2)
    ok = b.start_rect(0, 0, 2, 2).goal_rect(18, 8, 2, 2).build()
    assert build_grid(ok) is not None
    with pytest.raises(InputError, match="3 units apart"):
        build_grid(ok.with_changes(min_gap=3.5))
    assert build_grid(ok.with_changes(min_gap=0)) is not None


@given(st.lists(st.integers(1, 40), min_size=2, max_size=3), st.integers(0, 70), st.integers(0, 2**32 - 1),
       st.floats(0.0, 0.3))
def test_the_vicinity_is_scipys_box_maximum_filter_in_any_dimension(shape, depth, seed, density):
    from scipy import ndimage

    blocked = np.random.default_rng(seed).random(shape) < density
    if depth == 0 or not blocked.any():
        expected = np.zeros(blocked.shape, bool)
    else:
        expected = ndimage.maximum_filter(blocked.astype(np.uint8), size=2 * depth + 1, mode="constant").astype(bool)
        expected &= ~blocked
    assert np.array_equal(vicinity_mask(blocked, depth), expected)
