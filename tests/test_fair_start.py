"""One start cell for every planner: a start zone is resolved once (``Problem.start_point``), every
planner's path runs from it, so lengths compare; the swarm still fills the zone around it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.planners import specs
from swarmpath.planners.base import PlanHooks
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_arena, reachable_cells, zone_start_cell
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.swarm.simulate import Recording
from swarmpath.world.arena_file import load_arena

ARENAS = Path(__file__).resolve().parents[1] / "examples" / "arenas"
#: small budgets so that every planner runs in a second
QUICK = {"pso": {"robots": 12}, "aco": {"ants": 8, "iterations": 10}, "ga": {"population": 12, "generations": 10},
         "sa": {"steps": 300}}


def _zone_problem(name: str = "paper_figure1.toml"):
    return problem_from_arena(load_arena(ARENAS / name))


def _shortest_into_goal(problem) -> float:
    ys, xs = problem.goal_cells()
    return float(geodesic_distance(problem.grid.blocked, problem.start_point)[ys, xs].min())


def _quick(spec) -> dict:
    fields = spec.options.model_fields
    return {k: v for k, v in QUICK.get(spec.name, {}).items() if k in fields}


@pytest.mark.parametrize("name", [s.name for s in specs()])
def test_every_planner_starts_from_the_zones_one_cell(name):
    problem = _zone_problem()
    assert problem.start_cell is None and problem.grid.start.sum() > 1  # a zone, not a cell
    spec = next(s for s in specs() if s.name == name)
    res = solve(problem, spec, _quick(spec), rng=3)
    assert tuple(res.start) == problem.start_point
    assert tuple(np.asarray(res.path)[0]) == problem.start_point
    if res.success:  # never shorter than the shortest path from that cell into the goal region
        assert res.path_length >= _shortest_into_goal(problem) - 1e-9


@pytest.mark.parametrize("arena", ["paper_figure1.toml", "cavity.toml", "cluttered.toml"])
def test_the_swarm_fills_the_zone_and_its_path_compares_with_astar(arena):
    problem = _zone_problem(arena)
    pso = solve(problem, "pso", {"robots": 30}, rng=0, hooks=PlanHooks(recording=Recording("all")))
    astar = solve(problem, "astar", {}, rng=0)
    first = pso.agents.frames[0]
    assert problem.grid.start[first[:, 1], first[:, 0]].all()  # every robot starts in the zone (the paper's model)
    assert tuple(first[0]) == problem.start_point  # the formation grows from the start cell
    assert tuple(pso.start) == tuple(astar.start) == problem.start_point
    # both reach the goal region from the same cell: neither is shorter than the shortest way into it
    assert astar.success and pso.success
    assert min(pso.path_length, astar.path_length) >= _shortest_into_goal(problem) - 1e-9


def test_the_start_cell_is_the_same_for_every_seed():
    problem = _zone_problem()
    starts = {tuple(solve(problem, "pso", {"robots": 12}, rng=seed).start) for seed in range(3)}
    assert starts == {problem.start_point}


@given(seed=st.integers(0, 2**32 - 1), w=st.integers(4, 14), h=st.integers(4, 14),
       density=st.floats(0.0, 0.5))
def test_the_zone_resolves_to_a_free_zone_cell_that_reaches_the_goal_when_one_does(seed, w, h, density):
    rng = np.random.default_rng(seed)
    blocked = rng.random((h, w)) < density
    zone = np.zeros((h, w), bool)
    x0, y0 = int(rng.integers(0, w - 2)), int(rng.integers(0, h - 2))
    zone[y0:y0 + 3, x0:x0 + 3] = True
    free = np.argwhere(~blocked & ~zone)
    if not (zone & ~blocked).any() or not len(free):
        return
    gy, gx = free[int(rng.integers(len(free)))]
    cell = zone_start_cell(zone, blocked, (int(gx), int(gy)))
    assert zone[cell[1], cell[0]] and not blocked[cell[1], cell[0]]
    region = reachable_cells(blocked, (int(gx), int(gy)))
    assert region[cell[1], cell[0]] == bool((zone & ~blocked & region).any())
    assert zone_start_cell(zone, blocked, (int(gx), int(gy))) == cell  # deterministic
