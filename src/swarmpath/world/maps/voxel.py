"""MovingAI voxel maps (``.3dmap``), their scenarios (``.3dscen``) and NumPy volumes (``.npy``).

The format of the Warframe voxel benchmarks of https://movingai.com (Brewer and
Sturtevant, SoCS 2018)::

    voxel 4 3 2          <- the header: voxel X Y Z
    0 0 0                <- one blocked voxel "x y z" a line, 0-based
    3 2 1

A scenario file::

    version 1
    tiny.3dmap           <- the map file
    0 1 0 3 2 1 4.8637 1.05   <- sx sy sz gx gy gz optimal-length ratio

*Truncation.* Neither file says how many lines it holds, so a file cut exactly at the
end of a line reads as a valid map with fewer blocked voxels (or a scenario with fewer
problems): no reader can tell it from a smaller file. What can be told is refused: the
text must end with a line end (a file cut inside its last line does not; every writer
of these files, ours included, ends each line with one), every voxel line must hold
three integers inside the header's size, and every scenario line its eight columns.

The optimal length is over 26-connected moves (costs 1, sqrt 2, sqrt 3) whose box
is free (:mod:`swarmpath.search.geodesic`); the ratio is the benchmark's
heuristic ratio, read and written but not used. A volume is a boolean ``.npy``
array indexed ``[z, y, x]`` (True blocked). Every reader returns bool
``(Z, Y, X)``; every malformed file raises one
:class:`~swarmpath.errors.InputError` naming the file, the line and the field.

>>> import numpy as np, tempfile, pathlib
>>> b = np.zeros((2, 3, 4), bool); b[1, 2, 3] = b[0, 0, 0] = True
>>> path = pathlib.Path(tempfile.mkdtemp()) / "tiny.3dmap"
>>> _ = write_3dmap(path, b)
>>> path.read_text()
'voxel 4 3 2\\n0 0 0\\n3 2 1\\n'
>>> bool((read_3dmap(path) == b).all())
True
"""

from __future__ import annotations

import io
import math
import os
import re
import tokenize
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...outputs import atomic_write_bytes, atomic_write_text
from ..grid import MAX_VOXELS, check_blocked, check_volume_size
from .files import _read_bytes

#: Extensions of the voxel formats and their kinds.
VOXEL_EXTENSIONS = {".3dmap": "voxelmap", ".npy": "volume"}
#: Scenario file endings, longest first (``NAME.3dmap.3dscen`` is the benchmarks' own).
SCEN3D_SUFFIXES = (".3dmap.3dscen", ".3dscen")


def _text(path: Path) -> str:
    data = _read_bytes(path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(f"not a text file (byte {e.start} is not UTF-8)", source=str(path)) from None


def _check_line_end(text: str, source: str, what: str) -> None:
    """Refuse text whose last line has no line end: the file was cut inside that line."""
    if text and not text.endswith("\n"):
        last = text.count("\n") + 1
        raise InputError(f"the last line ({text.rsplit(chr(10), 1)[-1].strip()[:40]!r}) has no line end: the file "
                         f"is cut short; {what}", source=source, field=f"line {last}")


def _ints(parts: list[str], names: tuple[str, ...], source: str, where: str) -> list[int]:
    out = []
    for word, name in zip(parts, names):
        try:
            out.append(int(word))
        except ValueError:
            raise InputError(f"{name}: expected an integer, got {word[:30]!r}", source=source, field=where) from None
    return out


def parse_3dmap(text: str, *, source: str = "3dmap") -> np.ndarray:
    """Parse ``.3dmap`` text into a blocked volume bool ``(Z, Y, X)``.

    Refused with one :class:`~swarmpath.errors.InputError`: a header other than
    ``voxel X Y Z`` with positive sizes (within :data:`~swarmpath.world.grid.MAX_VOXELS`,
    checked before anything is allocated), a voxel line that is not three integers inside
    the size, and text whose last line has no line end (see *Truncation* in the module notes).
    """
    lines = text.split("\n")
    if not text.strip():
        raise InputError("the file is empty; expected the header 'voxel X Y Z'", source=source)
    head = lines[0].split()
    if len(head) != 4 or head[0] != "voxel":
        raise InputError(f"expected 'voxel X Y Z', got {lines[0].strip()[:60]!r}", source=source, field="line 1")
    xs, ys, zs = _ints(head[1:], ("X", "Y", "Z"), source, "line 1")
    for name, v in (("X", xs), ("Y", ys), ("Z", zs)):
        if v < 1:
            raise InputError(f"{name} must be a positive integer, got {v}", source=source, field="line 1")
    check_volume_size(xs, ys, zs, source, "line 1")
    _check_line_end(text, source, "a complete file ends every line, the last one too, with a line end")
    body = [ln.strip() for ln in lines[1:]]
    rows = [(k + 2, ln) for k, ln in enumerate(body) if ln]
    blocked = np.zeros((zs, ys, xs), dtype=bool)
    if not rows:
        return blocked
    try:
        vox = np.loadtxt(io.StringIO("\n".join(ln for _, ln in rows)), dtype=np.int64, ndmin=2)
    except ValueError:
        vox = None
    if vox is None or vox.shape[1] != 3:
        for lineno, ln in rows:  # find the first bad line, for the message
            parts = ln.split()
            if len(parts) != 3:
                raise InputError(f"expected three integers 'x y z', got {ln[:60]!r}", source=source,
                                 field=f"line {lineno}")
            _ints(parts, ("x", "y", "z"), source, f"line {lineno}")
        raise InputError("expected three integers 'x y z' a line", source=source)
    for axis, (name, size) in enumerate((("x", xs), ("y", ys), ("z", zs))):
        bad = np.flatnonzero((vox[:, axis] < 0) | (vox[:, axis] >= size))
        if len(bad):
            lineno = rows[int(bad[0])][0]
            raise InputError(f"{name} = {int(vox[bad[0], axis])} lies outside the map; allowed 0..{size - 1}",
                             source=source, field=f"line {lineno}")
    blocked[vox[:, 2], vox[:, 1], vox[:, 0]] = True
    return blocked


def read_3dmap(path: str | os.PathLike) -> np.ndarray:
    """Read a ``.3dmap`` file: bool ``(Z, Y, X)``, True where blocked."""
    p = Path(path)
    return parse_3dmap(_text(p), source=str(p))


def dump_3dmap(blocked: np.ndarray) -> str:
    """The ``.3dmap`` text of a blocked volume ``(Z, Y, X)`` (voxels in ``z, y, x`` order)."""
    b = check_blocked(blocked, dims=3)
    zs, ys, xs = b.shape
    z, y, x = np.nonzero(b)
    buf = io.StringIO()
    buf.write(f"voxel {xs} {ys} {zs}\n")
    if len(x):
        np.savetxt(buf, np.stack([x, y, z], axis=1), fmt="%d")
    return buf.getvalue()


def write_3dmap(path: str | os.PathLike, blocked: np.ndarray) -> Path:
    """Write a blocked volume ``(Z, Y, X)`` as a ``.3dmap`` file, atomically."""
    return atomic_write_text(path, dump_3dmap(blocked))


def read_volume(path: str | os.PathLike) -> np.ndarray:
    """Read a boolean ``.npy`` volume ``(Z, Y, X)`` (0/1 integers are accepted)."""
    p = Path(path)
    data = _read_bytes(p)
    fmt = np.lib.format
    buf = io.BytesIO(data)
    try:  # the header first: its shape is checked before the array is allocated
        version = fmt.read_magic(buf)
        with warnings.catch_warnings():  # a header as Python 2 wrote it is read all the same
            warnings.simplefilter("ignore", UserWarning)
            read_header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            shape, fortran, dtype = read_header(buf)
    except (ValueError, OSError, EOFError, SyntaxError, TypeError, RecursionError, tokenize.TokenError) as e:
        why = re.sub(r" at 0x[0-9a-fA-F]+", "", " ".join(str(e).split()))  # no object address: one line a file
        raise InputError(f"not a NumPy .npy array ({why[:80]})", source=str(p)) from None
    if any(d < 0 for d in shape):
        raise InputError(f"not a NumPy .npy array (its header gives the shape {shape})", source=str(p))
    if len(shape) == 3:
        check_volume_size(shape[2], shape[1], shape[0], str(p), "array")
    count = math.prod(shape)
    if count > MAX_VOXELS:
        raise InputError(f"the array has shape {shape}, {count} values; a volume has at most {MAX_VOXELS}",
                         source=str(p), field="array")
    if dtype.hasobject:
        raise InputError("not a NumPy .npy array of numbers: it holds Python objects", source=str(p))
    if len(data) - buf.tell() < count * dtype.itemsize:
        raise InputError(f"the data ends after {len(data) - buf.tell()} of {count * dtype.itemsize} bytes of the "
                         f"{shape} array; the file is truncated", source=str(p))
    flat = np.frombuffer(data, dtype=dtype, count=count, offset=buf.tell())
    arr = flat.reshape(shape, order="F" if fortran else "C").copy()
    return check_blocked(arr, name="array", source=str(p), dims=3)


def write_volume(path: str | os.PathLike, blocked: np.ndarray) -> Path:
    """Write a blocked volume ``(Z, Y, X)`` bool as ``.npy``, atomically."""
    buf = io.BytesIO()
    np.save(buf, check_blocked(blocked, dims=3), allow_pickle=False)
    return atomic_write_bytes(path, buf.getvalue())


def read_voxels(path: str | os.PathLike) -> np.ndarray:
    """Read a ``.3dmap`` or ``.npy`` volume, chosen by extension."""
    ext = Path(path).suffix.lower()
    if ext == ".npy":
        return read_volume(path)
    if ext == ".3dmap":
        return read_3dmap(path)
    raise InputError(f"unknown voxel map extension {ext!r}; allowed: .3dmap, .npy", source=str(path))


def write_voxels(path: str | os.PathLike, blocked: np.ndarray) -> Path:
    """Write a ``.3dmap`` or ``.npy`` volume, chosen by extension."""
    ext = Path(path).suffix.lower()
    if ext == ".npy":
        return write_volume(path, blocked)
    if ext == ".3dmap":
        return write_3dmap(path, blocked)
    raise InputError(f"unknown voxel map extension {ext!r}; allowed: .3dmap, .npy", source=str(path))


# --------------------------------------------------------------------------- .3dscen


@dataclass(frozen=True)
class VoxelScenario:
    """One voxel benchmark problem.

    Parameters
    ----------
    row : int
        0-based index of the problem in its file.
    map_name : str
        The map file as the scenario names it.
    start, goal : tuple of int
        Voxels ``(x, y, z)``.
    optimal : float
        Optimal path length, voxels (26-connected, no corner cutting).
    ratio : float
        The benchmark's heuristic ratio column (kept, not used).
    """

    row: int
    map_name: str
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    optimal: float
    ratio: float = 1.0


_SCEN_COLUMNS = ("start x", "start y", "start z", "goal x", "goal y", "goal z", "optimal length", "ratio")


def _number(word: str, name: str, source: str, where: str) -> float:
    try:
        v = float(word)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v >= 0):
        raise InputError(f"{name}: expected a number >= 0, got {word[:30]!r}", source=source, field=where)
    return v


def parse_3dscen(text: str, *, source: str = "3dscen") -> tuple[str, list[VoxelScenario]]:
    """Parse ``.3dscen`` text: ``(map name, problems)``."""
    lines = [ln.rstrip("\r") for ln in text.split("\n")]
    if not text.strip():
        raise InputError("the file is empty; expected 'version 1', the map name, then one problem a line",
                         source=source)
    head = lines[0].split()
    if len(head) != 2 or head[0] != "version" or head[1] not in ("1", "1.0"):
        raise InputError(f"expected 'version 1', got {lines[0].strip()[:60]!r}", source=source, field="line 1")
    if len(lines) < 2 or not lines[1].strip() or len(lines[1].split()) != 1:
        got = lines[1].strip()[:60] if len(lines) > 1 else ""
        raise InputError(f"expected the map file name, got {got!r}", source=source, field="line 2")
    map_name = lines[1].strip()
    _check_line_end(text, source, "a complete file ends every line, the last one too, with a line end")
    out: list[VoxelScenario] = []
    for lineno, line in enumerate(lines[2:], start=3):
        if not line.strip():
            continue
        where = f"line {lineno}"
        parts = line.split()
        if len(parts) != len(_SCEN_COLUMNS):
            raise InputError(f"expected {len(_SCEN_COLUMNS)} columns ({', '.join(_SCEN_COLUMNS)}), got {len(parts)}",
                             source=source, field=where)
        ints = _ints(parts[:6], _SCEN_COLUMNS[:6], source, where)
        for name, v in zip(_SCEN_COLUMNS, ints):
            if v < 0:
                raise InputError(f"{name}: must be >= 0, got {v}", source=source, field=where)
        optimal = _number(parts[6], "optimal length", source, where)
        ratio = _number(parts[7], "ratio", source, where)
        out.append(VoxelScenario(len(out), map_name, tuple(ints[:3]), tuple(ints[3:]), optimal, ratio))
    return map_name, out


def read_3dscen(path: str | os.PathLike) -> tuple[str, list[VoxelScenario]]:
    """Read a ``.3dscen`` / ``.3dmap.3dscen`` file: ``(map name, problems)``."""
    p = Path(path)
    return parse_3dscen(_text(p), source=str(p))


def dump_3dscen(map_name: str, problems: list[VoxelScenario]) -> str:
    """The ``.3dscen`` text of ``problems`` on ``map_name`` (lengths with 6 decimals)."""
    rows = [f"{' '.join(str(int(v)) for v in (*p.start, *p.goal))} {p.optimal:.6f} {p.ratio:g}" for p in problems]
    return "version 1\n" + map_name + "\n" + "".join(r + "\n" for r in rows)


def write_3dscen(path: str | os.PathLike, map_name: str, problems: list[VoxelScenario]) -> Path:
    """Write a ``.3dscen`` file, atomically."""
    return atomic_write_text(path, dump_3dscen(map_name, problems))


def is_3dscen(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a voxel scenario file (``.3dscen``)."""
    return str(path).lower().endswith(".3dscen")


def scen3d_map_path(scen_path: str | os.PathLike, map_name: str) -> Path:
    """The map file a ``.3dscen`` names, looked for beside it (by base name, then relative path)."""
    folder = Path(scen_path).parent
    base = re.split(r"[\\/]", map_name)[-1]
    candidates = [folder / base, folder / map_name.replace("\\", "/")]
    for c in candidates:
        if c.is_file():
            return c
    raise InputError(f"map {map_name!r} not found; looked for {candidates[0]}", source=str(scen_path), field="line 2")
