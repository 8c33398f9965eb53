"""swarmpath bench: CSV contract, per-row seeds, resume without loss or repeat, processes and Dask agree."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import SHARED_MAPS  # noqa: E402
from hypothesis import given
from hypothesis import strategies as st

from swarmpath import bench as B
from swarmpath.cli import main
from swarmpath.errors import InputError
from swarmpath.run import run
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.world import generate
from swarmpath.world.maps import write_movingai

RMTST_SCEN = SHARED_MAPS / "rmtst01.map.scen"
ROBOTS = 8
#: a short step limit keeps the failing ring runs fast
STEPS = 150


def pocket_grid() -> np.ndarray:
    """20 x 12 cells: a wall with a gap, and a closed 3 x 3 box whose centre (17, 9) is free but sealed."""
    b = np.zeros((12, 20), dtype=bool)
    b[0:9, 8] = True
    b[8:11, 16:19] = True
    b[9, 17] = False
    return b


def scen_text(map_name: str, blocked: np.ndarray, pairs) -> str:
    lines = ["version 1"]
    h, w = blocked.shape
    for s, g in pairs:
        d = float(geodesic_distance(blocked, g)[s[1], s[0]])
        opt = 0.0 if not math.isfinite(d) else d
        lines.append("\t".join(map(str, (int(opt // 4), map_name, w, h, s[0], s[1], g[0], g[1], f"{opt:.8f}"))))
    return "\n".join(lines) + "\n"


@pytest.fixture
def suite(tmp_path) -> Path:
    """Two maps with their .scen files in tmp_path/maps; returns the folder."""
    d = tmp_path / "maps"
    d.mkdir()
    a = pocket_grid()
    write_movingai(d / "pocket.map", a)
    free = np.argwhere(~a)
    rng = np.random.default_rng(5)
    pairs = []
    while len(pairs) < 7:
        (sy, sx), (gy, gx) = free[rng.integers(len(free), size=2)]
        s, g = (int(sx), int(sy)), (int(gx), int(gy))
        if s != g and (17, 9) not in (s, g):
            pairs.append((s, g))
    pairs.append(((2, 2), (17, 9)))  # unreachable, optimal 0 as MovingAI writes it
    (d / "pocket.map.scen").write_text(scen_text("pocket.map", a, pairs))
    m = generate.maze(3, cells=4)
    write_movingai(d / "maze.map", m.blocked)
    (d / "maze.map.scen").write_text(scen_text("maze.map", m.blocked, [(m.start, m.goal), (m.goal, m.start), ((1, 4), m.goal)]))
    return d


def scens(d: Path) -> list[Path]:
    return [d / "pocket.map.scen", d / "maze.map.scen"]


def by_key(path: Path) -> dict:
    rows = B.read_results(path)
    keys = [r.key for r in rows]
    assert len(keys) == len(set(keys)), "a row is repeated"
    return {r.key: r for r in rows}


def same_rows(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(a[k].same_outcome(b[k]) for k in a)


def test_csv_columns_and_values(suite, tmp_path):
    out = tmp_path / "r.csv"
    s = B.bench(scens(suite), out, robots=ROBOTS, jobs=1)
    text = out.read_text()
    assert text.splitlines()[0] == ("map,row,planner,dims,bucket,start_x,start_y,start_z,goal_x,goal_y,goal_z,"
                                    "optimal,success,path_length,ratio,steps,iterations,reason,wall_time_s")
    assert all(r.dims == 2 and r.start_z is None and r.goal_z is None for r in B.read_results(out))
    assert text.endswith("\n")
    rows = by_key(out)
    assert len(rows) == 11 and s.rows == 11 and s.ran == 11
    unreachable = rows[("pocket.map", 7)]
    assert (unreachable.reason, unreachable.success, unreachable.steps) == ("unreachable", False, 0)
    assert math.isnan(unreachable.ratio) and ",unreachable," in text
    for r in rows.values():
        if r.reachable:
            assert r.success and r.reason == "goal"
            assert r.ratio == pytest.approx(1.0, abs=1e-7) and r.path_length == pytest.approx(r.optimal, abs=1e-6)
            assert r.wall_time_s > 0 and r.steps >= 0
    assert rows[("maze.map", 0)].start_x == 1 and rows[("maze.map", 0)].goal_y == 11
    assert (s.unreachable, s.solved, s.reachable) == (1, 10, 10)
    assert s.line().startswith("11 rows (11 run now, 1 unreachable left out): success 100.0% (10/10), "
                               "ratio to optimal median 1.0000 p95 1.0000, median time ")


def test_row_seed_depends_on_seed_map_and_row_only():
    a = B.row_seed(0, "pocket.map", 3)
    assert a == B.row_seed(0, "pocket.map", 3) and 0 <= a < 2**64
    assert len({a, B.row_seed(1, "pocket.map", 3), B.row_seed(0, "maze.map", 3), B.row_seed(0, "pocket.map", 4)}) == 4


def test_a_row_replays_with_swarmpath_run(suite, tmp_path):
    out = tmp_path / "r.csv"
    B.bench([suite / "maze.map.scen"], out, robots=ROBOTS, field="ring", steps=STEPS, seed=4, jobs=1)
    row = by_key(out)[("maze.map", 2)]
    res = run(suite / "maze.map", robots=ROBOTS, field="ring", steps=STEPS, goal_tolerance=0, start=(row.start_x, row.start_y),
              goal=(row.goal_x, row.goal_y), seed=B.row_seed(4, "maze.map", 2), record="none", figures=False)
    assert (res.result.success, res.result.steps, res.result.reason) == (row.success, row.steps, row.reason)
    assert res.result.path_length == pytest.approx(row.path_length, abs=1e-12)


def test_results_do_not_depend_on_order_or_processes(suite, tmp_path):
    maps = B.load_scenarios(scens(suite))
    rows = [r for m in maps for r in m.rows]
    settings = B.BenchSettings(seed=9, field="ring", robots=ROBOTS, steps=STEPS)
    forward = {r.key: r for r in B.execute(maps, rows, settings, jobs=1)}
    backward = {r.key: r for r in B.execute(maps, rows[::-1], settings, jobs=1)}
    pooled = {r.key: r for r in B.execute(maps, rows, settings, jobs=2)}
    assert same_rows(forward, backward) and same_rows(forward, pooled)
    other = {r.key: r for r in B.execute(maps, rows, B.BenchSettings(seed=10, field="ring", robots=ROBOTS, steps=STEPS), jobs=1)}
    assert not all(forward[k].same_outcome(other[k]) for k in forward if forward[k].reachable)


class Interrupt(Exception):
    pass


def test_resume_after_an_interrupt_loses_and_repeats_no_row(suite, tmp_path):
    ref = tmp_path / "ref.csv"
    B.bench(scens(suite), ref, robots=ROBOTS, field="ring", steps=STEPS, jobs=1)
    out = tmp_path / "r.csv"

    def stop_after_4(done, total):
        if done == 4:
            raise Interrupt

    with pytest.raises(Interrupt):
        B.bench(scens(suite), out, robots=ROBOTS, field="ring", steps=STEPS, jobs=1, progress=stop_after_4)
    lines = out.read_text().splitlines(keepends=True)
    assert len(lines) == 1 + 4
    # the bench was killed while writing the fifth row: half of it reached the file
    fifth = B.execute(B.load_scenarios(scens(suite)), [r for m in B.load_scenarios(scens(suite)) for r in m.rows][4:5],
                      B.BenchSettings(field="ring", robots=ROBOTS, steps=STEPS), jobs=1)
    half = next(fifth).csv_line()
    with open(out, "a") as fh:
        fh.write(half[: len(half) // 2])
    assert len(B.read_results(out)) == 4  # the partial line is not a row
    with pytest.raises(InputError, match="continue it with --resume"):
        B.bench(scens(suite), out, robots=ROBOTS, field="ring", steps=STEPS, jobs=1)
    s = B.bench(scens(suite), out, robots=ROBOTS, field="ring", steps=STEPS, jobs=2, resume=True)
    assert s.ran == 11 - 4 and s.rows == 11
    assert same_rows(by_key(out), by_key(ref))
    assert out.read_text().count("\n") == 12
    again = B.bench(scens(suite), out, robots=ROBOTS, field="ring", steps=STEPS, jobs=1, resume=True)
    assert again.ran == 0 and again.rows == 11 and out.read_text().count("\n") == 12


def test_resume_a_sample_with_all_rows(suite, tmp_path):
    out = tmp_path / "r.csv"
    first = B.bench([suite / "pocket.map.scen"], out, robots=ROBOTS, sample=3, jobs=1)
    assert first.rows == 3
    rest = B.bench([suite / "pocket.map.scen"], out, robots=ROBOTS, jobs=1, resume=True)
    assert (rest.rows, rest.ran) == (8, 5)
    assert len(by_key(out)) == 8


def test_resume_refuses_a_foreign_file(suite, tmp_path):
    out = tmp_path / "r.csv"
    out.write_text("a,b,c\n1,2,3")
    with pytest.raises(InputError, match="not a bench file") as info:
        B.bench(scens(suite), out, robots=ROBOTS, jobs=1, resume=True)
    assert info.value.field == "line 1"
    assert out.read_text() == "a,b,c\n1,2,3"  # a foreign file is left as it was
    out.write_text(B.HEADER + "pocket.map,0,1\n")
    with pytest.raises(InputError, match="expected 19 fields") as info:
        B.bench(scens(suite), out, robots=ROBOTS, jobs=1, resume=True)
    assert info.value.field == "line 2"


def test_resume_a_file_cut_inside_its_header(suite, tmp_path):
    out = tmp_path / "r.csv"
    out.write_text(B.HEADER[:10])
    s = B.bench([suite / "maze.map.scen"], out, robots=ROBOTS, jobs=1, resume=True)
    assert s.ran == 3 and out.read_text().startswith(B.HEADER) and len(by_key(out)) == 3


@given(counts=st.lists(st.integers(1, 12), min_size=1, max_size=12), k=st.integers(1, 80))
def test_sample_is_spread_over_the_buckets(counts, k):
    rows = [(b, i) for b, n in enumerate(counts) for i in range(n)]
    items = [type("S", (), {"bucket": b, "i": i})() for b, i in rows]
    picked = B.sample_rows(items, k)
    assert len(picked) == min(k, len(items))
    idx = [items.index(p) for p in picked]
    assert idx == sorted(set(idx))
    per = {b: sum(1 for p in picked if p.bucket == b) for b in range(len(counts))}
    for a in per:  # balanced: a bucket has fewer than another only when it is used up
        for b in per:
            if per[a] + 1 < per[b]:
                assert per[a] == counts[a]
    assert B.sample_rows(items, k) == picked


def test_motion_check_counts_no_violation(suite):
    maps = B.load_scenarios([suite / "pocket.map.scen"])
    settings = B.BenchSettings(field="ring", robots=ROBOTS, steps=STEPS, check_motion=True)
    results = list(B.execute(maps, maps[0].rows[:3], settings, jobs=1))
    assert [r.violations for r in results] == [0, 0, 0]


def test_generated_maps_bench_through_bench_maps(tmp_path):
    arenas = generate.suite(1, families=("cavity", "rooms"), sizes={"cavity": {"size": 24},
                                                                   "rooms": {"rooms_x": 2, "rooms_y": 2, "room": 5}})
    maps = [B.BenchMap(a.name, a.blocked, (B.BenchRow(a.name, 0, int(a.optimal // 4), a.start, a.goal, a.optimal),))
            for a in arenas]
    seen = []
    s = B.bench_maps(maps, tmp_path / "g.csv", B.BenchSettings(robots=ROBOTS), jobs=1, on_result=seen.append)
    assert s.solved == 2 and s.ratio_p95 == pytest.approx(1.0) and {r.map for r in seen} == {"cavity-00", "rooms-00"}


# --------------------------------------------------------------------------- bad input, CLI


def test_cli_bench_prints_one_summary_line(suite, tmp_path, capsys):
    out = tmp_path / "r.csv"
    code = main(["bench", str(suite / "maze.map.scen"), "--out", str(out), "--robots", str(ROBOTS), "--jobs", "1"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert captured.out.strip().startswith("3 rows (3 run now): success 100.0% (3/3)")
    assert len(captured.out.strip().splitlines()) == 1
    assert main(["bench", str(suite / "maze.map.scen"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: {out}: --out: already exists; continue it with --resume, or remove it"


@pytest.mark.parametrize("make, args, words", [
    (None, ["{d}/nope.scen"], "nope.scen: no such file"),
    (lambda d: (d / "lonely.scen").write_text("version 1\n0\tgone.map\t4\t4\t0\t0\t1\t1\t1\n"), ["{d}/lonely.scen"],
     "map 'gone.map' of problem 0 not found"),
    (None, ["{d}/pocket.map.scen", "--sample", "0"], "--sample: must be an integer >= 1, got 0"),
    (None, ["{d}/pocket.map.scen", "--jobs", "0"], "--jobs: must be an integer >= 1, got 0"),
    (None, ["{d}/pocket.map.scen", "--field", "magnetic"], "unknown field 'magnetic'"),
    (None, ["{d}/pocket.map.scen", "--robots", "0"], "robots: must be an integer 1..1000000"),
    (lambda d: (d / "bad.scen").write_text("version 1\n0\tpocket.map\t20\t12\t0\t0\t99\t1\t1\n"), ["{d}/bad.scen"],
     "goal x: 99 lies outside the map"),
    (lambda d: (d / "size.scen").write_text("version 1\n0\tpocket.map\t30\t12\t0\t0\t1\t1\t1\n"), ["{d}/size.scen"],
     "says the map is 30 x 12 cells but"),
    (lambda d: (d / "wall.scen").write_text("version 1\n0\tpocket.map\t20\t12\t8\t0\t1\t1\t1\n"), ["{d}/wall.scen"],
     "the start cell (8, 0) is blocked"),
    (lambda d: (d / "empty.scen").write_text("version 1\n"), ["{d}/empty.scen"], "holds no problems"),
    (lambda d: (d / "again.scen").write_text((d / "pocket.map.scen").read_text()),
     ["{d}/pocket.map.scen", "{d}/again.scen"], "come from two scenario files"),
])
def test_bad_input_is_one_line_and_exit_2(suite, tmp_path, capsys, make, args, words):
    if make is not None:
        make(suite)
    out = tmp_path / "never.csv"
    code = main(["bench", *(a.format(d=suite) for a in args), "--out", str(out), "-q"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("error: ") and len(err.splitlines()) == 1 and words in err, err
    assert not out.exists()  # nothing is written before the input is known to be good


@pytest.mark.skipif(not RMTST_SCEN.exists(), reason="benchmark map not available")
def test_real_map_sample_meets_the_geodesic_targets(tmp_path):
    s = B.bench([RMTST_SCEN], tmp_path / "r.csv", sample=6, jobs=1)
    assert s.rows == 6 and s.success_rate == 1.0 and s.ratio_p95 <= 1.0001
    buckets = {r.bucket for r in B.read_results(tmp_path / "r.csv")}
    assert min(buckets) <= 4 and max(buckets) >= 42  # spread from short to long problems


# --------------------------------------------------------------------------- Dask


def test_dask_cluster_gives_the_same_rows(suite, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    local = tmp_path / "local.csv"
    B.bench(scens(suite), local, robots=ROBOTS, field="ring", steps=STEPS, seed=3, jobs=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=":0") as cluster:
        remote = tmp_path / "dask.csv"
        s = B.bench(scens(suite), remote, robots=ROBOTS, field="ring", steps=STEPS, seed=3, scheduler=cluster.scheduler_address)
    assert s.rows == 11 and s.ran == 11
    assert same_rows(by_key(local), by_key(remote))


@pytest.mark.skipif(not RMTST_SCEN.exists(), reason="benchmark map not available")
def test_bench_reads_every_map_kind(tmp_path):
    # the same scenarios against the real map as MovingAI, ROS yaml + pgm, PNG and arena file
    from swarmpath.world.convert import convert

    rows = [ln for ln in RMTST_SCEN.read_text().splitlines()[1:4]]
    results = {}
    for ext in (".map", ".pgm", ".png", ".toml"):
        folder = tmp_path / ext[1:]
        folder.mkdir()
        extra = {"start": (1, 23), "goal": (172, 41)} if ext == ".toml" else {}
        written = convert(RMTST_SCEN.parent / "rmtst01.map", folder / f"rm{ext}", **extra)
        target = next(p for p in written if p.suffix in (".map", ".yaml", ".png", ".toml"))
        scen = folder / "rm.scen"
        scen.write_text("version 1\n" + "".join(
            "\t".join([c if i != 1 else target.name for i, c in enumerate(r.split("\t"))]) + "\n" for r in rows))
        out = folder / "r.csv"
        B.bench([scen], out, jobs=1)
        results[ext] = [ln.split(",")[1:-1] for ln in out.read_text().splitlines()[1:]]
    assert len(results[".map"]) == 3
    assert all(r == results[".map"] for r in results.values())


def test_dask_without_the_extra_is_one_clear_error(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # as if not installed
    with pytest.raises(InputError, match=r"needs the 'dask' extra: pip install 'swarmpath\[dask\]'") as e:
        B.connect("tcp://127.0.0.1:1")
    assert e.value.field == "--scheduler"
