"""Compile the engine ahead of the first run, and tell beforehand whether a run will compile.

The kernels of :mod:`swarmpath.kernels` are compiled by numba on their first
call and cached on disk (``cache=True``: ``__pycache__`` beside the sources, or
``NUMBA_CACHE_DIR``); a later process loads them in about a second. On a fresh
machine, or after a kernel's source changed, that first call compiles instead,
for about a minute (65-75 s on the 2-core machine of docs/performance.md for the swarm
engine with its sensing, voxel and environment kernels, 82 kernels; the environments'
add about 10 s and spare a first episode 20 s). :func:`engine_cached` says beforehand
whether that will happen (the CLI then says so in one line and shows a spinner while
:func:`warmup` compiles), and ``swarmpath warmup`` compiles ahead.

How the cache is read: every cached kernel (an ``@njit(cache=True)`` not
inlined into its callers) has an index file stamped with its source file; a
missing index, or a stale one (the source changed), means a compile. Which
kernels a planner's run calls is learnt by :func:`warmup`, which runs the
planner on a tiny problem and records the kernels that were loaded in
``swarmpath-warmup.json`` beside the cache; a planner not recorded there yet
counts as not compiled.
"""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Callable, Iterable, Iterator

import numpy as np

from .outputs import atomic_write_text

#: The one line said before the engine is compiled.
NOTICE = "compiling the swarm engine once, about a minute"
#: The file, beside numba's cache of the kernels, that records which kernels each planner calls.
MANIFEST = "swarmpath-warmup.json"


@dataclass(frozen=True)
class Kernel:
    """One cached kernel: ``name`` (``module.function`` in :mod:`swarmpath.kernels`) and its dispatcher."""

    name: str
    dispatcher: object

    @property
    def cache_dir(self) -> Path:
        return Path(self.dispatcher._cache._cache_path)

    def cached(self) -> bool:
        """Whether the on-disk cache holds a compiled version of the present source."""
        try:
            return bool(self.dispatcher._cache._cache_file._load_index())
        except Exception:  # an unreadable index is a cache miss
            return False

    def loaded(self) -> bool:
        """Whether this process has compiled or loaded it."""
        return bool(self.dispatcher.overloads)


def kernels() -> list[Kernel]:
    """Every cached kernel of :mod:`swarmpath.kernels` not inlined into its callers
    (importing every kernel module, which compiles nothing)."""
    from numba.core.caching import FunctionCache
    from numba.core.registry import CPUDispatcher

    from . import kernels as package

    found = []
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        mod = importlib.import_module(f"{package.__name__}.{info.name}")
        for name, obj in sorted(vars(mod).items()):
            if not isinstance(obj, CPUDispatcher) or obj.__module__ != mod.__name__:
                continue
            if not isinstance(getattr(obj, "_cache", None), FunctionCache):
                continue  # not cached on disk
            if getattr(obj, "targetoptions", {}).get("inline", "never") == "always":
                continue  # inlined into its callers, never compiled on its own
            found.append(Kernel(f"{info.name}.{name}", obj))
    return found


def _manifest_file(found: list[Kernel]) -> Path | None:
    return found[0].cache_dir / MANIFEST if found else None


def _read_manifest(path: Path | None) -> dict[str, list[str]]:
    """``{planner: [kernel names]}`` recorded for this numba, ``{}`` when there is none."""
    import numba

    try:
        doc = json.loads(path.read_text()) if path is not None else {}
    except (OSError, ValueError):
        return {}
    if not isinstance(doc, dict) or doc.get("numba") != numba.__version__:
        return {}
    planners = doc.get("planners", {})
    return {k: list(v) for k, v in planners.items() if isinstance(v, list)} if isinstance(planners, dict) else {}


def missing_kernels(planner: str = "pso") -> list[str]:
    """The kernels a run of ``planner`` would compile now (empty: it runs from the cache).

    For a planner :func:`warmup` has not seen yet, the kernels of the kernel modules its
    module refers to stand in (``pso``, whose kernels lie behind the swarm and the fields,
    answers ``["<pso not warmed up>"]``)."""
    found = kernels()
    known = _read_manifest(_manifest_file(found)).get(planner)
    if known is None:
        if planner == "pso":
            return ["<pso not warmed up>"]
        mods = {m.split(".")[-1] for m in _kernel_modules(planner)}
        return [k.name for k in found if k.name.split(".")[0] in mods and not k.cached()]
    by_name = {k.name: k for k in found}  # a kernel renamed or removed since is not waited for
    return [name for name in known if name in by_name and not by_name[name].cached()]


def _kernel_modules(planner: str) -> set[str]:
    """The modules of :mod:`swarmpath.kernels` the module of ``planner``'s factory refers to."""
    from numba.core.registry import CPUDispatcher

    from .planners import get_spec

    mod = sys.modules.get(getattr(get_spec(planner).factory, "__module__", ""))
    prefix = f"{__package__}.kernels."
    found = set()
    for value in vars(mod).values() if mod is not None else ():
        if isinstance(value, CPUDispatcher) and value.__module__.startswith(prefix):
            found.add(value.__module__)
        elif isinstance(value, ModuleType) and value.__name__.startswith(prefix):
            found.add(value.__name__)
    return found


def uses_kernels(planner: str) -> bool:
    """Whether ``planner`` runs compiled kernels: ``pso`` (the swarm engine), or a planner whose
    module refers to a module or a kernel of :mod:`swarmpath.kernels`."""
    return planner == "pso" or bool(_kernel_modules(planner))


def engine_cached(planner: str = "pso") -> bool:
    """Whether a run of ``planner`` loads every kernel it calls from the on-disk cache
    (True for a planner without kernels)."""
    try:
        return not uses_kernels(planner) or not missing_kernels(planner)
    except Exception:  # the check must never stop a run
        return True


@contextmanager
def _threads(count: int) -> Iterator[None]:
    old = os.environ.get("SWARMPATH_THREADS")
    os.environ["SWARMPATH_THREADS"] = str(count)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("SWARMPATH_THREADS", None)
        else:
            os.environ["SWARMPATH_THREADS"] = old


def tasks(planner: str) -> list[tuple[str, Callable[[], object]]]:
    """What a run of ``planner`` calls, on a tiny problem, as ``(label, call)`` pairs: the
    problem (reachability, goal distance), the planner, and for ``pso`` both fields, the
    swarm step on one thread and on two, the local loop (sensing, repaired fields, movers),
    a voxel world's run and an episode of the learning environments."""
    from .planners.base import PlanHooks
    from .planners.solve import solve
    from .problem import problem_from_blocked

    blocked = np.zeros((16, 16), bool)
    blocked[4:12, 8] = True

    def run(options: dict | None = None, threads: int | None = None, hooks: PlanHooks | None = None,
            local: bool = False):
        def call():
            problem = problem_from_blocked(blocked, (1, 1), (14, 14))
            if local:  # sensing, the repaired field and a moving obstacle
                from .sensing import SensorModel
                from .world.movers import random_walkers

                problem = problem.with_world(sensor=SensorModel(4.0, "los"),
                                             movers=random_walkers(1, blocked, [(1, 1), (14, 14)], seed=0))
            with _threads(threads) if threads else _nothing():
                return solve(problem, planner, options, rng=np.random.default_rng(0), hooks=hooks)
        return call

    if planner == "astar":  # jump points by default, cells on request; also in voxel worlds
        return [("planner astar: jump points", run()), ("planner astar: cells", run({"expand": "cells"})),
                ("voxel worlds: astar on 26 moves", lambda: _voxel_baseline(planner))]
    if planner == "apf":  # the other baseline that also moves in voxel worlds
        return [(f"planner {planner}", run()),
                (f"voxel worlds: {planner} on 26 moves", lambda: _voxel_baseline(planner))]
    if planner != "pso":
        return [(f"planner {planner}", run())]
    from .swarm.simulate import Recording

    return [("fields, searches, swarm step, path", run({"field": "geodesic", "robots": 8}, 1)),
            ("ring field", run({"field": "ring", "robots": 8}, 1, PlanHooks(recording=Recording("none")))),
            ("swarm step on two threads", run({"field": "geodesic", "robots": 8}, 2)),
            ("local: sensing, repaired fields, movers, the team's searches",
             run({"field": "geodesic", "robots": 8}, 1, local=True)),
            ("local: the repaired ring field", run({"field": "ring", "robots": 8, "followers": "paper"}, 1,
                                                   local=True)),
            ("voxel worlds: 26-neighbour search, 3D swarm step", _voxel_run),
            ("environments: moves, rewards, windows", _env_episode)]


def _env_episode():
    """Tiny episodes of the learning environments, with full knowledge, with sensing and a mover,
    and of the mapf task: the kernels of :mod:`swarmpath.kernels.env_moves`, and with the ``env``
    extra installed (gymnasium, PettingZoo) those of the observations
    (:mod:`~swarmpath.kernels.env_windows`), through the PettingZoo environment."""
    import importlib.util

    if all(importlib.util.find_spec(m) is not None for m in ("gymnasium", "pettingzoo")):
        from .env import parallel_env

        for sensing, movers, task in ((0.0, 0, "swarm"), (4.0, 1, "swarm"), (0.0, 0, "mapf")):
            env = parallel_env(family="cavity", family_size={"size": 24}, robots=4, sensing=sensing,
                               movers=movers, max_steps=4, task=task)
            env.reset(seed=0)
            for k in range(3):
                env.step({a: (k + i) % 9 for i, a in enumerate(env.agents)})
        return
    from .env.core import SwarmCore
    from .env.options import EnvOptions

    for sensing, movers, task in ((0.0, 0, "swarm"), (4.0, 1, "swarm"), (0.0, 0, "mapf")):
        core = SwarmCore(EnvOptions(family="cavity", family_size={"size": 24}, robots=4, sensing=sensing,
                                    movers=movers, max_steps=4, task=task))
        core.reset(0)
        for _ in range(2):
            core.step(np.arange(4, dtype=np.int64) % 9)


def _voxel_run():
    """A tiny 3D run: the voxel search, the compiled 3D step, the retrace, and the
    threads' whole-volume search of big volumes."""
    from .planners import get_spec
    from .planners.pso3d import plan_voxels
    from .search.voxel import compile_team_search
    from .voxel_problem import problem_from_voxels

    compile_team_search()
    blocked = np.zeros((6, 6, 6), bool)
    blocked[1:5, 3, 1:5] = True
    problem = problem_from_voxels(blocked, (0, 0, 0), (5, 5, 5), goal_tolerance=0)
    return plan_voxels(problem, get_spec("pso").parse({"robots": 4}), np.random.default_rng(0))


def _voxel_baseline(planner: str):
    """A tiny 3D run of a baseline (``astar``, ``apf``): its kernels on the 26-move table."""
    from .planners import get_spec
    from .planners.voxels import plan_in_voxels
    from .voxel_problem import problem_from_voxels

    blocked = np.zeros((6, 6, 6), bool)
    blocked[1:5, 3, 1:5] = True
    problem = problem_from_voxels(blocked, (0, 0, 0), (5, 5, 5), goal_tolerance=0)
    return plan_in_voxels(planner, problem, get_spec(planner).parse({}), np.random.default_rng(0))


@contextmanager
def _nothing() -> Iterator[None]:
    yield


@dataclass(frozen=True)
class Warmed:
    """What :func:`warmup` did: ``seconds`` it took, ``compiled`` kernels (the others were loaded)."""

    seconds: float
    compiled: int


def warmup(planners: Iterable[str] = ("pso",),
           progress: Callable[[int, int, str], None] | None = None) -> Warmed:
    """Compile (or load from the cache) every kernel a run of each of ``planners`` calls.
    ``progress(done, total, label)`` is called before each part.

    The kernels each planner loaded are recorded beside the cache (for
    :func:`engine_cached`). A planner that fails on the tiny problem is not
    recorded (its own tests say why); the others still are.
    """
    from numba.core import event

    t0 = time.perf_counter()
    compiled: set[str] = set()

    class Count(event.Listener):
        def on_start(self, ev):
            compiled.add(getattr(ev.data.get("dispatcher"), "__qualname__", "?"))

        def on_end(self, ev):
            pass

    listener = Count()
    event.register("numba:compile", listener)
    try:
        learnt, failed, found = _run(planners, progress)
    finally:
        event.unregister("numba:compile", listener)
    _record(found, {p: names for p, names in learnt.items() if p not in failed})
    return Warmed(time.perf_counter() - t0, len(compiled))


def _run(planners: Iterable[str], progress) -> tuple[dict[str, list[str]], set[str], list[Kernel]]:
    work = [(p, label, call) for p in planners for label, call in tasks(p)]
    found = kernels()
    seen = {k.name for k in found if k.loaded()}
    learnt: dict[str, list[str]] = {}
    failed: set[str] = set()
    for i, (planner, label, call) in enumerate(work):
        if progress:
            progress(i, len(work), label)
        try:
            call()
        except Exception:  # a planner under construction must not stop the others' warm-up
            failed.add(planner)
        now = {k.name for k in found if k.loaded()}
        learnt.setdefault(planner, [])
        learnt[planner] += sorted(now - seen)
        seen = now
    if progress:
        progress(len(work), len(work), "done")
    return learnt, failed, found


def _record(found: list[Kernel], learnt: dict[str, list[str]]) -> None:
    import numba

    path = _manifest_file(found)
    if path is None or not learnt:
        return
    planners = _read_manifest(path)
    for planner, names in learnt.items():
        # with several planners, a kernel the first loaded is not seen again by the next: keep what was known
        keep = set(planners.get(planner, [])) if len(learnt) > 1 else set()
        planners[planner] = sorted(set(names) | keep)
    try:
        atomic_write_text(path, json.dumps({"numba": numba.__version__, "planners": planners}, indent=1) + "\n")
    except OSError:  # a read-only cache: the notice may show again, nothing worse
        pass
