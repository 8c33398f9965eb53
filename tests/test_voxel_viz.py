"""3D figures: the static view, slices, the self-contained HTML view and the animation of a run."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PIL import Image

from swarmpath.cli import main
from swarmpath.viz.animate import voxel_frames
from swarmpath.viz.stills import surface_voxels
from swarmpath.world.maps.voxel import write_3dmap


def test_surface_voxels_golden():
    b = np.zeros((5, 5, 5), bool)
    b[1:4, 1:4, 1:4] = True
    pts = surface_voxels(b)
    assert len(pts) == 26 and [2, 2, 2] not in pts.tolist()


def test_frames_show_robots_and_heights():
    b = np.zeros((4, 3, 3), bool)
    b[:2, 0, 0] = True  # a column two high
    frames = np.array([[[2, 2, 3], [1, 1, 0]]])
    im = voxel_frames(b, frames, scale=1)
    assert im.shape == (1, 3, 3)
    assert len({int(im[0, 0, 0]), int(im[0, 2, 2]), int(im[0, 1, 1]), int(im[0, 0, 1])}) == 4


def test_run_writes_every_3d_figure(tmp_path):
    pytest.importorskip("plotly")
    rng = np.random.default_rng(2)
    b = rng.random((8, 9, 10)) < 0.1
    b[0, 0, 0] = b[7, 8, 9] = False
    write_3dmap(tmp_path / "w.3dmap", b)
    out = tmp_path / "o"
    assert main(["run", str(tmp_path / "w.3dmap"), "--start", "0,0,0", "--goal", "9,8,7", "--robots", "8", "-q",
                 "--animate", "--out", str(out)]) == 0
    for name in ("view3d.png", "obstacles_slices.png", "power_slices.png", "view.html", "swarm.gif"):
        assert (out / name).stat().st_size > 0, name
    html = (out / "view.html").read_text()
    # self-contained: plotly's code is inside, no script is fetched from elsewhere
    assert "plotly" in html.lower() and not re.search(r"<script[^>]+src=\"http", html)
    assert '"frames"' in html or "frames" in html
    gif = Image.open(out / "swarm.gif")
    assert gif.n_frames >= 2
    gif.close()
