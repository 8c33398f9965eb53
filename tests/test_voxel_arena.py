"""3D arena files: shapes, the builder, the schema, round trips, one-line errors, runs and conversions."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.cli import main
from swarmpath.errors import InputError
from swarmpath.world.arena import Arena, ArenaBuilder
from swarmpath.world.arena_file import dump_arena_text, json_schema, load_arena, parse_arena_text
from swarmpath.world.grid import build_grid, rasterise
from swarmpath.world.shapes import Box, Cone, Cylinder, Sphere, Tetrahedron, Voxels

ROOT = Path(__file__).resolve().parents[1]
DOME = ROOT / "examples" / "voxels" / "dome.toml"


def test_shape_masks_golden():
    shape = (6, 6, 6)
    s = Sphere(3, 3, 3, 1.0).mask(shape, 1.0)
    assert s.sum() == 8 and s[2:4, 2:4, 2:4].all()
    b = Box(1, 2, 3, 2, 1, 3).mask(shape, 1.0)
    assert b.sum() == 6 and b[3:6, 2, 1:3].all()
    c = Cylinder(3, 3, 3, 1.0, 4, axis="x").mask(shape, 1.0)
    assert c.sum() == 4 * 4 and c[2:4, 2:4, 1:5].all()
    cone = Cone(3, 3, 0, 2.0, 4, axis="z").mask(shape, 1.0)
    per_z = cone.sum(axis=(1, 2))
    assert per_z[0] > per_z[1] > per_z[3] >= 0 and per_z[4:].sum() == 0
    t = Tetrahedron(((0, 0, 0), (4, 0, 0), (0, 4, 0), (0, 0, 4))).mask(shape, 1.0)
    assert t[0, 0, 0] and not t[3, 3, 3] and t.sum() == 10
    r = Box(1, 2, 0, 4, 2, 1, rotation=90).mask(shape, 1.0)
    assert r[0, 1:5, 2:4].sum() == r.sum() == 8  # 4 x 2 turned to 2 x 4 about its centre (3, 3)
    assert Voxels(((1, 2, 3),)).mask(shape, 1.0)[3, 2, 1]


def test_builder_and_grid():
    a = (ArenaBuilder(10, 10, 10, min_gap=0).sphere(5, 5, 5, 2).box(0, 0, 8, 10, 10, 1)
         .start_box(0, 0, 0, 2, 2, 2).goal_sphere(8.5, 8.5, 5, 1).build())
    grid = build_grid(a, robots=8)
    assert grid.shape == (10, 10, 10) and grid.blocked[5, 5, 5] and grid.blocked[8].all()
    assert grid.goal_cell == (8, 8, 4) or grid.goal[grid.goal_cell[2], grid.goal_cell[1], grid.goal_cell[0]]
    with pytest.raises(InputError, match="fewer than the 9 robots"):
        build_grid(a, robots=9)


def test_dome_example_round_trips(tmp_path):
    a = load_arena(DOME)
    assert isinstance(a, Arena) and a.dims == 3 and len(a.obstacles) == 5
    for fmt in ("toml", "json", "yaml"):
        assert parse_arena_text(dump_arena_text(a, fmt), fmt) == a


@given(st.lists(st.tuples(st.floats(0.2, 0.8), st.floats(0.2, 0.8), st.floats(0.2, 0.8), st.floats(0.5, 2)),
                max_size=4), st.sampled_from(["toml", "json", "yaml"]))
def test_round_trip_property(spheres, fmt):
    obs = tuple(Sphere(10 * x, 10 * y, 10 * z, r) for x, y, z, r in spheres
                if r <= min(10 * x, 10 * y, 10 * z, 10 - 10 * x, 10 - 10 * y, 10 - 10 * z))
    a = Arena(10, 10, Box(0, 0, 0, 1, 1, 1), Sphere(9, 9, 9, 0.5), obs, min_gap=0, depth=10)
    assert parse_arena_text(dump_arena_text(a, fmt), fmt) == a


def test_schema_file_is_current():
    committed = json.loads((ROOT / "schema" / "arena3d.schema.json").read_text())
    assert committed == json_schema(3)


GOOD = """width = 20
height = 20
depth = 10
[start]
type = "sphere"
cx = 2
cy = 2
cz = 2
radius = 1.5
[goal]
type = "box"
x = 16
y = 16
z = 6
width = 3
height = 3
depth = 3
[[obstacles]]
type = "sphere"
cx = 10
cy = 10
cz = 5
radius = 3
"""

BAD = [
    (GOOD + "colour = 1\n", "obstacles[0].colour", "unknown field; allowed: type, cx, cy, cz, radius"),
    (GOOD.replace('type = "sphere"\ncx = 10', 'type = "torus"\ncx = 10'), "obstacles[0]", "allowed: sphere, box"),
    (GOOD.replace("radius = 3", "radius = -3"), "obstacles[0].radius", "greater than 0"),
    (GOOD.replace("cz = 5", "cz = 9"), "obstacles[0]", "outside the arena"),
    (GOOD.replace("depth = 10", "depth = 0", 1), "depth", "greater than 0"),
    (GOOD + '[[obstacles]]\ntype = "cone"\ncx = 5\ncy = 5\ncz = 0\nradius = 1\nheight = 0\n',
     "obstacles[1].height", "must not be 0"),
    (GOOD + '[[obstacles]]\ntype = "tetrahedron"\nvertices = [[0,0,0],[1,0,0],[2,0,0],[3,0,0]]\n',
     "obstacles[1].vertices", "one plane"),
    (GOOD + '[[obstacles]]\ntype = "cylinder"\ncx = 5\ncy = 5\ncz = 5\nradius = 1\nlength = 2\naxis = "w"\n',
     "obstacles[1].axis", "x"),
    (GOOD.replace('[goal]\ntype = "box"', '[goal]\ntype = "cone"'), "goal", "allowed: box, sphere"),
]


@pytest.mark.parametrize("text, field, says", BAD)
def test_errors_name_the_field(text, field, says):
    with pytest.raises(InputError) as e:
        parse_arena_text(text, "toml", source="a.toml")
    assert e.value.field == field and says in e.value.message and e.value.source == "a.toml"


def test_grid_checks():
    near = GOOD + '[[obstacles]]\ntype = "sphere"\ncx = 15\ncy = 10\ncz = 5\nradius = 1\nmin_gap = 2\n'
    with pytest.raises(InputError):
        parse_arena_text(near, "toml")
    gap = GOOD.replace("width = 20", "min_gap = 3\nwidth = 20") + \
        '[[obstacles]]\ntype = "sphere"\ncx = 15\ncy = 10\ncz = 5\nradius = 1\n'
    with pytest.raises(InputError, match="apart"):
        build_grid(parse_arena_text(gap, "toml"))
    overlap = GOOD.replace("cx = 10\ncy = 10", "cx = 3\ncy = 3")
    with pytest.raises(InputError, match="overlaps an obstacle") as e:
        build_grid(parse_arena_text(overlap, "toml"))
    assert e.value.field == "start"


def test_run_and_convert(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", str(DOME), "--no-figures", "-q", "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["success"] and doc["input_kind"] == "arena3d" and doc["grid"]["depth"] == 20
    assert main(["convert", str(DOME), str(tmp_path / "d.3dmap")]) == 0
    assert main(["convert", str(tmp_path / "d.3dmap"), str(tmp_path / "d.json"), "--start", "3,3,3",
                 "--goal", "34,34,15"]) == 0
    back = load_arena(tmp_path / "d.json")
    assert np.array_equal(rasterise(back)[0], rasterise(load_arena(DOME))[0])
    assert main(["convert", str(DOME), str(tmp_path / "d.map")]) == 2
    assert "2D" in capsys.readouterr().err
    (tmp_path / "bad.toml").write_text(GOOD.replace("radius = 3", "radius = -3"))
    assert main(["run", str(tmp_path / "bad.toml"), "-q", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "obstacles[0].radius" in err and "\n" not in err
