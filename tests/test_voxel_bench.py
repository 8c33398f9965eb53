"""Generated voxel families, the geodesic swarm's optimal paths, and the bench in both dimensions: one CSV
format (``dims``), one summary, resume and processes, 3D rows as the planners' own runs."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import ndimage

from swarmpath import bench as B
from swarmpath.bench.results import COLUMNS_2D
from swarmpath.cli import main
from swarmpath.errors import InputError
from swarmpath.planners.solve import solve
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.world import generate
from swarmpath.world.maps import write_movingai
from swarmpath.planners.pso import PSOOptions
from swarmpath.planners.pso import plan_voxels
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.problem import problem_from_blocked
from swarmpath.world.maps.voxel import VoxelScenario, write_3dmap, write_3dscen
from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels


@pytest.mark.parametrize("family", VOXEL_FAMILIES)
def test_families_connected_and_seeded(family):
    a = generate_voxels(family, 20, np.random.default_rng(4))
    b = generate_voxels(family, 20, np.random.default_rng(4))
    assert np.array_equal(a[0], b[0]) and a[1:] == b[1:]
    blocked, s, g = a
    labels, _ = ndimage.label(~blocked)
    assert labels[s[2], s[1], s[0]] == labels[g[2], g[1], g[0]] != 0
    assert blocked.any()


@pytest.mark.parametrize("family", VOXEL_FAMILIES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_geodesic_swarm_path_is_optimal(family, seed):
    blocked, s, g = generate_voxels(family, 20, np.random.default_rng(seed))
    problem = problem_from_blocked(blocked, s, g, goal_tolerance=0)
    res = plan_voxels(problem, PSOOptions(field="geodesic"), np.random.default_rng(seed))
    optimal = voxel_distance_oracle(blocked, s)[g[2], g[1], g[0]]
    assert res.success and res.path_length == pytest.approx(optimal, abs=1e-9)


def test_cup_traps_ring():
    blocked, s, g = generate_voxels("cup", 20, np.random.default_rng(0))
    problem = problem_from_blocked(blocked, s, g, goal_tolerance=0, step_limit=300)
    assert not plan_voxels(problem, PSOOptions(field="ring"), np.random.default_rng(0)).success


def voxel_suite(d: Path) -> Path:
    """A pillars volume with three rows (one each way, one unreachable: a sealed voxel), as a .3dscen file."""
    d.mkdir(parents=True, exist_ok=True)
    blocked, s, g = generate_voxels("pillars", 12, np.random.default_rng(0))
    blocked = blocked.copy()
    sealed = (1, 1, 10)  # (x, y, z), walled in on every side
    x, y, z = sealed
    blocked[z - 1:z + 2, y - 1:y + 2, x - 1:x + 2] = True
    blocked[z, y, x] = False
    write_3dmap(d / "p.3dmap", blocked)
    dist = voxel_distance_oracle(blocked, s)
    opt = float(dist[g[2], g[1], g[0]])
    rows = [VoxelScenario(0, "p.3dmap", s, g, opt, 1.0), VoxelScenario(1, "p.3dmap", g, s, opt, 1.0),
            VoxelScenario(2, "p.3dmap", s, sealed, 0.0, 1.0)]
    write_3dscen(d / "p.3dmap.3dscen", "p.3dmap", rows)
    return d / "p.3dmap.3dscen"


def plane_suite(d: Path) -> Path:
    """The 2D counterpart: a maze with three rows, one unreachable."""
    d.mkdir(parents=True, exist_ok=True)
    m = generate.maze(3, cells=4)
    b = m.blocked.copy()
    write_movingai(d / "maze.map", b)
    dist = geodesic_distance(b, m.goal)
    opt = float(dist[m.start[1], m.start[0]])
    cell = next((int(x), int(y)) for y, x in np.argwhere(b) if 0 < x < b.shape[1] - 1 and 0 < y < b.shape[0] - 1)
    lines = ["version 1", *("\t".join(map(str, (int(o // 4), "maze.map", b.shape[1], b.shape[0], *a, *z, o)))
                            for a, z, o in ((m.start, m.goal, opt), (m.goal, m.start, opt)))]
    (d / "maze.map.scen").write_text("\n".join(lines) + "\n")
    return d / "maze.map.scen"


SUITES = {2: plane_suite, 3: voxel_suite}


def test_bench_reads_3dscen_into_the_one_csv_format(tmp_path, capsys):
    scen = voxel_suite(tmp_path / "v")
    out = tmp_path / "b.csv"
    assert main(["bench", str(scen), "--planner", "pso,astar", "--out", str(out), "--jobs", "1", "-q"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert [ln.split(":")[0] for ln in printed] == ["pso", "astar"]
    assert all("3 rows (3 run now, 1 unreachable left out): success 100.0% (2/2)" in ln for ln in printed)
    text = out.read_text()
    assert text.startswith(B.HEADER)
    with open(out) as fh:
        recs = list(csv.DictReader(fh))
    assert tuple(recs[0]) == B.COLUMNS and len(recs) == 6
    assert {r["dims"] for r in recs} == {"3"} and all(r["start_z"] and r["goal_z"] for r in recs)
    rows = B.read_results(out)
    for r in rows:
        if r.reachable:
            assert r.success and r.ratio == pytest.approx(1.0, abs=1e-7) and r.reason == "goal"  # optimal: 8 digits
        else:
            assert (r.row, r.success, r.steps) == (2, False, 0) and math.isnan(r.ratio)


@pytest.mark.parametrize("args, words", [
    (["--planner", "flat-2d"], "--planner: planner 'flat-2d' has no 3D form; allowed for .3dscen files: "),
    (["--sensing", "4"], "--sensing: a .3dscen bench plans with the whole volume known"),
    (["--movers", "2"], "--movers: a .3dscen bench plans with the whole volume known"),
])
def test_3d_bench_refuses_what_has_no_3d_form(tmp_path, capsys, args, words, flat_planner):
    out = tmp_path / "never.csv"
    assert main(["bench", str(voxel_suite(tmp_path / "v")), *args, "--out", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err
    assert not out.exists()


def test_a_3d_row_is_the_planners_run_with_the_rows_seed(tmp_path):
    maps = B.load_scenarios([voxel_suite(tmp_path / "v")])
    (m,) = maps
    for planner, options in (("pso", {"field": "geodesic", "robots": 6}), ("apf", {})):
        settings = B.BenchSettings(seed=3, planner=planner, options=options, check_motion=True)
        got = {r.row: r for r in B.execute(maps, m.rows, settings, jobs=1)}
        for row in m.rows[:2]:
            problem = problem_from_blocked(m.blocked, row.start, row.goal, goal_tolerance=0)
            ref = solve(problem, planner, settings.options, rng=np.random.default_rng(B.row_seed(3, "p.3dmap", row.row)))
            r = got[row.row]
            assert (r.success, r.steps, r.reason) == (ref.success, ref.steps, ref.reason)
            assert r.path_length == pytest.approx(ref.path_length, abs=1e-12)
            assert r.violations == 0 and (r.dims, r.start_z, r.goal_z) == (3, row.start[2], row.goal[2])


class Interrupt(Exception):
    pass


@pytest.mark.parametrize("dims", [2, 3])
def test_resume_and_processes_give_the_same_rows_in_both_dimensions(tmp_path, dims):
    scen = [SUITES[dims](tmp_path / "w")]
    kw = dict(planners=["pso", "astar"], robots=6, seed=2)
    ref = B.bench(scen, tmp_path / "ref.csv", jobs=1, **kw)
    out = tmp_path / "r.csv"

    def stop_after_2(done, total):
        if done == 2:
            raise Interrupt

    with pytest.raises(Interrupt):
        B.bench(scen, out, jobs=1, progress=stop_after_2, **kw)
    assert len(B.read_results(out)) == 2
    again = B.bench(scen, out, jobs=2, resume=True, **kw)
    assert again.ran == ref.rows - 2 and again.rows == ref.rows
    a = {r.run_key: r for r in B.read_results(out)}
    b = {r.run_key: r for r in B.read_results(tmp_path / "ref.csv")}
    assert a.keys() == b.keys() and all(a[k].same_outcome(b[k]) for k in a)
    assert {r.dims for r in a.values()} == {dims}
    assert again.by_planner.keys() == {"pso", "astar"} and again.by_planner["astar"].ratio_median == pytest.approx(1.0)


def test_2d_and_3d_rows_share_one_file(tmp_path):
    scen = [plane_suite(tmp_path / "w"), voxel_suite(tmp_path / "v")]
    s = B.bench(scen, tmp_path / "both.csv", planners="astar", jobs=1)
    rows = B.read_results(tmp_path / "both.csv")
    assert sorted({(r.map, r.dims) for r in rows}) == [("maze.map", 2), ("p.3dmap", 3)]
    assert (s.rows, s.unreachable, s.solved) == (5, 1, 4)


def test_resume_continues_a_file_of_the_columns_before_dims(tmp_path):
    scen = [plane_suite(tmp_path / "w")]
    ref = tmp_path / "ref.csv"
    B.bench(scen, ref, robots=6, jobs=1)
    rows = B.read_results(ref)
    old = tmp_path / "old.csv"
    keep = [B.COLUMNS.index(c) for c in COLUMNS_2D]
    lines = [",".join(COLUMNS_2D)] + [",".join(r.csv_fields()[i] for i in keep) for r in rows[:1]]
    old.write_text("\n".join(lines) + "\n")
    assert [r.csv_fields() for r in B.read_results(old)] == [rows[0].csv_fields()]  # read as 2D rows
    s = B.bench(scen, old, robots=6, jobs=1, resume=True)
    assert s.ran == len(rows) - 1 and old.read_text().startswith(B.HEADER)
    assert [r.csv_fields()[:-1] for r in B.read_results(old)] == [r.csv_fields()[:-1] for r in rows]


@given(dims=st.sampled_from([2, 3]), xs=st.lists(st.integers(0, 10**6), min_size=6, max_size=6),
       success=st.booleans(), length=st.floats(0, 1e6), iterations=st.none() | st.integers(0, 10**9),
       reason=st.sampled_from(["goal", "unreachable", "step_limit", "invalid: a, \"quoted\" reason"]))
def test_a_row_reads_back_as_written(dims, xs, success, length, iterations, reason):
    z = dict(start_z=xs[2], goal_z=xs[5]) if dims == 3 else {}
    r = B.RowResult(map="m,1.map", row=xs[0], planner="pso", bucket=xs[1], start_x=xs[0], start_y=xs[1],
                    goal_x=xs[3], goal_y=xs[4], optimal=float(xs[3]), success=success, path_length=length,
                    ratio=length / 3, steps=xs[4], reason=reason, wall_time_s=0.5, iterations=iterations,
                    dims=dims, **z)
    (fields,) = csv.reader([r.csv_line()])
    back = B.RowResult.from_csv(fields)
    assert back == r and len(fields) == len(B.COLUMNS)
    assert (fields[B.COLUMNS.index("start_z")] == "") == (dims == 2)


def test_a_row_with_dims_and_z_that_disagree_is_refused():
    r = B.RowResult(map="m", row=0, planner="pso", bucket=0, start_x=0, start_y=0, goal_x=1, goal_y=1, optimal=1.0,
                    success=True, path_length=1.0, ratio=1.0, steps=1, reason="goal", wall_time_s=0.1)
    fields = r.csv_fields()
    fields[B.COLUMNS.index("dims")] = "3"
    with pytest.raises(InputError, match="dims must be 2"):
        B.RowResult.from_csv(fields, source="x.csv", where="line 2")
