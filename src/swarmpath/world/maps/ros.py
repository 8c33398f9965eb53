"""ROS map_server / nav2 map YAML with its image.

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
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import InputError, short_repr
from ...outputs import atomic_write_bytes, atomic_write_text
from .files import _as_blocked, _read_bytes
from .image import _image_samples, _pgm_bytes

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
        raise InputError(f"expected a list of three numbers: x, y (metres) and yaw (radians), got {short_repr(origin)}",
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
        from ..arena_file import yaml_error_parts

        where, problem = yaml_error_parts(e)
        raise InputError(f"malformed YAML: {problem}", source=str(path), field=where) from None
    except RecursionError:
        raise InputError("malformed YAML: nested too deeply", source=str(path)) from None
    except ValueError as e:  # Python's cap on the digits of an integer
        what = "a number has too many digits" if "digits" in str(e) else str(e).split("\n")[0]
        raise InputError(f"malformed YAML: {what}", source=str(path)) from None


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
