"""What the web workbench asks of the server and of the planners: live layers of a planner's
search, the planner's own progress, a finished run's replay, start and goal cells as run
parameters, shapes turned into cells, ``.scen`` uploads."""

from __future__ import annotations

import io
import json
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402
from PIL import Image  # noqa: E402

from swarmpath.planners import AgentFrame, PlanHooks  # noqa: E402
from swarmpath.planners.solve import solve  # noqa: E402
from swarmpath.problem import problem_from_arena  # noqa: E402
from swarmpath.sensing.setup import local_problem  # noqa: E402
from swarmpath.swarm.simulate import Recording  # noqa: E402
from swarmpath.viz.colours import SEARCH_COLOURS, search_overlay  # noqa: E402
from swarmpath.web import WebSettings, create_app  # noqa: E402
from swarmpath.world.arena_file import arena_from_dict  # noqa: E402
from swarmpath.world.grid import rasterise  # noqa: E402
from swarmpath.world.maps import read_scen  # noqa: E402

from test_web_api import small_arena  # noqa: E402

DATA = Path(__file__).parent / "data"


def job(arena=None, **params) -> dict:
    return {"arena": arena or small_arena(), "params": {"delay_ms": 0, **params}}


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(WebSettings(data_dir=tmp_path_factory.mktemp("data"), figures=False))) as c:
        yield c


def finished(client, run_id: str, timeout: float = 60.0) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        info = client.get(f"/api/runs/{run_id}").json()
        if info["state"] in ("done", "cancelled", "failed"):
            return info
        time.sleep(0.02)
    raise AssertionError(f"run {run_id} did not finish: {info}")


def run(client, **params) -> dict:
    r = client.post("/api/runs", json=job(**params))
    assert r.status_code == 201, r.text
    info = finished(client, r.json()["id"])
    assert info["state"] == "done", info
    return info


def problem(sensing: float = 0.0):
    arena = arena_from_dict(small_arena())
    p = problem_from_arena(arena, robots=1)
    return local_problem(p, sensing=sensing, sensor_model="disc", movers=0, arena_movers=(), seed=0) if sensing else p


# --------------------------------------------------------------------------- the planners report what they explore
def test_dstar_lite_reports_its_expanded_cells_live_and_in_its_result():
    frames: list[AgentFrame] = []
    p = problem(sensing=3)
    live = solve(p, "dstar-lite", hooks=PlanHooks(recording=Recording("all"), on_step=frames.append))
    quiet = solve(p, "dstar-lite")
    assert np.array_equal(live.path, quiet.path) and live.steps == quiet.steps  # watching changes nothing
    layer = live.layers["expanded"]
    assert layer.shape == p.grid.shape
    expanded = np.isfinite(layer)
    assert expanded.any() and (layer[expanded] >= 0).all()
    assert (layer[expanded & p.grid.goal] == 0).any()  # the search runs from the goal cells
    known_walls = p.grid.blocked & (live.agents.known_at >= 0)
    assert known_walls.any() and not (expanded & known_walls).any()  # walls it has sensed are not expanded
    counts = [np.isfinite(f.layers["expanded"]).sum() for f in frames if f.layers]
    assert len(counts) == live.steps and counts[-1] == expanded.sum()
    assert np.array_equal(np.isfinite(frames[-1].layers["expanded"]), expanded)


def test_the_ant_colony_reports_its_pheromone_live():
    frames: list[AgentFrame] = []
    p = problem()
    live = solve(p, "aco", hooks=PlanHooks(on_step=frames.append), rng=3)
    quiet = solve(p, "aco", rng=3)
    assert np.array_equal(live.path, quiet.path)
    seen = [f.layers["pheromone"] for f in frames if f.layers]
    assert seen and all(s.shape == p.grid.shape for s in seen)
    free = ~p.grid.blocked
    assert np.allclose(seen[-1][free], live.layers["pheromone"][free])


@given(hnp.arrays(np.float64, (5, 7), elements=st.one_of(st.just(np.nan), st.floats(-1, 1e6))),
       st.sampled_from(["expanded", "pheromone", "visits"]))
def test_a_search_overlay_is_clear_exactly_where_the_layer_says_nothing(layer, name):
    img = search_overlay(layer, name)
    assert img.shape == (5, 7, 4) and img.dtype == np.uint8
    shown = np.isfinite(layer) if name == "expanded" else np.isfinite(layer) & (layer > 0)
    assert np.array_equal(img[..., 3] > 0, shown)
    assert (img[shown][:, :3] == SEARCH_COLOURS[name]).all()


# --------------------------------------------------------------------------- runs: layers, progress, replay
def test_a_run_serves_its_layers_as_pngs(client):
    info = run(client, planner="astar", expand="cells")
    r = client.get(f"/api/runs/{info['id']}/layers/expanded")
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    img = np.asarray(Image.open(io.BytesIO(r.content)))
    assert img.shape == (14, 24, 4)
    lib = solve(problem_from_arena(arena_from_dict(small_arena()), robots=1), "astar", {"expand": "cells"})
    assert np.array_equal(img[..., 3] > 0, np.isfinite(lib.layers["expanded"]))
    assert client.get(f"/api/runs/{info['id']}/layers/nonsense").status_code == 404


def test_a_run_streams_the_planners_own_progress(client):
    r = client.post("/api/runs", json=job(planner="aco", iterations=6))
    run_id = r.json()["id"]
    with client.stream("GET", f"/api/runs/{run_id}/events") as s:
        text = "".join(s.iter_text())
    steps = [json.loads(b.split("data: ", 1)[1]) for b in text.split("\n\n") if b.startswith("event: step")]
    progress = [tuple(s["progress"]) for s in steps if s["progress"]]
    assert progress and all(total == 6 and 0 <= done <= 6 for done, total in progress)
    assert any("pheromone" in s["layers"] for s in steps)


@pytest.mark.parametrize("planner", ["pso", "astar"])
def test_the_replay_of_a_run_is_its_record(client, planner):
    info = run(client, planner=planner, **({"robots": 6} if planner == "pso" else {}))
    doc = client.get(f"/api/runs/{info['id']}/replay").json()
    result = json.loads(client.get(f"/api/runs/{info['id']}/files/result.json").content)
    steps = info["result"]["steps"]
    assert doc["steps"] == list(range(steps + 1))
    assert len(doc["frames"]) == steps + 1 and len(doc["trail"]) == steps + 1 and len(doc["leader"]) == steps + 1
    assert doc["trail"] == result["leader_trail"] and doc["path"] == result["path"]
    for k in (0, steps // 2, steps):
        assert doc["frames"][k][doc["leader"][k]] == doc["trail"][k]
    assert doc["known_at"] is None


def test_the_replay_of_a_sensing_run_has_the_fog(client):
    info = run(client, planner="dstar-lite", sensing=3, sensor_model="disc")
    doc = client.get(f"/api/runs/{info['id']}/replay").json()
    known = np.array(doc["known_at"])
    assert known.shape == (14 * 24,)
    assert 0 < (known == 0).sum() < (known >= 0).sum() and known.max() <= info["result"]["steps"]


def test_the_replay_waits_for_the_planner(client):
    r = client.post("/api/runs", json=job(planner="astar", delay_ms=200))
    run_id = r.json()["id"]
    assert client.post(f"/api/runs/{run_id}/pause").status_code in (200, 409)
    got = client.get(f"/api/runs/{run_id}/replay")
    assert got.status_code in (200, 409)  # a path planner has its record before it is walked
    client.post(f"/api/runs/{run_id}/resume")
    client.post(f"/api/runs/{run_id}/cancel")
    finished(client, run_id)


# --------------------------------------------------------------------------- start and goal cells, cells for shapes
def test_start_and_goal_cells_replace_the_zones(client):
    info = run(client, planner="astar", start=[2, 2], goal=[20, 12], goal_tolerance=0)
    assert info["result"]["start"] == [2, 2] and info["result"]["end"] == [20, 12] and info["goal_cell"] == [20, 12]
    bad = client.post("/api/arena/check", json=job(start=[11, 3]))  # inside the wall
    assert bad.status_code == 422 and bad.json()["field"].startswith("params.start"), bad.json()
    zone = client.post("/api/arena/check", json=job(arena=small_arena(start={"type": "circle", "cx": 11, "cy": 3, "radius": 1})))
    assert zone.status_code == 422 and zone.json()["field"].startswith("arena"), zone.json()


def test_flatten_turns_every_shape_into_cells(client):
    doc = small_arena(obstacles=[{"type": "rectangle", "x": 10, "y": 0, "width": 3, "height": 9},
                                 {"type": "circle", "cx": 18, "cy": 10, "radius": 2.5}])
    r = client.post("/api/arena/flatten", json={"arena": doc})
    assert r.status_code == 200, r.text
    flat = r.json()["arena"]
    assert [o["type"] for o in flat["obstacles"]] == ["raster"]
    assert np.array_equal(rasterise(arena_from_dict(flat))[0], rasterise(arena_from_dict(doc))[0])
    assert flat["start"] == doc["start"] and flat["goal"] == doc["goal"]


# --------------------------------------------------------------------------- .scen uploads
def test_a_scen_upload_is_its_rows(client):
    path = DATA / "rooms120.map.scen"
    r = client.post("/api/import", files=[("files", (path.name, path.read_bytes()))])
    assert r.status_code == 200, r.text
    doc = r.json()
    rows = read_scen(path)
    assert doc["kind"] == "scen" and doc["name"] == path.name and len(doc["scenarios"]) == len(rows)
    first = doc["scenarios"][0]
    assert first == {"row": 0, "bucket": rows[0].bucket, "map": rows[0].map_name, "width": 120, "height": 120,
                     "start": list(rows[0].start), "goal": list(rows[0].goal), "optimal": rows[0].optimal}


def test_bad_scen_uploads_are_one_clear_422(client):
    r = client.post("/api/import", files=[("files", ("x.scen", b"version 1\n0\tx.map\t5\t4\t9\t1\t3\t1\t2\n"))])
    assert r.status_code == 422 and "start x" in r.json()["message"] and r.json()["field"] == "line 2", r.json()
    r = client.post("/api/import", files=[("files", ("x.scen", b"version 1\n")), ("files", ("x.map", b"type octile\n"))])
    assert r.status_code == 422 and r.json()["field"] == "files"


# --------------------------------------------------------------------------- the order of a search
@pytest.mark.parametrize("expand", ["cells", "jump_points"])
def test_astar_says_the_order_it_expanded_in(expand):
    from swarmpath.kernels import astar as ka

    p = problem_from_arena(arena_from_dict(small_arena()), robots=1, goal_tolerance=0)
    res = solve(p, "astar", {"expand": expand})
    order, g = res.explored, res.layers["expanded"]
    assert order.shape == p.grid.shape
    assert np.array_equal(order > 0, np.isfinite(g))  # the expanded nodes, and only those
    ranks = np.sort(order[order > 0])
    assert np.array_equal(ranks, np.arange(1, res.stats["expanded"] + 1))
    ys, xs = np.nonzero(order)
    by_rank = np.argsort(order[ys, xs])
    gx, gy = p.goal_cell
    f = [g[y, x] + ka.heuristic(0, x, y, gx, gy, 0.0) for x, y in zip(xs[by_rank], ys[by_rank])]
    assert all(b >= a - 1e-9 for a, b in zip(f, f[1:]))  # A* expands in order of f = g + h


def test_a_path_planners_search_is_shown_spreading_before_its_walk(client):
    r = client.post("/api/runs", json=job(planner="astar", expand="cells", delay_ms=30))
    run_id = r.json()["id"]
    counts = []
    while True:
        got = client.get(f"/api/runs/{run_id}/layers/expanded")
        if got.status_code == 200:
            counts.append(int((np.asarray(Image.open(io.BytesIO(got.content)))[..., 3] > 0).sum()))
        if client.get(f"/api/runs/{run_id}").json()["state"] in ("done", "cancelled", "failed"):
            break
        time.sleep(0.01)
    lib = solve(problem_from_arena(arena_from_dict(small_arena()), robots=1), "astar", {"expand": "cells"})
    assert counts[-1] == lib.stats["expanded"]
    assert counts == sorted(counts) and 0 < counts[0] < counts[-1]  # it grows, from a few cells to all
