"""``swarmpath generate``: hard arenas written as benchmark files that the readers load back, with
optimal lengths that an independent search (scipy's Dijkstra on the same graph) confirms."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmpath.cli import main
from swarmpath.errors import InputError
from swarmpath.search.oracle import scipy_geodesic_distance
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.world.generate import GENERATORS
from swarmpath.world.generate_files import families, generate_files
from swarmpath.world.maps import read_movingai, read_scen
from swarmpath.world.maps.voxel import read_3dmap, read_3dscen
from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels

#: small sizes, for speed: (size, params)
SMALL = {"cavity": ("24", {}), "wall_gap": ("16", {}), "rings": ("21", {}), "comb": ("24x20", {}),
         "rooms": (None, {"rooms_x": "2", "rooms_y": "3", "room": "4"}), "maze": (None, {"cells": "3"}),
         "cups": ("40x30", {}), "office": (None, {"rooms": "3", "room": "3"}), "spiral": ("21", {}),
         "cup": ("12", {}), "floors": ("12", {}), "pillars": ("12", {}), "blobs": ("12", {})}


def test_every_family_can_be_generated():
    assert families() == {**{f: 2 for f in GENERATORS}, **{f: 3 for f in VOXEL_FAMILIES}}
    assert set(SMALL) == set(families())


def _check_2d(made, size, params, seed):
    rows = read_scen(made.scen_path)
    blocked = read_movingai(made.map_path)
    kw = {k: (v == "true" if v in ("true", "false") else int(v)) for k, v in params.items()}
    if size is not None:
        kw.update(dict(zip(("width", "height"), map(int, size.split("x")))) if "x" in size else {"size": int(size)})
    arena = GENERATORS[made.family](seed, **kw)
    assert (blocked == arena.blocked).all()
    assert (rows[0].start, rows[0].goal) == (arena.start, arena.goal)  # the family's own problem first
    assert math.isclose(rows[0].optimal, arena.optimal, abs_tol=1e-7)
    for r in rows:
        assert (r.width, r.height) == blocked.shape[::-1] and r.map_name == made.map_path.name
        assert not blocked[r.start[1], r.start[0]] and not blocked[r.goal[1], r.goal[0]]
        oracle = scipy_geodesic_distance(blocked, r.goal)[r.start[1], r.start[0]]
        assert math.isfinite(oracle) and abs(r.optimal - oracle) < 1e-7, (r, oracle)
        assert r.bucket == int(r.optimal // 4)
    return rows


def _check_3d(made, size, seed):
    name, rows = read_3dscen(made.scen_path)
    blocked = read_3dmap(made.map_path)
    b, s, g = generate_voxels(made.family, int(size), np.random.default_rng(seed))
    assert name == made.map_path.name and (blocked == b).all()
    assert (rows[0].start, rows[0].goal) == (s, g)
    for r in rows:
        oracle = voxel_distance_oracle(blocked, r.goal)[r.start[2], r.start[1], r.start[0]]
        assert math.isfinite(oracle) and abs(r.optimal - oracle) < 1e-5, (r, oracle)  # 6 decimals printed
        assert r.ratio >= 1 - 1e-6  # optimal over the straight-line (octile) length
    return rows


@pytest.mark.parametrize("family", list(SMALL))
def test_files_round_trip_with_optimal_lengths(family, tmp_path):
    size, params = SMALL[family]
    made = generate_files(family, tmp_path / family, seed=5, size=size, params=params, problems=4)
    assert made.map_path.name == family + (".map" if made.dims == 2 else ".3dmap")
    assert made.scen_path.name == made.map_path.name + (".scen" if made.dims == 2 else ".3dscen")
    rows = _check_2d(made, size, params, 5) if made.dims == 2 else _check_3d(made, size, 5)
    assert len(rows) == 4 and [tuple(r.start) for r in rows] == [p[0] for p in made.problems]
    again = generate_files(family, tmp_path / "again" / family, seed=5, size=size, params=params, problems=4)
    assert again.map_path.read_bytes() == made.map_path.read_bytes()  # the same seed, the same files
    assert again.scen_path.read_text().replace(made.map_path.name, "") == made.scen_path.read_text().replace(
        made.map_path.name, "")


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), cells=st.integers(2, 6), corridor=st.integers(1, 3),
       branching=st.booleans(), problems=st.integers(1, 5))
def test_any_maze_round_trips_and_its_lengths_are_optimal(tmp_path_factory, seed, cells, corridor, branching,
                                                          problems):
    params = {"cells": str(cells), "corridor": str(corridor), "branching": str(branching).lower()}
    made = generate_files("maze", tmp_path_factory.mktemp("m") / "maze", seed=seed, params=params, problems=problems)
    assert len(_check_2d(made, None, params, seed)) == problems


def test_generated_scenarios_bench_at_ratio_one_for_astar(tmp_path):
    from swarmpath.bench import bench

    made = generate_files("office", tmp_path / "office", seed=2, params={"rooms": "3", "room": "4"}, problems=5)
    summary = bench([made.scen_path], tmp_path / "office.csv", planners="astar", jobs=1)
    assert summary.rows == 5 and summary.solved == 5 and summary.ratio_median == pytest.approx(1.0, abs=1e-6)
    cube = generate_files("floors", tmp_path / "floors", seed=2, size="12", problems=2)
    summary = bench([cube.scen_path], tmp_path / "floors.csv", planners="astar", jobs=1)
    assert summary.solved == 2 and summary.ratio_median == pytest.approx(1.0, abs=1e-5)


def test_the_command_writes_both_files_and_says_so(tmp_path, capsys):
    out = tmp_path / "deep" / "maze.map"
    assert main(["generate", "maze", str(out), "--set", "cells=4", "--seed", "3", "--problems", "2"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("maze seed 3, 13 x 13: 2 problems, the first from 1,1 to 11,11, optimal length ")
    assert out.is_file() and (tmp_path / "deep" / "maze.map.scen").is_file()
    assert main(["generate", "cup", str(tmp_path / "cup"), "--size", "12"]) == 0
    assert (tmp_path / "cup.3dmap").is_file() and (tmp_path / "cup.3dmap.3dscen").is_file()


@pytest.mark.parametrize("args, field", [
    (["nosuch", "o"], "FAMILY"),
    (["maze", "o", "--size", "30x30"], "--size"),
    (["comb", "o", "--size", "wide"], "--size"),
    (["cavity", "o", "--size", "30x20"], "--size"),
    (["maze", "o", "--set", "walls=3"], "--set walls"),
    (["maze", "o", "--set", "branching=maybe"], "--set branching"),
    (["maze", "o", "--set", "cells=1"], "cells"),
    (["cup", "o", "--size", "5"], "size"),
    (["cup", "o", "--set", "cells=4"], "--set"),
    (["maze", "o.3dmap"], "OUT"),
    (["maze", "o", "--problems", "0"], "--problems"),
    (["maze", "o", "--seed", "-1"], "--seed"),
])
def test_bad_input_is_one_line_and_status_2(args, field, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["generate", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and field in err[0], err
    assert not list(tmp_path.iterdir())  # nothing written


def test_library_errors_name_the_field(tmp_path):
    with pytest.raises(InputError, match="allowed: 2D cavity"):
        generate_files("labyrinth", tmp_path / "x")
