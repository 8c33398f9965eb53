"""The web app: a FastAPI shell over the library, and the page that draws arenas.

Arenas travel as documents of the arena file schema
(:func:`~swarmpath.arena_file.arena_from_dict` / :func:`~swarmpath.arena_file.arena_to_dict`).
Endpoints (all JSON unless said otherwise):

* ``GET /``: the page (``static/index.html``; its files under ``/static``);
* ``GET /api/info``: version, limits, fields, planners, default parameters;
* ``GET /api/schema``: the JSON Schema of arena documents;
* ``POST /api/arena/check``: validate ``{arena, params}`` as a run would; grid size, zone cells, step limit;
* ``POST /api/arena/export?format=toml|json|yaml``: the arena as an arena file to download;
* ``POST /api/arena/flatten``: ``{arena}`` with every obstacle turned into one raster layer of cells;
* ``POST /api/import``: multipart ``files``: an arena file, a map as the obstacle layer, a
  MovingAI ``.scen`` file (its rows), or a MovingAI ``.3dmap`` (a 3D arena, start and goal voxels);
* ``POST /api/overlays/obstacle``: PNG ``(H, W)`` of the obstacle matrix (vicinity cyan, free transparent);
* ``POST /api/overlays/power``: PNG ``(H, W)`` of the power matrix of the chosen field;
* ``POST /api/runs``: start a run of ``{arena, params}``; 201 with its state;
* ``GET /api/runs``, ``GET /api/runs/{id}``: the runs; one run's state, result and files;
* ``GET /api/runs/{id}/arena``: the arena a run plans on (a page reloaded while it runs shows it);
* ``GET /api/runs/{id}/events``: server-sent events ``hello``, ``step`` (robot cells, leader
  index, new trail cells; with sensing the cells newly known, as runs of flat cell indices, and
  the cells the movers cover), ..., ``done``;
* ``POST /api/runs/{id}/pause``, ``.../resume``, ``.../cancel``: control a run;
* ``GET /api/runs/{id}/layers/{name}``: PNG ``(H, W)`` of a planner's grid (``expanded``,
  ``pheromone``...), as it is now while the run goes on;
* ``GET /api/runs/{id}/replay``: a finished run step by step (every agent's cell, the fog);
* ``GET /api/runs/{id}/files/{name}``: a result file, ``name`` one of :data:`~swarmpath.web.runs.RUN_FILES`;
* ``GET /static/vendor/plotly.min.js``: plotly.js of the installed ``plotly`` package (the page's 3D view).

*3D.* A 3D arena document (one with a ``depth``, as a ``.3dmap`` upload gives) runs as
``swarmpath run`` runs a voxel world: any planner whose ``dims`` (in ``/api/info``) include 3,
``params.start`` / ``params.goal`` voxels ``[x, y, z]``, positions of three coordinates in the
events; its voxels count against ``max_cells``. The overlays and the flattening take 2D arenas.

Errors are JSON ``{"detail", "field", "message"}``: invalid input 422 (with the
field path, such as ``arena.obstacles[0].radius`` or ``params.robots``), a body
over the cap 413, no such run or file 404, an action that does not apply 409,
every run slot taken 429.
"""

from __future__ import annotations

import asyncio
import io
import json
import logging
import re
import shutil
import tempfile
import time
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any, Literal

import numpy as np
from fastapi import FastAPI, File, Query, Request, UploadFile
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException as StarletteHTTPException

from .. import __version__
from ..errors import InputError
from ..fields import DEFAULT_FIELD, FIELDS, FieldParams, build_field
from ..planners import DEFAULT_PLANNER, PlannerOptions, PlannerSpec, get_spec, specs
from ..planners.solve import dims_planners
from ..planners.options import allowed_text
from ..run import make_problem
from ..memory import check_memory
from ..run_options import ProblemOptions
from ..swarm.simulate import Recording
from ..sensing.sensors import SENSOR_MODELS
from ..sensing.setup import DEFAULT_SENSOR_MODEL, local_problem
from ..problem import problem_from_arena
from ..world.arena import Arena
from ..world.arena_file import (
    arena_from_dict,
    arena_to_dict,
    dump_arena_text,
    json_schema,
)
from ..world.grid import Grid, MatrixValues, make_grid, rasterise, zone_cell_nearest
from .runs import (
    FINISHED,
    RUN_FILES,
    Run,
    RunManager,
    RunSpec,
    RunStateError,
    TooManyRunsError,
    grid_info,
)
from .settings import WebSettings
from .uploads import read_upload, upload_extensions

STATIC = Path(__file__).parent / "static"
log = logging.getLogger("swarmpath.web")
_PROBLEM_FIELDS = ("steps", "goal_tolerance")  # make_problem fields that are run parameters
_WORLD_FIELDS = ("sensing", "sensor_model", "movers")  # local_problem fields that are run parameters
_MEDIA = {".json": "application/json", ".npz": "application/octet-stream", ".gif": "image/gif",
          ".png": "image/png", ".toml": "application/toml"}


# --------------------------------------------------------------------------- request documents
class RunParams(ProblemOptions):
    """Run parameters, as the options of ``swarmpath run``: the planner, the run's own
    settings (their bounds are :class:`~swarmpath.run_options.ProblemOptions`', the same as
    the command line's), and the planner's options, either nested in ``options`` or as
    further keys; the planner's declaration checks those (:mod:`swarmpath.planners.options`)."""

    model_config = ConfigDict(extra="allow", frozen=False)
    planner: str = DEFAULT_PLANNER
    sensor_range: int | None = Field(None, ge=0, le=64, description="deprecated: the old name of vicinity_depth")
    delay_ms: float = Field(25.0, ge=0, le=60_000, allow_inf_nan=False, description="viewing delay per step, ms")
    start: tuple[int, int] | tuple[int, int, int] | None = Field(
        None, description="start cell (x, y), or voxel (x, y, z) in 3D, instead of the start zone, as --start")
    goal: tuple[int, int] | tuple[int, int, int] | None = Field(
        None, description="goal cell (x, y), or voxel (x, y, z) in 3D, instead of the goal zone, as --goal")
    options: dict[str, Any] = Field(default_factory=dict, description="the planner's options")

    def planner_values(self) -> dict[str, Any]:
        """The planner's options as given: ``options`` and the further keys."""
        return {**self.options, **(self.model_extra or {})}

    def vicinity(self) -> tuple[int, str]:
        """``(depth, the key it came from)``."""
        if self.sensor_range is not None:
            return self.sensor_range, "sensor_range"
        return self.vicinity_depth, "vicinity_depth"


class Job(BaseModel):
    """An arena document and the parameters to run it with."""

    model_config = ConfigDict(extra="forbid")
    arena: dict[str, Any]
    params: RunParams = Field(default_factory=RunParams)


# --------------------------------------------------------------------------- validation
def _error(status: int, message: str, field: str | None = None, source: str | None = None) -> JSONResponse:
    detail = ": ".join(p for p in (source, field, message) if p)
    return JSONResponse({"detail": detail, "field": field, "message": message, "source": source}, status)


def _prefixed(prefix: str, e: InputError) -> InputError:
    return InputError(e.message, field=f"{prefix}.{e.field}" if e.field else prefix)


def _loc_path(loc: tuple | list) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def parse_arena(doc: dict[str, Any], settings: WebSettings, *, dims: tuple[int, ...] = (2,)) -> Arena:
    """The :class:`Arena` (or, when ``3`` is in ``dims``, the :class:`Arena`) of a document;
    errors name ``arena.<field path>``."""
    try:
        arena = arena_from_dict(doc, source="arena")
    except InputError as e:
        raise _prefixed("arena", e) from None
    if arena.dims == 3:
        if 3 not in dims:
            raise InputError("this takes a 2D arena; a 3D arena (one with a depth) is drawn and run in the 3D view",
                             field="arena.depth")
        x, y, z = arena.grid_size
        if x * y * z > settings.max_cells:
            raise InputError(f"the volume would have {x} x {y} x {z} = {x * y * z} voxels; this server allows at "
                             f"most {settings.max_cells}: lower the size or the resolution", field="arena.resolution")
        return arena
    h, w = arena.grid_shape
    if w * h > settings.max_cells:
        raise InputError(f"the grid would have {w} x {h} = {w * h} cells; this server allows at most "
                         f"{settings.max_cells}: lower the size or the resolution", field="arena.resolution")
    return arena


def _params(p: RunParams, settings: WebSettings) -> tuple[PlannerSpec, PlannerOptions, MatrixValues]:
    try:
        spec = get_spec(p.planner)
    except InputError as e:
        raise _prefixed("params", e) from None
    options = spec.parse(p.planner_values(), label=lambda k: f"params.{k}")
    agents = spec.agents_of(options)
    if agents > settings.max_robots:
        raise InputError(f"at most {settings.max_robots} robots on this server, got {agents}",
                         field=f"params.{spec.agents_option or 'planner'}")
    if p.steps is not None and p.steps > settings.max_steps:
        raise InputError(f"at most {settings.max_steps} steps on this server, got {p.steps}", field="params.steps")
    if p.delay_ms > settings.max_delay_ms:
        raise InputError(f"at most {settings.max_delay_ms:g} ms on this server, got {p.delay_ms:g}",
                         field="params.delay_ms")
    if p.movers > settings.max_movers:
        raise InputError(f"at most {settings.max_movers} random walkers on this server, got {p.movers}",
                         field="params.movers")
    depth, key = p.vicinity()
    try:
        values = MatrixValues(vicinity_depth=depth)
    except InputError as e:
        raise InputError(e.message, field=f"params.{key}") from None
    return spec, options, values


def _cell_arity(p: RunParams, n: int) -> None:
    for name in ("start", "goal"):
        cell = getattr(p, name)
        if cell is not None and len(cell) != n:
            what = "a cell x, y" if n == 2 else "a voxel x, y, z"
            raise InputError(f"a {n}D arena takes {what}, got {list(cell)}", field=f"params.{name}")


def prepare(job: Job, settings: WebSettings) -> RunSpec:
    """Validate a job into a :class:`RunSpec`, as ``swarmpath run`` would build its problem."""
    arena = parse_arena(job.arena, settings, dims=(2, 3))
    if arena.dims == 3:
        return prepare3(arena, job.params, settings)
    spec, options, values = _params(job.params, settings)
    p = job.params
    _cell_arity(p, 2)
    try:
        problem = make_problem(arena, robots=spec.agents_of(options), values=values, start=p.start, goal=p.goal,
                               goal_tolerance=p.goal_tolerance, steps=p.steps)
    except InputError as e:
        root = re.split(r"[.\[]", e.field or "")[0]
        given = root in ("start", "goal") and getattr(p, root) is not None
        raise _prefixed("params" if root in _PROBLEM_FIELDS or given else "arena", e) from None
    if problem.step_limit > settings.max_steps:
        raise InputError(f"the default step limit of this map is {problem.step_limit}, over this server's cap of "
                         f"{settings.max_steps}; set a lower step limit", field="params.steps")
    try:  # the world of local planning, as swarmpath run --sensing R --sensor-model M --movers K builds it
        problem = local_problem(problem, sensing=p.sensing, sensor_model=p.sensor_model, movers=p.movers,
                                arena_movers=arena.mover_specs(), seed=int(p.seed))
        spec.problem_for(problem)  # a planner that plans only with full knowledge says so now
    except InputError as e:
        root = re.split(r"[.\[]", e.field or "")[0]
        raise _prefixed("params" if root in _WORLD_FIELDS else "arena", e) from None
    check_memory(problem, spec, options, Recording("all"), cap=settings.max_run_memory,
                 cap_name="this server's cap a run (max_run_memory)", label=lambda k: f"params.{k}")
    return RunSpec(arena, problem, spec.name, options, int(p.seed), p.delay_ms / 1000.0)


def prepare3(arena: Arena, p: RunParams, settings: WebSettings) -> RunSpec:
    """A job on a 3D arena as a :class:`RunSpec`, as ``swarmpath run WORLD --start X,Y,Z --goal X,Y,Z``
    builds its problem (:func:`~swarmpath.problem.problem_from_arena`)."""
    try:
        pspec = get_spec(p.planner)
    except InputError as e:
        raise _prefixed("params", e) from None
    if 3 not in pspec.dims:
        raise InputError(f"planner {pspec.name!r} has no 3D form; allowed in 3D: {', '.join(dims_planners(3))}",
                         field="params.planner")
    for name, off in (("sensing", not p.sensing), ("movers", not p.movers)):
        if not off:
            raise InputError(f"a 3D run in the web app has no {name}; set it to 0", field=f"params.{name}")
    _cell_arity(p, 3)
    spec, options, values = _params(p, settings)
    try:
        problem = problem_from_arena(arena, robots=spec.agents_of(options), values=values, start=p.start,
                                       goal=p.goal, goal_tolerance=p.goal_tolerance, step_limit=p.steps)
    except InputError as e:
        root = re.split(r"[.\[]", e.field or "")[0]
        given = root in ("start", "goal") and getattr(p, root) is not None
        raise _prefixed("params" if root in _PROBLEM_FIELDS or given else "arena", e) from None
    if problem.step_limit > settings.max_steps:
        raise InputError(f"the default step limit of this world is {problem.step_limit}, over this server's cap of "
                         f"{settings.max_steps}; set a lower step limit", field="params.steps")
    return RunSpec(arena, problem, spec.name, options, int(p.seed), p.delay_ms / 1000.0)


def overlay_field(p: RunParams) -> tuple[str, FieldParams]:
    """The power field an overlay shows: the field named in the parameters (and its
    :class:`~swarmpath.fields.FieldParams` values found there), else the default."""
    given = p.planner_values()
    name = given.get("field", DEFAULT_FIELD)
    if name not in FIELDS:
        raise InputError(f"unknown field {name!r}; allowed: {', '.join(FIELDS)}", field="params.field")
    keys = FieldParams.__dataclass_fields__
    try:
        return name, FieldParams(**{k: given[k] for k in keys if k in given})
    except (InputError, TypeError) as e:
        raise InputError(getattr(e, "message", str(e)), field=f"params.{getattr(e, 'field', '') or 'field'}") from None


def overlay_grid(arena: Arena, values: MatrixValues) -> Grid:
    """The obstacle matrix of an arena without the run checks (zones may overlap obstacles)."""
    blocked, start, goal = rasterise(arena)
    free_goal = goal & ~blocked
    if not free_goal.any():
        raise InputError("the zone covers no free cell", field="arena.goal")
    gx, gy = arena.goal.centre()
    cell = zone_cell_nearest(free_goal, (gx * arena.resolution, gy * arena.resolution))
    return make_grid(blocked, start, goal, goal_cell=cell, values=values, resolution=arena.resolution)


def plotly_js_path() -> Path | None:
    """The ``plotly.min.js`` the installed ``plotly`` package ships (None without plotly)."""
    try:
        import plotly
    except ImportError:
        return None
    path = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    return path if path.is_file() else None


def png_bytes(img: np.ndarray) -> bytes:
    """PNG of an RGB ``(H, W, 3)`` or RGBA ``(H, W, 4)`` uint8 image."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return buf.getvalue()


# --------------------------------------------------------------------------- body cap
class BodyLimit:
    """ASGI middleware: answer 413 to a request body over ``max_bytes`` (declared or streamed)."""

    def __init__(self, app, max_bytes: int):
        self.app = app
        self.max_bytes = max_bytes

    def _too_large(self) -> StarletteHTTPException:
        return StarletteHTTPException(413, f"the request body is over this server's cap of {self.max_bytes} bytes")

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.max_bytes:
            return await _error(413, self._too_large().detail)(scope, receive, send)
        seen = 0
        started = False

        async def limited_receive():
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_bytes:
                    raise self._too_large()
            return message

        async def tracked_send(message):
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, limited_receive, tracked_send)
        except StarletteHTTPException as e:
            if e.status_code != 413 or started:
                raise
            await _error(413, e.detail)(scope, receive, send)


# --------------------------------------------------------------------------- the app
def _sse(event: str, data: Any) -> str:
    return f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"


def create_app(settings: WebSettings | None = None) -> FastAPI:
    """The web app with its own run manager and data area.

    Parameters
    ----------
    settings : WebSettings, optional
        Limits and the data directory (default: the defaults of
        :class:`~swarmpath.web.settings.WebSettings`, a temporary data directory).
    """
    settings = settings or WebSettings()
    owned_tmp = settings.data_dir is None
    root = Path(tempfile.mkdtemp(prefix="swarmpath-web-")) if owned_tmp else settings.data_dir
    root.mkdir(parents=True, exist_ok=True)
    manager = RunManager(settings, root / "runs")
    uploads = root / "uploads"

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        yield
        manager.shutdown()
        if owned_tmp:
            shutil.rmtree(root, ignore_errors=True)

    app = FastAPI(title="swarmpath", version=__version__, lifespan=lifespan,
                  description="Draw an arena, run the swarm, watch it live.")
    app.state.settings = settings
    app.state.manager = manager
    app.state.data_dir = root
    app.add_middleware(BodyLimit, max_bytes=settings.max_body_bytes)
    if settings.allowed_hosts is not None:
        from starlette.middleware.trustedhost import TrustedHostMiddleware

        app.add_middleware(TrustedHostMiddleware, allowed_hosts=list(settings.allowed_hosts))

    @app.exception_handler(InputError)
    async def input_error(request: Request, e: InputError):
        return _error(422, e.message, e.field, e.source)

    @app.exception_handler(RequestValidationError)
    async def validation_error(request: Request, e: RequestValidationError):
        err = e.errors()[0]
        loc = [p for p in err.get("loc", ()) if p not in ("body", "query", "path")]
        msg = err.get("msg", "invalid value")
        if err.get("type") == "json_invalid":
            return _error(422, f"malformed JSON: {err.get('ctx', {}).get('error', msg)}", "(body)")
        got = err.get("input")
        if err.get("type") not in ("missing", "extra_forbidden") and got is not None and len(repr(got)) <= 80:
            msg = f"{msg} (got {got!r})"
        info = RunParams.model_fields.get(str(loc[1])) if len(loc) == 2 and loc[0] == "params" else None
        if info is not None and err.get("type") not in ("missing", "extra_forbidden", "value_error"):
            msg = f"must be {allowed_text(info)}, got {got!r}"  # as the command line says it
        if err.get("type") == "extra_forbidden":
            msg = "unknown field"
        if err.get("type") == "missing":
            msg = "required field is missing"
        return _error(422, msg, _loc_path(loc) or "(body)")

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, e: StarletteHTTPException):
        return _error(e.status_code, str(e.detail))

    @app.exception_handler(Exception)
    async def internal_error(request: Request, e: Exception):  # a bug: say so in JSON, log the traceback
        log.error("internal error on %s %s", request.method, request.url.path, exc_info=e)
        return _error(500, f"internal error: {type(e).__name__}; please report it with the input that caused it")

    @app.exception_handler(TooManyRunsError)
    async def too_many(request: Request, e: TooManyRunsError):
        return _error(429, str(e))

    @app.exception_handler(RunStateError)
    async def wrong_state(request: Request, e: RunStateError):
        return _error(409, str(e))

    def get_run(run_id: str) -> Run:
        run = manager.get(run_id)
        if run is None:
            raise StarletteHTTPException(404, f"no run {run_id!r} on this server")
        return run

    # ------------------------------------------------------------------ page
    @app.get("/", include_in_schema=False)
    def index() -> FileResponse:
        return FileResponse(STATIC / "index.html", media_type="text/html")

    @app.get("/static/vendor/plotly.min.js", include_in_schema=False)
    def plotly_js() -> FileResponse:
        path = plotly_js_path()
        if path is None:
            raise StarletteHTTPException(404, "plotly is not installed on this server; pip install 'swarmpath[3d]'")
        return FileResponse(path, media_type="text/javascript", headers={"Cache-Control": "max-age=86400"})

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    # ------------------------------------------------------------------ arena
    @app.get("/api/info")
    def info() -> dict:
        return {
            "name": "swarmpath", "version": __version__, "limits": settings.limits(),
            "fields": list(FIELDS), "planners": [sp.name for sp in specs()],
            "dims": {sp.name: list(sp.dims) for sp in specs()},
            "planner_options": {sp.name: {"description": sp.description, "moves_agents": sp.moves_agents,
                                          "dims": list(sp.dims),
                                          "knowledge": sp.knowledge, "agents_option": sp.agents_option,
                                          "local": sp.local, "schema": sp.options.json_schema()}
                                for sp in specs()},
            "sensor_models": list(SENSOR_MODELS),
            "defaults": {**{k: v for k, v in RunParams().model_dump().items() if k not in ("options", "sensor_range", "start", "goal")},
                         **get_spec(DEFAULT_PLANNER).options().to_dict()},
            "formats": ["toml", "json", "yaml"], "upload_extensions": list(upload_extensions()),
            "run_files": list(RUN_FILES),
        }

    @app.get("/api/schema")
    def schema() -> dict:
        return json_schema()

    @app.post("/api/arena/check")
    def check(job: Job) -> dict:
        spec = prepare(job, settings)
        grid = spec.problem.grid
        return {
            "ok": True, "arena": arena_to_dict(spec.arena), "dims": grid.blocked.ndim,
            "grid": grid_info(grid),
            "blocked_cells": int(grid.blocked.sum()), "start_cells": int(grid.start.sum()),
            "goal_cells": int(grid.goal.sum()), "goal_cell": list(grid.goal_cell),
            "goal_tolerance": spec.problem.goal_tolerance, "step_limit": spec.problem.step_limit,
        }

    @app.post("/api/arena/export")
    def export(job: Job, format: Literal["toml", "json", "yaml"] = Query("toml")) -> Response:
        arena = parse_arena(job.arena, settings, dims=(2, 3))
        stem = re.sub(r"[^A-Za-z0-9_-]+", "_", arena.name).strip("_") or "arena"
        return Response(dump_arena_text(arena, format), media_type="application/json" if format == "json" else "text/plain",
                        headers={"Content-Disposition": f'attachment; filename="{stem}.{format}"'})

    @app.post("/api/arena/flatten")
    def flatten(job: Job) -> dict:
        from ..world.shapes import Raster

        arena = parse_arena(job.arena, settings)
        doc = arena_to_dict(arena)
        doc["obstacles"] = [{"type": "raster", "rows": list(Raster.from_mask(rasterise(arena)[0]).rows)}]
        return {"arena": doc}

    @app.post("/api/import")
    def import_file(files: list[UploadFile] = File(...)) -> dict:
        if len(files) > settings.max_upload_files:
            raise InputError(f"at most {settings.max_upload_files} files at once, got {len(files)}", field="files")
        pairs = [(f.filename or f"upload{i}", f.file.read()) for i, f in enumerate(files)]
        return read_upload(pairs, uploads, max_cells=settings.max_cells)

    @app.post("/api/overlays/{layer}", responses={200: {"content": {"image/png": {}}}})
    def overlay(layer: Literal["obstacle", "power"], job: Job) -> Response:
        from ..viz.colours import COLOURS, layer_image, power_image

        arena = parse_arena(job.arena, settings)
        _, _, values = _params(job.params, settings)
        grid = overlay_grid(arena, values)
        if layer == "obstacle":
            rgb = layer_image(grid)
            alpha = np.where((rgb == COLOURS["free"]).all(axis=2), 0, 255).astype(np.uint8)
            img = np.dstack([rgb, alpha])
        else:
            name, fparams = overlay_field(job.params)
            img = power_image(build_field(grid, name, fparams), grid)
        return Response(png_bytes(img), media_type="image/png")

    # ------------------------------------------------------------------ runs
    @app.post("/api/runs", status_code=201)
    def start_run(job: Job) -> dict:
        return manager.start(prepare(job, settings)).info()

    @app.get("/api/runs")
    def list_runs() -> list[dict]:
        return [{k: v for k, v in r.info().items() if k != "path"} for r in manager.all()]

    @app.get("/api/runs/{run_id}")
    def run_info(run_id: str) -> dict:
        return get_run(run_id).info()

    @app.get("/api/runs/{run_id}/arena")
    def run_arena(run_id: str) -> dict:
        return arena_to_dict(get_run(run_id).spec.arena)

    @app.post("/api/runs/{run_id}/{action}")
    def control(run_id: str, action: Literal["pause", "resume", "cancel"]) -> dict:
        run = get_run(run_id)
        getattr(run, action)()
        return run.info()

    @app.get("/api/runs/{run_id}/events")
    async def events(run_id: str) -> StreamingResponse:
        run = get_run(run_id)

        async def stream():
            info = run.info()
            yield _sse("hello", {k: info[k] for k in ("id", "state", "step_limit", "robots", "grid", "goal_cell",
                                                       "goal_tolerance", "seed", "planner", "options", "sensing")})
            sent_version, trail_sent, known_sent, last = -1, 0, -1, time.monotonic()
            while True:
                snap = run.snapshot(trail_sent)
                started = bool(snap["positions"] or snap["layers"]) or snap["state"] != "running"  # the planner has published
                if snap["version"] != sent_version and started:
                    sent_version, trail_sent, last = snap["version"], snap["trail_len"], time.monotonic()
                    snap["result"] = run.summary
                    if run.sensing is not None:  # only what became known since the last message
                        snap["known"], known_sent = run.known_runs(known_sent, snap["known_to"])
                    yield _sse("step", snap)
                if snap["state"] in FINISHED:
                    yield _sse("done", run.info())
                    return
                if time.monotonic() - last > 15:
                    last = time.monotonic()
                    yield ": keep-alive\n\n"
                await asyncio.sleep(0.03)

        return StreamingResponse(stream(), media_type="text/event-stream",
                                 headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"})

    @app.get("/api/runs/{run_id}/layers/{name}", responses={200: {"content": {"image/png": {}}}})
    def run_layer(run_id: str, name: str) -> Response:
        from ..viz.colours import search_overlay

        run = get_run(run_id)
        layer = run.layer(name)
        if layer is None:
            raise StarletteHTTPException(404, f"run {run_id!r} has no layer {name!r}")
        return Response(png_bytes(search_overlay(layer, name)), media_type="image/png",
                        headers={"Cache-Control": "no-store"})

    @app.get("/api/runs/{run_id}/replay")
    def run_replay(run_id: str) -> dict:
        doc = get_run(run_id).replay()
        if doc is None:
            raise RunStateError("the run has not finished planning; its replay comes when it has")
        return doc

    @app.get("/api/runs/{run_id}/files/{name}")
    def run_file(run_id: str, name: str) -> FileResponse:
        path = manager.file(run_id, name)
        if path is None:
            allowed = ", ".join(RUN_FILES)
            raise StarletteHTTPException(404, f"no file {name!r} for run {run_id!r}; files are named {allowed}")
        return FileResponse(path, media_type=_MEDIA.get(path.suffix, "application/octet-stream"), filename=name)

    return app
