"""Voxel maps: .3dmap, .3dscen and .npy read and write, round trips, one-line errors, convert."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from swarmpath.cli import main
from swarmpath.errors import InputError
from swarmpath.world.convert import convert
from swarmpath.world.maps import detect_kind
from swarmpath.world.maps.voxel import (
    VoxelScenario,
    dump_3dmap,
    dump_3dscen,
    parse_3dmap,
    parse_3dscen,
    read_3dmap,
    read_3dscen,
    read_volume,
    write_3dmap,
    write_3dscen,
    write_volume,
)
from swarmpath.world.sources import load_source

volumes = st.tuples(st.integers(1, 6), st.integers(1, 6), st.integers(1, 6)).flatmap(
    lambda shape: arrays(bool, shape))


def test_golden_3dmap():
    text = "voxel 3 2 2\n0 0 0\n2 1 1\n"
    b = parse_3dmap(text)
    assert b.shape == (2, 2, 3)
    assert b[0, 0, 0] and b[1, 1, 2] and b.sum() == 2
    assert dump_3dmap(b) == text


@given(volumes)
def test_3dmap_round_trip(b):
    assert np.array_equal(parse_3dmap(dump_3dmap(b)), b)


@given(volumes)
def test_npy_round_trip(tmp_path_factory, b):
    path = tmp_path_factory.mktemp("v") / "v.npy"
    write_volume(path, b)
    assert np.array_equal(read_volume(path), b)


def test_file_round_trip_and_convert(tmp_path):
    rng = np.random.default_rng(3)
    b = rng.random((4, 5, 6)) < 0.3
    write_3dmap(tmp_path / "a.3dmap", b)
    assert np.array_equal(read_3dmap(tmp_path / "a.3dmap"), b)
    convert(tmp_path / "a.3dmap", tmp_path / "a.npy")
    assert np.array_equal(np.load(tmp_path / "a.npy"), b)
    assert main(["convert", str(tmp_path / "a.npy"), str(tmp_path / "b.3dmap")]) == 0
    assert (tmp_path / "b.3dmap").read_text() == (tmp_path / "a.3dmap").read_text()
    src = load_source(tmp_path / "b.3dmap")
    assert src.kind == "voxelmap" and src.blocked.shape == (4, 5, 6)
    assert detect_kind(tmp_path / "a.npy") == "volume"


@pytest.mark.parametrize("text, where, says", [
    ("", None, "empty"),
    ("voxels 2 2 2\n", "line 1", "voxel X Y Z"),
    ("voxel 2 x 2\n", "line 1", "Y: expected an integer"),
    ("voxel 2 0 2\n", "line 1", "Y must be a positive"),
    ("voxel 2 2 2\n0 0\n", "line 2", "three integers"),
    ("voxel 2 2 2\n0 0 0\n1 a 0\n", "line 3", "y: expected an integer"),
    ("voxel 2 2 2\n\n0 0 2\n", "line 3", "z = 2 lies outside the map; allowed 0..1"),
    ("voxel 2 2 2\n0 -1 0\n", "line 2", "y = -1 lies outside"),
    ("voxel 5000 5000 5000\n", "line 1", "at most"),
])
def test_3dmap_errors(text, where, says):
    with pytest.raises(InputError) as e:
        parse_3dmap(text, source="m.3dmap")
    assert e.value.field == where and says in e.value.message and "\n" not in str(e.value)


def test_3dscen_round_trip(tmp_path):
    probs = [VoxelScenario(0, "a.3dmap", (0, 1, 2), (3, 4, 5), 6.123456, 1.25),
             VoxelScenario(1, "a.3dmap", (1, 1, 1), (0, 0, 0), 1.732051, 1.0)]
    write_3dscen(tmp_path / "a.3dmap.3dscen", "a.3dmap", probs)
    name, back = read_3dscen(tmp_path / "a.3dmap.3dscen")
    assert name == "a.3dmap" and back == probs
    assert dump_3dscen(name, back) == (tmp_path / "a.3dmap.3dscen").read_text()


@pytest.mark.parametrize("text, where, says", [
    ("version 2\n", "line 1", "version 1"),
    ("version 1\n", "line 2", "map file name"),
    ("version 1\na.3dmap\n1 2 3 4 5 6 7\n", "line 3", "expected 8 columns"),
    ("version 1\na.3dmap\n1 2 x 4 5 6 7 1\n", "line 3", "start z: expected an integer"),
    ("version 1\na.3dmap\n1 2 3 4 5 6 -7 1\n", "line 3", "optimal length: expected a number >= 0"),
    ("version 1\na.3dmap\n1 -2 3 4 5 6 7 1\n", "line 3", "start y: must be >= 0"),
])
def test_3dscen_errors(text, where, says):
    with pytest.raises(InputError) as e:
        parse_3dscen(text, source="s.3dscen")
    assert e.value.field == where and says in e.value.message


def test_cli_errors_exit_2(tmp_path, capsys):
    (tmp_path / "bad.3dmap").write_text("voxel 2 2 2\n0 0 9\n")
    assert main(["convert", str(tmp_path / "bad.3dmap"), str(tmp_path / "x.npy")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "line 2" in err and "allowed 0..1" in err
    np.save(tmp_path / "f.npy", np.zeros((2, 2)))
    assert main(["convert", str(tmp_path / "f.npy"), str(tmp_path / "x.3dmap")]) == 2
    assert "3-D array" in capsys.readouterr().err
    assert main(["convert", str(tmp_path / "f.npy"), str(tmp_path / "x.map")]) == 2
    assert "2D" in capsys.readouterr().err
