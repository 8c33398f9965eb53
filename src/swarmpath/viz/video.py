"""Writing frames as they are painted: a looping GIF of changed boxes, an H.264 MP4.

:class:`GifWriter` encodes each frame's changed box only (a frame that keeps
the pixels of the one before, GIF disposal 1), with one global palette, and
inside the box the pixels that did not change are the transparent index
(:data:`TRANSPARENT`, a palette slot no frame paints), which shows the frame
before through: a box that spans far-apart changes (a robot and a mover across
the map, the fog lifting) is then mostly one long run, which LZW encodes in
little time and few bytes (the trick of gifsicle's ``-O2``). Pillow's LZW
encoder does the compression. :class:`Mp4Writer` pipes YUV frames
to ffmpeg (the ``video`` extra, imageio-ffmpeg), which encodes on another
core while the next frames are painted. Both write to a temporary file that
replaces the target only when the animation is complete.
"""

from __future__ import annotations

import struct
from contextlib import ExitStack
from pathlib import Path

import numpy as np
from PIL import GifImagePlugin, Image

from ..errors import InputError
from ..outputs import atomic_path
from .canvas import Box
from .colours import PALETTE, RAMP_START

#: The palette index a GIF frame's unchanged pixels take (transparent: the frame before shows). The
#: animation paints only the named colours and their ramps (indices below ``RAMP_START``).
TRANSPARENT = 255
assert TRANSPARENT >= RAMP_START
#: How long the GIF holds its last frame, milliseconds.
HOLD_LAST_MS = 1500


def video_extra(path: str | Path):
    """The ``imageio_ffmpeg`` module, or one clear :class:`~swarmpath.errors.InputError`."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise InputError("an MP4 animation needs the 'video' extra: pip install 'swarmpath[video]'",
                         source=str(path)) from None
    return imageio_ffmpeg


class GifWriter:
    """A looping GIF of ``size`` ``(w, h)`` pixels at ``fps`` frames a second, written by :meth:`close`."""

    def __init__(self, path: str | Path, size: tuple[int, int], *, fps: float = 20.0,
                 palette: np.ndarray = PALETTE):
        self.path = Path(path)
        self.size = size
        self.delay = max(2, round(100 / fps)) * 10  # milliseconds, whole centiseconds
        self.chunks: list[bytes] = [self._header(size, palette)]
        self.pending: list[bytes] | None = None
        self.shown: np.ndarray | None = None  # what the GIF shows after the frames so far

    @staticmethod
    def _header(size: tuple[int, int], palette: np.ndarray) -> bytes:
        w, h = size
        screen = b"GIF89a" + struct.pack("<HHBBB", w, h, 0xF7, 0, 0)  # a global table of 256 colours
        table = np.ascontiguousarray(palette, dtype=np.uint8).reshape(-1)[:768].tobytes().ljust(768, b"\0")
        loop = b"!\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00"  # loop for ever
        return screen + table + loop

    def add(self, frame: np.ndarray, box: Box) -> None:
        """Add ``frame`` ``(h, w)`` palette indices, of which only ``box`` changed."""
        x0, y0, x1, y1 = box
        if x1 <= x0 or y1 <= y0:
            x0, y0, x1, y1 = 0, 0, 1, 1
        crop = np.array(frame[y0:y1, x0:x1], dtype=np.uint8)
        params = {}
        if self.shown is None:
            self.shown = np.array(frame, dtype=np.uint8)
        else:
            region = self.shown[y0:y1, x0:x1]
            same = crop == region
            region[...] = crop
            if same.any():
                crop[same] = TRANSPARENT
                params["transparency"] = TRANSPARENT
        im = Image.frombytes("P", (x1 - x0, y1 - y0), crop.tobytes())
        self._flush(self.delay)
        self.pending = GifImagePlugin.getdata(im, (x0, y0), duration=0, disposal=1, **params)

    def _flush(self, delay: int) -> None:
        if self.pending is not None:
            gce = self.pending[0]
            # the graphic control extension's delay (centiseconds), set now that it is known
            self.chunks.append(gce[:4] + struct.pack("<H", delay // 10) + gce[6:])
            self.chunks.extend(self.pending[1:])
            self.pending = None

    def close(self) -> Path:
        self._flush(self.delay + HOLD_LAST_MS)
        self.chunks.append(b";")
        with atomic_path(self.path) as tmp:
            tmp.write_bytes(b"".join(self.chunks))
        return self.path


def yuv_tables(palette: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Y, U and V (BT.601, limited range, as ffmpeg converts RGB by default) of every palette colour."""
    rgb = np.asarray(palette, dtype=float)
    r, g, b = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    y = 16 + 0.257 * r + 0.504 * g + 0.098 * b
    u = 128 - 0.148 * r - 0.291 * g + 0.439 * b
    v = 128 + 0.439 * r - 0.368 * g - 0.071 * b
    return tuple(np.clip(np.round(t), 0, 255).astype(np.uint8) for t in (y, u, v))


class Mp4Writer:
    """An H.264 MP4 of ``size`` pixels at ``fps``, streamed to ffmpeg; use as a context manager.

    Frames go to ffmpeg as YUV 4:2:0 planes looked up from the palette (half the bytes of RGB,
    and no conversion in ffmpeg), each plane updated only in the frame's changed box."""

    def __init__(self, path: str | Path, size: tuple[int, int], *, fps: float = 20.0,
                 palette: np.ndarray = PALETTE):
        self.path = Path(path)
        self.ffmpeg = video_extra(path)
        self.size = size
        self.fps = fps
        self.tables = yuv_tables(palette)
        w, h = size
        pw, ph = w + w % 2, h + h % 2  # H.264 wants even sizes: a padding row or column
        white = [int(t[0]) for t in self.tables]  # palette index 0, "free"
        self.planes = (np.full((ph, pw), white[0], np.uint8), np.full((ph // 2, pw // 2), white[1], np.uint8),
                       np.full((ph // 2, pw // 2), white[2], np.uint8))
        self._stack = ExitStack()
        self._gen = None

    def __enter__(self) -> Mp4Writer:
        tmp = self._stack.enter_context(atomic_path(self.path))
        ph, pw = self.planes[0].shape
        # "ultrafast": a third of the time of "veryfast" for these flat frames, files about twice as big
        self._gen = self.ffmpeg.write_frames(str(tmp), (pw, ph), fps=self.fps, codec="libx264", pix_fmt_in="yuv420p",
                                             pix_fmt_out="yuv420p", output_params=["-f", "mp4", "-preset", "ultrafast"],
                                             macro_block_size=1)
        self._gen.send(None)
        return self

    def add(self, frame: np.ndarray, box: Box) -> None:
        x0, y0, x1, y1 = box
        Y, U, V = self.planes
        ty, tu, tv = self.tables
        Y[y0:y1, x0:x1] = ty[frame[y0:y1, x0:x1]]
        # chroma: one sample (the top left one) of every 2 x 2 block the box touches
        cx0, cy0 = x0 // 2, y0 // 2
        cx1, cy1 = min((x1 + 1) // 2, U.shape[1]), min((y1 + 1) // 2, U.shape[0])
        h, w = frame.shape
        sub = frame[2 * cy0:min(2 * cy1, h):2, 2 * cx0:min(2 * cx1, w):2]
        U[cy0:cy0 + sub.shape[0], cx0:cx0 + sub.shape[1]] = tu[sub]
        V[cy0:cy0 + sub.shape[0], cx0:cx0 + sub.shape[1]] = tv[sub]
        self._gen.send(np.concatenate([Y.ravel(), U.ravel(), V.ravel()]))

    def __exit__(self, kind, value, tb) -> None:
        try:
            self._gen.close()
        finally:  # the video replaces the target only when no exception ended it
            self._stack.__exit__(kind, value, tb)


def write_gif(path: str | Path, images: np.ndarray, *, fps: float = 20.0) -> Path:
    """Write palette-index frames ``(F, H, W)`` as a looping GIF, atomically."""
    _f, h, w = images.shape
    gif = GifWriter(path, (w, h), fps=fps)
    prev = None
    for im in images:
        box = (0, 0, w, h) if prev is None else _changed(prev, im)
        gif.add(im, box)
        prev = im
    return gif.close()


def write_mp4(path: str | Path, images: np.ndarray, *, fps: float = 20.0) -> Path:
    """Write palette-index frames ``(F, H, W)`` as an H.264 MP4 (the ``video`` extra), atomically."""
    _f, h, w = images.shape
    with Mp4Writer(path, (w, h), fps=fps) as mp4:
        for im in images:
            mp4.add(im, (0, 0, w, h))
    return Path(path)


def _changed(a: np.ndarray, b: np.ndarray) -> Box:
    diff = a != b
    rows, cols = np.flatnonzero(diff.any(axis=1)), np.flatnonzero(diff.any(axis=0))
    if not len(rows):
        return (0, 0, 1, 1)
    return (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)
