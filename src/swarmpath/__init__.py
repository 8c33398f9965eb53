"""swarmpath: path planning for robot swarms with Particle Swarm Optimisation on potential fields.

The pipeline, one package a stage: :mod:`~swarmpath.world` (shapes, arenas,
maps, the obstacle grid) -> :mod:`~swarmpath.problem` (start, goal, stopping
rule) -> :mod:`~swarmpath.fields` (power matrix) -> :mod:`~swarmpath.swarm`
(leader and PSO followers, the motion rules, the simulation loop) ->
:mod:`~swarmpath.path` (retraced solution) -> :mod:`~swarmpath.viz`
(figures, animations). :mod:`~swarmpath.planners` holds the planners behind one
protocol; :mod:`~swarmpath.bench` compares them; :func:`plan` plans a world from
a start to a goal in one call; :func:`run` ties everything together as the CLI does. Compiled kernels are in :mod:`~swarmpath.kernels`.
"""

from .errors import InputError, Stopped, SwarmpathError, UnreachableGoalError
from .fields import FIELDS, FieldParams, build_field
from .planners import PLANNERS, PlannerOptions, PlannerSpec, PlanResult, check_planner, get_planner, make_planner
from .planners import register as register_planner
from .planning import plan
from .problem import Problem, problem_from_arena, problem_from_blocked
from .run import RunOutput, run
from .stop import Stop
from .swarm.params import SwarmParams
from .world.arena import Arena, ArenaBuilder
from .world.arena_file import load_arena, save_arena
from .world.grid import Grid, MatrixValues, build_grid
from .world.shapes import Circle, Polygon, Raster, Rectangle, Triangle

__version__ = "0.1.0"

__all__ = [
    "Arena", "ArenaBuilder", "load_arena", "save_arena", "InputError", "SwarmpathError",
    "UnreachableGoalError", "FIELDS", "FieldParams", "build_field", "Grid", "MatrixValues", "build_grid",
    "PLANNERS", "PlannerOptions", "PlannerSpec", "PlanResult", "check_planner", "get_planner", "make_planner",
    "register_planner", "plan", "Problem", "problem_from_arena", "problem_from_blocked", "RunOutput", "run",
    "Circle", "Polygon", "Raster", "Rectangle", "Triangle", "SwarmParams", "Stop", "Stopped",
]
