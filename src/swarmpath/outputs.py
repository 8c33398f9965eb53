"""Writing run outputs so that an interrupted run never leaves a half-written file.

Every writer goes to a temporary file in the destination folder and then
``os.replace``-s it over the target, which is atomic on POSIX file systems.
A run's files as a whole go through :func:`run_folder`: written into a temporary
folder, then moved in place of the earlier run's files.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Iterator

import numpy as np


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp" + target.suffix, dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_with(path: str | os.PathLike, writer: Callable[[Path], None]) -> Path:
    """Call ``writer(tmp_path)`` and move the file it wrote into place."""
    with atomic_path(path) as tmp:
        writer(tmp)
    return Path(path)


def write_json(path: str | os.PathLike, data: dict) -> Path:
    return atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def write_npz(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> Path:
    def writer(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)

    return atomic_write_with(path, writer)


#: The manifest a run folder keeps: the names of the files the last run wrote there.
MANIFEST = ".swarmpath-files.json"


@contextlib.contextmanager
def run_folder(out: str | os.PathLike, known: tuple[str, ...] = ()) -> Iterator[Path]:
    """Yield a new temporary folder inside ``out`` to write a run's files into; when the block ends
    without an exception, the files of the earlier run in ``out`` are removed and the new ones moved
    in, so ``out`` never holds the files of two runs side by side.

    The earlier run's files are the ones its manifest (:data:`MANIFEST`) names, or, without one,
    those of ``known`` (the names a run writes); no other file of ``out`` is touched. On an
    exception (a stopped run, a full disk) the temporary folder is removed and ``out`` is as it was.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".swarmpath-new-", dir=out))
    try:
        yield tmp
        new = sorted(p.name for p in tmp.iterdir() if p.is_file() and not p.name.startswith("."))
        for name in _earlier_files(out, known):
            if name not in new and (out / name).is_file():
                (out / name).unlink()
        for name in new:
            os.replace(tmp / name, out / name)
        write_json(out / MANIFEST, {"files": new})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)  # the folder made here, and only it


def _earlier_files(out: Path, known: tuple[str, ...]) -> list[str]:
    """The names of the files the last run wrote into ``out`` (see :func:`run_folder`)."""
    try:
        names = json.loads((out / MANIFEST).read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return list(known)
    if not isinstance(names, list):
        return list(known)
    return [n for n in names if isinstance(n, str) and n and Path(n).name == n and not n.startswith(".")]
