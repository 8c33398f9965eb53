"""A property-based fuzz of the web API over its OpenAPI schema: no request gets a 5xx answer.

schemathesis draws requests for every operation of the app's own OpenAPI document, both
ones that fit the schema (positive) and ones that break it (negative: wrong types, values
out of range, missing or unknown fields). Two places of the document are widened so the
fuzz reaches past the first check: a job's ``arena`` may be any document of the arena
JSON Schema or one of the shipped arenas, and its ``params`` any set of one planner's
options (each planner's declaration is a JSON Schema). The property: the status is below
500 and an error answer is JSON whose ``detail`` is one line. Runs started by the fuzz
are small and short (the server's caps: a 64 x 64 grid, 2000 steps, 3 s a run), and the
run endpoints are fuzzed again with the ids of real runs.
"""

from __future__ import annotations

import copy
import os
import json
import logging
import time
from pathlib import Path

import pytest

schemathesis = pytest.importorskip("schemathesis")
pytest.importorskip("fastapi")

from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis.errors import Unsatisfiable  # noqa: E402
from schemathesis import GenerationMode  # noqa: E402

from swarmpath.planners import specs  # noqa: E402
from swarmpath.web import WebSettings, create_app  # noqa: E402
from swarmpath.world.arena_file import arena_to_dict, json_schema, load_arena  # noqa: E402

#: The same examples every run (a failure is the code's, not the draw's); ``SWARMPATH_FUZZ_EXPLORE=1``
#: draws new ones each run.
DERANDOMIZE = not os.environ.get("SWARMPATH_FUZZ_EXPLORE")
ROOT = Path(__file__).parent.parent
#: Examples per operation: schema-fitting requests, and requests that break the schema.
POSITIVE, NEGATIVE = 30, 15
#: Every operation of the API (a test checks the list against the app's schema).
OPERATIONS = [("GET", "/api/info"), ("GET", "/api/schema"), ("POST", "/api/arena/check"),
              ("POST", "/api/arena/export"), ("POST", "/api/import"), ("POST", "/api/overlays/{layer}"),
              ("GET", "/api/runs"), ("POST", "/api/runs"), ("GET", "/api/runs/{run_id}"),
              ("POST", "/api/runs/{run_id}/{action}"), ("GET", "/api/runs/{run_id}/events"),
              ("GET", "/api/runs/{run_id}/files/{name}"), ("GET", "/api/runs/{run_id}/arena"),
              ("GET", "/api/runs/{run_id}/layers/{name}"), ("GET", "/api/runs/{run_id}/replay"),
              ("POST", "/api/arena/flatten")]
RUN_OPERATIONS = [op for op in OPERATIONS if "{run_id}" in op[1]]
#: Requests sent and answers by status, per operation (printed by ``pytest -s``; docs/reliability.md).
FIGURES: dict[str, dict[int, int]] = {}
#: Runs still going 2 s after their cancel (a cancel takes effect only between the steps of some phases).
STILL_RUNNING: list[dict] = []


def small_arena() -> dict:
    return {"version": 1, "name": "fuzz", "width": 24, "height": 14, "resolution": 1, "min_gap": 2,
            "start": {"type": "rectangle", "x": 1, "y": 8, "width": 4, "height": 4},
            "goal": {"type": "circle", "cx": 21, "cy": 3, "radius": 2},
            "obstacles": [{"type": "rectangle", "x": 10, "y": 0, "width": 3, "height": 9}]}


def _rehome_refs(node, prefix: str):
    """A JSON Schema with its ``#/$defs/X`` references pointing at ``#/components/schemas/<prefix>X``."""
    if isinstance(node, dict):
        return {k: _rehome_refs(v, prefix) for k, v in node.items()}
    if isinstance(node, list):
        return [_rehome_refs(v, prefix) for v in node]
    if isinstance(node, str) and node.startswith("#/$defs/"):
        return "#/components/schemas/" + prefix + node[len("#/$defs/"):]
    return node


def fuzz_document(app, *, any_arena: bool = True) -> dict:
    """The app's OpenAPI document, with a job's arena and params widened as the module notes say
    (``any_arena=False``: the arena is always one of the shipped ones, so the params are what varies)."""
    doc = copy.deepcopy(app.openapi())
    comp = doc["components"]["schemas"]
    arena = json_schema()
    for name, sub in arena.pop("$defs", {}).items():
        comp["Arena" + name] = _rehome_refs(sub, "Arena")
    comp["ArenaDocument"] = _rehome_refs(arena, "Arena")
    examples = sorted((ROOT / "examples" / "arenas").glob("*.toml"))
    shipped = [small_arena()] + [arena_to_dict(load_arena(p)) for p in examples]
    shipped = {"enum": json.loads(json.dumps(shipped))}
    comp["Job"]["properties"]["arena"] = {"anyOf": [{"$ref": "#/components/schemas/ArenaDocument"}, shipped]} \
        if any_arena else shipped
    run = comp["RunParams"]
    choices = [{"$ref": "#/components/schemas/RunParams"}]
    for sp in specs():
        options = sp.options.json_schema()
        props = {k: v for k, v in run["properties"].items() if k not in ("planner", "options")}
        props.update(options.get("properties", {}))
        props["planner"] = {"const": sp.name}
        choices.append({"type": "object", "properties": props, "required": ["planner"], "additionalProperties": False})
    comp["Job"]["properties"]["params"] = {"anyOf": choices}
    return doc


@pytest.fixture(scope="module")
def api(tmp_path_factory):
    logging.getLogger("swarmpath.web").setLevel(logging.CRITICAL)  # a 500 is asserted on, not logged
    settings_ = WebSettings(data_dir=tmp_path_factory.mktemp("web"), figures=False, max_cells=64 * 64, max_steps=2000,
                            max_robots=40, max_movers=5, max_run_seconds=3.0, max_delay_ms=25.0,
                            max_concurrent_runs=2, max_kept_runs=20, max_body_bytes=256 * 1024)
    app = create_app(settings_)
    schema = schemathesis.openapi.from_dict(fuzz_document(app))
    shipped = schemathesis.openapi.from_dict(fuzz_document(app, any_arena=False))
    schema.app = shipped.app = app
    yield app, schema, shipped
    app.state.manager.shutdown()


def _check(response, figures: dict[int, int]) -> None:
    figures[response.status_code] = figures.get(response.status_code, 0) + 1
    assert response.status_code < 500, response.text[:500]
    ctype = response.headers.get("content-type") or [""]  # schemathesis: a list of values a header
    if response.status_code >= 400 and (ctype if isinstance(ctype, str) else ctype[0]).startswith("application/json"):
        detail = response.json()["detail"]
        assert isinstance(detail, str) and detail and "\n" not in detail, detail


def _fuzz(operation, figures, strategies) -> None:
    for strategy, examples, negative in strategies:
        @settings(max_examples=examples, deadline=None, database=None, derandomize=DERANDOMIZE,
                  phases=[Phase.explicit, Phase.generate], suppress_health_check=list(HealthCheck), print_blob=False)
        @given(strategy)
        def case(case):
            _check(case.call(), figures)

        try:
            case()
        except Unsatisfiable:
            if not negative:
                raise
            # nothing can break the schema: no body, and path parameters any string fits




def test_the_fuzz_covers_every_operation(api):
    _, schema, _ = api
    got = sorted((op.ok().method.upper(), op.ok().path) for op in schema.get_all_operations())
    assert got == sorted(OPERATIONS)


@pytest.mark.slow
@pytest.mark.parametrize("method, path", OPERATIONS, ids=[f"{m} {p}" for m, p in OPERATIONS])
def test_no_request_gets_a_5xx(api, method, path):
    _, schema, _ = api
    operation = schema[path][method]
    figures = FIGURES.setdefault(f"{method} {path}", {})
    _fuzz(operation, figures, [(operation.as_strategy(generation_mode=GenerationMode.POSITIVE), POSITIVE, False),
                               (operation.as_strategy(generation_mode=GenerationMode.NEGATIVE), NEGATIVE, True)])


JOB_OPERATIONS = [("POST", "/api/arena/check"), ("POST", "/api/overlays/{layer}"), ("POST", "/api/runs")]


@pytest.mark.slow
@pytest.mark.parametrize("method, path", JOB_OPERATIONS, ids=[f"{m} {p}" for m, p in JOB_OPERATIONS])
def test_planner_options_on_shipped_arenas_never_get_a_5xx(api, method, path):
    """Valid arenas, so that every planner's options (in range and out of it) reach the planner."""
    _, _, shipped = api
    operation = shipped[path][method]
    figures = FIGURES.setdefault(f"{method} {path} (shipped arenas)", {})
    _fuzz(operation, figures, [(operation.as_strategy(generation_mode=GenerationMode.POSITIVE), POSITIVE, False),
                               (operation.as_strategy(generation_mode=GenerationMode.NEGATIVE), NEGATIVE, True)])


@pytest.mark.slow
def test_run_endpoints_with_real_runs_never_answer_5xx(api):
    """Control, files, events and state of runs that exist (running, finished, cancelled)."""
    from fastapi.testclient import TestClient

    app, schema, _ = api
    with TestClient(app) as client:
        ids = []
        for params in ({"robots": 6, "delay_ms": 5, "steps": 400}, {"planner": "astar", "delay_ms": 0},
                       {"robots": 4, "steps": 2}):
            r = client.post("/api/runs", json={"arena": small_arena(), "params": params})
            if r.status_code == 201:
                ids.append(r.json()["id"])
            else:
                assert r.status_code == 429, r.text  # the fuzz's own runs may hold every slot
        mine = list(ids)
        ids += [r["id"] for r in client.get("/api/runs").json() if r["id"] not in mine]
        assert ids, "no run could be started"
        figures = FIGURES.setdefault("runs by id", {})
        for method, path in RUN_OPERATIONS:
            if path.endswith("/events"):  # streams until the run ends: ask once every run is over
                continue
            operation = schema[path][method]
            for run_id in dict.fromkeys(ids[:4]):
                _fuzz(operation, figures, [(operation.as_strategy(path_parameters={"run_id": run_id}), 10, False)])
        for run_id in ids:
            client.post(f"/api/runs/{run_id}/cancel")
        end = time.monotonic() + 30  # this test's own runs are small: they stop at once
        while any(client.get(f"/api/runs/{i}").json()["state"] not in ("done", "cancelled", "failed") for i in mine):
            assert time.monotonic() < end, "runs did not stop"
            time.sleep(0.05)
        events = schema["/api/runs/{run_id}/events"]["GET"]
        for run_id in mine:
            _fuzz(events, figures, [(events.as_strategy(path_parameters={"run_id": run_id}), 5, False)])
        time.sleep(2)
        for run_id in ids:  # the fuzz's runs that a cancel did not stop (printed with the figures)
            info = client.get(f"/api/runs/{run_id}").json()
            if info["state"] not in ("done", "cancelled", "failed"):
                STILL_RUNNING.append({k: info.get(k) for k in ("planner", "options", "sensing", "step", "grid")})
        for run_id in ids:  # nothing the fuzz did made a run fail with an internal error
            info = client.get(f"/api/runs/{run_id}").json()
            assert "internal error" not in json.dumps(info), info


def test_zz_print_figures():
    """The fuzz's figures (``pytest -s tests/test_web_fuzz.py``): requests and answers by status."""
    for name, by_status in FIGURES.items():
        print(f"{name}: {sum(by_status.values())} requests, by status {dict(sorted(by_status.items()))}")
    for info in STILL_RUNNING:
        print("still running after its cancel:", json.dumps(info)[:300])
    assert all(status < 500 for by_status in FIGURES.values() for status in by_status)
