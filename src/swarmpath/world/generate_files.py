"""Generated hard arenas written as benchmark files: the map and a scenario file of its
problems with their optimal lengths.

A 2D family of :data:`swarmpath.world.generate.GENERATORS` (``cavity``, ``wall_gap``, ``rings``,
``comb``, ``rooms``, ``maze``, ``cups``, ``office``, ``spiral``) is written as a MovingAI
``.map`` with a ``.map.scen`` beside it; a 3D family of
:data:`swarmpath.world.generate.VOXEL_FAMILIES` (``cup``, ``floors``, ``pillars``,
``blobs``) as a ``.3dmap`` with a ``.3dmap.3dscen``. The first problem is the family's own start
and goal (the hard one: a trap between them); ``problems - 1`` more are drawn from the seed
among the free cells connected to that goal. Every optimal length is the project's exact search
(:func:`swarmpath.search.geodesic_distance`, 8 moves without corner cutting;
:func:`swarmpath.search.geodesic.voxel_distance`, 26 moves whose box is free), so ``swarmpath
bench`` on the scenario file compares planners against the optimum.

>>> import tempfile, os
>>> from swarmpath.world.maps import read_movingai, read_scen
>>> with tempfile.TemporaryDirectory() as d:
...     made = generate_files("maze", os.path.join(d, "maze"), seed=3, params={"cells": "4"}, problems=2)
...     rows = read_scen(made.scen_path)
...     (read_movingai(made.map_path).shape, made.map_path.name, made.scen_path.name, len(rows))
((13, 13), 'maze.map', 'maze.map.scen', 2)
"""

from __future__ import annotations

import inspect
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..search.geodesic import geodesic_distance
from .generate import GENERATORS
from .maps.movingai import Scenario, write_movingai, write_scen
from .maps.voxel import VoxelScenario, write_3dmap, write_3dscen
from .generate import VOXEL_FAMILIES, generate_voxels

#: The largest number of problems a scenario file gets.
MAX_PROBLEMS = 10_000


def families() -> dict[str, int]:
    """Every family that can be generated, with its dimension (2 or 3), 2D first."""
    return {**{f: 2 for f in GENERATORS}, **{f: 3 for f in VOXEL_FAMILIES}}


@dataclass(frozen=True)
class GeneratedFiles:
    """What :func:`generate_files` wrote.

    Attributes
    ----------
    family : str
        The family.
    dims : int
        2 (a ``.map``) or 3 (a ``.3dmap``).
    seed : int
        The seed that reproduces both files.
    shape : tuple of int
        ``(H, W)`` or ``(Z, Y, X)`` of the grid.
    map_path, scen_path : Path
        The files written.
    problems : tuple
        ``(start, goal, optimal)`` of every row of the scenario file, cells ``(x, y)`` or ``(x, y, z)``.
    """

    family: str
    dims: int
    seed: int
    shape: tuple[int, ...]
    map_path: Path
    scen_path: Path
    problems: tuple

    def line(self) -> str:
        """One line for the command line: what was written and the first problem."""
        size = " x ".join(str(v) for v in self.shape[::-1])
        start, goal, optimal = self.problems[0]
        cell = lambda c: ",".join(str(v) for v in c)  # noqa: E731
        return (f"{self.family} seed {self.seed}, {size}: {len(self.problems)} problem"
                f"{'' if len(self.problems) == 1 else 's'}, the first from {cell(start)} to {cell(goal)}, "
                f"optimal length {optimal:.3f}; wrote {self.map_path} and {self.scen_path}")


# --------------------------------------------------------------------------- arguments


def _size_numbers(size: str, dims: int) -> list[int]:
    parts = re.split(r"\s*[xX]\s*", str(size).strip())
    try:
        numbers = [int(p) for p in parts]
    except ValueError:
        numbers = []
    if not numbers or len(numbers) > dims or any(n <= 0 for n in numbers):
        form = "WxH or N" if dims == 2 else "N (a cube of side N) or NxNxN"
        raise InputError(f"expected {form} with positive integers, got {size!r}", field="--size")
    return numbers


def _convert(value, annotation: str, key: str, family: str):
    """A ``--set`` value (a string, or already typed) as the generator parameter's type."""
    text = str(value).strip()
    if "bool" in annotation:
        if isinstance(value, bool):
            return value
        if text.lower() in ("true", "1", "yes", "on"):
            return True
        if text.lower() in ("false", "0", "no", "off"):
            return False
        raise InputError(f"{family}: expected true or false, got {text!r}", field=f"--set {key}")
    if "None" in annotation and text.lower() in ("none", ""):
        return None
    try:
        return int(text)
    except ValueError:
        raise InputError(f"{family}: expected an integer, got {text!r}", field=f"--set {key}") from None


def generator_parameters(family: str) -> dict[str, object]:
    """The size and shape parameters of a 2D ``family``'s generator, with their defaults."""
    sig = inspect.signature(GENERATORS[family])
    return {k: p.default for k, p in sig.parameters.items() if p.kind is p.KEYWORD_ONLY}


def _keywords_2d(family: str, size: str | None, params: dict) -> dict:
    sig = inspect.signature(GENERATORS[family])
    known = {k: p for k, p in sig.parameters.items() if p.kind is p.KEYWORD_ONLY}
    out = {}
    if size is not None:
        numbers = _size_numbers(size, 2)
        if "width" in known:
            w, h = (numbers * 2)[:2]
            out.update(width=w, height=h)
        elif "size" in known:
            if len(set(numbers)) != 1:
                raise InputError(f"{family} is square: give --size N, got {size!r}", field="--size")
            out["size"] = numbers[0]
        else:
            raise InputError(f"{family} has no width and height; its size is set by "
                             f"{', '.join(known)} (--set KEY=VALUE)", field="--size")
    for key, value in params.items():
        key = key.replace("-", "_")
        if key not in known:
            raise InputError(f"{family} has no parameter {key!r}; allowed: {', '.join(known)}", field=f"--set {key}")
        if key in out:
            raise InputError(f"{key} is given by --size already", field=f"--set {key}")
        out[key] = _convert(value, str(known[key].annotation), key, family)
    return out


def _output_paths(out: str | os.PathLike, dims: int) -> tuple[Path, Path]:
    ext = ".map" if dims == 2 else ".3dmap"
    path = Path(out)
    if path.suffix.lower() in (".map", ".3dmap") and path.suffix.lower() != ext:
        raise InputError(f"a {dims}D world is written as {ext}, got {path.suffix!r}", field="OUT")
    if path.suffix.lower() != ext:
        path = path.with_name(path.name + ext)
    return path, path.with_name(path.name + (".scen" if dims == 2 else ".3dscen"))


def _check_seed(seed) -> int:
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"must be an integer >= 0, got {seed!r}", field="--seed")
    return int(seed)


# --------------------------------------------------------------------------- problems


def _draw_pairs(free: np.ndarray, count: int, rng: np.random.Generator) -> list[tuple[tuple, tuple]]:
    """``count`` pairs of distinct cells of the bool array ``free`` (indexed ``[.., y, x]``), as
    ``(x, y[, z])`` tuples."""
    cells = np.argwhere(free)  # rows of (y, x) or (z, y, x)
    if len(cells) < 2:
        return []
    out = []
    for _ in range(count):
        i, j = rng.choice(len(cells), size=2, replace=False)
        out.append((tuple(int(v) for v in cells[i][::-1]), tuple(int(v) for v in cells[j][::-1])))
    return out


def _octile3(a, b) -> float:
    d = sorted(abs(int(p) - int(q)) for p, q in zip(a, b))
    return math.sqrt(3) * d[0] + math.sqrt(2) * (d[1] - d[0]) + (d[2] - d[1])


def _problems(blocked: np.ndarray, start, goal, count: int, seed: int, distance) -> list[tuple]:
    """The family's own problem, then ``count - 1`` drawn among the cells connected to its goal;
    ``distance(blocked, goal)`` is the exact search from a goal."""
    own = distance(blocked, goal)
    out = [(tuple(start), tuple(goal), float(own[tuple(start[::-1])]))]
    pairs = _draw_pairs(np.isfinite(own), count - 1, np.random.default_rng([seed, 1]))
    for s, g in pairs:
        d = own if g == tuple(goal) else distance(blocked, g)
        out.append((s, g, float(d[s[::-1]])))
    return out


def _voxel_distance(blocked, goal):
    from ..search.geodesic import voxel_distance

    return voxel_distance(blocked, goal)


# --------------------------------------------------------------------------- the files


def generate_files(family: str, out: str | os.PathLike, *, seed: int = 0, size: str | None = None,
                   params: dict | None = None, problems: int = 1) -> GeneratedFiles:
    """Generate an arena of ``family`` and write it with its scenario file (module notes).

    Parameters
    ----------
    family : str
        A key of :func:`families`.
    out : path
        The map file; ``.map`` (2D) or ``.3dmap`` (3D) is appended when missing. The scenario
        file is written beside it, its name the map's with ``.scen`` / ``.3dscen`` appended.
    seed : int
        Seed of the arena and of the drawn problems (>= 0); the same seed writes the same files.
    size : str, optional
        ``WxH`` for the families with a width and a height (``comb``, ``cups``), ``N`` for the
        square ones (``cavity``, ``wall_gap``, ``rings``, ``spiral``), ``N`` (a cube) for the 3D
        families (12..512, default 32); the others are sized by their parameters.
    params : dict, optional
        The 2D generator's other keyword parameters, as strings or values (e.g. ``{"cells": "12",
        "branching": "true"}``; :func:`generator_parameters` lists them).
    problems : int
        Rows of the scenario file (1..10000): the family's own start and goal, then drawn pairs.
    """
    known = families()
    if family not in known:
        raise InputError(f"unknown family {family!r}; allowed: 2D {', '.join(GENERATORS)}; "
                         f"3D {', '.join(VOXEL_FAMILIES)}", field="FAMILY")
    seed = _check_seed(seed)
    if isinstance(problems, bool) or not isinstance(problems, (int, np.integer)) or not 1 <= problems <= MAX_PROBLEMS:
        raise InputError(f"must be an integer 1..{MAX_PROBLEMS}, got {problems!r}", field="--problems")
    dims = known[family]
    map_path, scen_path = _output_paths(out, dims)
    params = dict(params or {})
    if dims == 2:
        arena = GENERATORS[family](seed, **_keywords_2d(family, size, params))
        blocked = np.asarray(arena.blocked)
        rows = _problems(blocked, arena.start, arena.goal, int(problems), seed, geodesic_distance)
        h, w = blocked.shape
        write_movingai(map_path, blocked)
        write_scen(scen_path, [Scenario(i, int(d // 4), map_path.name, w, h, s, g, d)
                               for i, (s, g, d) in enumerate(rows)])
    else:
        if params:
            raise InputError(f"the 3D family {family} takes only --size N, not {', '.join(params)}", field="--set")
        n = 32 if size is None else _size_numbers(size, 3)
        if isinstance(n, list):
            if len(set(n)) != 1:
                raise InputError(f"the 3D worlds are cubes: give --size N, got {size!r}", field="--size")
            n = n[0]
        blocked, start, goal = generate_voxels(family, n, np.random.default_rng(seed))
        rows = _problems(blocked, start, goal, int(problems), seed, _voxel_distance)
        write_3dmap(map_path, blocked)
        write_3dscen(scen_path, map_path.name,
                     [VoxelScenario(i, map_path.name, s, g, d, d / _octile3(s, g) if s != g else 1.0)
                      for i, (s, g, d) in enumerate(rows)])
    return GeneratedFiles(family, dims, seed, tuple(int(v) for v in blocked.shape), map_path, scen_path, tuple(rows))


__all__ = ["GeneratedFiles", "MAX_PROBLEMS", "families", "generate_files", "generator_parameters"]
