"""A planner's options, declared once: one typed, validated value with defaults, ranges and help.

Every planner declares its options as a subclass of :class:`PlannerOptions`
(a frozen pydantic model that forbids unknown keys): each field has a type, a
default, its range (``ge``/``gt``/``le``/``lt``, or a ``Literal`` of allowed
values) and a ``description``, the help text. From that one declaration come
the JSON Schema (:meth:`PlannerOptions.json_schema`), the CLI flags, the web
form and the bench's ``--set`` parsing; front ends never list a planner's
options themselves.

:func:`parse_options` builds the value from a mapping (strings from the CLI,
JSON values from the web) and turns every pydantic error into one
:class:`~swarmpath.errors.InputError` that names the planner, the option as the
user wrote it and what is allowed, such as ``pso: --c1: must be in [1, 4], got 9``.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

from pydantic import BaseModel, ConfigDict, ValidationError
from pydantic.fields import FieldInfo

from ..errors import InputError

#: Names a planner option may not take: they are the run's own options.
RESERVED = frozenset({"input", "out", "planner", "seed", "steps", "goal_tolerance", "start", "goal", "vicinity",
                      "vicinity_depth", "sensor_range", "record", "figures", "animate", "animate_obstacles", "video",
                      "fps", "frame_size", "set", "quiet", "options", "delay_ms", "progress", "on_step", "hooks",
                      "jobs", "sample", "scheduler", "resume", "sensing", "sensor_model", "movers"})


class PlannerOptions(BaseModel):
    """Base of every planner's options: frozen, unknown keys refused, JSON-ready values."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False)

    @classmethod
    def json_schema(cls) -> dict:
        """The JSON Schema of these options (defaults, ranges and help included)."""
        return cls.model_json_schema()

    def to_dict(self) -> dict[str, Any]:
        """The options as JSON-ready values (``parameters`` of ``result.json``)."""
        return self.model_dump(mode="json")


class NoOptions(PlannerOptions):
    """Options of a planner that has none."""


def _num(v: float) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def allowed_text(info: FieldInfo) -> str:
    """What a field allows, in words: ``an integer 1..1000000``, ``in [0, 1]``, ``> 0``, ``one of a, b``."""
    from typing import Literal, get_args, get_origin

    import types
    from typing import Union

    ann = info.annotation
    if get_origin(ann) in (Union, types.UnionType):  # Optional[X]: what X allows
        rest = [a for a in get_args(ann) if a is not type(None)]
        ann = rest[0] if len(rest) == 1 else ann
    if get_origin(ann) is Literal:
        return "one of " + ", ".join(str(a) for a in get_args(ann))
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    if "allowed" in extra:
        return str(extra["allowed"])
    if "enum" in extra:
        return "one of " + ", ".join(str(a) for a in extra["enum"])
    bounds = {k: None for k in ("ge", "gt", "le", "lt")}
    for m in info.metadata:
        for k in bounds:
            if getattr(m, k, None) is not None:
                bounds[k] = getattr(m, k)
    integer = ann is int
    lo = (">=", bounds["ge"]) if bounds["ge"] is not None else ((">", bounds["gt"]) if bounds["gt"] is not None else None)
    hi = ("<=", bounds["le"]) if bounds["le"] is not None else (("<", bounds["lt"]) if bounds["lt"] is not None else None)
    if integer and lo and hi and lo[0] == ">=" and hi[0] == "<=":
        return f"an integer {lo[1]}..{hi[1]}"
    if lo and hi and lo[0] == ">=" and hi[0] == "<=":
        return f"in [{_num(lo[1])}, {_num(hi[1])}]"
    parts = [f"{b[0]} {_num(b[1])}" for b in (lo, hi) if b]
    kind = "an integer" if integer else ("true or false" if ann is bool else ("a number" if ann is float else ""))
    return " ".join(p for p in ([kind] if kind else []) + [" and ".join(parts)] if p) or "a valid value"


def parse_options(planner: str, cls: type[PlannerOptions], values: Mapping[str, Any] | PlannerOptions | None = None,
                  *, label: Callable[[str], str] = str, source: str | None = None) -> PlannerOptions:
    """``cls`` built from ``values`` (missing ones take their defaults).

    Parameters
    ----------
    planner : str
        The planner's name, for messages.
    cls : type
        Its options class.
    values : mapping or PlannerOptions or None
        Option values by name (strings are converted: ``"30"``, ``"true"``).
    label : callable
        How to name an option in a message (``lambda k: f"--{k}"`` for the CLI,
        ``lambda k: f"params.{k}"`` for the web).

    Raises
    ------
    InputError
        On an unknown option or a value outside what is allowed, naming the
        planner, the option (``field``) and what is allowed.
    """
    if isinstance(values, cls):
        return values
    source = source or f"planner {planner}"
    if isinstance(values, PlannerOptions):
        values = values.to_dict()
    data = dict(values or {})
    unknown = [k for k in data if k not in cls.model_fields]
    if unknown:
        allowed = ", ".join(label(k) for k in cls.model_fields) or "none"
        raise InputError(f"unknown field: planner {planner!r} has no option {unknown[0]!r}; its options: {allowed}",
                         field=label(unknown[0]), source=source)
    return build_model(cls, data, label=label, source=source)


def _numeric(annotation) -> bool:
    """Whether a field of this annotation holds a number (``int``, ``float``, or one of them or None)."""
    import types
    from typing import Union, get_args, get_origin

    if get_origin(annotation) in (Union, types.UnionType):
        return any(_numeric(a) for a in get_args(annotation) if a is not type(None))
    return annotation in (int, float)


def build_model(cls: type[BaseModel], data: Mapping[str, Any], *, label: Callable[[str], str] = str,
                source: str | None = None) -> BaseModel:
    """``cls(**data)``, a pydantic error turned into one :class:`~swarmpath.errors.InputError`
    naming the field through ``label`` and what it allows. A true or false is not a number here
    (pydantic would take it as 1 or 0)."""
    for name, value in data.items():
        info = cls.model_fields.get(name)
        if isinstance(value, bool) and info is not None and _numeric(info.annotation):
            raise InputError(f"must be {allowed_text(info)}, got {value!r}", field=label(name), source=source)
    try:
        return cls(**data)
    except ValidationError as e:
        err = e.errors()[0]
        loc = err.get("loc") or ()
        name = str(loc[0]) if loc else ""
        info = cls.model_fields.get(name)
        got = err.get("input")
        if info is not None and err.get("type") not in ("value_error", "assertion_error"):
            msg = f"must be {allowed_text(info)}, got {got!r}"
        else:
            msg = str(err.get("msg", "invalid value")).removeprefix("Value error, ")
        raise InputError(msg, field=label(name) if name else None, source=source) from None


def parse_assignments(items: list[str] | tuple[str, ...], *, source: str = "--set") -> dict[str, Any]:
    """``["KEY=VALUE", ...]`` as a dict of strings (dashes in keys become underscores);
    :func:`parse_options` converts them to the options' types."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            raise InputError(f"expected KEY=VALUE, got {item!r}", source=source)
        out[key] = value.strip()
    return out
