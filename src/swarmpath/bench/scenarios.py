"""Choosing the rows of a bench: MovingAI scenario files (2D ``.scen``, voxel ``.3dscen``) and spread
samples of them."""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..world.maps import read_scen, scen_map_path
from ..world.maps.voxel import read_3dscen, read_voxels, scen3d_map_path
from ..world.sources import load_source
from .results import BenchMap, BenchRow


def sample_rows(scenarios: Sequence, k: int | None) -> list:
    """A deterministic sample of ``k`` of ``scenarios`` (anything with ``bucket``),
    spread over the buckets; all of them, in order, when ``k`` is None or at least their number.

    Every bucket gets ``k // B`` rows (or all it has), the rest go one each to
    buckets evenly spaced over the bucket range; inside a bucket the rows taken
    are evenly spaced. No randomness: the same file and ``k`` give the same rows
    whatever the seed, so benches with other seeds or fields compare the same problems.

    >>> from types import SimpleNamespace as S
    >>> rows = [S(bucket=b, row=10 * b + i) for b in range(4) for i in range(10)]
    >>> [r.row for r in sample_rows(rows, 6)]
    [5, 12, 17, 25, 32, 37]
    """
    items = list(scenarios)
    if k is None or k >= len(items):
        return items
    if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or k < 1:
        raise InputError(f"must be an integer >= 1, got {k!r}", field="sample")
    by: dict[int, list[int]] = {}
    for i, s in enumerate(items):
        by.setdefault(s.bucket, []).append(i)
    buckets = sorted(by)
    quota = {b: 0 for b in buckets}
    left = k
    while left:
        open_ = [b for b in buckets if quota[b] < len(by[b])]
        if left >= len(open_):
            for b in open_:
                quota[b] += 1
            left -= len(open_)
        else:
            m = len(open_)
            for i in range(left):
                quota[open_[int((i + 0.5) * m / left)]] += 1
            left = 0
    chosen = []
    for b in buckets:
        n, q = len(by[b]), quota[b]
        chosen += [by[b][int((j + 0.5) * n / q)] for j in range(q)]
    return [items[i] for i in sorted(chosen)]


def load_scenarios(scen_paths: Sequence[str | os.PathLike], sample: int | None = None) -> list[BenchMap]:
    """The maps and rows of MovingAI scenario files, ``sample`` rows of each file (all if None).

    The map of every row is looked for beside its ``.scen`` file
    (:func:`swarmpath.maps.scen_map_path`); the ``map`` column is its file name. A
    ``.3dscen`` file names one voxel map (``.3dmap`` or ``.npy``, beside it); its rows'
    bucket is ``optimal // 4``, as MovingAI's 2D files make theirs.

    Raises
    ------
    InputError
        On a missing or malformed file, a map that is not found or does not match
        the scenario's size, a start or goal on a blocked cell, or two files giving
        rows of the same map.
    """
    if not scen_paths:
        raise InputError("give at least one .scen file", field="scen")
    if sample is not None and (not isinstance(sample, (int, np.integer)) or isinstance(sample, bool) or sample < 1):
        raise InputError(f"must be an integer >= 1, got {sample!r}", field="--sample")
    maps: dict[str, BenchMap] = {}
    owner: dict[str, str] = {}
    grids: dict[Path, np.ndarray] = {}
    for sp in scen_paths:
        sp = Path(sp)
        if sp.is_dir():
            raise InputError("is a folder; expected a .scen file", source=str(sp))
        scenarios = _read_3dscen(sp, grids) if sp.name.lower().endswith(".3dscen") else read_scen(sp)
        if not scenarios:
            raise InputError("holds no problems; expected 'version 1' and then one problem a line", source=str(sp))
        rows_of: dict[str, list[BenchRow]] = {}
        for s in sample_rows(scenarios, sample):
            voxel = isinstance(s, _Scenario3)
            mp = s.map_path if voxel else scen_map_path(sp, s)
            name = mp.name
            if name in owner and owner[name] != str(sp):
                raise InputError(f"rows of map {name!r} come from two scenario files ({owner[name]} and {sp}); "
                                 "bench them into separate --out files", source=str(sp), field="map")
            owner[name] = str(sp)
            if mp not in grids:
                grids[mp] = load_source(mp).blocked  # any kind: .map, ROS yaml, image, arena file
            blocked = grids[mp]
            where = f"problem {s.row}"
            shape = s.shape if voxel else (s.height, s.width)
            if blocked.shape != shape:
                raise InputError(f"says the map is {' x '.join(map(str, shape[::-1]))} cells but {mp} is "
                                 f"{' x '.join(map(str, blocked.shape[::-1]))}", source=str(sp), field=where)
            for what, c in (("start", s.start), ("goal", s.goal)):
                if blocked[tuple(c[::-1])]:
                    raise InputError(f"the {what} {'voxel' if len(c) == 3 else 'cell'} {tuple(c)} is blocked in {mp}",
                                     source=str(sp), field=where)
            rows_of.setdefault(name, []).append(BenchRow(name, s.row, s.bucket, s.start, s.goal, s.optimal))
            if name not in maps:
                maps[name] = BenchMap(name, blocked, (), str(mp))
        for name, rows in rows_of.items():
            maps[name] = replace(maps[name], rows=maps[name].rows + tuple(rows))
    return list(maps.values())


@dataclass(frozen=True)
class _Scenario3:
    """A ``.3dscen`` problem as :func:`load_scenarios` reads the rows of both kinds."""

    row: int
    map_path: Path
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    optimal: float
    shape: tuple[int, int, int]

    @property
    def bucket(self) -> int:
        return int(self.optimal // 4)


def _read_3dscen(sp: Path, grids: dict[Path, np.ndarray]) -> list[_Scenario3]:
    name, problems = read_3dscen(sp)
    mp = scen3d_map_path(sp, name)
    if mp not in grids:
        grids[mp] = read_voxels(mp)
    shape = grids[mp].shape
    for p in problems:
        for what, c in (("start", p.start), ("goal", p.goal)):
            if not all(0 <= v < n for v, n in zip(c, shape[::-1])):
                raise InputError(f"the {what} {tuple(c)} lies outside the {' x '.join(map(str, shape[::-1]))} map",
                                 source=str(sp), field=f"problem {p.row}")
    return [_Scenario3(p.row, mp, tuple(p.start), tuple(p.goal), float(p.optimal), shape) for p in problems]
