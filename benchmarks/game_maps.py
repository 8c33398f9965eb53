"""Game-like MovingAI maps of 768 x 768 and 1024 x 1024 cells, generated reproducibly, with their far rows.

No package on the registries this project uses ships the MovingAI benchmark maps of that size,
so the peer benchmark (:mod:`peers`) plays on maps made here, in the MovingAI formats
(``.map`` and ``.scen``), from a seed:

``cave``
    A cellular-automaton cave (the generator of many games' caverns: 45% random fill, five
    rounds of the 4-5 rule), its largest 4-connected region kept: wide irregular halls and
    narrow passages, like the Dragon Age maps.
``rooms``
    :func:`swarmpath.world.generate.rooms` at game size (rooms of 24 or 31 cells joined by
    doors two cells wide, a random spanning tree plus 15% more doors), like Baldur's Gate's
    buildings.

Each map gets scenario rows between random free cells of its region; their optimal lengths
are scipy's Dijkstra over the move graph (:mod:`swarmpath.search.oracle`, not the project's
own search), and the ``far`` rows are those of largest optimal length.

Run from a checkout::

    python benchmarks/game_maps.py OUT_DIR        # writes the four maps and their .scen files
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy import ndimage

from swarmpath.world.generate import rooms
from swarmpath.world.maps.movingai import write_movingai

#: The maps: name -> (family, side, seed).
MAPS = {
    "cave768": ("cave", 768, 1),
    "cave1024": ("cave", 1024, 2),
    "rooms768": ("rooms", 768, 3),
    "rooms1024": ("rooms", 1024, 4),
}


def cave(side: int, seed: int) -> np.ndarray:
    """bool ``(side, side)``, True blocked: a cellular-automaton cave, its largest region kept."""
    rng = np.random.default_rng(seed)
    wall = rng.random((side, side)) < 0.45
    kernel = np.ones((3, 3), dtype=np.int32)
    for _ in range(5):
        n = ndimage.convolve(wall.astype(np.int32), kernel, mode="constant", cval=1)
        wall = n >= 5
    labels, count = ndimage.label(~wall)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels != int(np.argmax(sizes))


def room_map(side: int, seed: int) -> np.ndarray:
    """bool ``(side, side)``: rooms joined by doors, cropped or padded with wall to the side."""
    room = 24 if side <= 800 else 31
    k = (side + 1) // (room + 1)
    blocked = rooms(seed, rooms_x=k, rooms_y=k, room=room).blocked
    out = np.ones((side, side), dtype=bool)
    h, w = min(side, blocked.shape[0]), min(side, blocked.shape[1])
    out[:h, :w] = blocked[:h, :w]
    return out


def make_map(name: str) -> np.ndarray:
    """The blocked grid of map ``name`` of :data:`MAPS`."""
    family, side, seed = MAPS[name]
    return cave(side, seed) if family == "cave" else room_map(side, seed)


def scenario_rows(blocked: np.ndarray, rows: int, seed: int) -> list[tuple[tuple[int, int], tuple[int, int], float]]:
    """``rows`` start/goal pairs ``((sx, sy), (gx, gy), optimal)`` on the largest free region, the
    optimal lengths by scipy's Dijkstra from each start (8-connected, no corner cutting)."""
    from swarmpath.search.oracle import scipy_geodesic_distance

    free = ~blocked
    labels, _ = ndimage.label(free)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    cells = np.flatnonzero(labels.ravel() == int(np.argmax(sizes)))
    rng = np.random.default_rng(seed)
    h, w = blocked.shape
    out = []
    for _ in range(rows):
        s = int(rng.choice(cells))
        d = scipy_geodesic_distance(blocked, (s % w, s // w)).ravel()
        # the goal: the farthest cell of a random sample, so that the rows cover long paths
        sample = rng.choice(cells, size=64, replace=False)
        g = int(sample[np.argmax(d[sample])])
        out.append(((s % w, s // w), (g % w, g // w), float(d[g])))
    return out


def write_scen(path: Path, map_name: str, shape: tuple[int, int], rows) -> Path:
    """A MovingAI ``.scen`` file of ``rows`` (optimal lengths to 8 decimals)."""
    h, w = shape
    lines = ["version 1"]
    for (sx, sy), (gx, gy), opt in rows:
        lines.append(f"{int(opt // 4)}\t{map_name}\t{w}\t{h}\t{sx}\t{sy}\t{gx}\t{gy}\t{opt:.8f}")
    path.write_text("\n".join(lines) + "\n")
    return path


def write_maps(out: str | Path, rows: int = 12, names=tuple(MAPS)) -> list[Path]:
    """Write every map of ``names`` and its ``.scen`` (``rows`` rows) into ``out``; returns the scen paths."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    scens = []
    for k, name in enumerate(names):
        blocked = make_map(name)
        map_path = folder / f"{name}.map"
        if not map_path.exists():
            write_movingai(map_path, blocked)
        scen = folder / f"{name}.map.scen"
        if not scen.exists():
            write_scen(scen, map_path.name, blocked.shape, scenario_rows(blocked, rows, seed=100 + k))
        scens.append(scen)
    return scens


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="folder for the .map and .scen files")
    ap.add_argument("--rows", type=int, default=12, help="scenario rows a map (default 12)")
    args = ap.parse_args(argv)
    for scen in write_maps(args.out, args.rows):
        print(scen)
    return 0


if __name__ == "__main__":
    sys.exit(main())
