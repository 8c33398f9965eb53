"""Planners by name: what each declares, and how front ends build one.

A :class:`PlannerSpec` is everything a front end needs to know of a planner:
its name, a line of description, its options class (:mod:`.options`), what it
may know of the problem (``knowledge``), and a factory
``factory(options, hooks) -> Planner``. :func:`register` adds one (a test,
a notebook or another package can add its own; packages can also declare an
entry point in the group ``swarmpath.planners`` naming a :class:`PlannerSpec`),
:func:`make_planner` builds one from option values.

Knowledge (the fairness rule of the comparisons): ``full`` planners may use
exact shortest-path results of the problem (the ``geodesic`` field, A*'s own
search); ``grid`` planners see the occupancy grid and straight-line or octile
distances only, so they get the problem without its goal distance
(:meth:`swarmpath.problem.Problem.blind`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping

from ..errors import InputError, PlannerNotFoundError
from ..problem import Problem
from .base import Planner, PlanHooks
from .options import RESERVED, PlannerOptions, parse_options

KNOWLEDGE = ("full", "grid")


class _Labels(dict):
    """``{name}`` in a reason, spelled as the front end spells options."""

    def __init__(self, label: Callable[[str], str]):
        super().__init__()
        self.label = label

    def __missing__(self, key: str) -> str:
        return self.label(key)


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planner.

    Attributes
    ----------
    name : str
        Its registered name (the CLI's ``--planner``, the CSV's ``planner``).
    options : type of PlannerOptions
        The declaration of its options.
    factory : callable
        ``factory(options, hooks) -> Planner``.
    description : str
        One line for listings and the web form.
    knowledge : {"full", "grid"}
        What the planner may know of the problem (see the module docstring).
    moves_agents : bool
        True when its agents move on the grid under the motion rules (its
        result has an :class:`~swarmpath.planners.base.AgentRecord`); False for
        a path planner, whose path one robot then walks.
    local : bool
        True when it plans locally: it takes problems whose robots sense only
        part of the map (``problem.sensor``) or whose obstacles move; others
        refuse such problems with a clear error.
    bytes_per_cell : int
        Memory a run keeps per grid cell at its peak, bytes (its fields, searches and
        marks; recorded frames are counted apart): the estimate of
        :func:`swarmpath.memory.estimate`, which refuses a run past the cap.
    memory : callable or None
        ``memory(options, problem) -> {"grid": bytes, "steps": steps}``: either part of the
        estimate of a planner whose needs are not ``bytes_per_cell`` a cell and the problem's
        step limit (the ants of ACO keep a tabu list each and walk tours of their own length).
    plan3d : callable or None
        ``plan3d(problem, options, rng, *, recording, stop)``: the planner in voxel worlds
        (a :class:`~swarmpath.problem.Problem`), given by its 3D module through
        :func:`register_3d`; None: it plans in 2D only. :attr:`dims` says which.
    senses3d : bool
        True when its voxel form takes a problem whose robot senses (``problem.sensor``).
    unused : callable or None
        ``unused(options, problem) -> {name: why}``: the options a run with these
        options on this problem does not use, and why (one phrase; ``{name}`` in it is an option,
        spelled as the front end spells it: "used only with {field} ring"). Giving one of them is an error (:meth:`check_used`).
    agents_option : str or None
        The option that sets how many agents it places in the start zone
        (checked against the zone's free cells and a server's cap before
        planning); None: one agent.
    """

    name: str
    options: type[PlannerOptions]
    factory: Callable[[PlannerOptions, PlanHooks], Planner]
    description: str = ""
    knowledge: str = "full"
    moves_agents: bool = False
    agents_option: str | None = None
    local: bool = False
    unused: Callable[[PlannerOptions, Problem], Mapping[str, str]] | None = None
    bytes_per_cell: int = 128
    memory: Callable[[PlannerOptions, Problem], Mapping[str, int]] | None = None
    plan3d: Callable[..., Any] | None = None
    senses3d: bool = False

    def __post_init__(self) -> None:
        if not self.name or not all(c.isalnum() or c in "-_" for c in self.name):
            raise ValueError(f"a planner name is letters, digits, '-' and '_', got {self.name!r}")
        if self.knowledge not in KNOWLEDGE:
            raise ValueError(f"knowledge must be one of {', '.join(KNOWLEDGE)}, got {self.knowledge!r}")
        if not (isinstance(self.options, type) and issubclass(self.options, PlannerOptions)):
            raise TypeError(f"options of planner {self.name!r} must be a PlannerOptions subclass")
        if self.agents_option is not None and self.agents_option not in self.options.model_fields:
            raise ValueError(f"planner {self.name!r}: agents_option {self.agents_option!r} is not one of its options")
        clash = sorted(set(self.options.model_fields) & RESERVED)
        if clash:
            raise ValueError(f"planner {self.name!r}: option name {clash[0]!r} is reserved for the run")

    def parse(self, values: Mapping[str, Any] | PlannerOptions | None = None, *,
              label: Callable[[str], str] = str, source: str | None = None) -> PlannerOptions:
        """This planner's options from ``values`` (see :func:`~swarmpath.planners.options.parse_options`)."""
        return parse_options(self.name, self.options, values, label=label, source=source)

    def build(self, options: Mapping[str, Any] | PlannerOptions | None = None,
              hooks: PlanHooks | None = None) -> Planner:
        """A planner with these options and hooks."""
        return self.factory(self.parse(options), hooks or PlanHooks())

    @property
    def dims(self) -> tuple[int, ...]:
        """The dimensions it plans in: ``(2,)``, or ``(2, 3)`` with a voxel form (:attr:`plan3d`)."""
        return (2, 3) if self.plan3d is not None else (2,)

    def check_used(self, options: PlannerOptions, problem: Problem, given, *,
                   label: Callable[[str], str] = str) -> None:
        """Raise an :class:`~swarmpath.errors.InputError` when an option in ``given`` (the names the
        user set) is one this run does not use, naming it (through ``label``) and why."""
        if self.unused is None:
            return
        idle = self.unused(options, problem)
        for name in given:
            if name in idle:
                why = idle[name].format_map(_Labels(label))
                raise InputError(f"{self.name} does not use it in this run: {why}", field=label(name))

    def agents_of(self, options: PlannerOptions) -> int:
        """How many agents these options place in the start zone."""
        return 1 if self.agents_option is None else int(getattr(options, self.agents_option))

    def problem_for(self, problem: Problem) -> Problem:
        """The problem as this planner may see it (``grid`` knowledge: without its goal distance).

        Raises :class:`~swarmpath.errors.InputError` when the problem is local (sensing,
        movers) and this planner plans only with full knowledge of a static map."""
        if problem.local and not self.local:
            raise InputError(f"planner {self.name!r} plans with full knowledge of a static map; it takes no "
                             "sensing range or moving obstacles", field="sensing")
        if problem.local:  # the step limit is the run's budget, the same for every local planner
            return replace(problem, given_step_limit=problem.step_limit).blind()
        return problem if self.knowledge == "full" else problem.blind()


_REGISTRY: dict[str, PlannerSpec] = {}
_LOADED = False


def register(spec: PlannerSpec, *, replace: bool = False) -> PlannerSpec:
    """Add ``spec`` to the registry (``replace`` allows a name already taken)."""
    if spec.name in _REGISTRY and not replace:
        raise ValueError(f"a planner named {spec.name!r} is registered already")
    _REGISTRY[spec.name] = spec
    return spec


def register_3d(name: str, plan3d: Callable[..., Any], *, senses: bool = False) -> PlannerSpec:
    """Give the registered planner ``name`` its form in voxel worlds (see :attr:`PlannerSpec.plan3d`):
    its 3D module calls this on import, so no list of 3D planners is kept by hand. ``senses``: the
    form takes problems whose robot senses (:attr:`PlannerSpec.senses3d`)."""
    from dataclasses import replace as with_changes

    return register(with_changes(_REGISTRY[name], plan3d=plan3d, senses3d=bool(senses)), replace=True)


def unregister(name: str) -> None:
    """Remove a planner (tests that register a toy one clean up with this)."""
    _REGISTRY.pop(name, None)


def _load_builtin() -> None:
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    from importlib import import_module
    from importlib.metadata import entry_points

    for module in builtin_modules():
        import_module(f"{__package__}.{module}")
    for ep in entry_points(group="swarmpath.planners"):
        try:
            spec = ep.load()
        except Exception as e:  # a broken plug-in must not break swarmpath
            import warnings

            warnings.warn(f"planner plug-in {ep.name!r} failed to load: {e}", RuntimeWarning, stacklevel=2)
            continue
        if isinstance(spec, PlannerSpec) and spec.name not in _REGISTRY:
            register(spec)


#: The modules of this package that are not planners.
INFRASTRUCTURE = frozenset({"base", "options", "registry", "solve", "contract", "check", "path_moves"})
#: The order built-in planners are listed in (others follow, by name).
ORDER = ("pso", "astar", "apf", "aco", "ga", "sa", "dstar_lite")


def builtin_modules() -> list[str]:
    """The modules of the built-in planners (every other module of this package; each
    registers itself on import), in :data:`ORDER`."""
    import pkgutil
    from pathlib import Path

    found = {m.name for m in pkgutil.iter_modules([str(Path(__file__).parent)])
             if not m.name.startswith("_") and m.name not in INFRASTRUCTURE}
    return sorted(found, key=lambda m: (ORDER.index(m) if m in ORDER else len(ORDER), m))


def specs() -> list[PlannerSpec]:
    """Every registered planner: the built-in ones in :data:`ORDER`, then the others as registered."""
    _load_builtin()
    rank = {name.replace("_", "-"): i for i, name in enumerate(ORDER)}
    found = list(_REGISTRY.values())
    return sorted(found, key=lambda s: (rank.get(s.name, len(ORDER)), found.index(s)))


def names() -> list[str]:
    return [s.name for s in specs()]


def get_spec(name: str) -> PlannerSpec:
    """The spec registered as ``name``; :class:`PlannerNotFoundError` naming the allowed ones otherwise."""
    _load_builtin()
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise PlannerNotFoundError(f"unknown planner {name!r}; allowed: {', '.join(names())}",
                                   field="planner") from None


def make_planner(name: str, options: Mapping[str, Any] | PlannerOptions | None = None,
                 hooks: PlanHooks | None = None) -> Planner:
    """The planner ``name`` built from option values (validated by its declaration)."""
    return get_spec(name).build(options, hooks)
