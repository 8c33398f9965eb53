"""Map formats: MovingAI benchmarks, ROS map_server / nav2 map YAML, and images.

Every reader returns an obstacle grid: a boolean array of shape ``(H, W)``,
``True`` where a cell is blocked, indexed ``[y, x]`` with cell ``(x, y) =
(column, row)`` and row 0 the first (top) row, the convention of
:mod:`swarmpath.cells`. Every malformed or truncated file raises one
:class:`~swarmpath.errors.InputError` naming the file, the line or field and
what was expected. :func:`detect_kind` and :func:`load_map_source` are what
:func:`swarmpath.sources.load_source` uses to read a map.

MovingAI
--------
The format of the grid benchmarks of https://movingai.com (Sturtevant 2012)::

    type octile
    height 50
    width 182
    map
    @@@@...        <- H rows of W characters, row 0 first

Passable characters are ``.`` ``G`` ``S``; blocked ones ``@`` ``O`` ``T``
``W``. A scenario file (``.scen``) starts with ``version 1`` and holds one
problem a line, tab-separated: bucket, map file, map width, map height,
start x, start y, goal x, goal y, optimal length. The optimal length is over
8-connected moves (1 straight, sqrt 2 diagonal) that never cut a blocked
corner, the rule of :mod:`swarmpath.geodesic`; the files print it with 6
significant digits.

ROS map YAML
------------
The map of ROS ``map_server`` and nav2 ``map_server``: a YAML file with the
keys ``image`` (the image file, relative to the YAML file), ``resolution``
(metres per cell), ``origin`` (``[x, y, yaw]``), ``negate`` (0/1),
``occupied_thresh``, ``free_thresh`` (all required) and ``mode``
(``trinary``, the default, ``scale`` or ``raw``). Images are PGM (P2 or P5,
read here) or anything Pillow reads (PNG, BMP, ...). The pixels are turned
into occupancy as ROS 1 ``map_server`` does (``image_loader.cpp``):

* the pixel's value is the mean of its colour channels; in ``trinary`` mode
  an alpha channel is averaged in too (map_server's "existing behaviour");
  PGM samples with ``maxval`` below 255 are scaled to 0..255 as SDL_image
  does (``v * 255 // maxval``), 16-bit samples are rounded to 0..255;
* with ``negate`` the value becomes ``255 - value``; the probability of
  occupancy is then ``p = (255 - value) / 255``;
* ``p > occupied_thresh`` is occupied (100), ``p < free_thresh`` is free
  (0), anything else is unknown (-1) in ``trinary`` mode and a graded value
  ``1 + 98 * ratio`` in ``scale`` mode (unknown when fully transparent);
* in ``raw`` mode the value itself is the occupancy (0..100, other values
  unknown) and ``p = value / 100``.

swarmpath plans on free cells only: **a cell is free when ``p <
free_thresh``; occupied, in-between and unknown cells are all blocked**.
:attr:`RosMap.occupancy` keeps the OccupancyGrid values (-1, 0..100).

*Coordinates.* Image row 0 is the top of the map and is grid row 0 here;
cells stay ``(column, row)``. ROS puts the lower-left pixel first: our cell
``(x, y)`` is OccupancyGrid cell ``(x, H - 1 - y)``, and ``origin = [ox, oy,
yaw]`` is the pose of the lower-left corner of the image in the map frame
(x right, y up). With ``yaw = 0`` (most tools ignore yaw) the centre of our
cell ``(x, y)`` lies at::

    ( ox + (x + 0.5) * resolution,  oy + (H - y - 0.5) * resolution )  metres

and a swarmpath world point ``(u, v)`` (metres from the top-left corner,
``v`` down; :class:`~swarmpath.sources.Source` ``resolution`` is ``1 /
resolution`` cells per metre) is the ROS point ``(ox + u, oy + H * resolution
- v)``. A non-zero yaw rotates these offsets about ``(ox, oy)``.
:func:`write_ros` writes occupied cells as 0 and free cells as 254 in a P5
PGM with ``negate: 0``, ``occupied_thresh: 0.65``, ``free_thresh: 0.196``
(map_saver's values).

Images
------
A plain PNG/BMP/PGM drawing: pixels darker than a threshold (luminance
``0.299 R + 0.587 G + 0.114 B < threshold``, default 128) are blocked;
transparent pixels count as white (free).

>>> import numpy as np, tempfile, pathlib
>>> blocked = np.array([[True, False, False], [False, False, True]])
>>> path = pathlib.Path(tempfile.mkdtemp()) / "tiny.map"
>>> _ = write_movingai(path, blocked)
>>> path.read_text()
'type octile\\nheight 2\\nwidth 3\\nmap\\n@..\\n..@\\n'
>>> bool((read_movingai(path) == blocked).all())
True
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .arena import MAX_CELLS, MAX_SIDE
from .errors import InputError
from .outputs import atomic_write_bytes, atomic_write_text, atomic_write_with

if TYPE_CHECKING:  # pragma: no cover
    from .sources import Source

#: Map file extensions and the kind each holds (a ``.yaml`` is a ROS map when
#: its top level has an ``image`` key, otherwise an arena file).
MAP_EXTENSIONS = {".map": "movingai", ".yaml": "ros", ".yml": "ros", ".png": "image", ".bmp": "image",
                  ".pgm": "image"}
#: The kinds :func:`detect_kind` tells apart.
KINDS = ("arena", "movingai", "ros", "image")
_ARENA_EXTENSIONS = (".toml", ".json", ".yaml", ".yml")

#: Characters of a passable MovingAI cell.
MOVINGAI_PASSABLE = ".GS"
#: Characters of a blocked MovingAI cell.
MOVINGAI_BLOCKED = "@OTW"

# byte -> 0 passable, 1 blocked, 2 not allowed
_MOVINGAI_TABLE = np.full(256, 2, dtype=np.uint8)
_MOVINGAI_TABLE[[ord(c) for c in MOVINGAI_PASSABLE]] = 0
_MOVINGAI_TABLE[[ord(c) for c in MOVINGAI_BLOCKED]] = 1
_ALLOWED_CHARS = f"passable {' '.join(MOVINGAI_PASSABLE)}, blocked {' '.join(MOVINGAI_BLOCKED)}"


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise InputError("no such file", source=str(path)) from None
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror or e}", source=str(path)) from None


def _check_grid_size(width: int, height: int, source: str, field: str) -> None:
    if width > MAX_SIDE or height > MAX_SIDE or width * height > MAX_CELLS:
        raise InputError(
            f"the map has {width} x {height} = {width * height} cells; at most {MAX_CELLS} cells "
            f"and {MAX_SIDE} per side are allowed",
            source=source, field=field,
        )


def _as_blocked(blocked: np.ndarray, name: str = "blocked") -> np.ndarray:
    b = np.asarray(blocked)
    if b.ndim != 2 or b.shape[0] < 1 or b.shape[1] < 1:
        raise InputError(f"must be a 2-D array of shape (H, W) with H, W >= 1, got shape {b.shape}", field=name)
    if b.dtype != bool:
        if not np.isin(b, (0, 1)).all():
            raise InputError("must hold only booleans (True = blocked)", field=name)
        b = b.astype(bool)
    return b


# --------------------------------------------------------------------------- MovingAI .map


def _header_value(line: str, key: str, lineno: int, source: str) -> int:
    parts = line.split()
    if len(parts) != 2 or parts[0] != key:
        raise InputError(f"expected '{key} N', got {line.strip()[:60]!r}", source=source, field=f"line {lineno}")
    try:
        value = int(parts[1])
    except ValueError:
        value = 0
    if value < 1:
        raise InputError(f"{key} must be a positive integer, got {parts[1][:20]!r}", source=source, field=f"line {lineno}")
    return value


def parse_movingai(text: str, *, source: str = "map") -> np.ndarray:
    """Parse MovingAI map text into a blocked grid.

    Parameters
    ----------
    text : str
        The whole file (``\\n`` or ``\\r\\n`` line ends).
    source : str
        The file name used in error messages.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool, True where blocked.
    """
    lines = text.split("\n")
    lines = [ln[:-1] if ln.endswith("\r") else ln for ln in lines]
    if not text.strip():
        raise InputError("the file is empty; expected the header 'type octile', 'height H', 'width W', 'map'",
                         source=source)
    first = lines[0].split()
    if first != ["type", "octile"]:
        raise InputError(f"expected 'type octile', got {lines[0].strip()[:60]!r}", source=source, field="line 1")
    dims: dict[str, int] = {}
    i = 1
    while True:
        if i >= len(lines) or (i == len(lines) - 1 and not lines[i]):
            missing = [k for k in ("height", "width") if k not in dims] or ["map"]
            raise InputError(f"the header ends early; expected '{missing[0]}' at line {i + 1}", source=source,
                             field=f"line {i + 1}")
        word = lines[i].split()[:1]
        if word == ["map"] and lines[i].strip() == "map":
            if "height" not in dims or "width" not in dims:
                missing = "height" if "height" not in dims else "width"
                raise InputError(f"expected '{missing} N' before 'map'", source=source, field=f"line {i + 1}")
            break
        if word and word[0] in ("height", "width") and word[0] not in dims:
            dims[word[0]] = _header_value(lines[i], word[0], i + 1, source)
        else:
            want = " or ".join(f"'{k} N'" for k in ("height", "width") if k not in dims) or "'map'"
            raise InputError(f"expected {want}, got {lines[i].strip()[:60]!r}", source=source, field=f"line {i + 1}")
        i += 1
    h, w = dims["height"], dims["width"]
    _check_grid_size(w, h, source, "height")
    first_row = i + 1  # 0-based index of the first map row
    rows = lines[first_row:]
    while rows and not rows[-1].strip():  # the final newline and trailing blank lines
        rows.pop()
    for k, row in enumerate(rows[:h]):
        if len(row) != w:
            raise InputError(f"map row {k} has {len(row)} characters, expected {w} (width {w})",
                             source=source, field=f"line {first_row + k + 1}")
    if len(rows) < h:
        raise InputError(f"expected {h} map rows (height {h}), got {len(rows)}; the file is truncated",
                         source=source, field=f"line {first_row + len(rows) + 1}")
    if len(rows) > h:
        raise InputError(f"more than {h} map rows (height {h}); unexpected text after the last row",
                         source=source, field=f"line {first_row + h + 1}")
    data = "".join(rows).encode("latin-1", errors="replace")  # one byte a character
    codes = _MOVINGAI_TABLE[np.frombuffer(data, dtype=np.uint8)].reshape(h, w)
    bad = np.argwhere(codes == 2)
    if len(bad):
        y, x = (int(v) for v in bad[0])
        raise InputError(f"unknown map character {rows[y][x]!r}; allowed: {_ALLOWED_CHARS}",
                         source=source, field=f"line {first_row + y + 1}, column {x + 1}")
    return codes == 1


def read_movingai(path: str | os.PathLike) -> np.ndarray:
    """Read a MovingAI ``.map`` file.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool, True where blocked (``@ O T W``), False where passable (``. G S``).
    """
    p = Path(path)
    return parse_movingai(_read_bytes(p).decode("latin-1"), source=str(p))


def dump_movingai(blocked: np.ndarray) -> str:
    """The MovingAI text of a blocked grid ``(H, W)``: ``@`` blocked, ``.`` passable."""
    b = _as_blocked(blocked)
    h, w = b.shape
    table = np.array([ord("."), ord("@")], dtype=np.uint8)
    body = "\n".join(table[row.astype(np.uint8)].tobytes().decode("ascii") for row in b)
    return f"type octile\nheight {h}\nwidth {w}\nmap\n{body}\n"


def write_movingai(path: str | os.PathLike, blocked: np.ndarray) -> Path:
    """Write a blocked grid ``(H, W)`` bool as a MovingAI ``.map`` file, atomically."""
    return atomic_write_text(path, dump_movingai(blocked))


# --------------------------------------------------------------------------- MovingAI .scen


@dataclass(frozen=True)
class Scenario:
    """One MovingAI benchmark problem.

    Parameters
    ----------
    row : int
        0-based index of the problem in its ``.scen`` file.
    bucket : int
        The benchmark's difficulty bucket (optimal length // 4 in the standard sets).
    map_name : str
        The map file as the scenario names it (a bare name or a relative path).
    width, height : int
        Size of the map in cells.
    start, goal : tuple of int
        Cells ``(x, y)``.
    optimal : float
        Optimal path length in cells (8-connected, no corner cutting), as printed in the file.
    """

    row: int
    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float


_SCEN_COLUMNS = ("bucket", "map", "map width", "map height", "start x", "start y", "goal x", "goal y",
                 "optimal length")


def _scen_int(value: str, column: str, source: str, where: str, low: int = 0) -> int:
    try:
        v = int(value)
    except ValueError:
        raise InputError(f"{column}: expected an integer, got {value[:30]!r}", source=source, field=where) from None
    if v < low:
        raise InputError(f"{column}: must be >= {low}, got {v}", source=source, field=where)
    return v


def parse_scen(text: str, *, source: str = "scen") -> list[Scenario]:
    """Parse MovingAI scenario text (``version 1`` then tab-separated rows)."""
    lines = text.split("\n")
    if not text.strip():
        raise InputError("the file is empty; expected 'version 1' and then one problem a line", source=source)
    head = lines[0].strip().split()
    if len(head) != 2 or head[0] != "version" or head[1] not in ("1", "1.0"):
        raise InputError(f"expected 'version 1', got {lines[0].strip()[:60]!r}", source=source, field="line 1")
    out: list[Scenario] = []
    for lineno, raw in enumerate(lines[1:], start=2):
        line = raw.rstrip("\r")
        if not line.strip():
            continue
        where = f"line {lineno}"
        cols = line.split("\t")
        if len(cols) != len(_SCEN_COLUMNS):
            raise InputError(
                f"expected {len(_SCEN_COLUMNS)} tab-separated columns ({', '.join(_SCEN_COLUMNS)}), got {len(cols)}",
                source=source, field=where,
            )
        cols = [c.strip() for c in cols]
        bucket = _scen_int(cols[0], "bucket", source, where)
        if not cols[1]:
            raise InputError("map: expected a map file name, got an empty column", source=source, field=where)
        width = _scen_int(cols[2], "map width", source, where, low=1)
        height = _scen_int(cols[3], "map height", source, where, low=1)
        sx, sy, gx, gy = (_scen_int(cols[k], _SCEN_COLUMNS[k], source, where) for k in range(4, 8))
        for name, v, size in (("start x", sx, width), ("start y", sy, height), ("goal x", gx, width),
                              ("goal y", gy, height)):
            if v >= size:
                raise InputError(f"{name}: {v} lies outside the map; allowed 0..{size - 1}", source=source, field=where)
        try:
            optimal = float(cols[8])
        except ValueError:
            optimal = math.nan
        if not (math.isfinite(optimal) and optimal >= 0):
            raise InputError(f"optimal length: expected a number >= 0, got {cols[8][:30]!r}", source=source, field=where)
        out.append(Scenario(len(out), bucket, cols[1], width, height, (sx, sy), (gx, gy), optimal))
    return out


def read_scen(path: str | os.PathLike) -> list[Scenario]:
    """Read a MovingAI ``.scen`` file; ``Scenario.row`` is the problem's 0-based index."""
    p = Path(path)
    data = _read_bytes(p)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(f"not a text file (byte {e.start} is not UTF-8); expected 'version 1' and "
                         "tab-separated rows", source=str(p)) from None
    return parse_scen(text, source=str(p))


def scen_map_path(scen_path: str | os.PathLike, scenario: Scenario) -> Path:
    """The map file of ``scenario``, looked for beside the ``.scen`` file.

    The map column may be a bare name or a relative path (with ``/`` or ``\\``);
    the file is looked for beside the scenario file by its base name, then at
    the relative path from the scenario's folder.

    Raises
    ------
    InputError
        When neither exists.
    """
    folder = Path(scen_path).parent
    base = re.split(r"[\\/]", scenario.map_name)[-1]
    candidates = [folder / base, folder / scenario.map_name.replace("\\", "/")]
    for c in candidates:
        if c.is_file():
            return c
    raise InputError(
        f"map {scenario.map_name!r} of problem {scenario.row} not found; looked for {candidates[0]}",
        source=str(scen_path), field="map",
    )


# --------------------------------------------------------------------------- images and PGM


def _parse_pgm(data: bytes, source: str) -> np.ndarray:
    """Samples ``(H, W)`` float64 on 0..255 of a PGM (P2 or P5) file."""
    magic = data[:2]
    if magic not in (b"P2", b"P5"):
        raise InputError(f"not a PGM image: it starts with {data[:2]!r}, expected P2 or P5", source=source)
    # header: magic, width, height, maxval, separated by whitespace and '#' comments
    tokens: list[int] = []
    pos = 2
    names = ("width", "height", "maxval")
    while len(tokens) < 3:
        while pos < len(data) and (data[pos:pos + 1].isspace() or data[pos:pos + 1] == b"#"):
            if data[pos:pos + 1] == b"#":
                end = data.find(b"\n", pos)
                pos = len(data) if end < 0 else end
            pos += 1
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace() and data[pos:pos + 1] != b"#":
            pos += 1
        word = data[start:pos]
        name = names[len(tokens)]
        if not word:
            raise InputError(f"the PGM header ends before its {name}; the file is truncated", source=source)
        if not word.isdigit() or int(word) < 1:
            raise InputError(f"PGM {name}: expected a positive integer, got {word[:20].decode('latin-1')!r}",
                             source=source)
        tokens.append(int(word))
    w, h, maxval = tokens
    if maxval > 65535:
        raise InputError(f"PGM maxval: must be 1..65535, got {maxval}", source=source)
    _check_grid_size(w, h, source, "")
    n = w * h
    if magic == b"P5":
        body = data[pos + 1:]  # exactly one whitespace character after maxval
        width = 1 if maxval < 256 else 2
        if len(body) < n * width:
            raise InputError(f"the PGM data ends after {len(body) // width} of {n} pixels ({w} x {h}); "
                             "the file is truncated", source=source)
        samples = np.frombuffer(body[:n * width], dtype=np.uint8 if width == 1 else ">u2").astype(np.int64)
    else:
        words = data[pos:].split()
        if len(words) < n:
            raise InputError(f"the PGM data ends after {len(words)} of {n} pixels ({w} x {h}); "
                             "the file is truncated", source=source)
        try:
            samples = np.array([int(v) for v in words[:n]], dtype=np.int64)
        except ValueError:
            bad = next(v for v in words[:n] if not v.isdigit())
            raise InputError(f"PGM pixel: expected an integer 0..{maxval}, got {bad[:20].decode('latin-1')!r}",
                             source=source) from None
    if samples.max(initial=0) > maxval:
        k = int(np.argmax(samples > maxval))
        raise InputError(f"PGM pixel ({k % w}, {k // w}) is {samples[k]}, above maxval {maxval}", source=source)
    samples = samples.reshape(h, w)
    if maxval <= 255:
        return (samples * 255 // maxval).astype(np.float64)
    return np.rint(samples * (255 / maxval))


def _image_samples(path: Path, source: str | None = None) -> np.ndarray:
    """The pixels of an image file as ``(H, W, C)`` float64 samples on 0..255.

    ``C`` is 1 (grey), 2 (grey, alpha), 3 (RGB) or 4 (RGBA). Row 0 is the top row.
    """
    from PIL import Image, UnidentifiedImageError

    src = source or str(path)
    data = _read_bytes(path)
    if data[:2] in (b"P2", b"P5") or path.suffix.lower() == ".pgm":
        return _parse_pgm(data, src)[:, :, None]
    import io

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            img = Image.open(io.BytesIO(data))
        _check_grid_size(img.width, img.height, src, "")
        img.load()
    except InputError:
        raise
    except UnidentifiedImageError:
        raise InputError("not an image file (expected PNG, BMP or PGM data)", source=src) from None
    except (OSError, SyntaxError, ValueError, Image.DecompressionBombError) as e:
        raise InputError(f"cannot decode the image: {e}; the file is damaged or truncated", source=src) from None
    mode = img.mode
    if mode in ("I;16", "I;16B", "I;16L", "I;16N", "I"):
        a = np.asarray(img, dtype=np.float64)
        return np.rint(np.clip(a, 0, 65535) * (255 / 65535))[:, :, None]
    if mode == "F":
        return np.clip(np.asarray(img, dtype=np.float64), 0, 255)[:, :, None]
    if mode in ("L", "LA", "RGB", "RGBA"):
        pass
    elif mode == "1":
        img = img.convert("L")
    elif mode in ("La", "PA") or (mode == "P" and "transparency" in img.info):
        img = img.convert("LA" if mode == "La" else "RGBA")
    elif mode == "RGBa":
        img = img.convert("RGBA")
    else:
        img = img.convert("RGB")
    a = np.asarray(img, dtype=np.float64)
    return a[:, :, None] if a.ndim == 2 else a


def _luminance(samples: np.ndarray) -> np.ndarray:
    """Luminance ``(H, W)`` on 0..255 of ``(H, W, C)`` samples, transparency over white."""
    c = samples.shape[2]
    colour = samples[:, :, :3] if c >= 3 else samples[:, :, :1]
    lum = colour[:, :, 0] if colour.shape[2] == 1 else colour @ np.array([299.0, 587.0, 114.0]) / 1000.0
    if c in (2, 4):
        alpha = samples[:, :, -1] / 255.0
        lum = lum * alpha + 255.0 * (1.0 - alpha)
    return lum


def _check_threshold(threshold: float, source: str | None) -> float:
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not 0 <= threshold <= 256:
        raise InputError(f"must be a number 0..256 (pixels darker than it are blocked), got {threshold!r}",
                         source=source, field="threshold")
    return float(threshold)


def read_image(path: str | os.PathLike, threshold: float = 128) -> np.ndarray:
    """Read a PNG/BMP/PGM image as an obstacle grid: dark pixels are blocked.

    Parameters
    ----------
    path : path-like
        The image; row 0 (top) becomes grid row 0.
    threshold : float
        Pixels with luminance (0..255) below it are blocked; transparent
        pixels count as white.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool, True where blocked.
    """
    p = Path(path)
    t = _check_threshold(threshold, str(p))
    return _luminance(_image_samples(p)) < t


def write_image(path: str | os.PathLike, blocked: np.ndarray) -> Path:
    """Write an obstacle grid ``(H, W)`` as a black (blocked) and white (free) image, atomically.

    The format follows the extension: ``.png``, ``.bmp`` or ``.pgm`` (P5).
    """
    p = Path(path)
    b = _as_blocked(blocked)
    pixels = np.where(b, 0, 255).astype(np.uint8)
    ext = p.suffix.lower()
    if ext == ".pgm":
        return atomic_write_bytes(p, _pgm_bytes(pixels))
    formats = {".png": "PNG", ".bmp": "BMP"}
    if ext not in formats:
        raise InputError(f"unknown image extension {p.suffix!r}; allowed: .png, .bmp, .pgm", source=str(p))
    from PIL import Image

    def writer(tmp: Path) -> None:
        Image.fromarray(pixels).save(tmp, format=formats[ext])

    return atomic_write_with(p, writer)


def _pgm_bytes(pixels: np.ndarray) -> bytes:
    h, w = pixels.shape
    return f"P5\n# CREATOR: swarmpath\n{w} {h}\n255\n".encode("ascii") + pixels.astype(np.uint8).tobytes()


# --------------------------------------------------------------------------- ROS map YAML

#: Occupancy modes of ROS map YAML.
ROS_MODES = ("trinary", "scale", "raw")
#: Keys a ROS map YAML must have (``mode`` is optional, default ``trinary``).
ROS_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
#: What :func:`write_ros` writes: occupied and free pixel values, thresholds.
ROS_OCCUPIED_PIXEL, ROS_FREE_PIXEL = 0, 254
ROS_OCCUPIED_THRESH, ROS_FREE_THRESH = 0.65, 0.196


@dataclass(frozen=True, eq=False)
class RosMap:
    """A ROS map read by :func:`read_ros`.

    Parameters
    ----------
    blocked : numpy.ndarray
        ``(H, W)`` bool, True where blocked (occupied, in-between or unknown); row 0 is the image top.
    occupancy : numpy.ndarray
        ``(H, W)`` int8 OccupancyGrid values: -1 unknown, 0 free .. 100 occupied (image rows, top first).
    resolution : float
        Metres per cell.
    origin : tuple of float
        ``(x, y, yaw)`` of the lower-left image corner in the map frame, metres and radians.
    image : pathlib.Path
        The image file.
    mode : str
        ``trinary``, ``scale`` or ``raw``.
    """

    blocked: np.ndarray
    occupancy: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    image: Path
    mode: str = "trinary"


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _ros_fields(doc, source: str) -> dict:
    if not isinstance(doc, dict):
        raise InputError(f"a ROS map YAML must be a mapping of keys, got {type(doc).__name__}", source=source)
    missing = [k for k in ROS_REQUIRED if k not in doc]
    if missing:
        raise InputError(f"required key is missing; a ROS map YAML needs {', '.join(ROS_REQUIRED)} "
                         "(and optionally mode)", source=source, field=missing[0])
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise InputError(f"expected the image file name, got {image!r}", source=source, field="image")
    res = doc["resolution"]
    if not _is_number(res) or res <= 0:
        raise InputError(f"expected a number > 0 (metres per cell), got {res!r}", source=source, field="resolution")
    origin = doc["origin"]
    if not (isinstance(origin, list) and len(origin) == 3 and all(_is_number(v) for v in origin)):
        raise InputError(f"expected [x, y, yaw], three numbers (metres, metres, radians), got {origin!r}",
                         source=source, field="origin")
    negate = doc["negate"]
    if negate not in (0, 1) or isinstance(negate, float):
        raise InputError(f"expected 0 or 1 (or false/true), got {negate!r}", source=source, field="negate")
    th = {}
    for k in ("occupied_thresh", "free_thresh"):
        v = doc[k]
        if not _is_number(v) or not 0 <= v <= 1:
            raise InputError(f"expected a probability 0..1, got {v!r}", source=source, field=k)
        th[k] = float(v)
    if not th["free_thresh"] < th["occupied_thresh"]:
        raise InputError(f"must be below occupied_thresh ({th['occupied_thresh']:g}), got {th['free_thresh']:g}",
                         source=source, field="free_thresh")
    mode = doc.get("mode", "trinary")
    if mode not in ROS_MODES:
        raise InputError(f"unknown mode {mode!r}; allowed: {', '.join(ROS_MODES)}", source=source, field="mode")
    return dict(image=image, resolution=float(res), origin=tuple(float(v) for v in origin), negate=bool(negate),
                mode=mode, **th)


def ros_occupancy(samples: np.ndarray, *, negate: bool, occupied_thresh: float, free_thresh: float,
                  mode: str = "trinary") -> tuple[np.ndarray, np.ndarray]:
    """OccupancyGrid values and the blocked grid of image samples, as map_server computes them.

    Parameters
    ----------
    samples : numpy.ndarray
        ``(H, W, C)`` pixel samples on 0..255, ``C`` 1 (grey), 2 (grey, alpha), 3 (RGB) or 4 (RGBA).
    negate, occupied_thresh, free_thresh, mode
        The fields of the map YAML.

    Returns
    -------
    occupancy : numpy.ndarray
        ``(H, W)`` int8: -1 unknown, 0 free .. 100 occupied.
    blocked : numpy.ndarray
        ``(H, W)`` bool: True unless the probability of occupancy is below ``free_thresh``.
    """
    c = samples.shape[2]
    has_alpha = c in (2, 4)
    channels = c if (mode == "trinary" or not has_alpha) else c - 1
    value = samples[:, :, :channels].sum(axis=2) / float(channels)
    if negate:
        value = 255 - value
    occ = np.full(value.shape, -1, dtype=np.int8)
    if mode == "raw":
        v = value.astype(np.int64)  # map_server: value = color_avg, stored as an integer
        ok = (v >= 0) & (v <= 100)
        occ[ok] = v[ok]
        return occ, ~(ok & (v / 100.0 < free_thresh))
    p = (255 - value) / 255.0
    occupied = p > occupied_thresh
    free = ~occupied & (p < free_thresh)
    occ[occupied] = 100
    occ[free] = 0
    if mode == "scale":
        alpha = samples[:, :, -1] if has_alpha else np.full(value.shape, 255.0)
        graded = ~occupied & ~free & (alpha >= 1.0)
        ratio = (p[graded] - free_thresh) / (occupied_thresh - free_thresh)
        occ[graded] = (1 + 98 * ratio).astype(np.int8)
    return occ, ~free


def _load_yaml(path: Path):
    import yaml

    data = _read_bytes(path)
    try:
        return yaml.safe_load(data.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise InputError(f"not a text file (byte {e.start} is not UTF-8); expected YAML", source=str(path)) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        raise InputError(f"malformed YAML: {getattr(e, 'problem', None) or e}", source=str(path), field=where) from None


def read_ros(yaml_path: str | os.PathLike) -> RosMap:
    """Read a ROS map_server / nav2 map YAML and its image (see the module notes for the semantics)."""
    p = Path(yaml_path)
    f = _ros_fields(_load_yaml(p), str(p))
    image = Path(f["image"]).expanduser()
    if not image.is_absolute():
        image = p.parent / image
    if not image.is_file():
        raise InputError(f"the image file {str(image)!r} does not exist", source=str(p), field="image")
    samples = _image_samples(image)
    occ, blocked = ros_occupancy(samples, negate=f["negate"], occupied_thresh=f["occupied_thresh"],
                                 free_thresh=f["free_thresh"], mode=f["mode"])
    return RosMap(blocked, occ, f["resolution"], f["origin"], image, f["mode"])


def write_ros(yaml_path: str | os.PathLike, blocked: np.ndarray, *, resolution: float = 1.0,
              origin: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Path:
    """Write a ROS map: ``NAME.yaml`` and its image ``NAME.pgm`` beside it, each atomically.

    Parameters
    ----------
    yaml_path : path-like
        The ``.yaml``/``.yml`` file; the PGM gets the same name with ``.pgm``.
    blocked : numpy.ndarray
        ``(H, W)`` bool, True where blocked (written as 0), free cells as 254.
    resolution : float
        Metres per cell.
    origin : tuple of float
        ``(x, y, yaw)`` of the lower-left image corner, metres and radians.

    Returns
    -------
    pathlib.Path
        The YAML file.
    """
    p = Path(yaml_path)
    if p.suffix.lower() not in (".yaml", ".yml"):
        raise InputError(f"a ROS map is written as .yaml or .yml, got {p.suffix!r}", source=str(p))
    b = _as_blocked(blocked)
    if not _is_number(resolution) or resolution <= 0:
        raise InputError(f"expected a number > 0 (metres per cell), got {resolution!r}", field="resolution")
    if len(origin) != 3 or not all(_is_number(v) for v in origin):
        raise InputError(f"expected (x, y, yaw), three numbers, got {origin!r}", field="origin")
    image = p.with_suffix(".pgm")
    atomic_write_bytes(image, _pgm_bytes(np.where(b, ROS_OCCUPIED_PIXEL, ROS_FREE_PIXEL)))
    ox, oy, yaw = (float(v) for v in origin)
    text = (
        f"image: {image.name}\n"
        "mode: trinary\n"
        f"resolution: {float(resolution)!r}\n"
        f"origin: [{ox!r}, {oy!r}, {yaw!r}]\n"
        "negate: 0\n"
        f"occupied_thresh: {ROS_OCCUPIED_THRESH!r}\n"
        f"free_thresh: {ROS_FREE_THRESH!r}\n"
    )
    return atomic_write_text(p, text)


# --------------------------------------------------------------------------- detection and sources


def detect_kind(path: str | os.PathLike) -> str:
    """``"arena"``, ``"movingai"``, ``"ros"`` or ``"image"``, from the extension (and content for YAML).

    A ``.yaml``/``.yml`` file whose top level has an ``image`` key is a ROS
    map, any other one an arena file (a malformed one too: the arena reader
    reports it).
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext in (".yaml", ".yml"):
        try:
            doc = _load_yaml(p)
        except InputError:
            if not p.exists():
                raise
            return "arena"
        return "ros" if isinstance(doc, dict) and "image" in doc else "arena"
    if ext in _ARENA_EXTENSIONS:
        return "arena"
    if ext in MAP_EXTENSIONS:
        return MAP_EXTENSIONS[ext]
    raise InputError(
        f"unknown input extension {p.suffix!r}; allowed: arena files {', '.join(_ARENA_EXTENSIONS)}, "
        "MovingAI .map, ROS map .yaml/.yml, images .png .bmp .pgm",
        source=str(p),
    )


def load_map_source(path: str | os.PathLike, kind: str) -> "Source":
    """A :class:`~swarmpath.sources.Source` of a map (``kind`` ``movingai``, ``ros`` or ``image``).

    The source has no arena (maps carry no zones). Its ``resolution`` is in
    cells per unit: 1 for MovingAI maps and images, ``1 / resolution`` cells
    per metre for ROS maps.
    """
    from .sources import Source

    p = Path(path)
    if kind == "movingai":
        return Source(str(p), kind, read_movingai(p), None, 1.0)
    if kind == "ros":
        m = read_ros(p)
        return Source(str(p), kind, m.blocked, None, 1.0 / m.resolution)
    if kind == "image":
        return Source(str(p), kind, read_image(p), None, 1.0)
    raise InputError(f"unknown map kind {kind!r}; allowed: movingai, ros, image", source=str(p))
