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


# ----------------------------------------------------------------------------- ROS map YAML


def ros1_pixel(channels: list[float], *, has_alpha: bool, negate: bool, occ_th: float, free_th: float,
               mode: str) -> int:
    """A literal transcription of ROS 1 map_server image_loader.cpp for one pixel."""
    n = len(channels)
    avg_channels = n if (mode == "trinary" or not has_alpha) else n - 1
    color_avg = sum(channels[:avg_channels]) / float(avg_channels)
    alpha = 1 if n == 1 else channels[n - 1]
    if negate:
        color_avg = 255 - color_avg
    if mode == "raw":
        v = int(color_avg)
        return v if 0 <= v <= 100 else -1
    occ = (255 - color_avg) / 255.0
    if occ > occ_th:
        return 100
    if occ < free_th:
        return 0
    if mode == "trinary" or alpha < 1.0:
        return -1
    return int(1 + 98 * (occ - free_th) / (occ_th - free_th))


def ros_yaml(tmp_path: Path, image: str, **fields) -> Path:
    doc = {"image": image, "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196, **fields}
    import yaml

    return write(tmp_path, "map.yaml", yaml.safe_dump({k: v for k, v in doc.items() if v is not None}))


def test_ros_fixture_matches_tiny_map():
    m = maps.read_ros(DATA / "ros_tiny.yaml")
    assert np.array_equal(m.blocked, maps.read_movingai(DATA / "tiny.map"))
    assert m.occupancy[1].tolist() == [100, 0, 0, 0, -1]  # 205 is map_saver's unknown grey
    assert (m.resolution, m.origin, m.mode) == (0.05, (-1.0, 2.5, 0.0), "trinary")
    assert m.image == DATA / "ros_tiny.pgm"


def test_ros_source_resolution_is_cells_per_metre():
    from swarmpath.sources import load_source

    src = load_source(DATA / "ros_tiny.yaml")
    assert src.kind == "ros" and src.arena is None and src.resolution == pytest.approx(20.0)


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
@pytest.mark.parametrize("negate", [False, True])
@pytest.mark.parametrize("thresholds", [(0.65, 0.196), (0.8, 0.2), (0.5, 0.25)])
def test_ros_occupancy_follows_map_server(mode, negate, thresholds):
    occ_th, free_th = thresholds
    grey = np.arange(256, dtype=np.float64).reshape(16, 16, 1)
    occ, blocked = maps.ros_occupancy(grey, negate=negate, occupied_thresh=occ_th, free_thresh=free_th, mode=mode)
    want = [ros1_pixel([float(v)], has_alpha=False, negate=negate, occ_th=occ_th, free_th=free_th, mode=mode)
            for v in range(256)]
    assert occ.ravel().tolist() == want
    value = [255 - v if negate else v for v in range(256)]
    p = np.array([int(v) / 100 if mode == "raw" else (255 - v) / 255 for v in value])
    free = (occ.ravel() >= 0) & (p < free_th)
    assert blocked.ravel().tolist() == (~free).tolist()


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
def test_ros_occupancy_colour_and_alpha_follow_map_server(mode):
    rng = np.random.default_rng(5)
    rgba = rng.integers(0, 256, size=(8, 8, 4)).astype(np.float64)
    rgba[0, :4, 3] = 0  # fully transparent pixels
    occ, _ = maps.ros_occupancy(rgba, negate=False, occupied_thresh=0.65, free_thresh=0.196, mode=mode)
    want = [ros1_pixel(list(px), has_alpha=True, negate=False, occ_th=0.65, free_th=0.196, mode=mode)
            for px in rgba.reshape(-1, 4)]
    assert occ.ravel().tolist() == want


def test_ros_threshold_boundaries_are_strict():
    # value 51 -> p = 204/255 = 0.8 exactly: not above occupied_thresh 0.8, so unknown
    occ, blocked = maps.ros_occupancy(np.array([[[51.0], [50.0], [204.0], [205.0]]]), negate=False,
                                      occupied_thresh=0.8, free_thresh=0.2, mode="trinary")
    assert occ.tolist() == [[-1, 100, -1, 0]]  # p = 0.2 exactly is not below free_thresh 0.2
    assert blocked.tolist() == [[True, True, True, False]]


def test_ros_image_row_zero_is_the_top(tmp_path):
    write(tmp_path, "m.pgm", b"P5 3 2 255\n" + bytes([0, 254, 254, 254, 254, 254]))
    m = maps.read_ros(ros_yaml(tmp_path, "m.pgm"))
    assert m.blocked.tolist() == [[True, False, False], [False, False, False]]


def test_ros_negate_and_png_image(tmp_path):
    from PIL import Image

    pixels = np.array([[0, 255], [255, 0]], dtype=np.uint8)
    Image.fromarray(pixels).save(tmp_path / "m.png")
    plain = maps.read_ros(ros_yaml(tmp_path, "m.png"))
    neg = maps.read_ros(ros_yaml(tmp_path, "m.png", negate=1))
    assert plain.blocked.tolist() == [[True, False], [False, True]]
    assert neg.blocked.tolist() == [[False, True], [True, False]]


def test_ros_pgm_p2_p5_png_agree(tmp_path):
    rng = np.random.default_rng(0)
    pixels = rng.integers(0, 256, size=(6, 9)).astype(np.uint8)
    write(tmp_path, "a.pgm", b"P5\n# c\n9 6\n255\n" + pixels.tobytes())
    write(tmp_path, "b.pgm", "P2\n9 6\n# comment\n255\n" + "\n".join(" ".join(map(str, r)) for r in pixels) + "\n")
    from PIL import Image

    Image.fromarray(pixels).save(tmp_path / "c.png")
    grids = [maps.read_ros(ros_yaml(tmp_path, name, mode="scale")).occupancy for name in ("a.pgm", "b.pgm", "c.png")]
    assert np.array_equal(grids[0], grids[1]) and np.array_equal(grids[0], grids[2])


def test_pgm_maxval_scaling(tmp_path):
    write(tmp_path, "low.pgm", "P2 3 1 100\n0 50 100\n")
    write(tmp_path, "high.pgm", b"P5 2 1 65535\n" + np.array([0, 65535], dtype=">u2").tobytes())
    assert maps._image_samples(tmp_path / "low.pgm")[0, :, 0].tolist() == [0, 127, 255]
    assert maps._image_samples(tmp_path / "high.pgm")[0, :, 0].tolist() == [0, 255]


def test_write_ros_round_trip(tmp_path):
    import yaml

    blocked = maps.read_movingai(DATA / "tiny.map")
    out = maps.write_ros(tmp_path / "out.yaml", blocked, resolution=0.05, origin=(1.5, -2.0, 0.25))
    doc = yaml.safe_load(out.read_text())
    assert doc == {"image": "out.pgm", "mode": "trinary", "resolution": 0.05, "origin": [1.5, -2.0, 0.25],
                   "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
    assert set(maps._image_samples(tmp_path / "out.pgm").ravel().tolist()) == {0.0, 254.0}
    m = maps.read_ros(out)
    assert np.array_equal(m.blocked, blocked) and (m.resolution, m.origin) == (0.05, (1.5, -2.0, 0.25))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.pgm", "out.yaml"]


@given(grids)
def test_ros_round_trip_property(blocked):
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        out = maps.write_ros(Path(d) / "m.yaml", blocked)
        assert np.array_equal(maps.read_ros(out).blocked, blocked)


def test_write_ros_rejects_bad_arguments(tmp_path):
    blocked = np.zeros((2, 2), bool)
    assert ".yaml" in error_of(maps.write_ros, tmp_path / "m.pgm", blocked).message
    assert error_of(maps.write_ros, tmp_path / "m.yaml", blocked, resolution=0).field == "resolution"
    assert error_of(maps.write_ros, tmp_path / "m.yaml", blocked, origin=(0, 0)).field == "origin"


# ----------------------------------------------------------------------------- plain images


def test_read_image_threshold_and_colour(tmp_path):
    from PIL import Image

    rgb = np.array([[[0, 0, 0], [255, 255, 255], [255, 0, 0]], [[0, 255, 0], [127, 127, 127], [128, 128, 128]]],
                   dtype=np.uint8)
    Image.fromarray(rgb).save(tmp_path / "c.png")
    # luminance: 0, 255, 76.2, 149.7, 127, 128
    assert maps.read_image(tmp_path / "c.png").tolist() == [[True, False, True], [False, True, False]]
    assert maps.read_image(tmp_path / "c.png", threshold=80).tolist() == [[True, False, True], [False, False, False]]
    assert not maps.read_image(tmp_path / "c.png", threshold=0).any()
    assert maps.read_image(tmp_path / "c.png", threshold=256).all()


def test_read_image_transparent_is_free_and_bmp(tmp_path):
    from PIL import Image

    rgba = np.zeros((1, 3, 4), dtype=np.uint8)
    rgba[0, 0, 3] = 255  # opaque black
    rgba[0, 1, 3] = 0  # transparent black
    rgba[0, 2, 3] = 200
    Image.fromarray(rgba).save(tmp_path / "t.png")
    assert maps.read_image(tmp_path / "t.png").tolist() == [[True, False, True]]
    Image.fromarray(np.array([[0, 255]], dtype=np.uint8)).convert("1").save(tmp_path / "b.bmp")
    assert maps.read_image(tmp_path / "b.bmp").tolist() == [[True, False]]


@given(grids)
def test_image_round_trip_property(blocked):
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        for ext in (".png", ".bmp", ".pgm"):
            out = maps.write_image(Path(d) / f"m{ext}", blocked)
            assert np.array_equal(maps.read_image(out), blocked), ext


def test_image_source():
    from swarmpath.sources import load_source

    src = load_source(DATA / "ros_tiny.pgm")
    assert src.kind == "image" and src.blocked.sum() == 11  # 205 (unknown grey) is light: free
