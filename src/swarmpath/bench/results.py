"""The rows of a bench and their CSV file: what one problem is, what its run gave, the summary.

The output (:data:`COLUMNS`) is a CSV file. Rows are appended as they finish,
each whole line with one ``write`` call on an unbuffered file, so a killed
bench leaves at most one partial last line. (The atomic writers of
:mod:`swarmpath.outputs` replace whole files; a file that grows row by row
cannot go through them.) :func:`read_results` reads the complete rows back.

One format serves both dimensions: ``dims`` is 2 for a row of a 2D map and 3 for a
row of a voxel world, whose ``start_z`` and ``goal_z`` are empty in 2D.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..outputs import atomic_write_text

#: The columns of a bench CSV file, in order.
COLUMNS = ("map", "row", "planner", "dims", "bucket", "start_x", "start_y", "start_z", "goal_x", "goal_y", "goal_z",
           "optimal", "success", "path_length", "ratio", "steps", "iterations", "reason", "wall_time_s")
HEADER = ",".join(COLUMNS) + "\n"
#: The columns of the 2D-only files of swarmpath before ``dims`` (read as 2D rows; rewritten on resume).
COLUMNS_2D = tuple(c for c in COLUMNS if c not in ("dims", "start_z", "goal_z"))
#: The header of the files of swarmpath before planners had names (refused on resume).
OLD_HEADER = ("map,row,bucket,start_x,start_y,goal_x,goal_y,optimal,success,path_length,ratio,steps,reason,"
              "wall_time_s\n")
#: Reason of a row whose goal cannot be reached from its start.
UNREACHABLE = "unreachable"


@dataclass(frozen=True)
class BenchRow:
    """One problem of a bench.

    Attributes
    ----------
    map : str
        Name of its map (the ``map`` column); with ``row`` it identifies the problem.
    row : int
        Index of the problem for its map (the 0-based line of a ``.scen`` file).
    bucket : int
        Difficulty bucket (MovingAI: optimal length // 4).
    start, goal : tuple of int
        Cells ``(x, y)``, or voxels ``(x, y, z)`` in a voxel world.
    optimal : float
        Optimal path length in cells (0 for an unreachable goal, as in MovingAI files).
    """

    map: str
    row: int
    bucket: int
    start: tuple[int, ...]
    goal: tuple[int, ...]
    optimal: float

    @property
    def key(self) -> tuple[str, int]:
        return (self.map, self.row)

    @property
    def dims(self) -> int:
        return len(self.start)


@dataclass(frozen=True, eq=False)
class BenchMap:
    """An obstacle grid ``(H, W)`` or volume ``(Z, Y, X)`` bool and the problems to run on it."""

    name: str
    blocked: np.ndarray
    rows: tuple[BenchRow, ...]
    source: str = ""


@dataclass(frozen=True)
class RowResult:
    """One finished row: the CSV columns, plus the violations counted when asked.

    ``path_length`` is the length of the retraced path, to the goal when
    ``success`` and to where the run stopped otherwise; ``ratio`` is
    ``path_length / optimal`` for a successful row and NaN otherwise (an empty
    CSV field). ``violations`` is None when motion was not checked. ``start_z`` and
    ``goal_z`` are None in 2D (``dims`` 2).
    """

    map: str
    row: int
    planner: str
    bucket: int
    start_x: int
    start_y: int
    goal_x: int
    goal_y: int
    optimal: float
    success: bool
    path_length: float
    ratio: float
    steps: int
    reason: str
    wall_time_s: float
    iterations: int | None = None
    violations: int | None = None
    dims: int = 2
    start_z: int | None = None
    goal_z: int | None = None

    @property
    def key(self) -> tuple[str, int]:
        """``(map, row)``: the problem."""
        return (self.map, self.row)

    @property
    def run_key(self) -> tuple[str, str, int]:
        """``(planner, map, row)``: the problem and who ran it (unique in a bench file)."""
        return (self.planner, self.map, self.row)

    @property
    def reachable(self) -> bool:
        return self.reason != UNREACHABLE

    def same_outcome(self, other: "RowResult") -> bool:
        """Equal in every column but ``wall_time_s``."""
        a, b = self.csv_fields(), other.csv_fields()
        return a[:-1] == b[:-1]

    def csv_fields(self) -> list[str]:
        """The CSV fields, as written."""
        return [self.map, str(self.row), self.planner, str(self.dims), str(self.bucket), str(self.start_x),
                str(self.start_y), _opt(self.start_z), str(self.goal_x), str(self.goal_y), _opt(self.goal_z),
                _num(self.optimal), "true" if self.success else "false",
                _num(self.path_length), _num(self.ratio), str(self.steps),
                _opt(self.iterations), self.reason, f"{self.wall_time_s:.4f}"]

    def csv_line(self) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(self.csv_fields())
        return buf.getvalue()

    @classmethod
    def from_csv(cls, fields: Sequence[str], *, source: str = "", where: str = "",
                 columns: Sequence[str] = COLUMNS) -> "RowResult":
        """Parse the fields of one CSV row of ``columns`` (:data:`COLUMNS`, or :data:`COLUMNS_2D`
        of a file written before ``dims``); raise :class:`InputError` when malformed."""
        if len(fields) != len(columns):
            raise InputError(f"expected {len(columns)} fields ({', '.join(columns)}), got {len(fields)}",
                             source=source or None, field=where or None)
        f = {"dims": "2", "start_z": "", "goal_z": "", **dict(zip(columns, fields))}
        try:
            if f["success"] not in ("true", "false"):
                raise ValueError("success must be true or false")
            dims = int(f["dims"])
            if dims not in (2, 3) or (f["start_z"] == "") != (dims == 2) or (f["goal_z"] == "") != (dims == 2):
                raise ValueError("dims must be 2 (start_z and goal_z empty) or 3 (both given)")
            return cls(
                map=f["map"], row=int(f["row"]), planner=f["planner"], bucket=int(f["bucket"]),
                start_x=int(f["start_x"]),
                start_y=int(f["start_y"]), goal_x=int(f["goal_x"]), goal_y=int(f["goal_y"]),
                optimal=float(f["optimal"]), success=f["success"] == "true",
                path_length=float(f["path_length"] or "nan"), ratio=float(f["ratio"] or "nan"),
                steps=int(f["steps"]), iterations=int(f["iterations"]) if f["iterations"] else None,
                reason=f["reason"], wall_time_s=float(f["wall_time_s"]), dims=dims,
                start_z=int(f["start_z"]) if dims == 3 else None, goal_z=int(f["goal_z"]) if dims == 3 else None,
            )
        except ValueError as e:
            raise InputError(f"malformed bench row: {e}", source=source or None, field=where or None) from None


def _num(v: float) -> str:
    return "" if not math.isfinite(v) else repr(float(v))


def _opt(v: int | None) -> str:
    return "" if v is None else str(v)


def read_results(path: str | os.PathLike, *, repair: bool = False) -> list[RowResult]:
    """The complete rows of a bench CSV file.

    A last line without its newline (a bench killed while writing it) is
    ignored, and cut off the file when ``repair`` is True. A file of the 2D-only
    columns written before ``dims`` (:data:`COLUMNS_2D`) reads as 2D rows; with
    ``repair`` it is rewritten, atomically, in the columns of today.

    Raises
    ------
    InputError
        When the file does not start with the bench header or a complete line is malformed.
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise InputError("no such file", source=str(p)) from None
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror or e}", source=str(p)) from None
    end = data.rfind(b"\n") + 1  # bytes of complete lines
    complete = data[:end].decode("utf-8", errors="replace")
    out: list[RowResult] = []
    if not complete:
        if data and not any(h.encode().startswith(data) for h in (HEADER, ",".join(COLUMNS_2D))):
            raise InputError(f"is not a bench file: expected the header {HEADER.strip()!r}", source=str(p),
                             field="line 1")
    else:
        lines = complete[:-1].split("\n")
        if lines[0] == OLD_HEADER[:-1]:
            raise InputError("was written by an older swarmpath (no planner column); start a new --out file",
                             source=str(p), field="line 1")
        columns = COLUMNS_2D if lines[0] == ",".join(COLUMNS_2D) else COLUMNS
        if lines[0] != ",".join(columns):
            raise InputError(f"is not a bench file: expected the header {HEADER.strip()!r}, got "
                             f"{lines[0].strip()[:80]!r}", source=str(p), field="line 1")
        for i, fields in enumerate(csv.reader(lines[1:]), start=2):
            out.append(RowResult.from_csv(fields, source=str(p), where=f"line {i}", columns=columns))
        if repair and columns is COLUMNS_2D:
            atomic_write_text(p, HEADER + "".join(r.csv_line() for r in out))
            return out
    if repair and end < len(data):  # only once the file is known to be a bench file
        os.truncate(p, end)
    return out


def _append(fd: int, text: str) -> None:
    data = text.encode("utf-8")
    n = os.write(fd, data)
    if n != len(data):  # pragma: no cover - only on a full disk
        raise OSError(f"short write: {n} of {len(data)} bytes")


@dataclass(frozen=True)
class BenchSummary:
    """What a bench measured over its rows.

    Attributes
    ----------
    rows : int
        Rows of the selection found in the output.
    unreachable : int
        Rows whose goal cannot be reached (left out of the rest).
    solved : int
        Reachable rows that reached the goal.
    ratio_median, ratio_p95 : float
        Median and 95th percentile of ``path_length / optimal`` over solved rows (NaN if none).
    steps_median, time_median : float
        Median steps and wall time (s) over reachable rows.
    ran : int
        Rows run by this call (the others were already in the output).
    by_planner : dict
        The summary of each planner's rows, by name (filled by :func:`swarmpath.bench.bench_maps`).
    """

    rows: int
    unreachable: int
    solved: int
    ratio_median: float
    ratio_p95: float
    steps_median: float
    time_median: float
    ran: int = 0
    by_planner: dict = field(default_factory=dict)

    @property
    def reachable(self) -> int:
        return self.rows - self.unreachable

    @property
    def success_rate(self) -> float:
        return self.solved / self.reachable if self.reachable else math.nan

    def line(self) -> str:
        """The one summary line ``swarmpath bench`` prints."""
        skip = f", {self.unreachable} unreachable left out" if self.unreachable else ""
        return (f"{self.rows} rows ({self.ran} run now{skip}): success {100 * self.success_rate:.1f}% "
                f"({self.solved}/{self.reachable}), ratio to optimal median {self.ratio_median:.4f} "
                f"p95 {self.ratio_p95:.4f}, median time {self.time_median:.3f} s")


def summarise(results: Sequence[RowResult], ran: int = 0) -> BenchSummary:
    """The :class:`BenchSummary` of ``results``."""
    reach = [r for r in results if r.reachable]
    ratios = np.array([r.ratio for r in reach if r.success], dtype=float)
    steps = np.array([r.steps for r in reach], dtype=float)
    times = np.array([r.wall_time_s for r in reach], dtype=float)

    def stat(a, q):
        return float(np.percentile(a, q)) if len(a) else math.nan

    return BenchSummary(
        rows=len(results), unreachable=len(results) - len(reach), solved=len(ratios),
        ratio_median=stat(ratios, 50), ratio_p95=stat(ratios, 95), steps_median=stat(steps, 50),
        time_median=stat(times, 50), ran=ran,
    )


def summarise_by_planner(results: Sequence[RowResult], ran_keys: set | None = None) -> dict[str, BenchSummary]:
    """One :class:`BenchSummary` a planner, in the order they first appear."""
    groups: dict[str, list[RowResult]] = {}
    for r in results:
        groups.setdefault(r.planner, []).append(r)
    ran_keys = ran_keys or set()
    return {p: summarise(rs, ran=sum(1 for r in rs if r.run_key in ran_keys)) for p, rs in groups.items()}
