"""The PNG figures: drawn without matplotlib, grids at their native resolution, every figure
for every kind of result; the drawing kit's ticks, text and palette; the matplotlib axes API."""

import sys

import numpy as np
import pytest
from PIL import Image

from swarmpath.viz.canvas import Canvas, nice_ticks, text_mask, tick_labels
from swarmpath.viz.colours import COLOURS, IDX, PALETTE, to_palette
from swarmpath.viz.layout import whole_scale
from swarmpath.viz.raster import layer_indices, scaled_indices
from swarmpath.viz.series import leader_changes, straight_distance, swarm_spread
from swarmpath.viz.stills import (
    convergence_figure,
    history_chart,
    path_figure,
    swarm_charts,
)
from swarmpath.world.grid import make_grid


def grid_of(blocked, start=(0, 0), goal=None):
    h, w = blocked.shape
    s = np.zeros_like(blocked)
    s[start[1], start[0]] = True
    g = np.zeros_like(blocked)
    gx, gy = goal or (w - 1, h - 1)
    g[gy, gx] = True
    return make_grid(blocked, s, g)


def test_ticks_and_their_labels_are_round():
    assert nice_ticks(-0.5, 1023.5).tolist() == [0, 200, 400, 600, 800, 1000]
    assert tick_labels(nice_ticks(0, 1.3)) == ["0", "0.25", "0.50", "0.75", "1.00", "1.25"]
    assert tick_labels(np.array([0.0, 10.0, 20.0])) == ["0", "10", "20"]
    assert tick_labels(np.array([-1.0, 0.0, 1.0])) == ["-1", "0", "1"]


def test_named_colours_map_onto_themselves_and_text_is_anti_aliased():
    named = np.ascontiguousarray(PALETTE[: len(COLOURS)][None])
    assert to_palette(named).tolist() == [list(range(len(COLOURS)))]
    mask = text_mask("step 12", 16)
    assert mask.max() == 255 and ((mask > 0) & (mask < 255)).any()
    c = Canvas(120, 40)
    c.text(4, 4, "step 12")
    assert len(np.unique(c.px)) > 3  # white, ink and the greys between


def test_series():
    assert leader_changes(np.array([3, 3, 1, 1, 1, 2])).tolist() == [2, 5]
    assert straight_distance(np.array([[3, 4], [0, 0]]), (0, 0)).tolist() == [5.0, 0.0]
    assert swarm_spread(np.array([[[0, 0], [0, 2]]])).tolist() == [1.0]


def test_a_big_grid_is_drawn_at_its_native_resolution():
    rng = np.random.default_rng(0)
    blocked = rng.random((1024, 1024)) < 0.2
    blocked[0, 0] = blocked[-1, -1] = False
    grid = grid_of(blocked)
    assert whole_scale((1024, 1024)) == 1 and whole_scale((60, 40)) == 12
    c = path_figure(grid, np.array([[0, 0], [1, 1]]))
    # somewhere on the canvas lies the grid, cell for cell
    want = layer_indices(grid)
    ys, xs = np.nonzero(c.px == IDX["obstacle"])
    y0, x0 = ys.min() - np.nonzero(want == IDX["obstacle"])[0].min(), xs.min() - np.nonzero(want == IDX["obstacle"])[1].min()
    panel = c.px[y0 + 20:y0 + 1000, x0 + 20:x0 + 1000]
    assert (panel == want[20:1000, 20:1000]).mean() > 0.999  # markers and the path cover a few cells


def test_scaled_panels_keep_thin_walls():
    blocked = np.zeros((100, 100), bool)
    blocked[:, 50] = True  # a one-cell wall
    grid = grid_of(blocked)
    small = scaled_indices(layer_indices(grid), PALETTE, 0.3, (30, 30))
    assert (small != IDX["free"]).any(axis=0).sum() >= 1  # the wall is still there, paler
    big = scaled_indices(layer_indices(grid), PALETTE, 3, (300, 300))
    assert (big[:, 150:153] == IDX["obstacle"]).all()


def test_path_figure_shows_the_final_swarm_and_where_the_leader_changed():
    blocked = np.zeros((30, 40), bool)
    grid = grid_of(blocked)
    trail = np.array([[0, 0], [1, 1], [5, 2], [6, 3], [7, 4]])
    leader = np.array([0, 0, 3, 3, 1])  # changed at steps 2 and 4
    final = np.array([[7, 4], [10, 10], [12, 11], [20, 20]])
    c = path_figure(grid, trail, trail, leader=leader, final=final, goal_tolerance=3)
    present = set(np.unique(c.px).tolist())
    assert {IDX["robot"], IDX["leader"], IDX["path"], IDX["start"], IDX["goal"]} <= present
    plain = path_figure(grid, trail, trail)
    assert (c.px == IDX["leader"]).sum() > (plain.px == IDX["leader"]).sum() + 10  # the crosses
    assert (c.px == IDX["robot"]).sum() > (plain.px == IDX["robot"]).sum() + 20  # the robots


def test_convergence_has_a_panel_for_each_record():
    trail = np.array([[0, 0], [1, 1], [2, 2], [3, 3]])
    frames = np.array([[[0, 0], [0, 2]], [[3, 3], [1, 1]]])
    swarm = swarm_charts(trail, (9, 9), leader=np.array([0, 0, 1, 1]), frames=frames, frame_steps=np.array([0, 3]),
                         goal_tolerance=2.0)
    assert [c.ylabel for c in swarm] == ["distance to the goal (cells)", "spread of the swarm (cells)"]
    assert swarm[0].events is not None and swarm[0].events[0].tolist() == [2]
    one = convergence_figure([history_chart([9.0, None, 7.5])])
    both = convergence_figure([history_chart([9.0, None, 7.5]), *swarm])
    assert both.px.shape[0] > 2.5 * one.px.shape[0] and both.px.shape[1] >= one.px.shape[1] - 40


def run_files(tmp_path, **kw):
    import swarmpath

    res = swarmpath.run("examples/arenas/open_field.toml", out=tmp_path, seed=1, **kw)
    return res, sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".png")


def test_every_planner_s_figures(tmp_path):
    from swarmpath.planners import names

    res, files = run_files(tmp_path / "pso", robots=12)
    assert files == ["arena.png", "convergence.png", "obstacle_matrix.png", "path.png", "power_matrix.png"]
    with Image.open(tmp_path / "pso" / "convergence.png") as im:
        assert im.size[1] > 450  # the leader's distance and the swarm's spread
    for name in names():
        if name == "pso":
            continue
        res, files = run_files(tmp_path / name, planner=name)
        assert "path.png" in files and "arena.png" in files, name
        assert ("power_matrix.png" in files) == (res.result.power is not None), name
        history = res.result.stats.get("history") or []
        assert ("convergence.png" in files) == any(v is not None for v in history), name  # one robot: no swarm panel


def test_no_matplotlib_for_the_files(tmp_path):
    import subprocess

    code = ("import sys, swarmpath; swarmpath.run('examples/arenas/open_field.toml', out=sys.argv[1], robots=8, "
            "animate=True); print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_matplotlib_axes_api_still_draws(tmp_path):
    from swarmpath.viz import figures

    grid = grid_of(np.zeros((20, 30), bool))
    trail = np.array([[0, 0], [1, 1], [2, 2]])
    ax = figures.draw_path(grid, trail, trail, final=np.array([[2, 2], [3, 3]]), leader=np.array([0, 1, 1]))
    assert any("leader changed" in t.get_text() for t in ax.get_legend().get_texts())
    ax = figures.draw_chart(swarm_charts(trail, (9, 9), leader=np.array([0, 1, 1]), goal_tolerance=1.0)[0])
    assert figures.save_figure(ax, tmp_path / "c.png").stat().st_size > 1000
    with pytest.raises(TypeError):
        figures.draw_path(grid, trail, trail, None, "t", np.zeros((1, 2)))  # final and leader are keywords
    known_at = np.where(np.arange(30)[None, :] < 10, 0, -1) * np.ones((20, 1), int)
    ax = figures.draw_belief(grid, known_at, trail, movers=np.array([[5, 5]]))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "obstacle never seen" in labels and "moving obstacles at the end" in labels
    assert "33.3% of the cells" in ax.get_title()
