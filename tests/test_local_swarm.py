"""The sensing swarm (issue 14): every motion rule against the true map and the movers, the compiled
engine against the reference step, one field for the personal bests and the leader, and arrival."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from conftest import reachable_pairs
from hypothesis import assume, given
from hypothesis import strategies as st

from swarmpath.errors import InputError
from swarmpath.planners import PlanHooks, check_planner, get_spec
from swarmpath.planners.check import unreachable_problem
from swarmpath.planners.contract import result_document, trajectory_arrays
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_blocked
from swarmpath.sensing import RepairableGeodesic, RepairableRing, SensorModel
from swarmpath.swarm.local import FOLLOWERS, LocalSwarm, run_local_swarm
from swarmpath.swarm.params import SwarmParams
from swarmpath.swarm.simulate import Recording
from swarmpath.swarm.state import formation, leader_of
from swarmpath.world.movers import DiscMover, random_walkers

SENSORS = st.builds(SensorModel, st.integers(1, 8).map(float) | st.sampled_from([1.5, 2.5]),
                    st.sampled_from(["los", "disc"]))


def local_case(draw_case, sensor, walkers, robots):
    """A local problem on a drawn map, the robots' start cells, or None when the map is too small."""
    blocked, start, goal, reach = draw_case
    assume(reach >= robots + 2)
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0, step_limit=400)
    cells = formation(~blocked, start, robots, blocked)
    movers = ()
    if walkers:
        try:  # away from the robots and the goal; a map too small for them has none
            movers = random_walkers(walkers, blocked, [*cells.tolist(), goal], seed=3, margin=1)
        except InputError:
            movers = ()
    return p.with_world(sensor=sensor, movers=movers, mover_seed=5), cells


def test_pso_is_a_local_planner_and_passes_the_checker():
    spec = get_spec("pso")
    assert spec.local and spec.options.model_fields["followers"].default == "frontier"
    assert set(FOLLOWERS) == {"frontier", "dstar", "nearest", "paper"}
    assert check_planner("pso").ok


@given(reachable_pairs(max_side=14, max_density=0.35), SENSORS, st.integers(0, 2), st.integers(1, 10),
       st.sampled_from(FOLLOWERS), st.integers(0, 2**16))
def test_every_step_keeps_every_motion_rule_against_the_true_map_and_the_movers(case, sensor, walkers, robots,
                                                                                 followers, seed):
    q, cells = local_case(case, sensor, walkers, robots)
    swarm = LocalSwarm(q, cells, SwarmParams(robots=robots), np.random.default_rng(seed), followers=followers,
                       validate=True)
    world = swarm.world
    for _ in range(60):
        before = swarm.positions.copy()
        sensed = world.belief.sensed_now.copy() if world.sensor is not None else None
        after = swarm.advance()
        # validate=True: on the true map (free cell, one cell, no corner cut), robots apart (no shared
        # cell, swap or crossing), movers apart (no shared cell, swap or crossing), and every move one
        # the world allowed at that step (onto cells sensed then, believed free, free of movers)
        assert world.violations == [], world.violations[:3]
        if sensed is not None:
            moved = np.flatnonzero((after != before).any(axis=1))
            w = q.grid.shape[1]
            assert np.isin(after[moved, 1] * w + after[moved, 0], sensed).all()  # never an unsensed cell
        if world.first_arrival is not None:
            break


@given(reachable_pairs(max_side=12, max_density=0.35), SENSORS, st.integers(0, 2), st.integers(1, 8),
       st.just("paper"), st.sampled_from(["geodesic", "ring"]), st.integers(0, 2**16))
def test_the_compiled_engine_walks_the_reference_steps_trajectory(case, sensor, walkers, robots, followers, field,
                                                                   seed):
    q, cells = local_case(case, sensor, walkers, robots)
    params = SwarmParams(robots=robots)
    runs = [run_local_swarm(q, cells, params, np.random.default_rng(seed), engine=engine, field=field,
                            followers=followers, recording=Recording("all"))
            for engine in ("fast", "reference")]
    a, b = runs
    assert (a.reason, a.steps, a.arrival) == (b.reason, b.steps, b.arrival)
    assert np.array_equal(a.frames, b.frames) and np.array_equal(a.trail, b.trail)
    assert np.array_equal(a.leader, b.leader) and np.array_equal(a.visited, b.visited)
    assert np.array_equal(a.final.velocities, b.final.velocities)
    assert np.array_equal(a.final.pbest_power, b.final.pbest_power)
    ta, tb = a.world.mover_track(), b.world.mover_track()
    assert (ta is None and tb is None) or np.array_equal(ta, tb)


@pytest.mark.parametrize("followers", ["paper"])
@pytest.mark.parametrize("field", ["geodesic", "ring"])
def test_with_movers_the_compiled_engine_walks_the_reference_steps_trajectory(followers, field):
    q = replace(moving_problem(), given_step_limit=150)
    cells = formation(~q.grid.blocked, q.start_cell, 12, q.grid.blocked)
    a, b = (run_local_swarm(q, cells, SwarmParams(robots=12), np.random.default_rng(3), engine=engine, field=field,
                            followers=followers, recording=Recording("all"), validate=True)
            for engine in ("fast", "reference"))
    assert a.steps > 10 and a.world.movers is not None
    assert np.array_equal(a.frames, b.frames) and np.array_equal(a.world.mover_track(), b.world.mover_track())
    assert a.world.violations == [] and b.world.violations == []


@given(reachable_pairs(max_side=12, max_density=0.35), SENSORS, st.integers(0, 1), st.integers(1, 8),
       st.sampled_from(FOLLOWERS), st.sampled_from(["fast", "reference"]), st.integers(0, 2**16))
def test_personal_bests_and_the_leader_compare_powers_of_one_field(case, sensor, walkers, robots, followers,
                                                                    engine, seed):
    """After every repair the remembered powers are those of a full rebuild on the same believed map."""
    q, cells = local_case(case, sensor, walkers, robots)
    swarm = LocalSwarm(q, cells, SwarmParams(robots=robots), np.random.default_rng(seed), engine=engine,
                       followers=followers)
    for _ in range(40):
        rebuilt = RepairableGeodesic.for_problem(q, belief=swarm.world.belief).power
        pos, pb = swarm.positions, swarm.pbest
        if swarm.team is None:  # the team rules keep no personal bests
            assert np.array_equal(swarm.pbest_power, rebuilt[pb[:, 1], pb[:, 0]])
        assert swarm.leader == leader_of(rebuilt[pos[:, 1], pos[:, 0]], pos, q.grid.goal_cell)
        if swarm.fast is not None:
            assert np.array_equal(swarm.fast.pnow, rebuilt[pos[:, 1], pos[:, 0]])
            assert swarm.fast.leader == swarm.leader
        if swarm.world.first_arrival is not None:
            break
        swarm.advance()


def test_the_ring_field_is_the_rebuild_of_the_believed_map_too():
    blocked = np.zeros((12, 20), bool)
    blocked[2:10, 9] = True
    q = problem_from_blocked(blocked, (2, 6), (17, 6), goal_tolerance=0).with_world(sensor=SensorModel(3, "los"))
    cells = formation(~blocked, (2, 6), 6, blocked)
    swarm = LocalSwarm(q, cells, SwarmParams(robots=6), np.random.default_rng(0), field="ring", followers="paper")
    for _ in range(30):
        rebuilt = RepairableRing.for_problem(q, belief=swarm.world.belief).power
        assert np.array_equal(swarm.power, rebuilt)
        pb = swarm.pbest
        assert np.array_equal(swarm.pbest_power, rebuilt[pb[:, 1], pb[:, 0]])
        swarm.advance()


@given(reachable_pairs(max_side=14, max_density=0.35), SENSORS, st.integers(1, 10), st.sampled_from(FOLLOWERS))
def test_every_reachable_goal_is_reached_with_sensing(case, sensor, robots, followers):
    q, _ = local_case(case, sensor, 0, robots)
    r = solve(q, "pso", {"robots": robots, "followers": followers}, hooks=PlanHooks(recording=Recording("none")))
    assert (r.status, r.reason) == ("solved", "goal")
    assert r.summary["first_arrival_step"] == r.steps
    assert q.at_goal(r.path[-1]) and tuple(r.path[0]) == q.start_cell


@given(reachable_pairs(max_side=14, max_density=0.3), SENSORS, st.integers(1, 3), st.integers(1, 6))
def test_walkers_never_make_a_reachable_goal_look_unreachable(case, sensor, walkers, robots):
    q, _ = local_case(case, sensor, walkers, robots)
    r = solve(q, "pso", {"robots": robots}, hooks=PlanHooks(recording=Recording("none")))
    assert r.status != "failed", r.reason  # walkers may stand in the way; only the known walls prove a cut
    if r.status == "solved":
        assert q.at_goal(r.path[-1])


@pytest.mark.parametrize("followers", FOLLOWERS)
def test_the_same_seed_gives_the_same_result_and_files(followers):
    q = moving_problem()
    docs, arrays = [], []
    for _ in range(2):
        r = solve(q, "pso", {"robots": 12, "followers": followers}, rng=7)
        doc = result_document(q, r, seed=7, wall_time_s=0.0)
        doc.pop("repair_time_s")
        docs.append(json.dumps(doc, sort_keys=True))
        arrays.append(trajectory_arrays(q, r))
    assert docs[0] == docs[1]
    assert arrays[0].keys() == arrays[1].keys()
    for k in arrays[0]:
        assert np.array_equal(arrays[0][k], arrays[1][k]), k
    other = solve(q, "pso", {"robots": 12, "followers": followers}, rng=8)
    if followers == "paper":  # PSO draws from the seed
        assert not np.array_equal(other.trail, r.trail) or other.steps != r.steps
    else:  # the team rules draw nothing (the movers draw from their own seed)
        assert np.array_equal(other.trail, r.trail) and other.steps == r.steps


def moving_problem():
    blocked = np.zeros((16, 24), bool)
    blocked[3:13, 11] = True
    p = problem_from_blocked(blocked, (2, 8), (21, 8), goal_tolerance=0)
    movers = (DiscMover(1, ((16, 2), (16, 13)), speed=0.5, mode="bounce"),
              *random_walkers(3, blocked, [(2, 8), (21, 8)], seed=2))
    return p.with_world(sensor=SensorModel(3, "los"), movers=movers, mover_seed=11)


def test_with_movers_the_swarm_arrives_and_writes_the_local_outputs():
    q = moving_problem()
    seen = []
    r = solve(q, "pso", {"robots": 12}, hooks=PlanHooks(recording=Recording("every", 5), on_step=seen.append))
    assert r.status == "solved" and r.parameters["followers"] == "frontier"
    assert [f.step for f in seen] == list(range(r.steps + 1))
    doc = json.loads(json.dumps(result_document(q, r, seed=0, wall_time_s=0.0)))
    for key in ("sensing", "sensor_model", "first_arrival_step", "distance_travelled", "known_fraction", "repairs",
                "repair_time_s"):
        assert key in doc, key
    assert doc["sensing"] == 3.0 and doc["sensor_model"] == "los" and doc["first_arrival_step"] == r.steps
    d = doc["distance_travelled"]
    assert d["first"] >= r.path_length - 1e-9 - 3 and d["total"] >= d["first"]  # the formation starts near
    assert 0 < doc["known_fraction"] < 1 and doc["repairs"] >= 1
    assert doc["repair_time_s"]["max"] <= doc["repair_time_s"]["total"]
    arrays = trajectory_arrays(q, r)
    assert arrays["known_at"].dtype == np.int32 and arrays["known_at"].shape == q.grid.shape
    assert arrays["movers"].shape == (r.steps + 1, 4, 2)
    assert (arrays["known_at"][r.path[:, 1], r.path[:, 0]] >= 0).all()  # the path runs over sensed cells


def test_without_a_sensor_or_movers_the_full_knowledge_path_runs():
    p = moving_problem().with_world()
    r = solve(p, "pso", {"robots": 12})
    assert "sensing" not in r.summary and "followers" not in r.parameters
    assert r.agents.known_at is None and r.agents.movers is None


def test_movers_without_a_sensor_are_full_knowledge_of_a_changing_map():
    q = moving_problem()
    r = solve(q.with_world(movers=q.movers, mover_seed=11), "pso", {"robots": 12})
    assert r.status == "solved" and r.summary["known_fraction"] == 1.0 and r.summary["sensing"] is None


def test_an_unreachable_goal_fails_once_the_sensed_walls_prove_it():
    p = unreachable_problem()
    for q in (p.with_world(sensor=SensorModel(2, "disc")),
              p.with_world(sensor=SensorModel(1, "los"), movers=random_walkers(2, p.grid.blocked, [(1, 4)], seed=0))):
        r = solve(q, "pso", {"robots": 3})
        assert (r.status, r.reason) == ("failed", "unreachable") and len(r.path) == 1


def test_bad_input_names_the_field():
    q = moving_problem()
    with pytest.raises(InputError, match="followers"):
        LocalSwarm(q, np.array([[2, 8]]), SwarmParams(robots=1), np.random.default_rng(0), followers="nobody")
    with pytest.raises(InputError, match="vicinity_cost"):
        solve(q, "pso", {"robots": 2, "vicinity_cost": 1.0})


def test_live_frames_carry_what_is_known_and_the_movers():
    # what the web app draws live as the fog: each frame's known cells are those known by its step
    blocked = np.zeros((16, 16), dtype=bool)
    blocked[4:12, 8] = True
    p = problem_from_blocked(blocked, (1, 1), (14, 14), goal_tolerance=0.0)
    movers = random_walkers(1, blocked, [(1, 1), (14, 14)], seed=3, margin=1)
    q = p.with_world(sensor=SensorModel(3.0, "los"), movers=movers, mover_seed=5)
    seen = []

    def on_step(frame):
        assert frame.known_at is not None and frame.movers is not None and len(frame.movers) == 1
        known = frame.known_at >= 0
        assert (frame.known_at[known] <= frame.step).all()
        seen.append((frame.step, int(known.sum())))

    r = solve(q, "pso", {"robots": 4}, hooks=PlanHooks(recording=Recording("none"), on_step=on_step))
    assert r.success and seen[0][0] == 0 and len(seen) == r.steps + 1
    assert [k for _, k in seen] == sorted(k for _, k in seen)  # the known map only grows
