"""MovingAI grid maps (``.map``) and scenario files (``.scen``).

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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...outputs import atomic_write_text
from .files import _as_blocked, _check_grid_size, _read_bytes

#: Characters of a passable MovingAI cell.
MOVINGAI_PASSABLE = ".GS"
#: Characters of a blocked MovingAI cell.
MOVINGAI_BLOCKED = "@OTW"

# byte -> 0 passable, 1 blocked, 2 not allowed
_MOVINGAI_TABLE = np.full(256, 2, dtype=np.uint8)
_MOVINGAI_TABLE[[ord(c) for c in MOVINGAI_PASSABLE]] = 0
_MOVINGAI_TABLE[[ord(c) for c in MOVINGAI_BLOCKED]] = 1
_ALLOWED_CHARS = f"passable {' '.join(MOVINGAI_PASSABLE)}, blocked {' '.join(MOVINGAI_BLOCKED)}"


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
    """Parse MovingAI scenario text (``version 1`` then tab-separated rows).

    The file holds no count of its rows, so one cut exactly at a line end reads as a
    scenario with fewer problems; one cut inside a line is refused (every line, the last
    one too, must end with a line end, and every row needs its nine columns).
    """
    lines = text.split("\n")
    if not text.strip():
        raise InputError("the file is empty; expected 'version 1' and then one problem a line", source=source)
    head = lines[0].strip().split()
    if len(head) != 2 or head[0] != "version" or head[1] not in ("1", "1.0"):
        raise InputError(f"expected 'version 1', got {lines[0].strip()[:60]!r}", source=source, field="line 1")
    if not text.endswith("\n"):  # the file has no count of its rows: a cut inside the last one shows only here
        raise InputError(f"the last line ({lines[-1].strip()[:40]!r}) has no line end: the file is cut short; a "
                         "complete file ends every line, the last one too, with a line end", source=source,
                         field=f"line {len(lines)}")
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


def dump_scen(problems: list[Scenario]) -> str:
    """The MovingAI ``.scen`` text of ``problems`` (``version 1``, then one tab-separated row each;
    lengths with 8 decimals, as the benchmark files print them)."""
    rows = [f"{p.bucket}\t{p.map_name}\t{p.width}\t{p.height}\t{p.start[0]}\t{p.start[1]}\t"
            f"{p.goal[0]}\t{p.goal[1]}\t{p.optimal:.8f}" for p in problems]
    return "version 1\n" + "".join(r + "\n" for r in rows)


def write_scen(path: str | os.PathLike, problems: list[Scenario]) -> Path:
    """Write a MovingAI ``.scen`` file, atomically."""
    return atomic_write_text(path, dump_scen(problems))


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
