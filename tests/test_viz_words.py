"""One vocabulary in every figure and animation: *path* is the planner's solution, the *leaders'
trail* (one robot: the *robot's trail*) the leader's cell at every step; the animation's growing
line is named for what it is."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import swarmpath
import swarmpath.viz.frames as frames
import swarmpath.viz.stills as stills
from swarmpath.problem import problem_from_blocked
from swarmpath.viz.colours import IDX
from swarmpath.viz.words import mover_name, path_label, run_title, trail_name

ARENA = Path(__file__).resolve().parents[1] / "examples" / "arenas" / "open_field.toml"


@pytest.fixture
def legends(monkeypatch):
    """The legend texts every map figure and animation frame laid out, in order."""
    seen: list[list[str]] = []

    def spy(module, name):
        real = getattr(module, name)

        def wrapper(*args, **kwargs):
            legend = next(a for a in (*args, *kwargs.values()) if isinstance(a, (list, tuple)) and a
                          and all(hasattr(e, "label") for e in a))
            seen.append([e.label for e in legend])
            return real(*args, **kwargs)
        monkeypatch.setattr(module, name, wrapper)

    spy(frames, "map_layout")
    spy(frames, "fit_layout")
    spy(stills, "_map_canvas")
    return seen


def test_the_words():
    assert trail_name(30) == "leaders' trail" and trail_name(1) == "robot's trail"
    assert trail_name(1, trail_is_path=True) == "path"
    assert mover_name(30) == "leader" and mover_name(1) == "robot"
    assert run_title(True, "goal", 44, 57.7695) == "goal reached: 44 steps, path length 57.77"
    assert run_title(False, "step_limit", 9, 3.0) == "step_limit: 9 steps, path length 3.00"
    assert path_label(45, 54.7695) == "path (45 cells, length 54.8)"


def test_the_animation_names_its_line_for_what_it_is(legends):
    grid = problem_from_blocked(np.zeros((12, 12), bool), (1, 1), (10, 10)).grid
    trail = np.array([[1, 1], [2, 2], [3, 3]])
    frames.FramePainter(grid, trail, robots=30)
    frames.FramePainter(grid, trail, robots=1, trail_is_path=True)
    swarm, walk = legends[0], legends[-1]
    assert "leaders' trail so far" in swarm and "leader" in swarm and "path so far" not in swarm
    assert "path so far" in walk and "robot" in walk and "leader" not in walk


def test_path_png_draws_and_names_the_trail_once(legends):
    grid = problem_from_blocked(np.zeros((30, 40), bool), (0, 0), (20, 20)).grid
    path = np.array([[0, 0], [1, 1], [2, 2], [3, 3]])
    trail = np.array([[0, 0], [2, 1], [3, 3]])
    swarm = stills.path_figure(grid, path, trail, final=np.array([[3, 3], [5, 5]]))
    walk = stills.path_figure(grid, path, path, robots=1, trail_is_path=True)
    assert legends[0][:2] == ["path (4 cells, length 4.2)", "leaders' trail"] and "leader at the end" in legends[0]
    assert legends[1][0] == "path (4 cells, length 4.2)" and "robot at the end" in legends[1]
    assert not any("trail" in w or "leader" in w for w in legends[1])
    assert (swarm.px == IDX["trail"]).any() and not (walk.px == IDX["trail"]).any()


@pytest.mark.parametrize("planner, line, head", [("pso", "leaders' trail so far", "leader"),
                                                 ("astar", "path so far", "robot")])
def test_a_runs_animation_and_path_png_use_the_words(planner, line, head, legends, tmp_path):
    options = {"robots": 8} if planner == "pso" else {}
    swarmpath.run(ARENA, out=tmp_path, planner=planner, animate=True, **options)
    gif = [words for words in legends if any(w.endswith("so far") for w in words)]
    assert gif and line in gif[0] and head in gif[0]
    path_png = [words for words in legends if words and words[0].startswith("path (")]
    assert path_png and (("leaders' trail" in path_png[0]) == (planner == "pso"))
