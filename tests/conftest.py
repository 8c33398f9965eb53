"""Shared test settings: hypothesis profiles (``ci`` runs more examples)."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile("dev", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


def shared_maps():
    """The folder of the benchmark map rmtst01: the repository's ``examples/maps``, else
    ``shared/maps`` beside the repository (as laid for CI), else ``/work/shared/maps``. Tests
    that need it skip when it is missing, except under CI, where its absence is an error."""
    from pathlib import Path

    here = Path(__file__).resolve().parents[1]
    for folder in (here / "examples" / "maps", here.parent / "shared" / "maps", Path("/work/shared/maps")):
        if (folder / "rmtst01.map").exists():
            return folder
    if os.environ.get("CI"):
        raise RuntimeError(f"the shared benchmark maps are missing (looked beside {here})")
    return here.parent / "shared" / "maps"


SHARED_MAPS = shared_maps()


def _reachable_pair(draw, min_side, max_side, max_density):
    """A random blocked grid ``(H, W)`` with a start cell, a goal cell reachable from
    it, and the number of cells reachable from the start (a hypothesis draw)."""
    import numpy as np
    from hypothesis import assume
    from hypothesis import strategies as st

    from swarmpath.search.geodesic import geodesic_distance

    w, h = draw(st.integers(min_side, max_side)), draw(st.integers(min_side, max_side))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    blocked = rng.random((h, w)) < draw(st.floats(0.0, max_density))
    free = np.flatnonzero(~blocked)
    assume(len(free) >= 2)
    s = int(rng.choice(free))
    reach = np.flatnonzero(np.isfinite(geodesic_distance(blocked, (s % w, s // w)).ravel()))
    assume(len(reach) >= 2)
    g = int(rng.choice(reach[reach != s]))
    return blocked, (s % w, s // w), (g % w, g // w), len(reach)


def reachable_pairs(min_side=4, max_side=16, max_density=0.35):
    """Strategy of ``(blocked, start, goal, reachable)``, see :func:`_reachable_pair`."""
    from hypothesis import strategies as st

    return st.composite(lambda draw: _reachable_pair(draw, min_side, max_side, max_density))()


import pytest  # noqa: E402


@pytest.fixture
def flat_planner():
    """The name of a registered planner without a voxel form (every built-in planner has one):
    astar's 2D declaration under another name, removed after the test."""
    from dataclasses import replace

    from swarmpath.planners import get_spec, register, unregister

    spec = register(replace(get_spec("astar"), name="flat-2d", plan3d=None))
    yield spec.name
    unregister(spec.name)


@pytest.fixture(scope="session", autouse=True)
def compiled_engine():
    """Compile (or load) every planner's kernels before the first test, as ``swarmpath warmup``
    does: on a fresh clone the CLI would otherwise print its one-line compile notice inside
    whichever test first runs a planner, beside the one line that test may expect."""
    from swarmpath.planners import names
    from swarmpath.warmup import warmup

    warmup(names())


def reference_step(state, world, params, rng, steer=None):
    """One step of the reference (:func:`swarmpath.swarm.table.table_step`) on a 2D
    :class:`~swarmpath.swarm.state.Arena2D`, drawing its numbers from ``rng``."""
    from swarmpath.swarm.table import TableWorld, draws, table_step

    return table_step(state, TableWorld.of_arena(world), params, *draws(rng, len(state.positions), 2), steer=steer)
