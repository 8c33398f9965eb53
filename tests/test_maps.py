"""Tests of swarmpath.maps: MovingAI maps and scenarios, ROS map YAML, images."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from swarmpath import geodesic, maps
from swarmpath.cells import octile_length
from swarmpath.errors import InputError

SHARED = Path("/work/shared/maps")
RMTST = SHARED / "rmtst01.map"
RMTST_SCEN = SHARED / "rmtst01.map.scen"
DATA = Path(__file__).parent / "data"
needs_shared = pytest.mark.skipif(not RMTST.exists(), reason="benchmark map not available")

grids = st.integers(1, 12).flatmap(
    lambda h: st.integers(1, 12).flatmap(lambda w: arrays(bool, (h, w)))
)


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


def error_of(fn, *args, **kwargs) -> InputError:
    with pytest.raises(InputError) as info:
        fn(*args, **kwargs)
    return info.value


# ----------------------------------------------------------------------------- MovingAI .map


def test_read_movingai_tiny_fixture():
    blocked = maps.read_movingai(DATA / "tiny.map")
    assert blocked.dtype == bool
    assert blocked.astype(int).tolist() == [
        [1, 1, 1, 1, 1],
        [1, 0, 0, 0, 1],
        [1, 0, 1, 0, 1],
        [1, 0, 0, 0, 1],
    ]


def test_every_movingai_character():
    text = "type octile\nheight 1\nwidth 7\nmap\n.GS@OTW\n"
    assert maps.parse_movingai(text).tolist() == [[False, False, False, True, True, True, True]]


def test_crlf_and_no_final_newline():
    text = "type octile\r\nheight 2\r\nwidth 2\r\nmap\r\n.@\r\n@."
    assert maps.parse_movingai(text).astype(int).tolist() == [[0, 1], [1, 0]]


def test_width_before_height_is_accepted():
    text = "type octile\nwidth 3\nheight 1\nmap\n.@.\n"
    assert maps.parse_movingai(text).shape == (1, 3)


@needs_shared
def test_rmtst01_shape_and_scenarios_free():
    blocked = maps.read_movingai(RMTST)
    assert blocked.shape == (50, 182)
    scen = maps.read_scen(RMTST_SCEN)
    assert len(scen) == 470
    assert [s.row for s in scen] == list(range(470))
    for s in scen:
        assert (s.width, s.height) == (182, 50)
        assert not blocked[s.start[1], s.start[0]]
        assert not blocked[s.goal[1], s.goal[0]]


@needs_shared
def test_rmtst01_optimal_lengths_match_geodesic():
    """The corner rule of geodesic.shortest_path is the benchmark's.

    The file prints 6 significant digits (``185.326``), so the lengths agree to
    a relative 5e-6, not to an absolute 1e-6. Two problems (rows 4 and 9) have
    optimal length 0 and start and goal in different regions: no path.
    """
    blocked = maps.read_movingai(RMTST)
    scen = maps.read_scen(RMTST_SCEN)
    rng = np.random.default_rng(3)
    sample = sorted(set(rng.choice(len(scen), size=30, replace=False).tolist()) | {0, 4, 9, 469})
    cut_shorter = 0
    for k in sample:
        s = scen[k]
        path = geodesic.shortest_path(~blocked, s.start, s.goal)
        if s.optimal == 0 and s.start != s.goal:
            assert path is None, s
            continue
        length = octile_length(path)
        assert math.isclose(length, s.optimal, rel_tol=5e-6, abs_tol=1e-9), (s, length)
        assert f"{length:.6g}" == f"{s.optimal:.6g}"
        cutting = geodesic.shortest_path(~blocked, s.start, s.goal, corners=np.ones_like(blocked))
        cut_shorter += octile_length(cutting) < s.optimal - 1e-3
    assert cut_shorter > 0  # corner cutting would beat the listed optima: the rule matters


@needs_shared
def test_rmtst01_round_trips(tmp_path):
    blocked = maps.read_movingai(RMTST)
    out = maps.write_movingai(tmp_path / "copy.map", blocked)
    assert np.array_equal(maps.read_movingai(out), blocked)


@given(grids)
def test_movingai_round_trip(blocked):
    assert np.array_equal(maps.parse_movingai(maps.dump_movingai(blocked)), blocked)


def test_write_movingai_is_atomic_and_leaves_no_temp(tmp_path):
    target = tmp_path / "sub" / "a.map"
    maps.write_movingai(target, np.eye(3, dtype=bool))
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.map"]


def test_write_movingai_rejects_bad_arrays(tmp_path):
    assert "2-D" in error_of(maps.write_movingai, tmp_path / "a.map", np.zeros(3, bool)).message
    assert "booleans" in error_of(maps.write_movingai, tmp_path / "a.map", np.full((2, 2), 3)).message


# ----------------------------------------------------------------------------- MovingAI .scen


def test_read_scen_fixture():
    scen = maps.read_scen(DATA / "tiny.map.scen")
    assert len(scen) == 2
    assert scen[0] == maps.Scenario(0, 0, "tiny.map", 5, 4, (1, 1), (3, 1), 2.0)
    assert scen[1] == maps.Scenario(1, 1, "maps/sub/tiny.map", 5, 4, (1, 1), (3, 3), 4.0)
    with pytest.raises(AttributeError):
        scen[0].row = 3  # frozen


def test_scen_map_path_by_basename(tmp_path):
    scen = maps.read_scen(DATA / "tiny.map.scen")
    assert maps.scen_map_path(DATA / "tiny.map.scen", scen[0]) == DATA / "tiny.map"
    assert maps.scen_map_path(DATA / "tiny.map.scen", scen[1]) == DATA / "tiny.map"  # relative path column
    windows = maps.Scenario(0, 0, r"maps\tiny.map", 5, 4, (1, 1), (3, 1), 2.0)
    assert maps.scen_map_path(DATA / "tiny.map.scen", windows) == DATA / "tiny.map"
    missing = maps.Scenario(7, 0, "nowhere.map", 5, 4, (1, 1), (3, 1), 2.0)
    e = error_of(maps.scen_map_path, tmp_path / "x.scen", missing)
    assert "nowhere.map" in e.message and "problem 7" in e.message and e.source == str(tmp_path / "x.scen")


def test_scen_optimal_lengths_of_fixture():
    blocked = maps.read_movingai(DATA / "tiny.map")
    for s in maps.read_scen(DATA / "tiny.map.scen"):
        assert octile_length(geodesic.shortest_path(~blocked, s.start, s.goal)) == pytest.approx(s.optimal)


# ----------------------------------------------------------------------------- detection and sources


def test_detect_kind(tmp_path):
    ros = write(tmp_path, "ros.yaml", "image: m.pgm\nresolution: 0.05\n")
    arena = write(tmp_path, "arena.yml", "width: 3\n")
    broken = write(tmp_path, "broken.yaml", "a: [1,\n")
    assert maps.detect_kind(ros) == "ros"
    assert maps.detect_kind(arena) == "arena"
    assert maps.detect_kind(broken) == "arena"  # the arena reader reports the YAML error
    assert maps.detect_kind(tmp_path / "x.toml") == "arena"
    assert maps.detect_kind(tmp_path / "x.JSON") == "arena"
    assert maps.detect_kind(DATA / "tiny.map") == "movingai"
    for ext in (".png", ".bmp", ".pgm"):
        assert maps.detect_kind(tmp_path / f"x{ext}") == "image"
    e = error_of(maps.detect_kind, tmp_path / "x.txt")
    assert ".txt" in e.message and ".map" in e.message and e.source == str(tmp_path / "x.txt")
    assert set(maps.MAP_EXTENSIONS.values()) == {"movingai", "ros", "image"}


def test_load_source_reads_maps():
    from swarmpath.sources import load_source

    src = load_source(DATA / "tiny.map")
    assert (src.kind, src.arena, src.resolution) == ("movingai", None, 1.0)
    assert np.array_equal(src.blocked, maps.read_movingai(DATA / "tiny.map"))
    with pytest.raises(InputError, match="unknown map kind"):
        maps.load_map_source(DATA / "tiny.map", "svg")


def test_run_on_a_map_through_the_cli(tmp_path, capsys):
    import json

    from swarmpath.cli import main

    out = tmp_path / "out"
    code = main(["run", str(DATA / "tiny.map"), "--start", "1,1", "--goal", "3,3", "--out", str(out),
                 "--robots", "3", "--no-figures", "-q"])
    assert code == 0, capsys.readouterr().err
    record = json.loads((out / "result.json").read_text())
    assert record["input_kind"] == "movingai" and record["goal"] == [3, 3]
    assert record["grid"] == {"width": 5, "height": 4, "resolution": 1.0}


def test_run_on_a_map_needs_start_and_goal(tmp_path, capsys):
    from swarmpath.cli import main

    assert main(["run", str(DATA / "tiny.map"), "--out", str(tmp_path), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--start" in err and "tiny.map" in err


@needs_shared
def test_run_on_rmtst01(tmp_path):
    from swarmpath.run import run

    res = run(RMTST, out=None, start=(1, 23), goal=(3, 22), seed=1, figures=False, robots=5)
    assert res.source.kind == "movingai" and res.problem.grid.shape == (50, 182)
    assert res.result.success
