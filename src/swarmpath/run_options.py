"""The run's own options, declared once with their bounds: seed, step limit, goal tolerance,
vicinity depth, sensing, movers, recording and animation.

:class:`ProblemOptions` holds the options every front end shares (``swarmpath run``,
the bench, the web app's run parameters, the environments); :class:`RunOptions` adds what
only a run that writes files has (recording, animation). Both are pydantic models, so the
web app's OpenAPI schema carries the same bounds the command line checks, and
:func:`parse_run_options` turns a value outside them into one
:class:`~swarmpath.errors.InputError` naming the option as the user spells it
(``--goal-tolerance`` on the command line, ``params.goal_tolerance`` in the web app).

Bounds that depend on the map are applied once the map is known: a sensing range or a goal
tolerance longer than the grid's diagonal covers the whole grid, so it is clamped to the
diagonal (:class:`~swarmpath.problem.Problem` and
:func:`~swarmpath.sensing.setup.local_problem` do it), and the result is the same as with
the longer value.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Callable, Iterator, Literal, Mapping

from pydantic import BaseModel, ConfigDict, Field

from .errors import InputError
from .planners.options import build_model

#: The longest step limit a run takes (the trail alone is 16 bytes a step).
MAX_STEPS = 10_000_000
#: The largest range in cells (sensing, goal tolerance) before the map clamps it to its diagonal.
MAX_RANGE = 1_000_000.0
#: The most random walkers a run adds.
MAX_MOVERS = 1_000_000
#: The largest seed: any unsigned 64-bit integer (the bench draws its rows' seeds from that range).
MAX_SEED = 2**64 - 1
#: The deepest vicinity of the obstacle matrix, cells.
MAX_VICINITY = 64

#: How the command line spells a run option whose flag differs from its name.
CLI_FLAGS = {"vicinity_depth": "--vicinity", "steps": "--steps"}


class ProblemOptions(BaseModel):
    """The options of a run's problem and world, shared by every front end."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    seed: int = Field(0, ge=0, le=MAX_SEED, description="random seed; the same seed gives the same result")
    steps: int | None = Field(None, ge=1, le=MAX_STEPS, description="step limit; default scales with the map")
    goal_tolerance: float | None = Field(
        None, ge=0, le=MAX_RANGE,
        description="cells from the goal point that count as arrived; 0 = the exact cell (default 5% of the diagonal)")
    vicinity_depth: int = Field(1, ge=0, le=MAX_VICINITY, description="depth of the obstacle matrix's vicinity, cells")
    sensing: float = Field(0.0, ge=0, le=MAX_RANGE,
                           description="local planning: robots sense the cells within this range, cells (0: full "
                                       "knowledge; a range past the grid's diagonal is the diagonal)")
    sensor_model: Literal["los", "disc"] = Field("los", description="los: cells in line of sight; disc: every cell "
                                                                    "in range")
    movers: int = Field(0, ge=0, le=MAX_MOVERS, description="random walkers of one cell besides the arena's moving "
                                                            "obstacles")


class RunOptions(ProblemOptions):
    """:class:`ProblemOptions` and the options of a run's files: recording and animation."""

    record: str = Field("all", pattern=r"^(all|leader|none|every:[1-9][0-9]{0,8})$",
                        description="positions to record: all, leader, none or every:K",
                        json_schema_extra={"allowed": "all, leader, none or every:K (K >= 1)"})
    fps: float = Field(20.0, gt=0, le=100, description="frames a second of the animation")
    frame_size: str | None = Field(None, pattern=r"^[1-9][0-9]{0,4}x[1-9][0-9]{0,4}$",
                                   description="frame size of the animation, WIDTHxHEIGHT pixels",
                                   json_schema_extra={"allowed": "WIDTHxHEIGHT in pixels, such as 640x480"})


def parse_run_options(values: Mapping[str, Any], *, label: Callable[[str], str] = str,
                      cls: type[BaseModel] = RunOptions) -> BaseModel:
    """``cls`` (:class:`RunOptions` or :class:`ProblemOptions`) built from ``values``; a value outside
    its bounds is an :class:`~swarmpath.errors.InputError` naming the option through ``label``.
    ``None`` values take the defaults; a sensing range of None is 0 (full knowledge)."""
    data = {k: v for k, v in values.items() if v is not None or k in ("steps", "goal_tolerance", "frame_size")}
    return build_model(cls, data, label=label)


#: The names of the run's own options, as the library spells them.
NAMES = frozenset(RunOptions.model_fields) | {"animate_obstacles", "animate", "video", "planner", "time_limit"}


@contextmanager
def labelled(label: Callable[[str], str]) -> Iterator[None]:
    """Errors raised inside name a run option through ``label`` (``--goal-tolerance``), as the
    front end that called spells it."""
    try:
        yield
    except InputError as e:
        if e.field in NAMES:
            e.field = label(e.field)
            e.args = (e.describe(),)
        raise
