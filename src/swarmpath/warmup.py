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

A part of the warm-up that needs an extra which is not installed (the learning
environments need the ``env`` extra: gymnasium and PettingZoo) is skipped and
named, and the rest is recorded: a run of the planner never calls those kernels.
The record also says which parts were skipped and which kernels were compiled.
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
#: The modules each optional extra of the package installs, as far as the warm-up needs them.
EXTRAS: dict[str, tuple[str, ...]] = {"env": ("gymnasium", "pettingzoo")}


@dataclass(frozen=True)
class Part:
    """One part of the warm-up: ``label`` (said while it runs), ``call`` (runs a tiny problem)
    and the optional ``extra`` it needs (a key of :data:`EXTRAS`; None: the core install)."""

    label: str
    call: Callable[[], object]
    extra: str | None = None

    def absent(self) -> tuple[str, ...]:
        """The modules of :attr:`extra` that are not installed (empty: the part can run)."""
        import importlib.util

        return tuple(m for m in EXTRAS.get(self.extra, ()) if importlib.util.find_spec(m) is None)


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


def _read_doc(path: Path | None) -> dict:
    """The record at ``path`` when it was written with this numba, else ``{}``."""
    import numba

    try:
        doc = json.loads(path.read_text()) if path is not None else {}
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) and doc.get("numba") == numba.__version__ else {}


def _read_manifest(path: Path | None) -> dict[str, list[str]]:
    """``{planner: [kernel names]}`` recorded for this numba, ``{}`` when there is none."""
    planners = _read_doc(path).get("planners", {})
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


def tasks(planner: str) -> list[Part]:
    """What a run of ``planner`` calls, on a tiny problem, as :class:`Part` values: the
    problem (reachability, goal distance), the planner, and for ``pso`` both fields, the
    swarm step on one thread and on two, the local loop (sensing, repaired fields, movers),
    a voxel world's run and (with the ``env`` extra) an episode of the learning environments."""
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
        return [Part("planner astar: jump points", run()), Part("planner astar: cells", run({"expand": "cells"})),
                Part("voxel worlds: astar on 26 moves", lambda: _voxel_baseline(planner))]
    if planner in ("apf", "dstar-lite"):  # the others that also move in voxel worlds
        return [Part(f"planner {planner}", run()),
                Part(f"voxel worlds: {planner} on 26 moves", lambda: _voxel_baseline(planner))]
    if planner != "pso":
        return [Part(f"planner {planner}", run())]
    from .swarm.simulate import Recording

    return [Part("fields, searches, swarm step, path", run({"field": "geodesic", "robots": 8}, 1)),
            Part("ring field", run({"field": "ring", "robots": 8}, 1, PlanHooks(recording=Recording("none")))),
            Part("swarm step on two threads", run({"field": "geodesic", "robots": 8}, 2)),
            Part("local: sensing, repaired fields, movers, the team's searches",
                 run({"field": "geodesic", "robots": 8}, 1, local=True)),
            Part("local: the repaired ring field", run({"field": "ring", "robots": 8, "followers": "paper"}, 1,
                                                       local=True)),
            Part("voxel worlds: 26-neighbour search, 3D swarm step", _voxel_run),
            Part("environments: moves, rewards, windows", _env_episode, extra="env")]


def _env_episode():
    """Tiny episodes of the learning environments through the PettingZoo environment, with full
    knowledge, with sensing and a mover, and of the mapf task, in a grid and in a voxel world: the
    kernels of :mod:`swarmpath.kernels.env_moves` and :mod:`~swarmpath.kernels.env_windows`. Needs
    the ``env`` extra (importing :mod:`swarmpath.env` imports gymnasium and PettingZoo)."""
    from .env import parallel_env

    for family, size, sensing, movers, task in (("cavity", {"size": 24}, 0.0, 0, "swarm"),
                                                ("cavity", {"size": 24}, 4.0, 1, "swarm"),
                                                ("cavity", {"size": 24}, 0.0, 0, "mapf"),
                                                ("cup", {"n": 12}, 0.0, 0, "swarm"), ("cup", {"n": 12}, 0.0, 0, "mapf")):
        env = parallel_env(family=family, family_size=size, robots=4, sensing=sensing, movers=movers, max_steps=4,
                           task=task)
        env.reset(seed=0)
        for k in range(3):
            env.step({a: (k + i) % len(env.core.moves) for i, a in enumerate(env.agents)})


def _voxel_run():
    """A tiny 3D run: the voxel search, the compiled 3D step, the retrace, and the
    threads' whole-volume search of big volumes."""
    from .planners import get_spec
    from .planners.pso import plan_voxels
    from .search.geodesic import compile_team_search
    from .problem import problem_from_blocked

    compile_team_search()
    blocked = np.zeros((6, 6, 6), bool)
    blocked[1:5, 3, 1:5] = True
    problem = problem_from_blocked(blocked, (0, 0, 0), (5, 5, 5), goal_tolerance=0)
    return plan_voxels(problem, get_spec("pso").parse({"robots": 4}), np.random.default_rng(0))


def _voxel_baseline(planner: str):
    """A tiny 3D run of a planner (``astar``, ``apf``, ``dstar-lite``): its kernels on the 26-move table."""
    from .planners import get_spec
    from .planners.solve import solve
    from .problem import problem_from_blocked

    blocked = np.zeros((6, 6, 6), bool)
    blocked[1:5, 3, 1:5] = True
    problem = problem_from_blocked(blocked, (0, 0, 0), (5, 5, 5), goal_tolerance=0)
    return solve(problem, planner, get_spec(planner).parse({}), rng=np.random.default_rng(0))


@contextmanager
def _nothing() -> Iterator[None]:
    yield


@dataclass(frozen=True)
class Skipped:
    """A part of the warm-up not run: its ``label``, the ``extra`` it needs and the ``absent`` modules."""

    planner: str
    label: str
    extra: str
    absent: tuple[str, ...]

    def describe(self) -> str:
        return (f"{self.label}: needs the {self.extra} extra ({', '.join(self.absent)} not installed; "
                f"pip install -e '.[{self.extra}]')")


@dataclass(frozen=True)
class Failed:
    """A part of the warm-up that raised: its planner is not recorded (a run says it compiles)."""

    planner: str
    label: str
    error: str


@dataclass(frozen=True)
class Warmed:
    """What :func:`warmup` did: ``seconds`` it took, ``compiled`` kernels (the others were loaded),
    their ``compiled_names``, the parts ``skipped`` for an absent extra and the parts that ``failed``."""

    seconds: float
    compiled: int
    compiled_names: tuple[str, ...] = ()
    skipped: tuple[Skipped, ...] = ()
    failed: tuple[Failed, ...] = ()


def warmup(planners: Iterable[str] = ("pso",),
           progress: Callable[[int, int, str], None] | None = None) -> Warmed:
    """Compile (or load from the cache) every kernel a run of each of ``planners`` calls.
    ``progress(done, total, label)`` is called before each part.

    The kernels each planner loaded are recorded beside the cache (for
    :func:`engine_cached`), with the kernels compiled and the parts skipped. A part
    whose extra is not installed is skipped and named in the result; the planner is
    still recorded. A planner with a part that fails on the tiny problem is not
    recorded (its own tests say why); the others still are.
    """
    from numba.core import event

    t0 = time.perf_counter()
    compiled: set[str] = set()

    class Count(event.Listener):
        def on_start(self, ev):
            dispatcher = ev.data.get("dispatcher")
            name = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
            compiled.add(f"{name.rsplit('.', 1)[-1]}.{getattr(dispatcher, '__qualname__', '?')}")

        def on_end(self, ev):
            pass

    listener = Count()
    event.register("numba:compile", listener)
    try:
        learnt, failed, skipped, found = _run(planners, progress)
    finally:
        event.unregister("numba:compile", listener)
    bad = {f.planner for f in failed}
    _record(found, {p: names for p, names in learnt.items() if p not in bad},
            {p: [s.label for s in skipped if s.planner == p] for p in learnt if p not in bad}, sorted(compiled))
    return Warmed(time.perf_counter() - t0, len(compiled), tuple(sorted(compiled)), tuple(skipped), tuple(failed))


def _run(planners: Iterable[str], progress):
    work = [(p, part) for p in planners for part in tasks(p)]
    found = kernels()
    seen = {k.name for k in found if k.loaded()}
    learnt: dict[str, list[str]] = {}
    failed: list[Failed] = []
    skipped: list[Skipped] = []
    for i, (planner, part) in enumerate(work):
        learnt.setdefault(planner, [])
        absent = part.absent()
        if absent:
            skipped.append(Skipped(planner, part.label, part.extra, absent))
            continue
        if progress:
            progress(i, len(work), part.label)
        try:
            part.call()
        except Exception as e:  # a planner under construction must not stop the others' warm-up
            failed.append(Failed(planner, part.label, f"{type(e).__name__}: {e}"))
        now = {k.name for k in found if k.loaded()}
        learnt[planner] += sorted(now - seen)
        seen = now
    if progress:
        progress(len(work), len(work), "done")
    return learnt, failed, skipped, found


def _record(found: list[Kernel], learnt: dict[str, list[str]], skipped: dict[str, list[str]],
            compiled: list[str]) -> None:
    """Write the record: ``planners`` (the kernels each planner's run loads), ``skipped`` (the
    parts each planner's warm-up left out for an absent extra) and ``compiled`` (the kernels
    the last warm-up compiled rather than loaded)."""
    import numba

    path = _manifest_file(found)
    if path is None or not learnt:
        return
    planners = _read_manifest(path)
    old_skipped = _read_doc(path).get("skipped", {})
    for planner, names in learnt.items():
        # with several planners, a kernel the first loaded is not seen again by the next: keep what was known
        keep = set(planners.get(planner, [])) if len(learnt) > 1 else set()
        planners[planner] = sorted(set(names) | keep)
    skips = {k: v for k, v in (old_skipped if isinstance(old_skipped, dict) else {}).items() if k not in learnt}
    skips.update({p: labels for p, labels in skipped.items() if labels})
    doc = {"numba": numba.__version__, "planners": planners, "skipped": skips, "compiled": compiled}
    try:
        atomic_write_text(path, json.dumps(doc, indent=1) + "\n")
    except OSError:  # a read-only cache: the notice may show again, nothing worse
        pass


def record() -> dict:
    """The warm-up's record (``{}`` when there is none for this numba): ``planners``, ``skipped``, ``compiled``."""
    return _read_doc(_manifest_file(kernels()))
