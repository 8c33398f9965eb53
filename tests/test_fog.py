"""Local planning in pictures: the fog of frame t is exactly the cells not known at t, the fog
lifts as the robots move, movers are drawn in every frame, belief.png is written for a run that
sensed and for no other.

Sample frames of a sensing run with movers are saved under ``test-artifacts/``
(``anim-sensing-*.png``), and its ``belief.png`` (``belief-sensing.png``).
"""

import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from swarmpath.viz.colours import COLOURS, IDX, PALETTE
from swarmpath.viz.fog import (
    FOG_LUT,
    FogLifter,
    belief_indices,
    fog_mask,
    mover_cells,
    pixel_known_at,
)
from swarmpath.viz.frames import FramePainter, paint_all
from swarmpath.viz.stills import belief_figure, path_figure
from swarmpath.world.grid import make_grid

ROOT = Path(__file__).parent.parent
ARTIFACTS = ROOT / "test-artifacts"
PAPER = ROOT / "examples/arenas/paper_figure1.toml"
FOGGED = [IDX[n] for n in ("fog", "unseen", "fog_start", "fog_goal")]


def grid_of(blocked):
    h, w = blocked.shape
    start = np.zeros_like(blocked)
    start[0, 0] = True
    goal = np.zeros_like(blocked)
    goal[h - 1, w - 1] = True
    blocked = blocked & ~start & ~goal
    return make_grid(blocked, start, goal)


# --------------------------------------------------------------------------- the raster functions


def test_the_fog_of_step_t_is_the_cells_not_known_at_t():
    known_at = np.array([[-1, 0, 1], [2, 5, -1]], dtype=np.int32)
    assert fog_mask(known_at, 0).tolist() == [[True, False, True], [True, True, True]]
    assert fog_mask(known_at, 2).tolist() == [[True, False, False], [False, True, True]]
    assert fog_mask(known_at, 5).tolist() == [[True, False, False], [False, False, True]]
    assert fog_mask(known_at, 99).tolist() == [[True, False, False], [False, False, True]]


@given(st.integers(1, 9), st.integers(1, 9), st.integers(0, 2**32 - 1), st.integers(-1, 12))
def test_fog_mask_is_known_at_below_zero_or_after_t(h, w, seed, t):
    k = np.random.default_rng(seed).integers(-1, 10, (h, w))
    fog = fog_mask(k, t)
    for y in range(h):
        for x in range(w):
            assert fog[y, x] == (k[y, x] < 0 or k[y, x] > t)


def test_fogged_colours_are_the_fog_colours():
    assert FOG_LUT[IDX["free"]] == IDX["fog"] and FOG_LUT[IDX["obstacle"]] == IDX["unseen"]
    assert FOG_LUT[IDX["start"]] == IDX["fog_start"] and FOG_LUT[IDX["goal"]] == IDX["fog_goal"]
    assert all(FOG_LUT[i] == i for i in FOGGED)  # fog over fog changes nothing
    for name in ("fog", "unseen", "mover"):  # distinct from every colour of the map and the swarm
        others = [v for k, v in COLOURS.items() if k != name]
        assert COLOURS[name] not in others


def test_belief_indices_tell_obstacles_discovered_from_those_never_seen():
    blocked = np.array([[0, 1, 1], [0, 0, 0]], bool)
    start = np.array([[1, 0, 0], [0, 0, 0]], bool)
    goal = np.array([[0, 0, 0], [0, 0, 1]], bool)
    known_at = np.array([[0, 3, -1], [-1, 2, -1]])
    idx = belief_indices(known_at, blocked, start, goal)
    assert idx.tolist() == [[IDX["start"], IDX["obstacle"], IDX["unseen"]],
                            [IDX["fog"], IDX["free"], IDX["fog_goal"]]]


def test_pixel_known_at_samples_the_cell_under_each_pixel():
    k = np.array([[0, -1], [3, 7]])
    up = pixel_known_at(k, (4, 4), 2.0)
    never = np.iinfo(np.int64).max
    assert up.tolist() == [[0, 0, never, never], [0, 0, never, never], [3, 3, 7, 7], [3, 3, 7, 7]]
    big = np.arange(64).reshape(8, 8)
    down = pixel_known_at(big, (2, 2), 0.25)  # a pixel covers 4 x 4 cells: the one under its centre
    assert down.tolist() == [[big[2, 2], big[2, 6]], [big[6, 2], big[6, 6]]]


@given(st.integers(1, 12), st.integers(1, 12), st.integers(0, 2**32 - 1))
def test_the_lifter_uncovers_each_pixel_once_at_its_step(h, w, seed):
    rng = np.random.default_rng(seed)
    pk = pixel_known_at(rng.integers(-1, 6, (h, w)), (w, h), 1.0)
    lifter = FogLifter(pk, (3, 5))
    seen = np.zeros((h, w), int)
    for a, b in ((-1, 0), (0, 2), (2, 5), (5, 9)):
        ys, xs = lifter.lifted(a, b)
        seen[ys - 5, xs - 3] += 1
        assert ((pk[ys - 5, xs - 3] > a) & (pk[ys - 5, xs - 3] <= b)).all()
        assert np.array_equal(lifter.fogged(b), pk > b)
    assert np.array_equal(seen, (pk <= 9).astype(int))


def test_mover_cells_add_each_footprint_and_stay_on_the_grid():
    track = np.array([[[0, 0], [3, 3]], [[1, 0], [3, 2]]])
    square = np.array([[0, 0], [1, 0], [0, 1], [1, 1]])
    assert mover_cells(track, 0).tolist() == [[0, 0], [3, 3]]
    assert mover_cells(track, 1, [None, square]).tolist() == [[1, 0], [3, 2], [4, 2], [3, 3], [4, 3]]
    assert mover_cells(track, 7, [None, square], shape=(4, 4)).tolist() == [[1, 0], [3, 2], [3, 3]]
    assert mover_cells(np.zeros((3, 0, 2)), 1).shape == (0, 2)


# --------------------------------------------------------------------------- frames


def cell_pixels(painter, cells):
    return painter.layout.to_pixel(np.asarray(cells).reshape(-1, 2))


@st.composite
def fog_runs(draw):
    big = draw(st.booleans())  # a map larger than the frame is shrunk into it
    w, h = (draw(st.integers(300, 900)), draw(st.integers(300, 700))) if big else (draw(st.integers(3, 40)),
                                                                               draw(st.integers(3, 30)))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    blocked = rng.random((h, w)) < 0.25
    steps = draw(st.integers(1, 10))
    known_at = rng.integers(-1, steps + 2, (h, w)).astype(np.int32)
    order = draw(st.sampled_from(["forward", "back"]))
    frame_steps = np.arange(steps + 1) if order == "forward" else np.r_[np.arange(steps + 1), np.arange(steps // 2 + 1)]
    size = draw(st.sampled_from([None, (240, 200)]))
    return grid_of(blocked), known_at, frame_steps, size


@settings(max_examples=40, deadline=None)
@given(fog_runs())
def test_the_fog_in_every_frame_is_exactly_the_cells_not_known_then(run):
    """Every cell's centre pixel in the background of frame t is fogged (its colour under the fog,
    not its own) iff known_at < 0 or > t;
    what changed is inside the box the GIF encodes (also when frames go back in time)."""
    grid, known_at, frame_steps, size = run
    h, w = grid.shape
    trail = np.zeros((frame_steps.max() + 1, 2), np.int64)  # the robot stays on the start cell
    frames = np.zeros((len(frame_steps), 1, 2), np.int32)
    painter = FramePainter(grid, trail, known_at=known_at, frame_size=size)
    ys, xs = np.mgrid[0:h, 0:w]
    px = cell_pixels(painter, np.stack([xs.ravel(), ys.ravel()], axis=1))
    prev = None
    for (img, box), t in zip(paint_all(painter, frames, frame_steps), frame_steps):
        base, clear = painter.base[px[:, 1], px[:, 0]], painter.clear[px[:, 1], px[:, 0]]
        fogged = (base != clear).reshape(h, w)
        expect = fog_mask(known_at, t)
        assert (base[fogged.ravel()] == FOG_LUT[clear[fogged.ravel()]]).all()
        # the path's dot on the start cell and the zones' markers are drawn over the fog; below
        # 4 pixels a cell they cover the centres of the cells beside them too
        fogged[0, 0], fogged[h - 1, w - 1] = expect[0, 0], expect[h - 1, w - 1]
        if painter.layout.scale >= 4:
            assert np.array_equal(fogged, expect), t
        # at any scale, pixel by pixel: the panel is the map under the fog where the cell under a
        # pixel's centre is not known at t, and the map itself elsewhere (the path is drawn on top)
        x0, y0, x1, y1 = painter.layout.panel
        pk = pixel_known_at(known_at, (x1 - x0, y1 - y0), painter.layout.scale)
        cl, bs = painter.clear[y0:y1, x0:x1], painter.base[y0:y1, x0:x1]
        want = np.where(pk > t, FOG_LUT[cl], cl)
        ok = cl != IDX["path"]
        assert np.array_equal(bs[ok], want[ok]), t
        if prev is not None:
            outside = np.ones(img.shape, bool)
            outside[box[1]:box[3], box[0]:box[2]] = False
            assert (img[outside] == prev[outside]).all()
        prev = img.copy()


def test_movers_are_drawn_in_every_frame_and_leave_no_trace():
    grid = grid_of(np.zeros((10, 12), bool))
    track = np.array([[[4 + s, 5], [8, 1 + (s % 3)]] for s in range(6)])
    trail = np.zeros((6, 2), np.int64)
    frames = np.zeros((6, 1, 2), np.int32)
    painter = FramePainter(grid, trail, movers=track, mover_offsets=[None, np.array([[0, 0], [1, 0]])])
    prev = None
    for s, (img, box) in enumerate(paint_all(painter, frames, np.arange(6))):
        cells = [[4 + s, 5], [8, 1 + s % 3], [9, 1 + s % 3]]
        px = cell_pixels(painter, cells)
        assert (img[px[:, 1], px[:, 0]] == IDX["mover"]).all(), s
        x0, y0, x1, y1 = painter.layout.panel
        panel_movers = (img[y0:y1, x0:x1] == IDX["mover"]).sum()
        one = painter.mover_mark[0].size
        assert panel_movers == 3 * one  # the cells of the frame before are restored
        if prev is not None:
            outside = np.ones(img.shape, bool)
            outside[box[1]:box[3], box[0]:box[2]] = False
            assert (img[outside] == prev[outside]).all()
        prev = img.copy()
    lx, ly = painter.layout.legend_at
    assert IDX["mover"] in np.unique(img[ly:, lx:])  # in the legend


def test_without_sensing_the_frames_have_no_fog_and_no_movers():
    grid = grid_of(np.random.default_rng(0).random((20, 20)) < 0.2)
    trail = np.zeros((3, 2), np.int64)
    painter = FramePainter(grid, trail)
    img = next(iter(paint_all(painter, np.zeros((1, 1, 2), np.int32), [0])))[0]
    assert not np.isin(img, FOGGED + [IDX["mover"]]).any()


# --------------------------------------------------------------------------- runs


@pytest.fixture(scope="module")
def sensing_run(tmp_path_factory):
    import swarmpath

    out = tmp_path_factory.mktemp("sensing")
    return swarmpath.run(PAPER, out=out, planner="dstar-lite", sensing=4, movers=3, seed=0, animate=True), out


def test_a_sensing_run_writes_belief_png_and_shows_fog_and_movers(sensing_run):
    res, out = sensing_run
    r = res.result
    assert (out / "belief.png").is_file() and (out / "swarm.gif").is_file()
    belief = np.asarray(Image.open(out / "belief.png").convert("RGB"))
    colours = {tuple(c) for c in belief.reshape(-1, 3)[::7].tolist()}
    for name in ("fog", "unseen", "obstacle", "path", "start", "goal", "mover"):
        assert COLOURS[name] in colours, name
    path = np.asarray(Image.open(out / "path.png").convert("RGB"))
    assert (path == COLOURS["mover"]).all(axis=2).any()  # movers in the final state
    # the fog lifts: fewer fogged pixels at the end of the animation than at its start
    with Image.open(out / "swarm.gif") as gif:
        first = np.asarray(gif.convert("RGB"))
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    fog = np.array(COLOURS["fog"])
    assert (last == fog).all(axis=2).sum() < (first == fog).all(axis=2).sum()
    assert (last == COLOURS["mover"]).all(axis=2).any() and (first == COLOURS["mover"]).all(axis=2).any()
    assert r.agents.known_at is not None
    ARTIFACTS.mkdir(exist_ok=True)
    shutil.copyfile(out / "belief.png", ARTIFACTS / "belief-sensing.png")


def test_sample_frames_of_a_sensing_run(sensing_run):
    res, _ = sensing_run
    r, p = res.result, res.problem
    from swarmpath.viz.fog import mover_offsets

    painter = FramePainter(p.grid, r.trail, title="dstar-lite, sensing 4, 3 movers", goal_tolerance=p.goal_tolerance,
                           arena=res.source.arena, known_at=r.agents.known_at, movers=r.agents.movers,
                           mover_offsets=mover_offsets(p.movers))
    frames = np.stack([f.copy() for f, _ in paint_all(painter, r.frames, r.frame_steps)])
    picks = (0, len(frames) // 2, len(frames) - 1)
    fogged = [np.isin(frames[i], FOGGED).sum() for i in picks]
    assert fogged[0] > fogged[1] > fogged[2] > 0  # the fog lifts as the robot moves
    for i in picks:
        assert (frames[i] == IDX["mover"]).any() and (frames[i] == IDX["leader"]).any()
    ARTIFACTS.mkdir(exist_ok=True)
    for i in picks:
        Image.fromarray(PALETTE[frames[i]]).save(ARTIFACTS / f"anim-sensing-{i:03d}.png")


def test_a_full_knowledge_run_writes_no_belief_png(tmp_path):
    import swarmpath

    swarmpath.run(PAPER, out=tmp_path / "full", planner="dstar-lite", seed=0)
    swarmpath.run(PAPER, out=tmp_path / "movers", planner="dstar-lite", movers=2, seed=0)
    assert not (tmp_path / "full" / "belief.png").exists()
    assert not (tmp_path / "movers" / "belief.png").exists()  # movers alone: the whole map is known
    assert (tmp_path / "full" / "path.png").is_file()


def test_belief_and_path_figures_draw_movers_and_count_them():
    blocked = np.zeros((8, 10), bool)
    blocked[3, 2:6] = True
    grid = grid_of(blocked)
    known_at = np.full(grid.shape, -1)
    known_at[:, :4] = 0
    movers = np.array([[7, 1], [8, 1]])
    for c in (belief_figure(grid, known_at, np.array([[0, 0], [1, 1]]), movers=movers, mover_count=1),
              path_figure(grid, np.array([[0, 0], [1, 1]]), movers=movers, mover_count=1)):
        assert (c.px == IDX["mover"]).sum() > 2 * 9  # two cells, more than 3 x 3 pixels each
    c = belief_figure(grid, known_at)
    assert (c.px == IDX["unseen"]).any() and (c.px == IDX["obstacle"]).any() and (c.px == IDX["fog"]).any()


@pytest.mark.slow
def test_sample_frames_of_a_sensing_run_on_a_1024_map(tmp_path):
    """A 1024 x 1024 map is shrunk into the frame: the fog, the path in the known corridor and the
    movers (squares of at least 5 pixels) are all in sight; samples saved as anim-sensing-1024-*.png."""
    import swarmpath
    from swarmpath.viz.animate import pick_frames
    from swarmpath.viz.fog import mover_offsets
    from swarmpath.world.maps import write_movingai

    rng = np.random.default_rng(5)
    blocked = np.kron(rng.random((256, 256)) < 0.2, np.ones((4, 4), bool))
    for x, y in ((846, 124), (81, 1011)):
        blocked[y - 6: y + 6, x - 6: x + 6] = False
    path = write_movingai(tmp_path / "m1024.map", blocked)
    res = swarmpath.run(path, start=(846, 124), goal=(81, 1011), planner="dstar-lite", sensing=4, movers=3,
                        seed=0, figures=False, steps=600)
    r, p = res.result, res.problem
    painter = FramePainter(p.grid, r.trail, title="dstar-lite, sensing 4, 3 movers", known_at=r.agents.known_at,
                           movers=r.agents.movers, mover_offsets=mover_offsets(p.movers))
    assert painter.layout.scale < 1
    pick = pick_frames(len(r.frames), 40)
    frames = np.stack([f.copy() for f, _ in paint_all(painter, r.frames[pick], r.frame_steps[pick])])
    x0, y0, x1, y1 = painter.layout.panel
    for i in (0, len(frames) // 2, len(frames) - 1):
        panel = frames[i][y0:y1, x0:x1]
        assert (panel == IDX["mover"]).sum() >= 3 * 25 - 25  # 5 x 5 squares (one may hide under the leader)
        assert (panel == IDX["fog"]).mean() > 0.3 and (panel == IDX["leader"]).any()
    ARTIFACTS.mkdir(exist_ok=True)
    for i in (0, len(frames) // 2, len(frames) - 1):
        Image.fromarray(PALETTE[frames[i]]).save(ARTIFACTS / f"anim-sensing-1024-{i:03d}.png")


def test_an_arena_s_own_movers_are_drawn_with_their_footprint(tmp_path):
    """A disc of radius 1 (5 cells) and a 2 x 1 rectangle declared in the arena: path.png and the
    animation's frames draw every cell of their footprints, not only their anchors."""
    import swarmpath
    from swarmpath.viz.fog import mover_offsets
    from swarmpath.world.arena import ArenaBuilder

    arena = (ArenaBuilder(30, 20, min_gap=0).circle(15, 10, 3).start_rect(1, 1, 4, 4).goal_circle(26, 16, 2)
             .moving_disc(1, [(3, 17), (12, 17)], speed=0.5, mode="bounce")
             .moving_rectangle(2, 1, [(20, 2), (20, 8)]).build())
    res = swarmpath.run(arena, out=tmp_path, planner="dstar-lite", sensing=3, seed=0)
    r, p = res.result, res.problem
    assert [len(o) for o in mover_offsets(p.movers)] == [5, 2]
    path = np.asarray(Image.open(tmp_path / "path.png").convert("RGB"))
    k = 720 // 30  # the figure's pixels a cell
    assert (path == COLOURS["mover"]).all(axis=2).sum() > 5 * k * k  # more than one cell a mover
    painter = FramePainter(p.grid, r.trail, known_at=r.agents.known_at, movers=r.agents.movers,
                           mover_offsets=mover_offsets(p.movers))
    img = next(iter(paint_all(painter, r.frames[:1], r.frame_steps[:1])))[0]
    cells = mover_cells(r.agents.movers, 0, mover_offsets(p.movers))
    px = painter.layout.to_pixel(cells)
    assert len(cells) == 7 and (img[px[:, 1], px[:, 0]] == IDX["mover"]).all()
