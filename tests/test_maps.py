"""Tests of swarmpath.maps: MovingAI maps and scenarios, ROS map YAML, images."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import SHARED_MAPS as SHARED  # noqa: E402
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from swarmpath.cells import octile_length
from swarmpath.errors import InputError
from swarmpath.search import geodesic
from swarmpath.world import maps, sources
from swarmpath.world.maps import image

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
    from swarmpath.world.sources import load_source

    src = load_source(DATA / "tiny.map")
    assert (src.kind, src.arena, src.resolution) == ("movingai", None, 1.0)
    assert np.array_equal(src.blocked, maps.read_movingai(DATA / "tiny.map"))
    with pytest.raises(InputError, match="unknown map kind"):
        sources.load_map_source(DATA / "tiny.map", "svg")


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
    from swarmpath.world.sources import load_source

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
    assert image._image_samples(tmp_path / "low.pgm")[0, :, 0].tolist() == [0, 127, 255]
    assert image._image_samples(tmp_path / "high.pgm")[0, :, 0].tolist() == [0, 255]


def test_write_ros_round_trip(tmp_path):
    import yaml

    blocked = maps.read_movingai(DATA / "tiny.map")
    out = maps.write_ros(tmp_path / "out.yaml", blocked, resolution=0.05, origin=(1.5, -2.0, 0.25))
    doc = yaml.safe_load(out.read_text())
    assert doc == {"image": "out.pgm", "mode": "trinary", "resolution": 0.05, "origin": [1.5, -2.0, 0.25],
                   "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
    assert set(image._image_samples(tmp_path / "out.pgm").ravel().tolist()) == {0.0, 254.0}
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
    from swarmpath.world.sources import load_source

    src = load_source(DATA / "ros_tiny.pgm")
    assert src.kind == "image" and src.blocked.sum() == 11  # 205 (unknown grey) is light: free


# ----------------------------------------------------------------------------- malformed files

GOOD_YAML = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
GOOD_PGM = b"P5\n3 2\n255\n" + bytes([0, 254, 254, 254, 254, 0])


def png_bytes(pixels: np.ndarray) -> bytes:
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(pixels).save(buf, format="PNG")
    return buf.getvalue()


PNG_BYTES = png_bytes(np.random.default_rng(1).integers(0, 256, size=(32, 32), dtype=np.uint8))


def ros_case(**changes) -> dict:
    text = GOOD_YAML
    for key, value in changes.items():
        if key == "drop":
            text = "\n".join(ln for ln in text.splitlines() if not ln.startswith(value + ":")) + "\n"
        elif key == "pgm":
            continue
        else:
            text = "\n".join(f"{key}: {value}" if ln.startswith(key + ":") else ln for ln in text.splitlines())
            text += "\n" if f"{key}:" in text else f"\n{key}: {value}\n"
    return {"m.yaml": text, "m.pgm": changes.get("pgm", GOOD_PGM)}


MAP_HEAD = "type octile\nheight 2\nwidth 3\nmap\n"
# (case id, files, the input file, the file the error names, words of the message, the field)
MALFORMED = [
    ("map-empty", {"m.map": ""}, "m.map", "m.map", ["empty", "type octile"], None),
    ("map-bad-type", {"m.map": "type tile\nheight 2\n"}, "m.map", "m.map", ["type octile", "type tile"], "line 1"),
    ("map-binary", {"m.map": PNG_BYTES}, "m.map", "m.map", ["type octile"], "line 1"),
    ("map-no-height", {"m.map": "type octile\nwidth 3\nmap\n...\n"}, "m.map", "m.map", ["height"], "line 3"),
    ("map-bad-height", {"m.map": "type octile\nheight two\nwidth 3\nmap\n"}, "m.map", "m.map",
     ["height", "positive integer", "two"], "line 2"),
    ("map-zero-width", {"m.map": "type octile\nheight 2\nwidth 0\nmap\n"}, "m.map", "m.map", ["width", "positive"],
     "line 3"),
    ("map-header-cut", {"m.map": "type octile\nheight 2\n"}, "m.map", "m.map", ["header ends", "width"], "line 3"),
    ("map-junk-header", {"m.map": "type octile\nheight 2\nsize 3\nmap\n"}, "m.map", "m.map", ["width", "size 3"],
     "line 3"),
    ("map-too-big", {"m.map": "type octile\nheight 100000\nwidth 100000\nmap\n"}, "m.map", "m.map",
     ["cells", "at most"], "height"),
    ("map-truncated", {"m.map": MAP_HEAD + "...\n"}, "m.map", "m.map", ["expected 2 map rows", "got 1", "truncated"],
     "line 6"),
    ("map-short-row", {"m.map": MAP_HEAD + "...\n..\n"}, "m.map", "m.map", ["row 1", "2 characters", "expected 3"],
     "line 6"),
    ("map-bad-char", {"m.map": MAP_HEAD + "...\n.x.\n"}, "m.map", "m.map", ["'x'", "allowed", "@ O T W"],
     "line 6, column 2"),
    ("map-extra-rows", {"m.map": MAP_HEAD + "...\n...\n...\n"}, "m.map", "m.map", ["more than 2 map rows"], "line 7"),
    ("ros-malformed-yaml", {"m.yaml": "image: m.pgm\nresolution: [0.05\n"}, "m.yaml", "m.yaml", ["malformed YAML"],
     None),
    ("ros-missing-key", ros_case(drop="resolution"), "m.yaml", "m.yaml", ["required", "resolution, origin"],
     "resolution"),
    ("ros-missing-thresh", ros_case(drop="free_thresh"), "m.yaml", "m.yaml", ["required"], "free_thresh"),
    ("ros-bad-resolution", ros_case(resolution="-1"), "m.yaml", "m.yaml", ["> 0", "-1"], "resolution"),
    ("ros-text-resolution", ros_case(resolution="fine"), "m.yaml", "m.yaml", ["> 0", "fine"], "resolution"),
    ("ros-bad-origin", ros_case(origin="[1, 2]"), "m.yaml", "m.yaml", ["x, y (metres) and yaw"], "origin"),
    ("ros-bad-negate", ros_case(negate="2"), "m.yaml", "m.yaml", ["0 or 1"], "negate"),
    ("ros-bad-occupied", ros_case(occupied_thresh="1.5"), "m.yaml", "m.yaml", ["0..1", "1.5"], "occupied_thresh"),
    ("ros-thresh-order", ros_case(free_thresh="0.7"), "m.yaml", "m.yaml", ["below occupied_thresh"], "free_thresh"),
    ("ros-bad-mode", ros_case(mode="fancy"), "m.yaml", "m.yaml", ["fancy", "trinary, scale, raw"], "mode"),
    ("ros-bad-image-field", ros_case(image="3"), "m.yaml", "m.yaml", ["image file name"], "image"),
    ("ros-image-missing", {"m.yaml": GOOD_YAML}, "m.yaml", "m.yaml", ["m.pgm", "does not exist"], "image"),
    ("ros-image-not-pgm", ros_case(pgm=b"hello world"), "m.yaml", "m.pgm", ["not a PGM", "P2 or P5"], None),
    ("ros-pgm-truncated", ros_case(pgm=GOOD_PGM[:-2]), "m.yaml", "m.pgm", ["4 of 6 pixels", "truncated"], None),
    ("ros-pgm-header-cut", ros_case(pgm=b"P5\n3"), "m.yaml", "m.pgm", ["height", "truncated"], None),
    ("ros-pgm-bad-size", ros_case(pgm=b"P5\n3 x\n255\n"), "m.yaml", "m.pgm", ["height", "positive integer", "'x'"],
     None),
    ("ros-pgm-bad-maxval", ros_case(pgm=b"P2 1 1 70000 5\n"), "m.yaml", "m.pgm", ["maxval", "65535"], None),
    ("ros-p2-bad-pixel", ros_case(pgm=b"P2 2 1 255 7 q\n"), "m.yaml", "m.pgm", ["integer", "'q'"], None),
    ("ros-p2-above-maxval", ros_case(pgm=b"P2 2 1 100 7 101\n"), "m.yaml", "m.pgm", ["(1, 0)", "above maxval"], None),
    ("image-not-image", {"m.png": b"this is text"}, "m.png", "m.png", ["not an image", "PNG, BMP or PGM"], None),
    ("image-truncated", {"m.png": PNG_BYTES[: len(PNG_BYTES) // 2]}, "m.png", "m.png", ["cannot decode", "truncated"], None),
    ("image-bmp-garbage", {"m.bmp": b"BM" + b"\x00" * 10}, "m.bmp", "m.bmp", ["image"], None),
    ("image-empty-pgm", {"m.pgm": b""}, "m.pgm", "m.pgm", ["not a PGM"], None),
]


def make_files(tmp_path: Path, files: dict) -> None:
    for name, content in files.items():
        write(tmp_path, name, content)


def check_error(e: InputError, tmp_path: Path, named: str, words: list[str], field: str | None) -> None:
    assert e.source == str(tmp_path / named), e.describe()
    for w in words:
        assert w in e.message, (w, e.describe())
    assert e.field == field, e.describe()


@pytest.mark.parametrize("case, files, target, named, words, field", MALFORMED, ids=[c[0] for c in MALFORMED])
def test_malformed_map_gives_one_clear_error(tmp_path, case, files, target, named, words, field):
    from swarmpath.world.sources import load_source

    make_files(tmp_path, files)
    if case == "ros-malformed-yaml":  # not recognisably ROS: the arena reader reports it
        e = error_of(maps.read_ros, tmp_path / target)
        assert e.field == "line 2, column 20" or e.field.startswith("line ")
        e = error_of(load_source, tmp_path / target)
        assert e.source == str(tmp_path / target) and "malformed YAML" in e.message
        return
    check_error(error_of(load_source, tmp_path / target), tmp_path, named, words, field)


@pytest.mark.parametrize("case, files, target, named, words, field", MALFORMED, ids=[c[0] for c in MALFORMED])
def test_malformed_map_through_the_cli(tmp_path, capsys, case, files, target, named, words, field):
    from swarmpath.cli import main

    make_files(tmp_path, files)
    code = main(["run", str(tmp_path / target), "--start", "1,0", "--goal", "2,0", "--out", str(tmp_path / "o"),
                 "-q", "--no-figures"])
    captured = capsys.readouterr()
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    assert str(tmp_path / named) in lines[0] and "Traceback" not in captured.err
    assert not (tmp_path / "o").exists()


def test_bad_image_threshold():
    e = error_of(maps.read_image, DATA / "ros_tiny.pgm", threshold=-1)
    assert e.field == "threshold" and "0..256" in e.message
    assert error_of(maps.read_image, DATA / "ros_tiny.pgm", threshold="dark").field == "threshold"


SCEN_ROW = "0\tm.map\t3\t2\t0\t0\t2\t1\t2.41421"
SCEN_CASES = [
    ("empty", "", ["empty", "version 1"], None),
    ("no-version", SCEN_ROW + "\n", ["expected 'version 1'"], "line 1"),
    ("version-2", "version 2\n", ["expected 'version 1'", "version 2"], "line 1"),
    ("columns", "version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\n", ["9 tab-separated columns", "got 8", "goal y"], "line 2"),
    ("spaces", "version 1\n0 m.map 3 2 0 0 2 1 2.4\n", ["9 tab-separated columns", "got 1"], "line 2"),
    ("bucket", "version 1\nb\tm.map\t3\t2\t0\t0\t2\t1\t2\n", ["bucket", "integer", "'b'"], "line 2"),
    ("start-x", "version 1\n" + SCEN_ROW + "\n0\tm.map\t3\t2\tone\t0\t2\t1\t2\n", ["start x", "integer", "'one'"],
     "line 3"),
    ("width", "version 1\n0\tm.map\t0\t2\t0\t0\t2\t1\t2\n", ["map width", ">= 1"], "line 2"),
    ("outside", "version 1\n0\tm.map\t3\t2\t0\t0\t3\t1\t2\n", ["goal x", "outside", "0..2"], "line 2"),
    ("negative", "version 1\n0\tm.map\t3\t2\t0\t-1\t2\t1\t2\n", ["start y", ">= 0"], "line 2"),
    ("optimal", "version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\tlong\n", ["optimal length", "number", "'long'"], "line 2"),
    ("optimal-nan", "version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\tnan\n", ["optimal length"], "line 2"),
    ("map-empty", "version 1\n0\t\t3\t2\t0\t0\t2\t1\t2\n", ["map", "empty"], "line 2"),
    ("binary", b"version 1\n\xff\xfe\x00", ["not a text file"], None),
]


@pytest.mark.parametrize("case, text, words, field", SCEN_CASES, ids=[c[0] for c in SCEN_CASES])
def test_malformed_scen(tmp_path, case, text, words, field):
    p = write(tmp_path, "m.map.scen", text)
    check_error(error_of(maps.read_scen, p), tmp_path, "m.map.scen", words, field)


def test_scen_blank_lines_and_crlf(tmp_path):
    p = write(tmp_path, "m.scen", "version 1\r\n" + SCEN_ROW + "\r\n\r\n" + SCEN_ROW.replace("\t0\t0\t", "\t1\t1\t") + "\n")
    scen = maps.read_scen(p)
    assert [(s.row, s.start) for s in scen] == [(0, (0, 0)), (1, (1, 1))]


def test_missing_files():
    for fn in (maps.read_movingai, maps.read_scen, maps.read_ros, maps.read_image):
        e = error_of(fn, "/nonexistent/x.map")
        assert e.message == "no such file" and e.source == "/nonexistent/x.map"
