"""The web API in 3D: a ``.3dmap`` upload, runs of every planner that plans in 3D (the
registry's list), their events with voxel positions, the files, plotly.js served by the app,
and the bad input of 3D jobs."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

from swarmpath.planners.solve import dims_planners  # noqa: E402
from swarmpath.run import run  # noqa: E402
from swarmpath.web import WebSettings, create_app  # noqa: E402
from swarmpath.web.uploads import suggest_voxels  # noqa: E402
from swarmpath.world.sources import load_source  # noqa: E402

ROOT = Path(__file__).parent.parent
CUP = ROOT / "examples" / "voxels" / "cup32.3dmap"


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    app = create_app(WebSettings(data_dir=tmp_path_factory.mktemp("web3d"), figures=False, max_concurrent_runs=4))
    with TestClient(app) as c:
        yield c


@pytest.fixture(scope="module")
def world(client) -> dict:
    r = client.post("/api/import", files=[("files", ("cup32.3dmap", CUP.read_bytes()))])
    assert r.status_code == 200, r.text
    return r.json()


def finished(client, run_id: str, timeout: float = 120) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        info = client.get(f"/api/runs/{run_id}").json()
        if info["state"] in ("done", "failed", "cancelled"):
            return info
        time.sleep(0.05)
    raise AssertionError(f"run {run_id} did not finish")


def events(client, run_id: str) -> list[tuple[str, dict]]:
    with client.stream("GET", f"/api/runs/{run_id}/events") as s:
        text = "".join(s.iter_text())
    out = []
    for block in text.split("\n\n"):
        lines = dict(line.split(": ", 1) for line in block.splitlines() if ": " in line and not line.startswith(":"))
        if "event" in lines:
            out.append((lines["event"], json.loads(lines["data"])))
    return out


def test_a_3dmap_upload_is_a_3d_arena_with_free_connected_start_and_goal(world):
    blocked = load_source(CUP).blocked
    assert world["kind"] == "voxelmap" and world["name"] == "cup32.3dmap"
    arena = world["arena"]
    assert (arena["width"], arena["height"], arena["depth"]) == (32, 32, 32)
    cells = np.array(arena["obstacles"][0]["cells"])
    assert len(cells) == int(blocked.sum())
    assert blocked[cells[:, 2], cells[:, 1], cells[:, 0]].all()
    for v in (world["start"], world["goal"]):
        assert not blocked[v[2], v[1], v[0]]


def test_info_lists_each_planners_dims_from_the_registry(client):
    info = client.get("/api/info").json()
    three = [n for n in info["planners"] if 3 in info["dims"][n]]
    assert three == dims_planners(3) and {"pso", "astar", "apf"} <= set(three)
    assert all(info["planner_options"][n]["dims"] == info["dims"][n] for n in info["planners"])
    assert ".3dmap" in info["upload_extensions"]


@pytest.mark.parametrize("planner", dims_planners(3))
def test_every_3d_planner_runs_on_the_uploaded_world_as_the_cli_does(client, world, planner):
    params = {"planner": planner, "start": world["start"], "goal": world["goal"], "delay_ms": 0, "seed": 3}
    if planner == "pso":
        params["robots"] = 10
    r = client.post("/api/runs", json={"arena": world["arena"], "params": params})
    assert r.status_code == 201, r.text
    assert r.json()["dims"] == 3 and r.json()["grid"]["depth"] == 32
    info = finished(client, r.json()["id"])
    assert info["state"] == "done", info["error"]
    res = info["result"]
    assert res["success"] and res["end"] and len(res["start"]) == 3
    assert info["path"][0] == world["start"] and len(info["path"][-1]) == 3

    # the same run as `swarmpath run cup32.3dmap --planner P --start .. --goal .. --seed 3`
    opts = {"robots": 10} if planner == "pso" else {}
    cli = run(load_source(CUP), planner=planner, options=opts, seed=3, start=tuple(world["start"]),
                     goal=tuple(world["goal"]), figures=False)
    assert info["path"] == cli.result.path.tolist() and res["steps"] == cli.result.steps

    evs = events(client, info["id"])
    names = [e for e, _ in evs]
    assert names[0] == "hello" and names[-1] == "done"
    assert evs[0][1]["grid"]["depth"] == 32 and len(evs[0][1]["goal_cell"]) == 3
    steps = [d for e, d in evs if e == "step"]
    assert steps and all(len(p) == 3 for s in steps for p in s["positions"])
    robots = 10 if planner in ("pso", "aco") else 1  # the swarm and the colony move 10 robots by default
    assert all(len(s["positions"]) == robots for s in steps)
    last = steps[-1]
    assert last["trail"][-1] == info["path"][-1] or last["trail_len"] == res["steps"] + 1

    replay = client.get(f"/api/runs/{info['id']}/replay").json()
    assert np.shape(replay["frames"])[1:] == (robots, 3) and replay["path"] == info["path"]
    assert {"result.json", "trajectory.npz", "arena.toml"} <= set(info["files"])
    doc = client.get(f"/api/runs/{info['id']}/files/result.json").json()
    assert doc["dims"] == 3 and doc["path"] == info["path"]
    assert client.get(f"/api/runs/{info['id']}/arena").json()["depth"] == 32


def test_a_3d_run_with_figures_serves_the_3d_files(tmp_path, world):
    app = create_app(WebSettings(data_dir=tmp_path, figures=True))
    with TestClient(app) as c:
        r = c.post("/api/runs", json={"arena": world["arena"], "params": {
            "planner": "astar", "start": world["start"], "goal": world["goal"], "delay_ms": 0}})
        info = finished(c, r.json()["id"])
        assert info["state"] == "done", info["error"]
        assert {"view.html", "view3d.png"} <= set(info["files"])
        page = c.get(f"/api/runs/{info['id']}/files/view.html")
        assert page.status_code == 200 and b"plotly" in page.content.lower()
        assert c.get(f"/api/runs/{info['id']}/files/swarm.gif").status_code == 404


def test_plotly_js_is_served_by_the_app_from_the_installed_package(client):
    import plotly

    r = client.get("/static/vendor/plotly.min.js")
    assert r.status_code == 200 and "javascript" in r.headers["content-type"]
    shipped = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    assert r.content == shipped.read_bytes()
    page = client.get("/").text
    assert "/static/view3d.js" in page and "cdn" not in page.lower()


def job(world, **params) -> dict:
    return {"arena": world["arena"], "params": {"start": world["start"], "goal": world["goal"], **params}}


@pytest.mark.parametrize(("params", "field"), [
    ({"planner": "flat-2d"}, "params.planner"),
    ({"start": [0, 0]}, "params.start"),
    ({"goal": [40, 0, 0]}, "params.goal"),
    ({"sensing": 4}, "params.sensing"),
    ({"movers": 2}, "params.movers"),
    ({"steps": 10 ** 9}, "params.steps"),
    ({"robots": 10 ** 7}, "params.robots"),
])
def test_bad_3d_jobs_are_422_naming_the_field(client, world, params, field, flat_planner):
    r = client.post("/api/runs", json=job(world, **params))
    assert r.status_code == 422, r.text
    assert r.json()["field"] == field, r.json()


def test_a_voxel_world_counts_its_voxels_against_max_cells(tmp_path, world):
    app = create_app(WebSettings(data_dir=tmp_path, figures=False, max_cells=32 * 32 * 32 - 1))
    with TestClient(app) as c:
        r = c.post("/api/import", files=[("files", ("cup32.3dmap", CUP.read_bytes()))])
        assert r.status_code == 422 and "32768 voxels" in r.json()["detail"]
        r = c.post("/api/runs", json=job(world, planner="astar"))
        assert r.status_code == 422 and r.json()["field"] == "arena.resolution"


def test_2d_only_endpoints_refuse_a_3d_arena_and_2d_jobs_refuse_a_voxel(client, world):
    for path in ("/api/overlays/obstacle", "/api/arena/flatten"):
        r = client.post(path, json={"arena": world["arena"]})
        assert r.status_code == 422 and r.json()["field"] == "arena.depth"
    flat = {"width": 20, "height": 10, "start": {"type": "rectangle", "x": 1, "y": 1, "width": 3, "height": 3},
            "goal": {"type": "rectangle", "x": 15, "y": 5, "width": 3, "height": 3}}
    r = client.post("/api/runs", json={"arena": flat, "params": {"planner": "astar", "start": [1, 1, 1]}})
    assert r.status_code == 422 and r.json()["field"] == "params.start"
    r = client.post("/api/arena/check", json=job(world, planner="astar"))
    assert r.status_code == 200 and r.json()["dims"] == 3 and r.json()["grid"]["depth"] == 32
    r = client.post("/api/arena/export?format=toml", json={"arena": world["arena"]})
    assert r.status_code == 200 and "depth = 32" in r.text


def test_a_3dmap_upload_goes_alone_and_must_be_a_voxel_map(client):
    r = client.post("/api/import", files=[("files", ("a.3dmap", CUP.read_bytes())), ("files", ("b.map", b"x"))])
    assert r.status_code == 422 and r.json()["field"] == "files"
    r = client.post("/api/import", files=[("files", ("bad.3dmap", b"voxel 2 2\n"))])
    assert r.status_code == 422 and r.json()["source"] == "bad.3dmap"


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6), st.integers(1, 6), st.integers(1, 6), st.floats(0, 0.9), st.integers(0, 2 ** 31))
def test_suggested_voxels_are_free_and_in_one_region(x, y, z, density, seed):
    blocked = np.random.default_rng(seed).random((z, y, x)) < density
    start, goal = suggest_voxels(blocked)
    if blocked.all():
        assert (start, goal) == (None, None)
        return
    for v in (start, goal):
        assert not blocked[v[2], v[1], v[0]]
    labels, _ = ndimage.label(~blocked)
    assert labels[start[2], start[1], start[0]] == labels[goal[2], goal[1], goal[0]]
