"""Generated voxel families, the 3D bench on .3dscen files, and the geodesic swarm's optimal paths."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from scipy import ndimage

from swarmpath.cli import main
from swarmpath.planners.pso import PSOOptions
from swarmpath.planners.pso3d import plan_voxels
from swarmpath.search.voxel import voxel_distance_oracle
from swarmpath.voxel_problem import problem_from_voxels
from swarmpath.world.maps.voxel import VoxelScenario, write_3dmap, write_3dscen
from swarmpath.world.voxel_generate import VOXEL_FAMILIES, generate_voxels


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
    problem = problem_from_voxels(blocked, s, g, goal_tolerance=0)
    res = plan_voxels(problem, PSOOptions(field="geodesic"), np.random.default_rng(seed))
    optimal = voxel_distance_oracle(blocked, s)[g[2], g[1], g[0]]
    assert res.success and res.path_length == pytest.approx(optimal, abs=1e-9)


def test_cup_traps_ring():
    blocked, s, g = generate_voxels("cup", 20, np.random.default_rng(0))
    problem = problem_from_voxels(blocked, s, g, goal_tolerance=0, step_limit=300)
    assert not plan_voxels(problem, PSOOptions(field="ring"), np.random.default_rng(0)).success


def test_bench_reads_3dscen(tmp_path, capsys):
    blocked, s, g = generate_voxels("pillars", 16, np.random.default_rng(0))
    write_3dmap(tmp_path / "p.3dmap", blocked)
    d = voxel_distance_oracle(blocked, s)
    rows = [VoxelScenario(0, "p.3dmap", s, g, float(d[g[2], g[1], g[0]]), 1.0),
            VoxelScenario(1, "p.3dmap", g, s, float(d[g[2], g[1], g[0]]), 1.0)]
    write_3dscen(tmp_path / "p.3dmap.3dscen", "p.3dmap", rows)
    assert main(["bench", str(tmp_path / "p.3dmap.3dscen"), "--out", str(tmp_path / "b.csv"), "--jobs", "1",
                 "-q"]) == 0
    assert "success 100.0% (2/2)" in capsys.readouterr().out
    with open(tmp_path / "b.csv") as fh:
        recs = list(csv.DictReader(fh))
    assert len(recs) == 2 and all(float(r["ratio"]) == pytest.approx(1.0) for r in recs)
    assert all(r["violations"] == "0" for r in recs)
    assert main(["bench", str(tmp_path / "p.3dmap.3dscen"), "--out", str(tmp_path / "c.csv"),
                 "--planner", "aco", "-q"]) == 2  # no 3D form
    assert main(["bench", str(tmp_path / "p.3dmap.3dscen"), "--out", str(tmp_path / "d.csv"),
                 "--planner", "astar", "-q"]) == 0
