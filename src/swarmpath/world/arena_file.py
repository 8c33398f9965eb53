"""Arena files: one schema, in TOML, JSON or YAML, validated with pydantic.

The schema (JSON Schema in ``schema/arena.schema.json``, regenerate with
``swarmpath schema``)::

    name = "figure 1"          # optional label
    width = 60                 # units, > 0
    height = 40                # units, > 0
    resolution = 1             # cells per unit, > 0 (default 1)
    min_gap = 2                # units between separate obstacles, >= 0 (default 2)

    [start]                    # a zone: circle or rectangle
    type = "rectangle"
    x = 2                      # top-left corner, units (y grows downwards)
    y = 2
    width = 6
    height = 6

    [goal]
    type = "circle"
    cx = 55
    cy = 35
    radius = 2

    [[obstacles]]              # circle, rectangle, triangle, polygon or raster
    type = "triangle"
    vertices = [[20, 5], [30, 5], [25, 15]]

    [[movers]]                 # optional moving obstacles: disc or rectangle (3D: sphere or box)
    type = "disc"
    radius = 1.5               # units, >= 0 (0: one cell)
    waypoints = [[20, 30], [40, 30]]   # the centre's (a rectangle's: its top-left corner's), units
    speed = 0.5                # cells per step, in (0, 1] (default 1)
    mode = "bounce"            # loop (default: back to the first waypoint) or bounce

Any error names the file, the field path (``obstacles[2].radius``) and what is
allowed, as an :class:`~swarmpath.errors.InputError`. A document with a ``depth``
is a 3D arena (its schema ``schema/arena3d.schema.json``, ``swarmpath schema --dims 3``): a
``depth``, box or sphere zones, and obstacles ``sphere``, ``box`` (an optional ``rotation``
about z), ``cylinder`` (``axis`` x, y or z, ``length``), ``cone`` (the base centre, ``radius``,
a signed ``height`` along ``axis``), ``tetrahedron`` (four ``vertices``) or ``voxels`` (grid
``cells`` ``[x, y, z]``), and movers ``sphere`` (``radius``, the centre's ``waypoints``) or ``box``
(``width``, ``height``, ``depth``, the lowest corner's ``waypoints``), each ``[x, y, z]``.
"""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..errors import InputError, short_repr
from .arena import Arena
from .movers import MODES, Movers, arena_mover_from_dict
from .shapes import shape3d_from_dict, shape_from_dict, shape_to_dict

FORMATS = {".toml": "toml", ".json": "json", ".yaml": "yaml", ".yml": "yaml"}
Number = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Point = Annotated[list[Number], Field(min_length=2, max_length=2)]
Point3 = Annotated[list[Number], Field(min_length=3, max_length=3)]
Axis = Literal["x", "y", "z"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False)


class CircleModel(_Strict):
    type: Literal["circle"]
    cx: Number
    cy: Number
    radius: Positive


class RectangleModel(_Strict):
    type: Literal["rectangle"]
    x: Number
    y: Number
    width: Positive
    height: Positive
    rotation: Number = 0.0


class TriangleModel(_Strict):
    type: Literal["triangle"]
    vertices: Annotated[list[Point], Field(min_length=3, max_length=3)]


class PolygonModel(_Strict):
    type: Literal["polygon"]
    vertices: Annotated[list[Point], Field(min_length=3)]


class RasterModel(_Strict):
    type: Literal["raster"]
    rows: Annotated[list[Annotated[str, Field(pattern=r"^[@.]+$")]], Field(min_length=1)]


class ZoneRectangle(_Strict):
    type: Literal["rectangle"]
    x: Number
    y: Number
    width: Positive
    height: Positive


#: A mover's speed: the range is checked (with its own message) by :mod:`.movers`.
Speed = Annotated[float, Field(allow_inf_nan=False, json_schema_extra={"exclusiveMinimum": 0, "maximum": 1},
                               description="cells per step, in (0, 1]")]
Waypoints = Annotated[list[Point], Field(min_length=1)]


class MovingDiscModel(_Strict):
    type: Literal["disc"]
    radius: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    waypoints: Waypoints
    speed: Speed = 1.0
    mode: Literal[MODES] = "loop"


class MovingRectangleModel(_Strict):
    type: Literal["rectangle"]
    width: Positive
    height: Positive
    waypoints: Waypoints
    speed: Speed = 1.0
    mode: Literal[MODES] = "loop"


Mover = Annotated[MovingDiscModel | MovingRectangleModel, Field(discriminator="type")]
Obstacle = Annotated[
    Union[CircleModel, RectangleModel, TriangleModel, PolygonModel, RasterModel], Field(discriminator="type")
]
ZoneModel = Annotated[Union[CircleModel, ZoneRectangle], Field(discriminator="type")]


class ArenaModel(_Strict):
    """The arena file schema."""

    model_config = ConfigDict(extra="forbid", title="swarmpath arena")
    version: Literal[1] = 1
    name: str = ""
    width: Positive
    height: Positive
    resolution: Positive = 1.0
    min_gap: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 2.0
    start: ZoneModel
    goal: ZoneModel
    obstacles: list[Obstacle] = []
    movers: list[Mover] = []


# --------------------------------------------------------------------------- the 3D schema
Axis = Literal["x", "y", "z"]


class SphereModel(_Strict):
    type: Literal["sphere"]
    cx: Number
    cy: Number
    cz: Number
    radius: Positive


class BoxModel(_Strict):
    type: Literal["box"]
    x: Number
    y: Number
    z: Number
    width: Positive
    height: Positive
    depth: Positive
    rotation: Number = 0.0


class ZoneBoxModel(_Strict):
    type: Literal["box"]
    x: Number
    y: Number
    z: Number
    width: Positive
    height: Positive
    depth: Positive


class CylinderModel(_Strict):
    type: Literal["cylinder"]
    cx: Number
    cy: Number
    cz: Number
    radius: Positive
    length: Positive
    axis: Axis = "z"


class ConeModel(_Strict):
    type: Literal["cone"]
    cx: Number
    cy: Number
    cz: Number
    radius: Positive
    height: Annotated[float, Field(allow_inf_nan=False, description="signed, along axis; not 0")]
    axis: Axis = "z"


class TetrahedronModel(_Strict):
    type: Literal["tetrahedron"]
    vertices: Annotated[list[Point3], Field(min_length=4, max_length=4)]


class VoxelsModel(_Strict):
    type: Literal["voxels"]
    cells: list[Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=3, max_length=3)]]


class MovingSphereModel(_Strict):
    type: Literal["sphere"]
    radius: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    waypoints: Annotated[list[Point3], Field(min_length=1)]
    speed: Speed = 1.0
    mode: Literal[MODES] = "loop"


class MovingBoxModel(_Strict):
    type: Literal["box"]
    width: Positive
    height: Positive
    depth: Positive
    waypoints: Annotated[list[Point3], Field(min_length=1)]
    speed: Speed = 1.0
    mode: Literal[MODES] = "loop"


Mover3 = Annotated[MovingSphereModel | MovingBoxModel, Field(discriminator="type")]
_MOVER3_MODELS = {"sphere": MovingSphereModel, "box": MovingBoxModel}
Obstacle3 = Annotated[SphereModel | BoxModel | CylinderModel | ConeModel | TetrahedronModel | VoxelsModel,
                      Field(discriminator="type")]
Zone3 = Annotated[SphereModel | ZoneBoxModel, Field(discriminator="type")]
_MODELS = {"sphere": SphereModel, "box": BoxModel, "cylinder": CylinderModel, "cone": ConeModel,
           "tetrahedron": TetrahedronModel, "voxels": VoxelsModel}


class Arena3DModel(_Strict):
    """The 3D arena file schema."""

    model_config = ConfigDict(extra="forbid", title="swarmpath 3D arena")
    version: Literal[1] = 1
    name: str = ""
    width: Positive
    height: Positive
    depth: Positive
    resolution: Positive = 1.0
    min_gap: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 1.0
    start: Zone3
    goal: Zone3
    obstacles: list[Obstacle3] = []
    movers: list[Mover3] = []





def _path3(loc) -> str:
    out = ""
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _MODELS and i > 0 and (isinstance(loc[i - 1], int) or loc[i - 1] in ("start", "goal")):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _explain3(err: dict) -> str:
    kind, loc = err["type"], tuple(err["loc"])
    if kind == "extra_forbidden":
        parent = loc[:-1]
        model = Arena3DModel if not parent else _MODELS.get(parent[-1]) if isinstance(parent[-1], str) else None
        if parent and parent[0] == "movers":
            model = _MOVER3_MODELS.get(parent[-1]) if isinstance(parent[-1], str) else None
        if parent and parent[-1] == "box" and len(parent) >= 2 and parent[-2] in ("start", "goal"):
            model = ZoneBoxModel
        return "unknown field" + (f"; allowed: {', '.join(model.model_fields)}" if model else "")
    if kind == "missing":
        return "required field is missing"
    if kind == "union_tag_invalid":
        allowed = "box, sphere" if loc and loc[-1] in ("start", "goal") else ", ".join(_MODELS)
        if loc and loc[0] == "movers":
            allowed = ", ".join(_MOVER3_MODELS)
        got = err.get("input", {}).get("type") if isinstance(err.get("input"), dict) else None
        return f"unknown type {got!r}; allowed: {allowed}"
    if kind == "union_tag_not_found":
        return "needs a 'type' field"
    return f"{err['msg']} (got {short_repr(err.get('input'))})"


def _arena3d_from_dict(data: Any, *, source: str = "arena") -> Arena:
    """Validate a parsed 3D arena document and build its :class:`Arena`."""
    if not isinstance(data, dict):
        raise InputError(f"the document must be a table/object, got {type(data).__name__}", source=source)
    try:
        m = Arena3DModel.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        raise InputError(_explain3(err), source=source, field=_path3(err["loc"])) from None

    def shape(field, model):
        try:
            return shape3d_from_dict(model.model_dump())
        except (InputError, ZeroDivisionError) as e:
            msg = e.message if isinstance(e, InputError) else "must not be 0"
            sub = e.field if isinstance(e, InputError) and e.field else ("height" if model.type == "cone" else "")
            raise InputError(msg, source=source, field=f"{field}.{sub}" if sub else field) from None

    if any(o.type == "cone" and o.height == 0 for o in m.obstacles):
        i = next(i for i, o in enumerate(m.obstacles) if o.type == "cone" and o.height == 0)
        raise InputError("must not be 0 (signed, along the axis)", source=source, field=f"obstacles[{i}].height")
    try:
        movers = tuple(_with_field(f"movers[{i}]", lambda v: arena_mover_from_dict(v.model_dump()), v)
                       for i, v in enumerate(m.movers))
        return _checked_movers(Arena(m.width, m.height, shape("start", m.start), shape("goal", m.goal),
                                     tuple(shape(f"obstacles[{i}]", o) for i, o in enumerate(m.obstacles)),
                                     m.resolution, m.min_gap, m.name, movers, depth=m.depth))
    except InputError as e:
        raise e.with_source(source) from None


def _arena3d_to_dict(arena: Arena) -> dict:
    """The arena as a document of the 3D schema."""
    def zone(z):
        d = z.to_dict()
        d.pop("rotation", None)
        return d

    doc = {"version": 1, "name": arena.name, "width": arena.width, "height": arena.height, "depth": arena.depth,
           "resolution": arena.resolution, "min_gap": arena.min_gap, "start": zone(arena.start),
           "goal": zone(arena.goal), "obstacles": [o.to_dict() for o in arena.obstacles]}
    if arena.movers:
        doc["movers"] = [m.to_dict() for m in arena.movers]
    return doc



# --------------------------------------------------------------------------- both


def json_schema(dims: int = 2) -> dict:
    """The JSON Schema of arena files: 2D, or 3D (a document with a ``depth``)."""
    return (ArenaModel if dims == 2 else Arena3DModel).model_json_schema()


def _loc_to_path(loc: tuple) -> str:
    out = ""
    skip_tags = {"circle", "rectangle", "triangle", "polygon", "raster", "disc"}
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in skip_tags and i > 0 and (isinstance(loc[i - 1], int) or loc[i - 1] in ("start", "goal")):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


_SHAPE_MODELS = {"circle": CircleModel, "rectangle": RectangleModel, "triangle": TriangleModel,
                 "polygon": PolygonModel, "raster": RasterModel}
_MOVER_MODELS = {"disc": MovingDiscModel, "rectangle": MovingRectangleModel}


def _allowed_fields(loc: tuple) -> list[str]:
    """The field names allowed beside the last element of ``loc``."""
    parent = loc[:-1]
    if not parent:
        return list(ArenaModel.model_fields)
    tag = parent[-1]
    if parent[0] == "movers":
        model = _MOVER_MODELS.get(tag) if isinstance(tag, str) else None
    elif tag in ("start", "goal") or (len(parent) >= 2 and parent[-2] in ("start", "goal")):
        model = ZoneRectangle if tag == "rectangle" else CircleModel
    else:
        model = _SHAPE_MODELS.get(tag) if isinstance(tag, str) else None
    return list(model.model_fields) if model else []


def _explain(err: dict) -> str:
    kind = err["type"]
    loc = err["loc"]
    if kind == "extra_forbidden":
        allowed = _allowed_fields(tuple(loc))
        return "unknown field" + (f"; allowed: {', '.join(allowed)}" if allowed else "")
    if kind == "missing":
        return "required field is missing"
    if kind == "union_tag_invalid":
        allowed = "circle, rectangle" if loc and loc[-1] in ("start", "goal") else "circle, rectangle, triangle, polygon, raster"
        if loc and loc[0] == "movers":
            allowed = ", ".join(_MOVER_MODELS)
        return f"unknown type {err.get('input', {}).get('type')!r}; allowed: {allowed}" if isinstance(err.get("input"), dict) else f"allowed types: {allowed}"
    if kind == "union_tag_not_found":
        return "needs a 'type' field"
    return f"{err['msg']} (got {short_repr(err.get('input'))})"


def _arena_from_model(m: ArenaModel) -> Arena:
    def shape(model):
        return shape_from_dict(model.model_dump())

    start = _with_field("start", shape, m.start)
    goal = _with_field("goal", shape, m.goal)
    obstacles = tuple(_with_field(f"obstacles[{i}]", shape, o) for i, o in enumerate(m.obstacles))
    movers = tuple(_with_field(f"movers[{i}]", lambda v: arena_mover_from_dict(v.model_dump()), v)
                   for i, v in enumerate(m.movers))
    return _checked_movers(Arena(
        width=m.width, height=m.height, resolution=m.resolution, min_gap=m.min_gap,
        name=m.name, start=start, goal=goal, obstacles=obstacles, movers=movers,
    ))


def _checked_movers(arena: Arena) -> Arena:
    """``arena`` once every mover's track is on free cells of its map, no corner cut (else an
    InputError naming ``movers[i]``)."""
    if arena.movers:
        from .grid import rasterise

        Movers(arena.mover_specs(), rasterise(arena)[0])
    return arena


def _with_field(prefix: str, fn, value):
    try:
        return fn(value)
    except InputError as e:
        raise InputError(e.message, field=f"{prefix}.{e.field}" if e.field else prefix) from None


#: Most values (numbers, strings, lists, tables) an arena document may hold; a YAML alias
#: counts each time it is used, so a few aliases cannot make a small file a huge document.
MAX_DOCUMENT_VALUES = 1 << 24
#: Deepest nesting of an arena document (the schema itself needs 4: ``obstacles[i].vertices[j][k]``).
MAX_DOCUMENT_DEPTH = 32


def check_document_size(data: Any, *, source: str | None = None) -> None:
    """Refuse a parsed document with more than :data:`MAX_DOCUMENT_VALUES` values or nested deeper
    than :data:`MAX_DOCUMENT_DEPTH` (a YAML alias that contains itself is infinitely deep).

    >>> check_document_size({"width": 10, "obstacles": [{"vertices": [[0, 0], [1, 0], [0, 1]]}]})
    >>> loop = []; loop.append(loop)
    >>> check_document_size({"obstacles": loop})
    Traceback (most recent call last):
    ...
    swarmpath.errors.InputError: the document nests deeper than 32 levels; an arena needs at most 4
    """
    stack = [(data, 1)]
    count = 0
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_DOCUMENT_VALUES:
            raise InputError(f"the document holds more than {MAX_DOCUMENT_VALUES} values (a YAML alias counts "
                             "each time it is used)", source=source)
        if depth > MAX_DOCUMENT_DEPTH:
            raise InputError(f"the document nests deeper than {MAX_DOCUMENT_DEPTH} levels; an arena needs at most 4",
                             source=source)
        if isinstance(node, dict):
            stack.extend((v, depth + 1) for v in node.values())
        elif isinstance(node, (list, tuple)):
            stack.extend((v, depth + 1) for v in node)


def arena_from_dict(data: Any, *, source: str = "arena") -> Arena:
    """Validate a parsed arena document and build the :class:`Arena` (a 3D one when the
    document has a ``depth``)."""
    check_document_size(data, source=source)
    if isinstance(data, dict) and "depth" in data:
        return _arena3d_from_dict(data, source=source)
    if not isinstance(data, dict):
        raise InputError(f"the document must be a table/object, got {type(data).__name__}", source=source)
    try:
        model = ArenaModel.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        raise InputError(_explain(err), source=source, field=_loc_to_path(err["loc"])) from None
    try:
        return _arena_from_model(model)
    except InputError as e:
        raise e.with_source(source) from None


def arena_to_dict(arena: Arena) -> dict:
    """The arena as a document of the schema (JSON/TOML/YAML ready)."""
    if arena.dims == 3:
        return _arena3d_to_dict(arena)
    def zone(z):
        d = shape_to_dict(z)
        d.pop("rotation", None)  # zones are axis-aligned (Arena checks): the schema has no rotation for them
        return d

    doc = {
        "version": 1,
        "name": arena.name,
        "width": arena.width,
        "height": arena.height,
        "resolution": arena.resolution,
        "min_gap": arena.min_gap,
        "start": zone(arena.start),
        "goal": zone(arena.goal),
        "obstacles": [shape_to_dict(o) for o in arena.obstacles],
    }
    if arena.movers:  # a static arena's document is what it was before movers existed
        doc["movers"] = [m.to_dict() for m in arena.movers]
    return doc


def _format_of(path: Path) -> str:
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise InputError(f"unknown arena file extension {path.suffix!r}; allowed: {', '.join(FORMATS)}", source=str(path))
    return fmt


def parse_arena_text(text: str, fmt: str, *, source: str = "arena") -> Arena:
    """Parse arena text in format ``fmt`` (``toml``, ``json`` or ``yaml``)."""
    try:
        if fmt == "toml":
            data = tomllib.loads(text)
        elif fmt == "json":
            data = json.loads(text)
        else:
            data = yaml.safe_load(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"malformed TOML: {e}", source=source) from None
    except json.JSONDecodeError as e:
        raise InputError(f"malformed JSON: {e.msg} at line {e.lineno} column {e.colno}", source=source) from None
    except yaml.YAMLError as e:
        raise InputError(f"malformed YAML{yaml_error_text(e)}", source=source) from None
    except RecursionError:
        raise InputError(f"malformed {fmt.upper()}: nested too deeply; an arena needs at most 4 levels",
                         source=source) from None
    except ValueError as e:  # Python's cap on the digits of an integer
        what = "a number has too many digits" if "digits" in str(e) else str(e).split("\n")[0]
        raise InputError(f"malformed {fmt.upper()}: {what}", source=source) from None
    return arena_from_dict(data, source=source)


def yaml_error_parts(e: Exception) -> tuple[str | None, str]:
    """``(where, problem)`` of a YAML error, each on one line: ``"line L, column C"`` (or
    ``"character N"`` for a character YAML does not allow; None when not known) and what is wrong."""
    mark = getattr(e, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
    if isinstance(e, yaml.reader.ReaderError):
        where = f"character {e.position + 1}"
        code = ord(e.character) if isinstance(e.character, str) else e.character
        problem = f"{e.reason} (character #x{code:04x})" if isinstance(code, int) else e.reason
    else:
        problem = getattr(e, "problem", None) or str(e)
    return where, " ".join(str(problem).split())


def yaml_error_text(e: Exception) -> str:
    """A YAML error as one line: `` at line L, column C: problem`` (the place when known).

    >>> try:
    ...     yaml.safe_load("a: [1, b: 2")
    ... except yaml.YAMLError as e:
    ...     print("malformed YAML" + yaml_error_text(e))
    malformed YAML at line 1, column 12: expected ',' or ']', but got '<stream end>'
    """
    where, problem = yaml_error_parts(e)
    return f"{' at ' + where if where else ''}: {problem}"


def load_arena(path: str | os.PathLike) -> Arena:
    """Read and validate an arena file (``.toml``, ``.json``, ``.yaml``/``.yml``)."""
    p = Path(path)
    fmt = _format_of(p)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such file", source=str(p)) from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"cannot read the file: {e}", source=str(p)) from None
    return parse_arena_text(text, fmt, source=str(p))


def dump_arena_text(arena: Arena, fmt: str) -> str:
    """The arena as text in ``fmt`` (``toml``, ``json`` or ``yaml``)."""
    data = arena_to_dict(arena)
    if fmt == "json":
        return json.dumps(data, indent=2) + "\n"
    if fmt == "yaml":
        return yaml.safe_dump(data, sort_keys=False)
    import tomli_w

    return tomli_w.dumps(data)


def save_arena(arena: Arena, path: str | os.PathLike) -> Path:
    """Write the arena file atomically; the format follows the extension."""
    from ..outputs import atomic_write_text

    p = Path(path)
    return atomic_write_text(p, dump_arena_text(arena, _format_of(p)))
