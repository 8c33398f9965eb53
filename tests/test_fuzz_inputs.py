"""Fuzzing every input parser: damaged copies of valid shipped files are read, or refused with one line.

Every reader (arena TOML/JSON/YAML, 2D and 3D; MovingAI ``.map`` and ``.scen``; ROS map
YAML and its PGM; PNG, BMP and PGM images; ``.3dmap``, ``.3dscen`` and ``.npy`` volumes)
gets mutations of a valid file drawn by hypothesis: cut at any byte or at a line end,
bytes overwritten, junk inserted, a number of the header scaled or replaced by a huge,
negative or non-integer one, the whole file emptied or replaced by binary junk. The
property: the file is read, or the reader raises one
:class:`~swarmpath.errors.InputError` that names the file on one line; nothing else
(no other exception, no warning: the test run turns warnings into errors). Every
refused file is also given to the command line, in-process: exit status 2, exactly one
line on stderr, the same line the library gave, and nothing written into ``--out``.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmpath.bench.scenarios import load_scenarios
from swarmpath.cli import main
from swarmpath.errors import InputError
from swarmpath.world.arena_file import dump_arena_text, load_arena
from swarmpath.world.maps import read_movingai, write_image
from swarmpath.world.maps.voxel import write_volume
from swarmpath.world.sources import load_source

#: The same examples every run (a failure is the code's, not the draw's); ``SWARMPATH_FUZZ_EXPLORE=1``
#: draws new ones each run.
DERANDOMIZE = not os.environ.get("SWARMPATH_FUZZ_EXPLORE")
ROOT = Path(__file__).parent.parent
DATA = ROOT / "tests" / "data"

#: Examples per parser target.
FUZZ_EXAMPLES = 60


def _seed_files(folder: Path) -> dict[str, Path]:
    """Valid files of every format, written into ``folder`` (with the files they refer to)."""
    folder.mkdir(parents=True, exist_ok=True)
    out: dict[str, Path] = {}
    for p in sorted((ROOT / "examples" / "arenas").glob("*.toml")) + [ROOT / "examples" / "voxels" / "dome.toml"]:
        out[p.name] = Path(shutil.copy(p, folder / p.name))
    for name, src in (("cavity", ROOT / "examples" / "arenas" / "cavity.toml"),
                      ("dome", ROOT / "examples" / "voxels" / "dome.toml")):
        arena = load_arena(src)
        for fmt in ("json", "yaml"):
            (folder / f"{name}.{fmt}").write_text(dump_arena_text(arena, fmt))
            out[f"{name}.{fmt}"] = folder / f"{name}.{fmt}"
    for name in ("tiny.map", "cave128.map", "tiny.map.scen", "ros_tiny.yaml", "ros_tiny.pgm"):
        out[name] = Path(shutil.copy(DATA / name, folder / name))
    for name in ("cup32.3dmap", "cup32.3dmap.3dscen"):
        out[name] = Path(shutil.copy(ROOT / "examples" / "voxels" / name, folder / name))
    cave = read_movingai(DATA / "cave128.map")
    for ext in (".png", ".bmp", ".pgm"):
        out[f"cave{ext}"] = write_image(folder / f"cave{ext}", cave)
    rng = np.random.default_rng(0)
    out["volume.npy"] = write_volume(folder / "volume.npy", rng.random((4, 5, 6)) < 0.3)
    return out



@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> dict[str, Path]:
    return _seed_files(tmp_path_factory.mktemp("seeds"))


def load(path: Path) -> object:
    """Read ``path`` as the command line would: a scenario with its map, anything else as a source."""
    name = path.name.lower()
    if name.endswith(".scen") or name.endswith(".3dscen"):
        return load_scenarios([path])
    return load_source(path)


_HUGE = [b"0", b"-1", b"-7", b"1000000000000", b"99999999999999999999999", b"1e308", b"nan", b"1.5", b"x",
         b"1" + b"0" * 5000]


@st.composite
def mutations(draw, data: bytes) -> tuple[str, bytes]:
    """``(what was done, the damaged bytes)`` of a valid file's bytes."""
    kind = draw(st.sampled_from(["cut", "cut at a line end", "overwrite", "insert", "number", "empty", "junk",
                                 "latin-1"]))
    n = len(data)
    if kind == "cut":
        return kind, data[:draw(st.integers(0, max(n - 1, 0)))]
    if kind == "cut at a line end":
        ends = [m.end() for m in re.finditer(b"\n", data)][:-1] or [0]
        return kind, data[:draw(st.sampled_from(ends))]
    if kind == "overwrite":
        b = bytearray(data)
        for _ in range(draw(st.integers(1, 6))):
            b[draw(st.integers(0, n - 1))] = draw(st.integers(0, 255))
        return kind, bytes(b)
    if kind == "insert":
        at = draw(st.integers(0, n))
        return kind, data[:at] + draw(st.binary(min_size=1, max_size=40)) + data[at:]
    if kind == "number":  # a number of the file, most often one of the first (the header's)
        numbers = list(re.finditer(rb"\d+(\.\d+)?", data))
        if not numbers:
            return kind, data
        m = numbers[draw(st.integers(0, min(len(numbers), 12) - 1))] if draw(st.booleans()) else \
            numbers[draw(st.integers(0, len(numbers) - 1))]
        new = draw(st.sampled_from(_HUGE) | st.integers(2, 1000).map(lambda k: str(int(float(m.group())) * k).encode()))
        return kind, data[:m.start()] + new + data[m.end():]
    if kind == "empty":
        return kind, b""
    if kind == "latin-1":  # a byte that is not UTF-8 somewhere
        at = draw(st.integers(0, n))
        return kind, data[:at] + b"\xe9\xff" + data[at:]
    return kind, draw(st.binary(min_size=1, max_size=400))


def _cli_args(path: Path, out: Path) -> list[str]:
    name = path.name.lower()
    if name.endswith(".scen") or name.endswith(".3dscen"):
        return ["bench", str(path), "--out", str(out / "bench.csv"), "-q", "--jobs", "1"]
    return ["run", str(path), "--out", str(out), "-q", "--no-figures", "--steps", "5"]


def check_refused_by_cli(path: Path, message: str, out: Path, capsys) -> None:
    """The command line refuses ``path``: exit 2, the library's one line on stderr, nothing in ``out``."""
    capsys.readouterr()
    rc = main(_cli_args(path, out))
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert rc == 2, (rc, captured.err)
    assert lines == [f"error: {message}"], captured.err
    assert "Traceback" not in captured.err + captured.out
    assert not out.exists() or not any(out.iterdir()), sorted(out.iterdir())


TARGETS = ["paper_figure1.toml", "cavity.toml", "cluttered.toml", "cavity.json", "cavity.yaml", "dome.toml",
           "dome.json", "dome.yaml", "tiny.map", "cave128.map", "tiny.map.scen", "ros_tiny.yaml", "ros_tiny.pgm",
           "cave.png", "cave.bmp", "cave.pgm", "cup32.3dmap", "cup32.3dmap.3dscen", "volume.npy"]
#: Cases run per target, and how many of them the readers refused (filled as the tests run; printed by
#: ``pytest -s``: the figures of docs/reliability.md).
FIGURES: dict[str, list[int]] = {}


@pytest.mark.slow
@pytest.mark.parametrize("target", TARGETS)
def test_damaged_file_is_read_or_refused_in_one_line(target, seeds, tmp_path_factory, capsys):
    original = seeds[target]
    data = original.read_bytes()
    figures = FIGURES.setdefault(target, [0, 0])

    @settings(max_examples=FUZZ_EXAMPLES, deadline=None, database=None, derandomize=DERANDOMIZE,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                     HealthCheck.data_too_large])
    @given(mutations(data))
    def case(mutation):
        what, damaged = mutation
        folder = tmp_path_factory.mktemp("case")
        for p in original.parent.iterdir():  # the files it refers to (the map of a .scen, the image of a YAML)
            if p != original:
                shutil.copy(p, folder / p.name)
        path = folder / original.name
        path.write_bytes(damaged)
        figures[0] += 1
        try:
            load(path)
        except InputError as e:
            message = e.describe()
            assert "\n" not in message and "\r" not in message, (what, message)
            assert str(path) in message or (e.source and Path(e.source).name in message), (what, message)
            figures[1] += 1
            check_refused_by_cli(path, message, folder / "out", capsys)

    case()


# --------------------------------------------------------------------------- damage that must be refused
def _cut_lines(text: str, keep: int) -> str:
    return "".join(text.splitlines(keepends=True)[:keep])


@pytest.mark.parametrize("name, make, says", [
    ("a.map", lambda: "type octile\nheight 10\nwidth 10\nmap\n" + "..........\n" * 9, "expected 10 map rows"),
    ("a.map", lambda: "type octile\nheight 2\nwidth 10\nmap\n..........\n.........\n", "has 9 characters"),
    ("a.map", lambda: "type octile\nheight 1000000000000\nwidth 1000000000000\nmap\n", "at most"),
    ("a.map", lambda: "type octile\nheight 99999999999999999999999999\nwidth 1\nmap\n.\n", "at most"),
    ("a.3dmap", lambda: "voxel 1000000000000 1000000000000 1000000000000\n", "at most"),
    ("a.3dmap", lambda: "voxel 4 4 4\n0 0 0\n3 3 4\n", "lies outside"),
    ("a.3dmap", lambda: "voxel 4 4 4\n0 0 0\n3 3 3", "no line end"),
    ("a.3dmap", lambda: (ROOT / "examples/voxels/cup32.3dmap").read_text()[:-2], "no line end"),
    ("a.3dscen", lambda: "version 1\ncup32.3dmap\n1 1 1 30 30 30 61.14", "no line end"),
    ("a.scen", lambda: "version 1\n0\ttiny.map\t5\t4\t1\t1\t3\t1\t2.0", "no line end"),
    ("a.pgm", lambda: b"P5\n1000000000000 1000000000000\n255\n", "at most"),
    ("a.pgm", lambda: b"P5\n4 4\n255\n" + bytes(10), "truncated"),
    ("a.pgm", lambda: b"P2\n2 1\n255\n1 99999999999999999999999\n", "above maxval"),
    ("a.pgm", lambda: b"P2\n2 1\n255\n1 -5\n", "expected an integer"),
    ("a.png", lambda: _png_header(10**9, 10**9), "at most"),
    ("a.png", lambda: _png_header(20000, 10), "at most"),
    ("a.png", lambda: _png_bytes()[:50], "truncated"),
    ("a.toml", lambda: "width = 1" + "0" * 5000, "too many digits"),
    ("a.json", lambda: "[" * 100000, "nested too deeply"),
    ("a.yaml", lambda: "width: &a [*a]\n", "nests deeper"),
    ("a.yaml", lambda: "name: x\n\x1c", "at character 9"),
    ("a.toml", lambda: "", "required field is missing"),
    ("a.npy", lambda: b"\x93NUMPY\x01\x00", "not a NumPy"),
])
def test_damage_is_refused_before_allocating(name, make, says, tmp_path, capsys):
    content = make()
    path = tmp_path / name
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    if name.endswith(".scen"):
        shutil.copy(DATA / "tiny.map", tmp_path / "tiny.map")
    if name.endswith(".3dscen"):
        shutil.copy(ROOT / "examples/voxels/cup32.3dmap", tmp_path / "cup32.3dmap")
    tracemalloc.start()
    try:
        with pytest.raises(InputError) as e:
            load(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    message = e.value.describe()
    assert says in message and str(path) in message and "\n" not in message, message
    assert peak < 64 * 2**20, f"{peak / 2**20:.0f} MiB allocated to refuse {name}"
    check_refused_by_cli(path, message, tmp_path / "out", capsys)


def _png_bytes() -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.zeros((40, 30), np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def _png_header(width: int, height: int) -> bytes:
    """A PNG whose header declares ``width x height`` grey pixels (and holds no pixel data)."""
    import struct
    import zlib

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"")) + chunk(b"IEND", b"")


def test_a_cut_at_a_line_end_of_a_3dmap_reads_as_a_smaller_map(seeds):
    """What the format cannot tell: a ``.3dmap`` cut exactly at a line end is a valid map with
    fewer blocked voxels (the module notes say so); cut inside its last line, it is refused."""
    text = seeds["cup32.3dmap"].read_text()
    lines = text.splitlines(keepends=True)
    from swarmpath.world.maps.voxel import parse_3dmap

    assert parse_3dmap(text).sum() == len(lines) - 1
    assert parse_3dmap(_cut_lines(text, 500)).sum() == 499
    with pytest.raises(InputError, match="no line end"):
        parse_3dmap(text[:-1])


def test_zz_print_figures():
    """The fuzz's figures (``pytest -s tests/test_fuzz_inputs.py``): cases per file, and how many were refused."""
    for target, (cases, refused) in FIGURES.items():
        print(f"{target}: {cases} damaged copies, {refused} refused in one line, {cases - refused} read")
    assert all(refused <= cases for cases, refused in FIGURES.values())
