"""Plain images as maps, and the PGM reader the ROS maps share.

A plain PNG/BMP/PGM drawing: pixels darker than a threshold (luminance
``0.299 R + 0.587 G + 0.114 B < threshold``, default 128) are blocked;
transparent pixels count as white (free).
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...outputs import atomic_write_bytes, atomic_write_with
from ..arena import MAX_CELLS, MAX_SIDE
from .files import _as_blocked, _check_grid_size, _read_bytes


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
        bad = next((k for k, v in enumerate(words[:n]) if not v.isdigit()), None)
        if bad is not None:
            raise InputError(f"PGM pixel ({bad % w}, {bad // w}): expected an integer 0..{maxval}, "
                             f"got {words[bad][:20].decode('latin-1')!r}", source=source)
        samples = np.array([min(int(v), 65536) for v in words[:n]], dtype=np.int64)  # 65536: over any maxval
        over = np.flatnonzero(samples > maxval)
        if len(over):
            k = int(over[0])
            raise InputError(f"PGM pixel ({k % w}, {k // w}) is {words[k][:20].decode('latin-1')}, above maxval "
                             f"{maxval}", source=source)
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
    except Image.DecompressionBombError as e:  # a header of more pixels than Pillow opens at all
        pixels = re.search(r"\((\d+) pixels\)", str(e))
        raise InputError(f"the image has {pixels.group(1) if pixels else 'too many'} pixels; at most {MAX_CELLS} "
                         f"cells and {MAX_SIDE} per side are allowed", source=src) from None
    except (OSError, SyntaxError, ValueError) as e:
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
