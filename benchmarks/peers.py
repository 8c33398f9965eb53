"""swarmpath against the libraries a user would pick instead, side by side in one process.

Run from a checkout (the peers are the optional extra ``pip install -e '.[peers]'``: pyastar2d,
scikit-image, scikit-fmm, networkx; scipy comes with swarmpath; a missing peer is skipped with a
note)::

    python benchmarks/peers.py                  # the table of docs/performance.md (a few minutes)
    python benchmarks/peers.py --quick          # one far row a map, the 3D field at 64^3
    python benchmarks/peers.py --maps DIR       # the .map.scen files of DIR (default: the game maps)

Four tasks, each on the same input for every library:

``single pair``
    One shortest path between the start and goal of the far rows (largest optimal length) of
    each map's ``.scen``. Ours is :func:`swarmpath.plan` (A*, jump points), one call from the
    obstacle array, the problem's set-up included. Peers: pyastar2d's ``astar_path``, scipy's
    ``csgraph.dijkstra`` from the start (whole grid: it has no goal stop) and networkx's
    ``astar_path`` (first far row only; both on a graph built beforehand, not timed), and the
    project's own goal-stopping Dijkstra (:func:`swarmpath.search.geodesic.shortest_path`)
    and cell-by-cell A* (``expand="cells"``).
``2d field``
    The distance of every cell to the goal of the farthest row, the search of the ``geodesic``
    field (:func:`swarmpath.search.geodesic.geodesic_distance`). Peers: scipy's Dijkstra,
    scikit-fmm's ``distance`` (the eikonal equation) and scikit-image's ``MCP_Geometric``.
``3d field``
    The 26-neighbour distance to the goal voxel of a pillars volume
    (:func:`swarmpath.search.geodesic.voxel_distance`) against scipy's Dijkstra on the voxel graph.
``swarm``
    The PSO planner (30 robots, ``geodesic`` field, the paper's goal vicinity) on the farthest
    row of each map, from the obstacle array; no library of the extra runs a swarm, so the line
    gives our time and the path's length against the optimum.

Times are medians of ``--repeat`` runs (ours and the peer in turn, in one process, after a
warm-up call each); the ratio is the median of the paired ratios ``peer / ours`` (above 1: we
are faster). ``agree`` says whether the peer's path length (or distances) equal ours within
1e-6; where a peer's rules differ from the project's (8-connected, moves 1 and sqrt 2, a
diagonal only with both orthogonal cells free) the ``rules`` column says how.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import swarmpath  # noqa: E402
from swarmpath.cells import octile_length  # noqa: E402
from swarmpath.path import is_valid_path  # noqa: E402
from swarmpath.search.geodesic import geodesic_distance, shortest_path  # noqa: E402
from swarmpath.search.oracle import grid_graph  # noqa: E402
from swarmpath.world.maps import read_movingai, read_scen  # noqa: E402

#: The peers of the ``[peers]`` extra, by the module each is imported as.
PEER_MODULES = {"pyastar2d": "pyastar2d", "scikit-image": "skimage.graph", "scikit-fmm": "skfmm",
                "networkx": "networkx"}
SAME_RULES = "same"
#: Lines printed under the table.
NOTES: list[str] = []


@dataclass
class Line:
    """One row of the table: a task on one world, ours against one peer."""

    task: str
    world: str
    peer: str
    ours_ms: float | None
    peer_ms: float | None
    ratio: float | None
    agree: str
    rules: str


def peer_module(name: str):
    """The peer's module, or None when it is not installed."""
    import importlib

    try:
        return importlib.import_module(PEER_MODULES[name])
    except ImportError:
        return None


def paired(ours: Callable[[], object], peer: Callable[[], object], repeat: int):
    """``(ours_ms, peer_ms, ratio, ours_result, peer_result)``: medians of ``repeat`` runs in turn."""
    a_out, b_out = ours(), peer()  # warm-up (and the results)
    a_t, b_t = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        ours()
        a_t.append(time.perf_counter() - t)
        t = time.perf_counter()
        peer()
        b_t.append(time.perf_counter() - t)
    ratio = statistics.median(b / a for a, b in zip(a_t, b_t))
    return 1e3 * statistics.median(a_t), 1e3 * statistics.median(b_t), ratio, a_out, b_out


def far_rows(scen: Path, k: int):
    """The ``k`` rows of ``scen`` of largest optimal length."""
    rows = [r for r in read_scen(scen) if r.optimal > 0]
    return sorted(rows, key=lambda r: -r.optimal)[:k]


def maps(folder: Path | None, quick: bool) -> list[Path]:
    """The ``.map.scen`` files to play: those of ``folder``, else the generated game maps."""
    if folder is not None and sorted(folder.glob("*.map.scen")):
        return sorted(folder.glob("*.map.scen"))
    import tempfile

    import game_maps

    out = folder or Path(tempfile.gettempdir()) / "swarmpath-game-maps"
    names = [n for n in game_maps.MAPS if not quick or n.endswith("768")]
    return game_maps.write_maps(out, names=names)


def _merge(lines: list[Line], task: str, world: str, peer: str, runs: list, agree: list[bool] | str,
           rules: str) -> None:
    if not runs:
        return
    ours = statistics.median(r[0] for r in runs)
    theirs = statistics.median(r[1] for r in runs)
    ratio = statistics.median(r[2] for r in runs)
    ok = agree if isinstance(agree, str) else ("yes" if all(agree) else f"no ({agree.count(False)}/{len(agree)})")
    lines.append(Line(task, world, peer, ours, theirs, ratio, ok, rules))


def single_pair(scens: list[Path], rows: int, repeat: int) -> list[Line]:
    """The ``single pair`` task on the far rows of every map."""
    from scipy.sparse.csgraph import dijkstra

    lines: list[Line] = []
    pyastar2d = peer_module("pyastar2d")
    nx = peer_module("networkx")
    for scen in scens:
        blocked = read_movingai(scen.with_suffix(""))
        h, w = blocked.shape
        name = f"{scen.name.split('.')[0]} {w}x{h}"
        far = far_rows(scen, rows)
        graph = grid_graph(~blocked)
        weights = np.where(blocked, np.inf, 1.0).astype(np.float32)
        results: dict[str, list] = {}
        agree: dict[str, list[bool]] = {}
        expanded = []

        def ours_for(r):
            return lambda: swarmpath.plan(blocked, r.start, r.goal)

        for r in far:
            ours = ours_for(r)
            res = ours()
            assert res.success and abs(res.path_length - r.optimal) < 1e-4, (scen, r)
            expanded.append(res.stats["expanded"])
            def same_length(p, best=res.path_length):
                return p is not None and abs(octile_length(p) - best) < 1e-6

            peers = {
                "swarmpath goal-stopping Dijkstra": (lambda r=r: shortest_path(~blocked, r.start, r.goal),
                                                     same_length),
                "swarmpath A*, cell by cell": (lambda r=r: swarmpath.plan(blocked, r.start, r.goal, expand="cells"),
                                               lambda p: abs(p.path_length - res.path_length) < 1e-6),
                "scipy dijkstra": (lambda r=r: dijkstra(graph, directed=False, indices=r.start[1] * w + r.start[0]),
                                   lambda d: abs(d[r.goal[1] * w + r.goal[0]] - res.path_length) < 1e-6),
            }
            if pyastar2d is not None:
                peers["pyastar2d"] = (
                    lambda r=r: pyastar2d.astar_path(weights, (r.start[1], r.start[0]), (r.goal[1], r.goal[0]),
                                                     allow_diagonal=True),
                    lambda p: p is not None and is_valid_path(p[:, ::-1], blocked)
                    and abs(octile_length(p[:, ::-1]) - res.path_length) < 1e-6)
            for peer, (call, check) in peers.items():
                out = paired(ours, call, repeat)
                results.setdefault(peer, []).append(out)
                agree.setdefault(peer, []).append(bool(check(out[4])))
        rules = {"pyastar2d": "cuts corners; a diagonal costs 1 (its path's octile length differs)",
                 "scipy dijkstra": "same moves; the whole grid from the start (no goal stop)"}
        for peer in results:
            _merge(lines, "single pair", name, peer, results[peer], agree[peer], rules.get(peer, SAME_RULES))
        if pyastar2d is None:
            lines.append(Line("single pair", name, "pyastar2d", None, None, None, "-", "not installed"))
        if nx is not None:
            lines.append(_networkx_line(nx, blocked, far[0], name, repeat))
        else:
            lines.append(Line("single pair", name, "networkx", None, None, None, "-", "not installed"))
        NOTES.append(f"{name}: our A* expanded {int(np.median(expanded))} jump points (median of the far rows)")
    return lines


def _networkx_line(nx, blocked: np.ndarray, row, name: str, repeat: int) -> Line:
    h, w = blocked.shape
    graph = nx.Graph()
    free = ~blocked
    for dx, dy in ((1, 0), (0, 1), (1, 1), (-1, 1)):
        ys, xs = np.nonzero(free)
        tx, ty = xs + dx, ys + dy
        ok = (tx >= 0) & (tx < w) & (ty < h)
        xs, ys, tx, ty = xs[ok], ys[ok], tx[ok], ty[ok]
        ok = free[ty, tx]
        if dx and dy:
            ok &= free[ys, tx] & free[ty, xs]
        cost = math.sqrt(2) if dx and dy else 1.0
        graph.add_weighted_edges_from(zip((ys[ok] * w + xs[ok]).tolist(), (ty[ok] * w + tx[ok]).tolist(),
                                          [cost] * int(ok.sum())))
    gx, gy = row.goal

    def octile(u, v):
        dx, dy = abs(u % w - v % w), abs(u // w - v // w)
        return max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy)

    s, g = row.start[1] * w + row.start[0], gy * w + gx
    ours = lambda: swarmpath.plan(blocked, row.start, row.goal)  # noqa: E731
    peer = lambda: nx.astar_path_length(graph, s, g, heuristic=octile)  # noqa: E731
    a, b, ratio, res, length = paired(ours, peer, max(1, repeat // 3))
    return Line("single pair", name, "networkx astar (first far row)", a, b, ratio,
                "yes" if abs(length - res.path_length) < 1e-6 else "no", SAME_RULES)


def field_2d(scens: list[Path], repeat: int) -> list[Line]:
    """The ``2d field`` task: distances to the goal of each map's farthest row."""
    from scipy.sparse.csgraph import dijkstra

    lines: list[Line] = []
    skfmm = peer_module("scikit-fmm")
    mcp = peer_module("scikit-image")
    for scen in scens:
        blocked = read_movingai(scen.with_suffix(""))
        h, w = blocked.shape
        name = f"{scen.name.split('.')[0]} {w}x{h}"
        row = far_rows(scen, 1)[0]
        gx, gy = row.goal
        sx, sy = row.start
        graph = grid_graph(~blocked)
        ours = lambda: geodesic_distance(blocked, row.goal)  # noqa: E731
        a, b, ratio, d, ref = paired(ours, lambda: dijkstra(graph, directed=False, indices=gy * w + gx), repeat)
        ref = ref.reshape(h, w)
        fin = np.isfinite(d)
        same = bool(np.array_equal(fin, np.isfinite(ref)) and np.abs(d[fin] - ref[fin]).max() < 1e-6)
        lines.append(Line("2d field", name, "scipy dijkstra", a, b, ratio, "yes" if same else "no", SAME_RULES))
        if skfmm is not None:
            def fmm():
                phi = np.ones((h, w))
                phi[gy, gx] = -1.0
                return skfmm.distance(np.ma.MaskedArray(phi, blocked))
            a, b, ratio, d, f = paired(ours, fmm, repeat)
            rel = abs(float(f[sy, sx]) + 0.5 - d[sy, sx]) / d[sy, sx]
            lines.append(Line("2d field", name, "scikit-fmm distance", a, b, ratio, "no",
                              f"eikonal (any direction, no moves): {100 * rel:.1f}% off at the far start"))
        else:
            lines.append(Line("2d field", name, "scikit-fmm", None, None, None, "-", "not installed"))
        if mcp is not None:
            costs = np.where(blocked, np.inf, 1.0)

            def geometric():
                m = mcp.MCP_Geometric(costs, fully_connected=True)
                return m.find_costs([(gy, gx)])[0]
            a, b, ratio, d, c = paired(ours, geometric, repeat)
            agree = abs(float(c[sy, sx]) - d[sy, sx]) < 1e-6
            lines.append(Line("2d field", name, "scikit-image MCP_Geometric", a, b, ratio,
                              "yes" if agree else "no",
                              "cuts corners; a move costs its length times the mean of the two cells"
                              + ("" if agree else f": {100 * (d[sy, sx] - c[sy, sx]) / d[sy, sx]:.1f}% shorter at "
                                 "the far start")))
        else:
            lines.append(Line("2d field", name, "scikit-image", None, None, None, "-", "not installed"))
    return lines


def field_3d(side: int, repeat: int) -> list[Line]:
    """The ``3d field`` task on a pillars volume of ``side``^3 voxels."""
    from scipy.sparse.csgraph import dijkstra

    from swarmpath.search.geodesic import voxel_distance
    from swarmpath.search.oracle import voxel_graph
    from swarmpath.world.generate import pillars

    blocked, _, goal = pillars(side, np.random.default_rng(0))
    graph = voxel_graph(blocked)
    gx, gy, gz = goal
    zs, ys, xs = blocked.shape
    ours = lambda: voxel_distance(blocked, goal)  # noqa: E731
    a, b, ratio, d, ref = paired(ours, lambda: dijkstra(graph, directed=False, indices=(gz * ys + gy) * xs + gx),
                                 max(1, repeat // 2))
    ref = ref.reshape(blocked.shape)
    fin = np.isfinite(d)
    same = bool(np.array_equal(fin, np.isfinite(ref)) and np.abs(d[fin] - ref[fin]).max() < 1e-6)
    return [Line("3d field", f"pillars {side}^3", "scipy dijkstra", a, b, ratio, "yes" if same else "no",
                 "same moves (26, no corner cutting)")]


def swarm(scens: list[Path], repeat: int) -> list[Line]:
    """The ``swarm`` task: PSO from the obstacle array on each map's farthest row."""
    lines = []
    for scen in scens:
        blocked = read_movingai(scen.with_suffix(""))
        h, w = blocked.shape
        row = far_rows(scen, 1)[0]
        run = lambda: swarmpath.plan(blocked, row.start, row.goal, "pso", robots=30, seed=1,  # noqa: E731
                                     goal_tolerance=None)
        try:
            run()
        except swarmpath.InputError as e:
            lines.append(Line("swarm", f"{scen.name.split('.')[0]} {w}x{h}", "(none in the extra)", None, None,
                              None, "-", f"not run: {e}"))
            continue
        times, res = [], None
        for _ in range(max(1, repeat // 2)):
            t = time.perf_counter()
            res = run()
            times.append(time.perf_counter() - t)
        note = (f"{'reached the goal vicinity' if res.success else res.reason}; path {res.path_length:.1f} "
                f"cells (the goal cell's optimum {row.optimal:.1f}); {res.steps} steps")
        lines.append(Line("swarm", f"{scen.name.split('.')[0]} {w}x{h}", "(none in the extra)",
                          1e3 * statistics.median(times), None, None, "-", note))
    return lines


def table(lines: list[Line]) -> str:
    """The lines as a markdown table."""
    def ms(v):
        return "-" if v is None else (f"{v:.1f}" if v < 1000 else f"{v / 1e3:.2f} s")

    out = ["| task | world | peer | ours ms | peer ms | peer / ours | lengths agree | rules |",
           "|---|---|---|---:|---:|---:|---|---|"]
    for ln in lines:
        ratio = "-" if ln.ratio is None else f"{ln.ratio:.2f}x"
        out.append(f"| {ln.task} | {ln.world} | {ln.peer} | {ms(ln.ours_ms)} | {ms(ln.peer_ms)} | {ratio} | "
                   f"{ln.agree} | {ln.rules} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the 768 maps, one far row, 3D at 64^3, 3 repeats")
    ap.add_argument("--maps", type=Path, help="a folder of .map.scen files (default: the generated game maps)")
    ap.add_argument("--rows", type=int, default=3, help="far rows a map for the single pair (default 3)")
    ap.add_argument("--repeat", type=int, default=7, help="timed runs of each side (default 7)")
    ap.add_argument("--voxels", type=int, default=128, help="side of the 3D volume (default 128)")
    ap.add_argument("--only", choices=("pair", "2d", "3d", "swarm"), action="append",
                    help="run only these tasks (repeatable)")
    args = ap.parse_args(argv)
    rows, repeat, side = (1, 3, 64) if args.quick else (args.rows, args.repeat, args.voxels)
    only = set(args.only or ("pair", "2d", "3d", "swarm"))
    scens = maps(args.maps, args.quick) if only - {"3d"} else []
    missing = [n for n in PEER_MODULES if peer_module(n) is None]
    print(f"# swarmpath {swarmpath.__version__}; load average {', '.join(f'{v:.2f}' for v in os.getloadavg())}; "
          f"{os.cpu_count()} cores")
    if missing:
        print(f"# not installed (skipped): {', '.join(missing)}; pip install -e '.[peers]'")
    lines: list[Line] = []
    if "pair" in only:
        lines += single_pair(scens, rows, repeat)
    if "2d" in only:
        lines += field_2d(scens, repeat)
    if "3d" in only:
        lines += field_3d(side, repeat)
    if "swarm" in only:
        lines += swarm(scens, repeat)
    print(table(lines))
    for note in NOTES:
        print(f"# {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
