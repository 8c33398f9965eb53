"""The web app's API: every endpoint, the caps, invalid input (422 with the field path, never 500)."""

from __future__ import annotations

import io
import json
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402
from PIL import Image  # noqa: E402

import swarmpath  # noqa: E402
from swarmpath.cli import main  # noqa: E402
from swarmpath.web import WebSettings, create_app  # noqa: E402
from swarmpath.outputs import MANIFEST  # noqa: E402
from swarmpath.web.runs import RUN_FILES  # noqa: E402
from swarmpath.web.server import is_loopback, serve  # noqa: E402
from swarmpath.web.uploads import suggest_zones  # noqa: E402
from swarmpath.world.arena_file import arena_from_dict, load_arena  # noqa: E402

ROOT = Path(__file__).parent.parent
from conftest import SHARED_MAPS  # noqa: E402

MAP = SHARED_MAPS / "rmtst01.map"


def small_arena(**changes) -> dict:
    """A 24 x 14 arena with one wall, runnable in a few dozen steps."""
    doc = {
        "version": 1, "name": "web test", "width": 24, "height": 14, "resolution": 1, "min_gap": 2,
        "start": {"type": "rectangle", "x": 1, "y": 8, "width": 4, "height": 4},
        "goal": {"type": "circle", "cx": 21, "cy": 3, "radius": 2},
        "obstacles": [{"type": "rectangle", "x": 10, "y": 0, "width": 3, "height": 9}],
    }
    doc.update(changes)
    return doc


def job(arena=None, **params) -> dict:
    return {"arena": arena or small_arena(), "params": {"robots": 8, "delay_ms": 0, **params}}


@pytest.fixture
def settings(tmp_path) -> WebSettings:
    return WebSettings(data_dir=tmp_path / "data", figures=False)


@pytest.fixture
def client(settings):
    with TestClient(create_app(settings)) as c:
        yield c


def wait_finished(client, run_id: str, timeout: float = 30.0) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        info = client.get(f"/api/runs/{run_id}").json()
        if info["state"] in ("done", "cancelled", "failed"):
            return info
        time.sleep(0.02)
    raise AssertionError(f"run {run_id} did not finish in {timeout} s: {info}")


def wait_state(client, run_id: str, state: str, timeout: float = 10.0) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        info = client.get(f"/api/runs/{run_id}").json()
        if info["state"] == state:
            return info
        time.sleep(0.01)
    raise AssertionError(f"run {run_id} never reached {state}: {info}")


def sse(text: str) -> list[tuple[str, dict]]:
    """Parse a server-sent event stream into (event, data) pairs."""
    out = []
    for block in text.split("\n\n"):
        lines = [ln for ln in block.split("\n") if ln and not ln.startswith(":")]
        if not lines:
            continue
        event = next(ln[7:] for ln in lines if ln.startswith("event: "))
        data = json.loads("".join(ln[6:] for ln in lines if ln.startswith("data: ")))
        out.append((event, data))
    return out


def assert_422(r, field: str, words: str = "") -> dict:
    assert r.status_code == 422, r.text
    body = r.json()
    assert body["field"] == field, body
    assert words.lower() in body["message"].lower(), body
    assert body["detail"].startswith(field) or body["source"], body
    return body


# --------------------------------------------------------------------------- page and info
def test_page_and_static_files(client):
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    for testid in ("arena-canvas", "tool-rectangle", "tool-circle", "tool-triangle", "tool-polygon", "tool-select",
                   "tool-start", "tool-goal", "undo", "redo", "run-button", "pause-button", "cancel-button",
                   "overlay-obstacle", "overlay-power", "save-arena", "file-input", "run-status", "help"):
        assert f'data-testid="{testid}"' in page.text, testid
    for name in ("app.js", "style.css"):
        assert client.get(f"/static/{name}").status_code == 200
    assert client.get("/static/../api.py").status_code == 404


def test_info_and_schema(client, settings):
    info = client.get("/api/info").json()
    assert info["version"] == swarmpath.__version__
    assert info["limits"]["max_robots"] == settings.max_robots
    assert set(info["fields"]) == set(swarmpath.FIELDS) and "pso" in info["planners"]
    assert info["defaults"]["robots"] == 30 and info["defaults"]["field"] == "geodesic"
    assert ".toml" in info["upload_extensions"] and ".map" in info["upload_extensions"]
    assert info["run_files"] == list(RUN_FILES)
    assert info["sensor_models"] == ["los", "disc"] and info["defaults"]["sensing"] == 0
    assert info["planner_options"]["dstar-lite"]["local"] is True and info["planner_options"]["astar"]["local"] is False
    schema = client.get("/api/schema").json()
    assert schema["title"] == "swarmpath arena" and "obstacles" in schema["properties"]


# --------------------------------------------------------------------------- arena check / export
def test_check_reports_the_grid(client):
    r = client.post("/api/arena/check", json=job())
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["grid"] == {"width": 24, "height": 14, "resolution": 1.0}
    assert body["start_cells"] == 16 and body["blocked_cells"] == 27
    assert arena_from_dict(body["arena"]) == arena_from_dict(small_arena())


@pytest.mark.parametrize("change, field, words", [
    (lambda a: a["obstacles"][0].update(width=-1), "arena.obstacles[0].width", "greater than 0"),
    (lambda a: a["obstacles"].append({"type": "hexagon"}), "arena.obstacles[1]", "unknown type"),
    (lambda a: a["obstacles"][0].update(colour="red"), "arena.obstacles[0].colour", "unknown field"),
    (lambda a: a.pop("start"), "arena.start", "missing"),
    (lambda a: a.update(width="wide"), "arena.width", "number"),
    (lambda a: a["obstacles"].append({"type": "circle", "cx": 30, "cy": 5, "radius": 2}), "arena.obstacles[1]", "outside"),
    (lambda a: a["obstacles"].append({"type": "triangle", "vertices": [[1, 1], [2, 2], [3, 3]]}),
     "arena.obstacles[1].vertices", "no area"),
    (lambda a: a.update(start={"type": "rectangle", "x": 9, "y": 2, "width": 4, "height": 4}), "arena.start", "overlaps"),
    (lambda a: a["obstacles"].append({"type": "rectangle", "x": 14, "y": 0, "width": 1, "height": 9}),
     "arena.obstacles", "min_gap"),
    (lambda a: a["obstacles"].append({"type": "rectangle", "x": 10, "y": 8, "width": 14, "height": 1}),
     "arena.goal", "cannot be reached"),
])
def test_invalid_arena_names_the_field(client, change, field, words):
    doc = small_arena()
    change(doc)
    assert_422(client.post("/api/arena/check", json=job(doc)), field, words)
    if field not in ("arena.start", "arena.goal", "arena.obstacles"):  # run checks are not needed to save
        assert_422(client.post("/api/runs", json=job(doc)), field, words)


JSON = st.recursive(st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=True)
                    | st.text(max_size=8), lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)
KEYS = st.sampled_from(["width", "height", "resolution", "min_gap", "start", "goal", "obstacles", "name", "version",
                        "type", "cx", "radius", "vertices", "rows", "x"])


@pytest.fixture(scope="module")
def shared_client(tmp_path_factory):
    with TestClient(create_app(WebSettings(data_dir=tmp_path_factory.mktemp("web"), figures=False))) as c:
        yield c


@given(key=KEYS, value=JSON, where=st.sampled_from(["top", "start", "obstacle"]))
def test_any_mangled_arena_is_a_422_or_fine_never_a_500(shared_client, key, value, where):
    doc = small_arena()
    target = {"top": doc, "start": doc["start"], "obstacle": doc["obstacles"][0]}[where]
    target[key] = value
    # encoded by hand: a mangled document may hold inf or NaN, which the client's encoder refuses
    body = json.dumps({"arena": doc, "params": {"robots": 4}})
    for url in ("/api/arena/check", "/api/arena/export", "/api/overlays/obstacle"):
        r = shared_client.post(url, content=body, headers={"content-type": "application/json"})
        assert r.status_code in (200, 422), (url, r.status_code, r.text)
        if r.status_code == 422:
            assert r.json()["field"].startswith("arena"), r.json()


@pytest.mark.parametrize("params, field, words", [
    ({"robots": "many"}, "params.robots", "integer"),
    ({"robots": 0}, "params.robots", "1..1000000"),
    ({"robots": 17}, "arena.start", "fewer than the 17 robots"),
    ({"c1": 9}, "params.c1", "[1, 4]"),
    ({"inertia": -0.5}, "params.inertia", "[0, 1]"),
    ({"field": "magnetic"}, "params.field", "allowed: ring, geodesic"),
    ({"planner": "ants"}, "params.planner", "allowed: pso"),
    ({"seed": -1}, "params.seed", "must be an integer 0..18446744073709551615"),
    ({"sensor_range": 99}, "params.sensor_range", "0..64"),
    ({"ring_spacing": 0.5}, "params.ring_spacing", "in [1, 1e+06]"),
    ({"sensing": 1e308}, "params.sensing", "in [0, 1e+06]"),
    ({"goal_tolerance": 1e308}, "params.goal_tolerance", "in [0, 1e+06]"),
    ({"goal_tolerance": -2}, "params.goal_tolerance", "must be in [0, 1e+06], got -2"),
    ({"wings": 2}, "params.wings", "unknown field"),
])
def test_invalid_params_name_the_field(client, params, field, words):
    assert_422(client.post("/api/runs", json=job(**params)), field, words)


def test_malformed_bodies_are_422(client):
    r = client.post("/api/arena/check", content=b'{"arena": ', headers={"content-type": "application/json"})
    assert_422(r, "(body)", "malformed JSON")
    assert_422(client.post("/api/arena/check", json={"arena": [1, 2]}), "arena", "dictionary")
    assert_422(client.post("/api/arena/check", json={"params": {}}), "arena", "missing")
    assert_422(client.post("/api/arena/check", json={**job(), "extra": 1}), "extra", "unknown field")


@pytest.mark.parametrize("fmt", ["toml", "json", "yaml"])
def test_export_round_trips(client, fmt, tmp_path):
    doc = small_arena(obstacles=[{"type": "polygon", "vertices": [[10, 1], [14, 2], [12, 7]]},
                                 {"type": "rectangle", "x": 3, "y": 1, "width": 2, "height": 3, "rotation": 30}])
    r = client.post(f"/api/arena/export?format={fmt}", json={"arena": doc})
    assert r.status_code == 200, r.text
    assert r.headers["content-disposition"] == f'attachment; filename="web_test.{fmt}"'
    path = tmp_path / f"a.{fmt}"
    path.write_bytes(r.content)
    assert load_arena(path) == arena_from_dict(doc)


def test_export_rejects_bad_format_and_arena(client):
    assert_422(client.post("/api/arena/export?format=xml", json={"arena": small_arena()}), "format", "toml")
    assert_422(client.post("/api/arena/export", json={"arena": small_arena(height=0)}), "arena.height", "greater than 0")
    # a work in progress (zone on an obstacle) can still be saved
    wip = small_arena(start={"type": "rectangle", "x": 9, "y": 2, "width": 4, "height": 4})
    assert client.post("/api/arena/export", json={"arena": wip}).status_code == 200


# --------------------------------------------------------------------------- import
def upload(client, *files):
    return client.post("/api/import", files=[("files", (name, data)) for name, data in files])


def test_import_arena_files(client):
    toml = (ROOT / "examples/arenas/paper_figure1.toml").read_bytes()
    body = upload(client, ("figure1.toml", toml)).json()
    assert body["kind"] == "arena" and body["name"] == "figure1.toml"
    assert arena_from_dict(body["arena"]) == load_arena(ROOT / "examples/arenas/paper_figure1.toml")
    doc = small_arena()
    assert arena_from_dict(upload(client, ("a.json", json.dumps(doc).encode())).json()["arena"]) == arena_from_dict(doc)
    assert arena_from_dict(upload(client, ("a.yaml", yaml.safe_dump(doc).encode())).json()["arena"]) == arena_from_dict(doc)


def test_import_bad_files_are_422_without_server_paths(client, tmp_path):
    r = upload(client, ("bad.toml", b"width = 10\nheight = \n"))
    assert r.status_code == 422 and r.json()["source"] == "bad.toml" and "malformed TOML" in r.json()["message"]
    assert_422(upload(client, ("a.json", json.dumps(small_arena(width=-3)).encode())), "width", "greater than 0")
    r = upload(client, ("notes.exe", b"MZ"))
    assert r.status_code == 422 and "unsupported file type" in r.json()["message"]
    r = upload(client, ("broken.map", b"type octile\nheight 3\nwidth 3\nmap\n...\n"))
    assert r.status_code == 422 and r.json()["source"] == "broken.map"
    assert str(tmp_path) not in r.text and "upload-" not in r.text
    r = upload(client, ("binary.toml", b"\xff\xfe\x00"))
    assert r.status_code == 422 and "UTF-8" in r.json()["message"]
    assert client.post("/api/import").status_code == 422


def test_import_ros_yaml_reads_only_its_uploaded_image(client):
    evil = b"image: ../../../../etc/passwd\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n" \
           b"occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    assert_422(upload(client, ("map.yaml", evil)), "image", "upload that image")
    assert_422(upload(client, ("map.yaml", evil.replace(b"../../../../etc/passwd", b"map.pgm"))), "image", "upload")


def test_import_ros_map_yaml_and_image(client):
    img = np.full((10, 16), 254, dtype=np.uint8)
    img[2:8, 6:9] = 0
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    meta = (b"image: room.png\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
            b"occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    r = upload(client, ("room.yaml", meta), ("room.png", buf.getvalue()))
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["kind"] == "ros" and body["name"] == "room.yaml"
    layer = body["layer"]
    assert layer["cells"] == [16, 10] and layer["resolution"] == 2.0 and layer["width"] == 8.0
    blocked = np.array([[c == "@" for c in row] for row in layer["raster"]["rows"]])
    assert (blocked == (img == 0)).all()


def test_import_movingai_map_as_obstacle_layer(client):
    if not MAP.exists():
        pytest.skip("the shared benchmark map is not here")
    body = upload(client, ("rmtst01.map", MAP.read_bytes())).json()
    assert body["kind"] == "movingai"
    layer = body["layer"]
    assert layer["cells"] == [182, 50] and layer["width"] == 182 and layer["resolution"] == 1
    rows = layer["raster"]["rows"]
    assert len(rows) == 50 and all(len(r) == 182 for r in rows)
    # the suggested zones make a runnable arena with the map as its obstacle layer
    doc = {"version": 1, "name": "rm", "width": layer["width"], "height": layer["height"],
           "resolution": layer["resolution"], "min_gap": 0, "start": layer["start"], "goal": layer["goal"],
           "obstacles": [layer["raster"]]}
    r = client.post("/api/arena/check", json={"arena": doc, "params": {"robots": 30}})
    assert r.status_code == 200, r.text


def test_import_png_map(client):
    img = np.full((20, 30), 255, dtype=np.uint8)
    img[5:15, 12:16] = 0
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    r = upload(client, ("walls.png", buf.getvalue()))
    assert r.status_code == 200, r.text
    layer = r.json()["layer"]
    assert layer["cells"] == [30, 20]
    blocked = np.array([[c == "@" for c in row] for row in layer["raster"]["rows"]])
    assert (blocked == (img == 0)).all()


def test_suggest_zones_lie_in_free_space():
    blocked = np.zeros((30, 40), dtype=bool)
    blocked[:, 18:22] = True
    blocked[25:, 18:22] = False  # one gap at the bottom
    start, goal = suggest_zones(blocked, 1.0, robots=30)
    arena = arena_from_dict({"width": 40, "height": 30, "min_gap": 0, "start": start, "goal": goal,
                             "obstacles": [{"type": "raster", "rows": ["".join("@" if b else "." for b in r)
                                                                       for r in blocked]}]})
    grid = swarmpath.build_grid(arena, robots=30)
    assert grid.start.sum() >= 30 and start["x"] == 0 and start["y"] == 0
    assert goal["x"] + goal["width"] == 40 and goal["y"] + goal["height"] == 30
    assert suggest_zones(np.ones((3, 3), dtype=bool), 1.0) == (None, None)


# --------------------------------------------------------------------------- overlays
def test_overlays_are_pngs_of_the_grid(client):
    r = client.post("/api/overlays/obstacle", json=job())
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    img = np.asarray(Image.open(io.BytesIO(r.content)))
    assert img.shape == (14, 24, 4)
    assert (img[0, 10, :3] == (40, 70, 200)).all() and img[0, 10, 3] == 255  # obstacle blue
    assert (img[0, 9, :3] == (0, 220, 230)).all()  # vicinity cyan
    assert img[13, 23, 3] == 0  # free cells are transparent
    wide = np.asarray(Image.open(io.BytesIO(client.post("/api/overlays/obstacle", json=job(sensor_range=3)).content)))
    assert (wide[0, 7, :3] == (0, 220, 230)).all() and wide[0, 6, 3] == 0
    for field in ("geodesic", "ring"):
        r = client.post("/api/overlays/power", json=job(field=field))
        assert r.status_code == 200
        assert np.asarray(Image.open(io.BytesIO(r.content))).shape == (14, 24, 3)
    # a zone on an obstacle still shows its matrix; bad input does not
    wip = small_arena(start={"type": "rectangle", "x": 9, "y": 2, "width": 4, "height": 4})
    assert client.post("/api/overlays/obstacle", json=job(wip)).status_code == 200
    assert_422(client.post("/api/overlays/power", json=job(field="magnetic")), "params.field", "allowed")
    assert client.post("/api/overlays/heat", json=job()).status_code == 422


# --------------------------------------------------------------------------- runs
def test_run_streams_steps_and_matches_the_library(client, settings):
    r = client.post("/api/runs", json=job(seed=4))
    assert r.status_code == 201, r.text
    info = r.json()
    # a small run may have finished already
    assert info["state"] in ("running", "writing", "done") and info["robots"] == 8 and info["grid"]["width"] == 24
    with client.stream("GET", f"/api/runs/{info['id']}/events") as s:
        assert s.headers["content-type"].startswith("text/event-stream")
        events = sse("".join(s.iter_text()))
    kinds = [e for e, _ in events]
    assert kinds[0] == "hello" and kinds[-1] == "done" and "step" in kinds
    done = events[-1][1]
    assert done["state"] == "done" and done["result"]["success"] is True
    trail = []
    for kind, data in events:
        if kind == "step":
            assert data["trail_from"] == len(trail)
            trail += data["trail"]
            assert len(data["positions"]) == 8 and 0 <= data["leader"] < 8
    # what the page saw is the run's record, and the same run as the library's
    result = json.loads(client.get(f"/api/runs/{info['id']}/files/result.json").content)
    assert trail == result["leader_trail"]
    lib = swarmpath.run(arena_from_dict(small_arena()), robots=8, seed=4, out=None, figures=False)
    assert result["path"] == lib.result.path.tolist() and result["steps"] == lib.result.steps
    assert done["path"] == result["path"]
    # files: only in the run's folder below the data directory
    assert set(done["files"]) == {"result.json", "trajectory.npz", "arena.toml"}
    folder = settings.data_dir / "runs" / info["id"]
    assert sorted(p.name for p in folder.iterdir()) == sorted([*done["files"], MANIFEST])  # and the file list
    npz = np.load(io.BytesIO(client.get(f"/api/runs/{info['id']}/files/trajectory.npz").content))
    assert npz["positions"].shape == (result["steps"] + 1, 8, 2)
    saved = tomllib.loads(client.get(f"/api/runs/{info['id']}/files/arena.toml").text)
    assert arena_from_dict(saved) == arena_from_dict(small_arena())
    listed = client.get("/api/runs").json()
    assert [x["id"] for x in listed] == [info["id"]] and "path" not in listed[0]


def known_cells(runs: list[int]) -> list[int]:
    """The flat cell indices of runs ``[start, length, ...]``."""
    return [c for a, n in zip(runs[::2], runs[1::2]) for c in range(a, a + n)]


def local_planners() -> list[str]:
    from swarmpath.planners import specs

    return [sp.name for sp in specs() if sp.local]


@pytest.mark.parametrize("planner", local_planners())
def test_a_sensing_run_streams_the_fog_and_the_movers(tmp_path, planner):
    """The step events carry only the cells that became known since the message before (runs of
    flat indices) and the movers' cells; together they are the run's known_at; belief.png is written."""
    from swarmpath.planners import get_spec

    extra = {"robots": 8} if get_spec(planner).agents_option == "robots" else {}
    with TestClient(create_app(WebSettings(data_dir=tmp_path))) as client:
        r = client.post("/api/runs", json={"arena": small_arena(), "params": {
            "planner": planner, "sensing": 3, "sensor_model": "disc", "movers": 2, "delay_ms": 5, "seed": 1, **extra}})
        assert r.status_code == 201, r.text
        run_id = r.json()["id"]
        assert r.json()["sensing"] == {"range": 3.0, "model": "disc"} and r.json()["movers"] == 2
        with client.stream("GET", f"/api/runs/{run_id}/events") as s:
            events = sse("".join(s.iter_text()))
        assert events[0][0] == "hello" and events[0][1]["sensing"] == {"range": 3.0, "model": "disc"}
        steps = [d for e, d in events if e == "step"]
        sent: list[int] = []
        for d in steps:
            cells = known_cells(d["known"])
            assert cells == sorted(cells) and len(d["movers"]) in (0, 2)  # (0: frames without the movers)
            sent += cells
        assert len(sent) == len(set(sent))  # each cell is sent once
        assert max(len(d["known"]) for d in steps) < 24 * 14  # runs, not the map
        info = wait_finished(client, run_id, timeout=60)
        assert info["state"] == "done" and "belief.png" in info["files"], info
        npz = np.load(io.BytesIO(client.get(f"/api/runs/{run_id}/files/trajectory.npz").content))
        assert sorted(sent) == np.flatnonzero(npz["known_at"].reshape(-1) >= 0).tolist()
        assert 0 < len(sent) < 24 * 14
        assert client.get(f"/api/runs/{run_id}/files/belief.png").content[:8] == b"\x89PNG\r\n\x1a\n"
        if planner == "dstar-lite":  # its live frames carry the fog and the movers (AgentFrame.local)
            assert all(len(d["movers"]) == 2 for d in steps)
            assert sum(1 for d in steps if d["known"]) > 2  # the fog lifts step by step, not at the end
            last = steps[-1]  # the movers streamed are where the trajectory has them
            assert sorted(map(tuple, last["movers"])) == sorted(map(tuple, npz["movers"][last["step"]].tolist()))


def test_a_run_without_sensing_streams_no_fog(client):
    run_id = client.post("/api/runs", json=job()).json()["id"]
    events = sse(client.get(f"/api/runs/{run_id}/events").text)
    assert events[0][1]["sensing"] is None
    assert all("known" not in d and d["movers"] == [] for e, d in events if e == "step")


@pytest.mark.parametrize("params, field, words", [
    ({"planner": "dstar-lite", "sensing": 0.5}, "params.sensing", ">= 1"),
    ({"planner": "dstar-lite", "sensing": -1}, "params.sensing", "must be in [0, 1e+06], got -1"),
    ({"planner": "dstar-lite", "sensing": 4, "sensor_model": "radar"}, "params.sensor_model", "los"),
    ({"planner": "dstar-lite", "movers": -1}, "params.movers", "must be an integer 0..1000000, got -1"),
    ({"planner": "dstar-lite", "movers": 201}, "params.movers", "at most 200"),
    ({"planner": "astar", "sensing": 4}, "params.sensing", "full knowledge"),
])
def test_invalid_sensing_params_name_the_field(client, params, field, words):
    assert_422(client.post("/api/runs", json={"arena": small_arena(), "params": params}), field, words)


def test_a_run_writes_every_file(tmp_path):
    with TestClient(create_app(WebSettings(data_dir=tmp_path))) as client:
        run_id = client.post("/api/runs", json=job()).json()["id"]
        info = wait_finished(client, run_id, timeout=60)
        voxel_only = ("view.html", "view3d.png", "obstacles_slices.png", "power_slices.png")
        want = [n for n in RUN_FILES if n != "belief.png" and n not in voxel_only]  # no sensing, a 2D arena
        assert info["state"] == "done" and info["files"] == want
        gif = client.get(f"/api/runs/{run_id}/files/swarm.gif")
        assert gif.status_code == 200 and gif.headers["content-type"] == "image/gif" and gif.content[:3] == b"GIF"
        assert 'filename="swarm.gif"' in gif.headers["content-disposition"]
        for name in ("path.png", "arena.png", "obstacle_matrix.png", "power_matrix.png"):
            assert client.get(f"/api/runs/{run_id}/files/{name}").content[:8] == b"\x89PNG\r\n\x1a\n"


def test_downloads_only_by_run_id_and_file_name(client):
    run_id = client.post("/api/runs", json=job()).json()["id"]
    wait_finished(client, run_id)
    for name in ("..%2F..%2Fetc%2Fpasswd", "..%2Fresult.json", "result.json%00", "swarm.gif", "secret.txt", "%2E%2E"):
        assert client.get(f"/api/runs/{run_id}/files/{name}").status_code == 404, name
    for name in ("../result.json", ".."):  # the client normalises these to other routes: never a file
        assert b"leader_trail" not in client.get(f"/api/runs/{run_id}/files/{name}").content
    for bad_id in ("0" * 32, "..", "not-a-run", run_id.upper()):
        assert client.get(f"/api/runs/{bad_id}").status_code == 404
        assert client.get(f"/api/runs/{bad_id}/files/result.json").status_code == 404
        assert client.get(f"/api/runs/{bad_id}/events").status_code == 404
        assert client.post(f"/api/runs/{bad_id}/cancel").status_code == 404
    body = client.get(f"/api/runs/{'0' * 32}").json()
    assert "no run" in body["message"]


def test_pause_resume_cancel(client):
    run_id = client.post("/api/runs", json=job(delay_ms=40, steps=500)).json()["id"]
    wait_state(client, run_id, "running")
    time.sleep(0.1)
    assert client.post(f"/api/runs/{run_id}/pause").json()["state"] == "paused"
    step = client.get(f"/api/runs/{run_id}").json()["step"]
    time.sleep(0.25)
    assert client.get(f"/api/runs/{run_id}").json()["step"] <= step + 1
    r = client.post(f"/api/runs/{run_id}/pause")
    assert r.status_code == 409 and "paused" in r.json()["message"]
    assert client.post(f"/api/runs/{run_id}/resume").json()["state"] == "running"
    assert client.post(f"/api/runs/{run_id}/cancel").status_code == 200
    info = wait_finished(client, run_id)
    assert info["state"] == "cancelled" and info["files"] == []
    assert client.get(f"/api/runs/{run_id}/files/result.json").status_code == 404
    assert client.post(f"/api/runs/{run_id}/resume").status_code == 409
    assert client.post(f"/api/runs/{run_id}/cancel").status_code == 409
    assert client.post(f"/api/runs/{run_id}/explode").status_code == 422
    # the stream of a finished run ends at once with its final state
    events = sse(client.get(f"/api/runs/{run_id}/events").text)
    assert events[-1][0] == "done" and events[-1][1]["state"] == "cancelled"


def test_cancel_a_paused_run(client):
    run_id = client.post("/api/runs", json=job(delay_ms=30, steps=500)).json()["id"]
    wait_state(client, run_id, "running")
    client.post(f"/api/runs/{run_id}/pause")
    client.post(f"/api/runs/{run_id}/cancel")
    assert wait_finished(client, run_id, timeout=5)["state"] == "cancelled"


def test_a_slow_run_does_not_block_another(client):
    slow = client.post("/api/runs", json=job(delay_ms=200, steps=500)).json()["id"]
    fast = client.post("/api/runs", json=job(seed=2)).json()["id"]
    assert wait_finished(client, fast)["state"] == "done"
    assert client.get(f"/api/runs/{slow}").json()["state"] == "running"
    client.post(f"/api/runs/{slow}/cancel")
    assert wait_finished(client, slow)["state"] == "cancelled"


# --------------------------------------------------------------------------- caps
def test_body_cap_is_413(tmp_path):
    with TestClient(create_app(WebSettings(data_dir=tmp_path, max_body_bytes=2000))) as client:
        big = job(small_arena(name="x" * 3000))
        r = client.post("/api/arena/check", json=big)
        assert r.status_code == 413 and "2000 bytes" in r.json()["message"]
        # a body without a declared length is counted as it streams in
        chunks = (json.dumps(big)[i:i + 500].encode() for i in range(0, 4000, 500))
        r = client.post("/api/arena/check", content=chunks, headers={"content-type": "application/json"})
        assert r.status_code == 413
        r = client.post("/api/import", files=[("files", ("a.map", b"." * 5000))])
        assert r.status_code == 413
        assert client.post("/api/arena/check", json=job()).status_code == 200


def test_grid_robot_step_and_delay_caps(tmp_path):
    s = WebSettings(data_dir=tmp_path, max_cells=1000, max_robots=10, max_steps=600, max_delay_ms=100, figures=False)
    with TestClient(create_app(s)) as client:
        assert_422(client.post("/api/runs", json=job(small_arena(resolution=2))), "arena.resolution", "at most 1000")
        assert_422(client.post("/api/arena/export", json={"arena": small_arena(width=100)}), "arena.resolution",
                   "at most 1000")
        assert_422(client.post("/api/runs", json=job(robots=11)), "params.robots", "at most 10 robots")
        assert_422(client.post("/api/runs", json=job(steps=601)), "params.steps", "at most 600 steps")
        assert_422(client.post("/api/runs", json=job(delay_ms=500)), "params.delay_ms", "at most 100 ms")
        # the default step limit (at least 1000) is over the cap: the message says what to do
        assert_422(client.post("/api/arena/check", json=job()), "params.steps", "set a lower step limit")
        assert client.post("/api/arena/check", json=job(steps=600)).status_code == 200
        img = np.zeros((40, 40), dtype=np.uint8) + 255
        buf = io.BytesIO()
        Image.fromarray(img).save(buf, format="PNG")
        r = upload(client, ("big.png", buf.getvalue()))
        assert r.status_code == 422 and "at most 1000" in r.json()["message"]
        too_many = [("files", (f"a{i}.toml", b"")) for i in range(5)]
        assert_422(client.post("/api/import", files=too_many), "files", "at most 4 files")


def test_concurrent_run_cap_is_429(tmp_path):
    with TestClient(create_app(WebSettings(data_dir=tmp_path, max_concurrent_runs=1, figures=False))) as client:
        first = client.post("/api/runs", json=job(delay_ms=100, steps=500)).json()["id"]
        r = client.post("/api/runs", json=job())
        assert r.status_code == 429 and "max_concurrent_runs = 1" in r.json()["message"]
        client.post(f"/api/runs/{first}/cancel")
        wait_finished(client, first)
        assert client.post("/api/runs", json=job()).status_code == 201


def test_run_time_cap_stops_the_run(tmp_path):
    with TestClient(create_app(WebSettings(data_dir=tmp_path, max_run_seconds=0.3, figures=False))) as client:
        run_id = client.post("/api/runs", json=job(delay_ms=50, steps=500)).json()["id"]
        info = wait_finished(client, run_id)
        assert info["state"] == "failed" and "run time cap of 0.3 s" in info["error"]
        assert 0 < info["step"] < 50


def test_old_runs_are_pruned(tmp_path):
    with TestClient(create_app(WebSettings(data_dir=tmp_path, max_kept_runs=2, figures=False))) as client:
        ids = []
        for seed in range(3):
            ids.append(client.post("/api/runs", json=job(seed=seed)).json()["id"])
            wait_finished(client, ids[-1])
        assert client.get(f"/api/runs/{ids[0]}").status_code == 404
        assert not (tmp_path / "runs" / ids[0]).exists()
        assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == sorted(ids[1:])


def test_default_data_dir_is_temporary_and_removed():
    app = create_app(WebSettings(figures=False))
    root = app.state.data_dir
    with TestClient(app) as client:
        run_id = client.post("/api/runs", json=job()).json()["id"]
        wait_finished(client, run_id)
        assert (root / "runs" / run_id / "result.json").is_file()
    assert not root.exists()


def test_settings_validate():
    with pytest.raises(swarmpath.InputError, match="max_robots"):
        WebSettings(max_robots=0)
    with pytest.raises(swarmpath.InputError, match="max_run_seconds"):
        WebSettings(max_run_seconds=float("nan"))


# --------------------------------------------------------------------------- serve
def test_serve_command_and_host_check(capsys):
    assert main(["serve", "--help"]) == 0
    assert "127.0.0.1" in capsys.readouterr().out
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.2") and not is_loopback("example.org")
    with pytest.raises(swarmpath.InputError, match="1..65535"):
        serve(port=70000)


def test_a_busy_port_is_one_line_before_the_url(capsys):
    import socket

    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        assert main(["serve", "--port", str(port)]) == 2
    out, err = capsys.readouterr()
    assert "http://" not in out  # no URL of a server that never started
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"127.0.0.1:{port}" in lines[0] and "--port" in lines[0]


def test_allowed_hosts_refuse_other_host_names(tmp_path):
    s = WebSettings(data_dir=tmp_path, allowed_hosts=("127.0.0.1", "localhost"))
    with TestClient(create_app(s), base_url="http://127.0.0.1:8000") as client:
        assert client.get("/api/info").status_code == 200
        assert client.get("/api/info", headers={"host": "localhost:8000"}).status_code == 200
        assert client.get("/api/info", headers={"host": "evil.example"}).status_code == 400


def test_a_bug_is_a_json_500_not_a_crash(settings, monkeypatch):
    import swarmpath.web.api as api

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(api, "make_problem", broken)
    with TestClient(create_app(settings), raise_server_exceptions=False) as client:
        r = client.post("/api/arena/check", json=job())
        assert r.status_code == 500 and "internal error: RuntimeError" in r.json()["message"]
        assert client.get("/api/info").status_code == 200
