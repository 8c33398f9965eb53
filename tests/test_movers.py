"""Moving obstacles: specs, tracks, one step of the movers, the motion rules with movers, arena files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.cells import MOVES
from swarmpath.errors import InputError
from swarmpath.swarm.motion import check_transition, check_transition_with_movers
from swarmpath.world.arena import ArenaBuilder
from swarmpath.world.arena_file import (
    arena_to_dict,
    load_arena,
    parse_arena_text,
    save_arena,
)
from swarmpath.world.movers import (
    DiscMover,
    Movers,
    MovingDisc,
    MovingRectangle,
    RandomWalker,
    RectMover,
    octile_line,
    random_walkers,
    track_of,
)

# --- specs -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("bad, field", [
    (lambda: DiscMover(1, ((0, 0),), speed=1.5), "speed"),
    (lambda: DiscMover(1, ((0, 0),), speed=0), "speed"),
    (lambda: DiscMover(1, ((0, 0),), speed=float("nan")), "speed"),
    (lambda: DiscMover(1, ((0, 0),), speed=True), "speed"),
    (lambda: DiscMover(-1, ((0, 0),)), "radius"),
    (lambda: DiscMover(1, ()), "waypoints"),
    (lambda: DiscMover(1, ((0, 0.5),)), "waypoints[0]"),
    (lambda: DiscMover(1, ((0, 0),), mode="spin"), "mode"),
    (lambda: RectMover(0, 2, ((0, 0),)), "width"),
    (lambda: RectMover(2, 1.5, ((0, 0),)), "height"),
    (lambda: RandomWalker((1, 2, 3, 4)), "cell"),
    (lambda: MovingDisc(1, ((1, 1),), speed=2), "speed"),
    (lambda: MovingRectangle(0, 1, ((1, 1),)), "width"),
])
def test_specs_are_validated_naming_the_field(bad, field):
    with pytest.raises(InputError) as e:
        bad()
    assert e.value.field == field
    if field == "speed":
        assert "must be in (0, 1] cells per step" in e.value.message


def test_footprints():
    assert sorted(map(tuple, DiscMover(0, ((0, 0),)).offsets().tolist())) == [(0, 0)]
    assert sorted(map(tuple, DiscMover(1, ((0, 0),)).offsets().tolist())) == [(-1, 0), (0, -1), (0, 0), (0, 1), (1, 0)]
    assert len(DiscMover(1.5, ((0, 0),)).offsets()) == 9 and len(DiscMover(2, ((0, 0),)).offsets()) == 13
    assert RectMover(3, 2, ((0, 0),)).offsets().tolist() == [[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]]


@given(st.integers(-20, 20), st.integers(-20, 20), st.integers(-20, 20), st.integers(-20, 20))
def test_octile_lines_are_walks_of_one_move_a_step(ax, ay, bx, by):
    line = octile_line((ax, ay), (bx, by))
    assert line[0].tolist() == [ax, ay] and line[-1].tolist() == [bx, by]
    assert len(line) == max(abs(bx - ax), abs(by - ay)) + 1
    assert (np.abs(np.diff(line, axis=0)).max(axis=1, initial=1) == 1).all()


def test_tracks_loop_and_bounce():
    loop = track_of(RectMover(1, 1, ((0, 0), (2, 0), (2, 1))))
    assert loop.tolist() == [[0, 0], [1, 0], [2, 0], [2, 1], [1, 1]]  # back towards (0, 0), not repeated
    bounce = track_of(RectMover(1, 1, ((0, 0), (2, 0), (2, 1)), mode="bounce"))
    assert bounce.tolist() == [[0, 0], [1, 0], [2, 0], [2, 1]]
    assert track_of(DiscMover(1, ((3, 3), (3, 3)))).tolist() == [[3, 3]]


# --- tracks on the map -----------------------------------------------------------------------------


def test_a_track_off_the_free_cells_is_an_error_naming_the_mover():
    b = np.zeros((5, 8), bool)
    b[2, 4] = True
    fine = RectMover(1, 1, ((0, 0), (7, 0)))
    with pytest.raises(InputError, match=r"covers blocked cell \(4, 2\)") as e:
        Movers([fine, DiscMover(1, ((1, 2), (6, 2)))], b)
    assert e.value.field == "movers[1]"
    with pytest.raises(InputError, match="outside the 8 x 5 grid") as e:
        Movers([DiscMover(1, ((0, 2), (3, 2)))], b)
    assert e.value.field == "movers[0]"
    c = np.zeros((3, 3), bool)
    c[0, 1] = True
    with pytest.raises(InputError, match="cuts a blocked corner"):
        Movers([RandomWalker((0, 2)), RectMover(1, 1, ((0, 0), (1, 1)), mode="bounce")], c)
    with pytest.raises(InputError, match="blocked cell"):
        Movers([RandomWalker((1, 0))], c)


# --- stepping --------------------------------------------------------------------------------------

FAR = np.array([[0, 4]])


def anchors_over(m: Movers, steps: int, robots=FAR) -> list[list[int]]:
    out = []
    for _ in range(steps):
        m.step(robots, robots)
        out.append(m.cells[0].tolist())
    return out


def test_speed_loop_and_bounce():
    free = np.zeros((5, 6), bool)
    half = Movers([RectMover(1, 1, ((0, 0), (3, 0)), speed=0.5)], free)
    assert anchors_over(half, 6) == [[0, 0], [1, 0], [1, 0], [2, 0], [2, 0], [3, 0]]
    tenth = Movers([RectMover(1, 1, ((0, 0), (3, 0)), speed=0.1)], free)
    assert anchors_over(tenth, 10)[-2:] == [[0, 0], [1, 0]]  # ten tenths make a move
    loop = Movers([RectMover(1, 1, ((0, 0), (2, 0)))], free)
    assert anchors_over(loop, 4) == [[1, 0], [2, 0], [1, 0], [0, 0]]
    bounce = Movers([RectMover(1, 1, ((0, 0), (2, 0), (2, 2)), mode="bounce")], free)
    assert anchors_over(bounce, 6) == [[1, 0], [2, 0], [2, 1], [2, 2], [2, 1], [2, 0]]


def test_a_mover_waits_for_a_robot_and_keeps_its_credit():
    m = Movers([RectMover(2, 1, ((0, 0), (3, 0)))], np.zeros((3, 5), bool))
    robot = np.array([[2, 1]])
    m.step(robot, np.array([[2, 0]]))  # the robot stands where the rectangle would go
    assert m.cells.tolist() == [[0, 0]]
    m.step(np.array([[2, 0]]), np.array([[2, 1]]))  # it leaves: the mover takes the cell the same step
    assert m.cells.tolist() == [[1, 0]]


def test_no_swap_and_no_crossing():
    free = np.zeros((3, 3), bool)
    swap = Movers([RectMover(1, 1, ((0, 0), (1, 0)), mode="bounce")], free)
    swap.step(np.array([[1, 0]]), np.array([[0, 0]]))  # robot (1, 0) -> (0, 0) (illegal, but the mover must not swap)
    assert swap.cells.tolist() == [[0, 0]]
    cross = Movers([RectMover(1, 1, ((1, 0), (0, 1)), mode="bounce")], free)
    cross.step(np.array([[0, 0]]), np.array([[1, 1]]))  # robot's diagonal crosses (1, 0) -> (0, 1)
    assert cross.cells.tolist() == [[1, 0]]
    cross.step(np.array([[1, 1]]), np.array([[1, 1]]))
    assert cross.cells.tolist() == [[0, 1]]


def test_random_walkers_draw_from_their_own_stream():
    free = np.zeros((12, 12), bool)
    specs = random_walkers(4, free, [(0, 0), (11, 11)], seed=3)
    assert len({w.cell for w in specs}) == 4
    assert all(max(abs(x - 0), abs(y - 0)) > 2 and max(abs(x - 11), abs(y - 11)) > 2 for x, y in (w.cell for w in specs))
    assert specs == random_walkers(4, free, [(0, 0), (11, 11)], seed=3)
    a, b, c = Movers(specs, free, seed=5), Movers(specs, free, seed=5), Movers(specs, free, seed=6)
    ta, tb, tc = ([m.step(FAR, FAR) or m.cells.tolist() for _ in range(20)] for m in (a, b, c))
    assert ta == tb and ta != tc
    with pytest.raises(InputError, match="random walkers") as e:
        random_walkers(200, free, [(5, 5)])
    assert e.value.field == "movers"


@st.composite
def worlds(draw):
    """A random map, a robot on it, walkers and a small rectangle bouncing along a free row."""
    w, h = draw(st.integers(5, 14)), draw(st.integers(5, 14))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    blocked = rng.random((h, w)) < draw(st.floats(0, 0.3))
    free = np.flatnonzero(~blocked)
    if len(free) < 4:
        blocked[:] = False
        free = np.flatnonzero(~blocked)
    cells = rng.choice(free, size=min(4, len(free)), replace=False)
    robot = (int(cells[0] % w), int(cells[0] // w))
    specs = [RandomWalker((int(c % w), int(c // w))) for c in cells[1:]]
    rows = [y for y in range(h - 1) if not blocked[y:y + 2].any()]
    if rows and robot[1] not in (rows[0], rows[0] + 1):
        specs.append(RectMover(2, 2, ((0, rows[0]), (w - 2, rows[0])), speed=draw(st.sampled_from([1.0, 0.5, 0.3])),
                               mode=draw(st.sampled_from(["loop", "bounce"]))))
    return blocked, robot, specs, draw(st.integers(0, 100))


@given(worlds())
def test_movers_obey_every_rule_around_a_random_robot(world):
    blocked, robot, specs, seed = world
    movers = Movers(specs, blocked, seed=seed)
    rng = np.random.default_rng(seed)
    pos = np.array([robot])
    for _ in range(30):
        mask = movers.mask
        h, w = blocked.shape
        options = [m for m in range(9) if 0 <= pos[0, 0] + MOVES[m, 0] < w and 0 <= pos[0, 1] + MOVES[m, 1] < h]
        ok = []
        for m in options:
            x, y = pos[0] + MOVES[m]
            corner = MOVES[m, 0] and MOVES[m, 1] and (blocked[pos[0, 1], x] or blocked[y, pos[0, 0]])
            if not (blocked[y, x] or corner or (m and mask[y, x])):
                ok.append(m)
        new = pos + MOVES[ok[int(rng.integers(len(ok)))]]
        before = movers.footprints()
        movers.step(pos, new)
        assert check_transition_with_movers(blocked, pos, new, before, movers.footprints()) == []
        assert not (blocked & movers.mask).any()
        covered = np.zeros_like(blocked)
        for c in movers.footprints():
            covered[c[:, 1], c[:, 0]] = True
        assert (covered == movers.mask).all()
        pos = new


# --- the checker -----------------------------------------------------------------------------------

FREE4 = np.zeros((4, 4), bool)


@pytest.mark.parametrize("before, after, m0, m1, words", [
    ([[0, 0]], [[1, 0]], [[1, 0]], [[1, 0]], "share cell (1, 0)"),
    ([[0, 0]], [[1, 0]], [[1, 0]], [[0, 0]], "swapped"),
    ([[0, 0]], [[1, 1]], [[1, 0]], [[0, 1]], "crossed"),
    ([[0, 0]], [[1, 1]], [[0, 1]], [[1, 0]], "crossed"),
    ([[3, 3]], [[3, 3]], [[0, 0]], [[2, 0]], "did not move rigidly"),
])
def test_the_checker_reports_each_rule(before, after, m0, m1, words):
    bad = check_transition_with_movers(FREE4, np.array(before), np.array(after), np.array(m0), np.array(m1))
    assert len(bad) == 1 and words in bad[0], bad


def test_the_checker_on_footprints_and_the_map():
    square = [np.array([[1, 1], [2, 1], [1, 2], [2, 2]])]
    right = [square[0] + [1, 0]]
    # a bar moving down, a robot moving up through it: from a cell it covers after to one it covered before
    bar = [np.array([[0, 0], [1, 0]])]
    bad = check_transition_with_movers(FREE4, [[1, 1]], [[0, 0]], bar, [bar[0] + [0, 1]])
    assert len(bad) == 1 and "swapped" in bad[0]
    assert "share" in check_transition_with_movers(FREE4, [[3, 1]], [[2, 1]], square, right)[0]
    assert check_transition_with_movers(FREE4, [[0, 1]], [[1, 1]], square, right) == []  # following it: allowed
    wall = FREE4.copy()
    wall[1, 3] = True
    assert "blocked cell (3,1)" in check_transition_with_movers(wall, [[0, 3]], [[0, 3]], square, right)[0]
    corner = FREE4.copy()
    corner[0, 1] = True
    assert "cut a corner" in check_transition_with_movers(corner, [[3, 3]], [[3, 3]], [[[0, 0]]], [[[1, 1]]])[0]


def _pairs(problems: list[str], n: int) -> set[tuple[int, int, str]]:
    """``(robot, mover, kind)`` of robot-mover conflicts in messages of either checker (movers after the n robots)."""
    import re

    out = set()
    for p in problems:
        kind = next(k for k in ("share", "swapped", "crossed") if k in p)
        m = re.match(r"robot (\d+) and mover (\d+)", p)
        if m:
            out.add((int(m[1]), int(m[2]), kind))
            continue
        i, j = sorted(map(int, re.match(r"robots (\d+) and (\d+)", p).groups()))
        if i < n <= j:
            out.add((i, j - n, kind))
    return out


@given(st.integers(0, 2**32 - 1))
def test_one_cell_movers_conflict_with_robots_as_robots_would(seed):
    rng = np.random.default_rng(seed)
    n, k = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    cells = rng.choice(16, size=n + k, replace=False)
    before = np.stack([cells % 4, cells // 4], axis=1)
    after = np.clip(before + MOVES[rng.integers(0, 9, size=n + k)], 0, 3)
    if check_transition(FREE4, before[:n], after[:n]) or check_transition(FREE4, before[n:], after[n:]):
        return  # robots among themselves, and movers, legal: only robot-mover conflicts are compared
    ours = check_transition_with_movers(FREE4, before[:n], after[:n], before[n:], after[n:])
    assert _pairs(ours, n) == _pairs(check_transition(FREE4, before, after), n) and len(ours) == len(_pairs(ours, n))


# --- arena files -----------------------------------------------------------------------------------


def arena_with_movers():
    return (ArenaBuilder(30, 20, min_gap=0).circle(15, 10, 3).start_rect(1, 1, 4, 4).goal_circle(26, 16, 2)
            .moving_disc(1, [(3, 17), (12, 17)], speed=0.5, mode="bounce")
            .moving_rectangle(2, 1, [(20, 2), (20, 8)]).build())


@pytest.mark.parametrize("ext", [".toml", ".json", ".yaml"])
def test_arena_files_round_trip_with_movers(tmp_path, ext):
    arena = arena_with_movers()
    back = load_arena(save_arena(arena, tmp_path / f"a{ext}"))
    assert back == arena and back.mover_specs() == (DiscMover(1.0, ((3, 17), (12, 17)), 0.5, "bounce"),
                                                    RectMover(2, 1, ((20, 2), (20, 8))))
    assert "movers" not in arena_to_dict(arena.with_changes(movers=()))  # a static arena's file is as before


def test_resolution_converts_movers_to_cells():
    arena = arena_with_movers().with_changes(resolution=2.0)
    disc, rect = arena.mover_specs()
    assert disc == DiscMover(2.0, ((6, 34), (24, 34)), 0.5, "bounce") and (rect.width, rect.height) == (4, 2)


@pytest.mark.parametrize("mover, key, value, field, words", [
    (0, "speed", 2, "movers[0].speed", "must be in (0, 1] cells per step"),
    (1, "speed", 0, "movers[1].speed", "must be in (0, 1] cells per step"),
    (0, "mode", "spin", "movers[0].mode", "'loop' or 'bounce'"),
    (0, "type", "blob", "movers[0]", "allowed: disc, rectangle"),
    (0, "colour", 1, "movers[0].colour", "allowed: type, radius, waypoints, speed, mode"),
    (1, "waypoints", [[20, 2], [40, 8]], "movers[1].waypoints[1]", "outside the arena"),
    (0, "waypoints", [[3, 17], [15, 12]], "movers[0]", "covers blocked cell"),
    (0, "waypoints", [], "movers[0].waypoints", "at least 1"),
])
def test_mover_errors_name_the_field(mover, key, value, field, words):
    doc = arena_to_dict(arena_with_movers())
    doc["movers"][mover][key] = value
    with pytest.raises(InputError) as e:
        parse_arena_text(json.dumps(doc), "json", source="a.json")
    assert e.value.field == field and words in e.value.message and e.value.source == "a.json", str(e.value)
