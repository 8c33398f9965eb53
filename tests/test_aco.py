"""The ant colony planner (``aco``): its invariants, its motion rules, its fair play, its kernels."""

from itertools import pairwise

import numpy as np
import pytest
from conftest import reachable_pairs
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmpath.cells import octile_length
from swarmpath.errors import InputError, KnowledgeError
from swarmpath.kernels.aco_state import T_EXHAUSTED, T_GAVE_UP
from swarmpath.kernels.aco_tours import cut_loops
from swarmpath.kernels.paths import remove_loops
from swarmpath.path import is_valid_path
from swarmpath.planners import PlanHooks, get_spec, make_planner
from swarmpath.planners.aco import TALLY, ACOOptions, ACOPlanner, Cells, nest_cells
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_blocked
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.swarm.motion import check_transition
from swarmpath.swarm.simulate import Recording

FAST = {"ants": 6, "iterations": 8}


def corridor(width=20, height=9):
    """A wall with a gap one cell wide: the ants must queue through it both ways."""
    blocked = np.zeros((height, width), bool)
    blocked[:, width // 2] = True
    blocked[height // 2, width // 2] = False
    return blocked


def plan(problem, options=None, seed=0, record="all", **hooks):
    spec = get_spec("aco")
    return solve(problem, spec, {**FAST, **(options or {})}, rng=seed,
                 hooks=PlanHooks(recording=Recording.parse(record), **hooks))


def motion_problems(frames, blocked):
    return [p for a, b in pairwise(frames) for p in check_transition(blocked, a, b)]


def test_solves_the_gap_with_the_optimal_path_and_legal_moves():
    blocked = corridor()
    p = problem_from_blocked(blocked, (1, 1), (18, 7), goal_tolerance=0.0)
    res = plan(p, {"ants": 12, "iterations": 20})
    assert res.status == "solved" and res.reason == "goal"
    assert is_valid_path(res.path, blocked) and tuple(res.path[0]) == (1, 1) and tuple(res.path[-1]) == (18, 7)
    optimal = float(geodesic_distance(blocked, (18, 7))[1, 1])
    assert res.path_length == pytest.approx(optimal)
    assert res.robots == 12 and res.frames.shape == (res.steps + 1, 12, 2)
    assert (res.frame_steps == np.arange(res.steps + 1)).all()
    assert motion_problems(res.frames, blocked) == []
    lead = res.leader[res.frame_steps]
    assert (res.frames[np.arange(len(res.frames)), lead] == res.trail[res.frame_steps]).all()


def test_every_step_of_every_ant_is_tallied_once():
    blocked = corridor()
    p = problem_from_blocked(blocked, (1, 1), (18, 7), goal_tolerance=0.0)
    res = plan(p, {"ants": 12, "iterations": 10}, record="none")
    tally = res.stats["ant_steps"]
    assert set(tally) == set(TALLY) and sum(tally.values()) == res.steps * 12
    assert tally["wait"] > 0  # the gap makes them queue
    assert res.stats["evaluations"] == 10 * 12 and res.stats["iterations"] == 10
    assert res.stats["tours_found"] <= res.stats["evaluations"]


def test_history_is_the_best_length_so_far():
    p = problem_from_blocked(corridor(), (1, 1), (18, 7), goal_tolerance=0.0)
    res = plan(p, {"iterations": 12}, record="none")
    h = res.stats["history"]
    assert len(h) == 12
    known = [v for v in h if v is not None]
    assert known and all(a >= b for a, b in pairwise(known))
    assert known[-1] == pytest.approx(res.path_length)
    assert h.index(known[0]) == sum(v is None for v in h)  # None only before the first tour


@pytest.mark.parametrize("rule", [{"variant": "mmas"}, {"variant": "mmas", "first_trail": "max", "best_every": 0},
                                  {"variant": "mmas", "best_every": 3, "alpha": 1.5}, {"variant": "elitist"},
                                  {"variant": "as", "tidy_window": 0}])
def test_every_pheromone_rule_solves_and_lays_pheromone(rule):
    blocked = corridor()
    p = problem_from_blocked(blocked, (1, 1), (18, 7), goal_tolerance=0.0)
    res = plan(p, {**rule, "iterations": 10, "q0": 0.3}, record="none")
    assert res.status == "solved" and is_valid_path(res.path, blocked)
    tau = res.layers["pheromone"]
    assert tau.shape == blocked.shape and np.isnan(tau[blocked]).all() and (tau[~blocked] > 0).all()
    on_path = tau[res.path[:, 1], res.path[:, 0]]
    assert on_path.mean() > np.nanmean(tau)  # the best tours lay on their cells
    assert res.layers["visits"].shape == blocked.shape


def test_the_same_seed_gives_the_same_run():
    p = problem_from_blocked(corridor(), (1, 1), (18, 7), goal_tolerance=0.0)
    a, b = plan(p, seed=7), plan(p, seed=7)
    assert (a.path == b.path).all() and (a.trail == b.trail).all() and (a.frames == b.frames).all()
    assert a.stats == b.stats and np.array_equal(a.layers["pheromone"], b.layers["pheromone"], equal_nan=True)
    c = plan(p, seed=8)
    assert c.stats != a.stats or not np.array_equal(c.frames, a.frames)


def test_an_unreachable_goal_fails():
    blocked = np.zeros((9, 15), bool)
    blocked[2:7, 9] = blocked[2:7, 13] = True
    blocked[2, 9:14] = blocked[6, 9:14] = True
    p = problem_from_blocked(blocked, (1, 4), (11, 4), goal_tolerance=0.0, check_reachable=False)
    res = plan(p)
    assert res.status == "failed" and res.reason == "unreachable" and len(res.path) == 1


def test_out_of_steps_is_approximate_and_heads_for_the_goal():
    blocked = np.zeros((10, 40), bool)
    p = problem_from_blocked(blocked, (1, 5), (38, 5), goal_tolerance=0, step_limit=12)
    res = plan(p)
    assert res.status == "approximate" and res.reason == "step_limit" and res.steps == 12
    assert is_valid_path(res.path, blocked) and tuple(res.path[0]) == (1, 5)
    assert res.path[-1][0] >= 7  # ant 0 walked 12 steps, most of them towards the goal


def test_a_walk_limit_too_short_for_any_tour_ends_on_the_budget():
    blocked = np.zeros((10, 40), bool)
    p = problem_from_blocked(blocked, (1, 5), (38, 5), goal_tolerance=0)
    res = plan(p, {"walk_steps": 10, "iterations": 3}, record="none")
    assert res.status == "approximate" and res.reason == "budget"
    assert res.stats["tours_found"] == 0 and res.stats["ant_steps"]["gave_up"] > 0
    assert is_valid_path(res.path, blocked)


def test_a_start_on_the_goal_is_solved_at_once():
    p = problem_from_blocked(np.zeros((6, 6), bool), (2, 2), (3, 3), goal_tolerance=1.5)
    res = plan(p)
    assert res.status == "solved" and res.steps == 0 and res.path.tolist() == [[2, 2]]


def test_the_live_hooks_see_every_step():
    p = problem_from_blocked(corridor(), (1, 1), (18, 7), goal_tolerance=0.0)
    frames, progress = [], []
    res = plan(p, {"iterations": 3}, on_step=frames.append, progress=lambda d, t: progress.append((d, t)))
    assert [f.step for f in frames] == list(range(res.steps + 1))
    assert all(np.array_equal(f.positions, res.frames[f.step]) for f in frames)
    assert [f.leader for f in frames] == res.leader.tolist()
    assert progress[-1] == (3, 3)


def test_every_k_th_frame_and_the_last():
    p = problem_from_blocked(corridor(), (1, 1), (18, 7), goal_tolerance=0.0)
    full = plan(p, {"iterations": 3})
    some = plan(p, {"iterations": 3}, record="every:7")
    steps = some.frame_steps.tolist()
    assert steps[:-1] == list(range(0, full.steps + 1, 7)) and steps[-1] == full.steps
    assert (some.frames == full.frames[steps]).all()
    assert plan(p, {"iterations": 3}, record="none").frames is None


def test_the_ants_start_in_the_nest():
    blocked = corridor()
    blocked[0:3, 3] = True
    p = problem_from_blocked(blocked, (1, 1), (18, 7), goal_tolerance=0.0)
    nest = nest_cells(p, 9)
    assert tuple(nest[0]) == (1, 1) and len({tuple(c) for c in nest}) == 9
    assert not blocked[nest[:, 1], nest[:, 0]].any()
    d = np.abs(nest - (1, 1))
    octile = d.max(axis=1) - d.min(axis=1) + np.sqrt(2) * d.min(axis=1)
    assert (np.diff(octile) >= -1e-12).all()
    tiny = np.ones((5, 5), bool)
    tiny[1:3, 1:3] = False
    with pytest.raises(InputError, match="only 4 free cells") as e:
        nest_cells(problem_from_blocked(tiny, (1, 1), (2, 2), goal_tolerance=0.0), 5)
    assert e.value.field == "ants"


def test_too_many_ants_for_the_memory_is_a_clear_error(monkeypatch):
    import swarmpath.planners.aco as pa

    monkeypatch.setattr(pa, "MAX_STATE_BYTES", 1000)
    p = problem_from_blocked(corridor(), (1, 1), (18, 7), goal_tolerance=0.0)
    with pytest.raises(InputError, match="6 ants on 20 x 9 cells need") as e:
        plan(p)
    assert e.value.field == "ants"


def test_options_are_checked_by_their_declaration():
    with pytest.raises(InputError, match=r"must be a number > 0 and <= 1, got 0") as e:
        make_planner("aco", {"rho": 0})
    assert e.value.field == "rho"
    with pytest.raises(InputError, match="mmas, elitist, as"):
        make_planner("aco", {"variant": "acs"})
    assert make_planner("aco", {"ants": "7"}).options.ants == 7
    assert get_spec("aco").agents_option == "ants" and get_spec("aco").knowledge == "grid"


def test_it_plans_blind_and_never_searches(monkeypatch):
    import swarmpath.kernels.search as ks
    import swarmpath.search.geodesic as sg

    def refuse(*a, **k):
        raise AssertionError("an exact search was called")

    for mod in (sg, ks):
        for name in dir(mod):
            if callable(getattr(mod, name)) and not name.startswith("_") and getattr(getattr(mod, name), "__module__",
                                                                                     "") == mod.__name__:
                monkeypatch.setattr(mod, name, refuse)
    blocked = corridor()
    p = problem_from_blocked(blocked, (1, 1), (18, 7), goal_tolerance=0.0).blind()
    with pytest.raises(KnowledgeError):
        _ = p.goal_distance
    res = ACOPlanner(ACOOptions(**FAST)).plan(p, np.random.default_rng(0))
    assert res.status == "solved" and is_valid_path(res.path, blocked)


def test_many_ants_in_a_narrow_world_keep_every_rule():
    """A crowded corridor one cell wide: ants queue, give way and squeeze, never break a rule."""
    blocked = np.ones((7, 30), bool)
    blocked[3, 1:29] = False
    blocked[1:6, 1:4] = False
    blocked[1:6, 26:29] = False
    p = problem_from_blocked(blocked, (2, 3), (27, 3), goal_tolerance=0.0)
    res = plan(p, {"ants": 14, "iterations": 6})
    assert res.status == "solved" and res.path_length == pytest.approx(25.0)
    assert motion_problems(res.frames, blocked) == []
    t = res.stats["ant_steps"]
    assert t["give_way"] + t["squeeze"] > 0


def test_a_goal_at_the_end_of_a_dead_end_does_not_jam():
    """Row 133 of rmtst01: the goal is a cell with one way in; the ant that leaves it has the right of way
    over those that come to it (they used to push it back in for 30,000 steps)."""
    from conftest import SHARED_MAPS

    from swarmpath.bench import load_scenarios

    scen = SHARED_MAPS / "rmtst01.map.scen"
    if not scen.exists():
        pytest.skip("benchmark map not available")
    m = load_scenarios([scen])[0]
    row = m.rows[133]
    p = problem_from_blocked(m.blocked, row.start, row.goal, goal_tolerance=0.0)
    res = solve(p, "aco", {}, rng=133, hooks=PlanHooks(recording=Recording("none")))
    assert res.status == "solved" and res.path_length == pytest.approx(row.optimal, rel=1e-5)
    assert res.steps < 10_000 and res.stats["ant_steps"]["gave_up"] == 0


@settings(max_examples=25, deadline=None)
@given(reachable_pairs(min_side=4, max_side=14, max_density=0.35), st.integers(0, 2**31 - 1))
def test_paths_are_valid_and_never_shorter_than_optimal(case, seed):
    blocked, start, goal, reach = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    res = plan(p, {"ants": max(1, min(5, reach // 3)), "iterations": 4}, seed=seed)
    assert is_valid_path(res.path, blocked) and tuple(res.path[0]) == start
    assert res.status == "solved"  # the walks are depth-first: they always arrive
    assert tuple(res.path[-1]) == goal
    optimal = float(geodesic_distance(blocked, goal)[start[1], start[0]])
    assert res.path_length >= optimal - 1e-9
    assert motion_problems(res.frames, blocked) == []


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 60))
def test_cutting_loops_is_the_reference_loop_removal(seed, k):
    rng = np.random.default_rng(seed)
    moves = np.array([(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (-1, -1)])
    path = np.cumsum(np.vstack([[5, 5], moves[rng.integers(0, len(moves), k)]]), axis=0).clip(0, 10)
    cells = Cells((11, 11))
    seen = np.zeros(cells.size, dtype=np.int64)
    flat = cells.flat(path)
    a = cells.coords(cut_loops(flat, seen, 1))
    b = cells.coords(cut_loops(flat, seen, 1 + len(path) + 1))  # a second call with a fresh token
    ref = remove_loops(path, (11, 11))
    assert a.tolist() == b.tolist() == ref.tolist()
    assert octile_length(a) <= octile_length(path) + 1e-9


def test_tally_names_match_the_kernel():
    assert TALLY.index("gave_up") == T_GAVE_UP and TALLY.index("exhausted") == T_EXHAUSTED


def test_ants_that_cannot_pass_in_a_corridor_leave_it_to_one_ant():
    # a corridor one cell wide from a dead-end start to a dead-end goal, no passing place: two
    # robots keep their order along it, so no ant can walk end to end; the run repeats with one ant
    blocked = np.array([[0, 1, 0, 1], [0, 1, 0, 0], [1, 0, 1, 0], [1, 1, 0, 0]], dtype=bool)
    p = problem_from_blocked(blocked, (2, 3), (2, 0), goal_tolerance=0.0)
    for ants in (2, 3):
        res = plan(p, {"ants": ants, "iterations": 4}, seed=0)
        assert res.status == "solved" and res.path_length == pytest.approx(5.0)
        assert res.stats["fallback"]["ants"] == ants and res.agents.robots == 1
        assert motion_problems(res.frames, blocked) == []
    wide = problem_from_blocked(np.zeros((6, 6), dtype=bool), (0, 0), (5, 5), goal_tolerance=0.0)
    assert "fallback" not in plan(wide, {"ants": 3, "iterations": 4}, seed=0).stats
