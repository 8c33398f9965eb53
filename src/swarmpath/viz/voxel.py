"""Figures of a voxel world: a static 3D view, slices of the obstacle and power matrices, an
interactive HTML view, and the animation.

* :func:`draw_view3d` draws obstacles (as points, thinned to at most ``max_points``
  surface voxels), the start and goal, the path and the final swarm into a
  matplotlib 3D axes (``ax`` given or made) and returns it;
* :func:`draw_slices` draws ``z`` slices of a volume ``(Z, Y, X)`` (the obstacle
  matrix or the power) into a grid of axes;
* :func:`view_html` writes one self-contained HTML file (plotly with its JavaScript
  embedded, so it opens offline) with the obstacles, the path and the swarm's motion
  as animation frames with a slider; plotly is the ``3d`` extra;
* :func:`write_voxel_animation` writes ``swarm.gif`` / ``swarm.mp4``: each frame the
  swarm over the obstacles seen from above (x right, y down), each voxel's colour its
  height ``z``, drawn on a palette canvas with PIL.

Voxels are ``(x, y, z)``, arrays ``[z, y, x]``; nothing here computes a plan.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ..outputs import atomic_write_text, atomic_write_with
from .words import run_title

#: Surface voxels drawn at most in a static view or the HTML view.
MAX_POINTS = 20000


def surface_voxels(blocked: np.ndarray, max_points: int = MAX_POINTS, seed: int = 0) -> np.ndarray:
    """Blocked voxels ``(k, 3)`` ``(x, y, z)`` with a free 6-neighbour (the visible shell), at most
    ``max_points`` of them (an even subsample, fixed by ``seed``)."""
    b = np.asarray(blocked, dtype=bool)
    pad = np.pad(b, 1, constant_values=False)
    inner = pad[1:-1, 1:-1, 1:-1]
    hidden = inner.copy()
    for axis in range(3):
        for d in (-1, 1):
            hidden &= np.roll(pad, d, axis=axis)[1:-1, 1:-1, 1:-1]
    z, y, x = np.nonzero(b & ~hidden)
    pts = np.stack([x, y, z], axis=1)
    if len(pts) > max_points:
        idx = np.sort(np.random.default_rng(seed).choice(len(pts), max_points, replace=False))
        pts = pts[idx]
    return pts


def draw_view3d(blocked: np.ndarray, *, path=None, swarm=None, start=None, goal=None, ax=None,
                max_points: int = MAX_POINTS, title: str = ""):
    """The static 3D view into ``ax`` (a matplotlib 3D axes; made when None); returns it."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    obs = surface_voxels(blocked, max_points)
    if len(obs):
        ax.scatter(obs[:, 0], obs[:, 1], obs[:, 2], s=4, c="0.35", alpha=0.35, depthshade=True, label="obstacle")
    if path is not None and len(path):
        p = np.asarray(path)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:red", lw=2, label="path")
    if swarm is not None and len(swarm):
        s = np.asarray(swarm)
        ax.scatter(s[:, 0], s[:, 1], s[:, 2], s=14, c="tab:blue", label=f"final swarm ({len(s)} robots)")
    for cell, colour, name in ((start, "tab:green", "start"), (goal, "gold", "goal")):
        if cell is not None:
            ax.scatter([cell[0]], [cell[1]], [cell[2]], s=80, c=colour, edgecolors="k", label=name)
    zs, ys, xs = np.shape(blocked)
    ax.set_xlim(0, xs)
    ax.set_ylim(0, ys)  # a right-handed frame, z up (a 2D map's rows downwards would mirror it)
    ax.set_zlim(0, zs)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    return ax


def draw_slices(volume: np.ndarray, *, count: int = 6, axes=None, cmap: str = "viridis", title: str = "",
                log: bool = False):
    """``count`` evenly spaced ``z`` slices of ``volume`` ``(Z, Y, X)`` into ``axes`` (made when None)."""
    import matplotlib.pyplot as plt

    v = np.asarray(volume, dtype=np.float64)
    zs = v.shape[0]
    ks = np.unique(np.linspace(0, zs - 1, min(count, zs)).round().astype(int))
    if axes is None:
        cols = min(len(ks), 3)
        rows = -(-len(ks) // cols)
        fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3 * rows), squeeze=False)
    flat = np.ravel(axes)
    shown = np.sign(v) * np.log10(1 + np.abs(v)) if log else v
    lo, hi = float(np.nanmin(shown)), float(np.nanmax(shown))
    for a, k in zip(flat, ks):
        im = a.imshow(shown[k], cmap=cmap, vmin=lo, vmax=hi, interpolation="nearest")
        a.set_title(f"z = {k}", fontsize=9)
        a.set_xticks([])
        a.set_yticks([])
    for a in flat[len(ks):]:
        a.axis("off")
    fig = flat[0].figure
    fig.colorbar(im, ax=list(flat), shrink=0.8, label=("sign(v) log10(1 + |v|)" if log else "value"))
    if title:
        fig.suptitle(title)
    return axes


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    def writer(tmp: Path) -> None:
        fig.savefig(tmp, format="png", dpi=100)

    try:
        return atomic_write_with(path, writer)
    finally:
        plt.close(fig)


def save_voxel_figures(out: Path, problem, result) -> list[Path]:
    """``view3d.png``, the slices of the obstacle matrix, of the power (a field's run) and of each of
    the result's layers (``expanded_slices.png`` for ``astar``), and ``view.html`` of a 3D run."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    frames = result.frames if result.frames is not None and len(result.frames) else None
    swarm = frames[-1] if frames is not None else None
    title = run_title(result.success, result.reason, result.steps, result.path_length)
    ax = draw_view3d(problem.grid.blocked, path=result.path, swarm=swarm, start=problem.start_point,
                     goal=problem.goal_cell, title=title)
    files = [_save(ax.figure, out / "view3d.png")]
    axes = draw_slices(problem.grid.matrix, title="obstacle matrix (z slices)", log=True, cmap="magma")
    files.append(_save(np.ravel(axes)[0].figure, out / "obstacles_slices.png"))
    if result.power is not None:
        axes = draw_slices(np.where(problem.grid.blocked, np.nan, result.power), title="power (z slices)", log=True)
        files.append(_save(np.ravel(axes)[0].figure, out / "power_slices.png"))
    for name, layer in result.layers.items():  # astar: the path length of the voxels reached
        if name == "power":
            continue
        axes = draw_slices(np.where(problem.grid.blocked, np.nan, layer), title=f"{name} (z slices)", log=False)
        files.append(_save(np.ravel(axes)[0].figure, out / f"{name}_slices.png"))
    if plotly_available():
        files.append(view_html(out / "view.html", problem.grid.blocked, path=result.path, frames=frames,
                               frame_steps=None if frames is None else result.frame_steps, start=problem.start_point,
                               goal=problem.goal_cell, title=title))
    return files


def plotly_available() -> bool:
    try:
        import plotly  # noqa: F401
    except ImportError:
        return False
    return True


def view_html(out: str | Path, blocked: np.ndarray, *, path=None, frames=None, frame_steps=None,
              start=None, goal=None, title: str = "", max_frames: int = 200, max_points: int = MAX_POINTS) -> Path:
    """Write the interactive HTML view (self-contained: plotly's JavaScript embedded) to ``out``.

    ``frames`` ``(F, n, 3)`` become animation frames (at most ``max_frames``, evenly chosen,
    the last kept) with a play button and a slider over ``frame_steps``.
    """
    try:
        import plotly.graph_objects as go
    except ImportError:
        raise InputError("the HTML view needs plotly: pip install 'swarmpath[3d]'", field="html") from None
    cells = path
    obs = surface_voxels(blocked, max_points)
    data = [go.Scatter3d(x=obs[:, 0], y=obs[:, 1], z=obs[:, 2], mode="markers", name="obstacle",
                         marker={"size": 2, "color": "grey", "opacity": 0.3})]
    if cells is not None and len(cells):
        c = np.asarray(cells)
        data.append(go.Scatter3d(x=c[:, 0], y=c[:, 1], z=c[:, 2], mode="lines", name="path",
                                 line={"color": "red", "width": 6}))
    for cell, colour, name in ((start, "green", "start"), (goal, "gold", "goal")):
        if cell is not None:
            data.append(go.Scatter3d(x=[cell[0]], y=[cell[1]], z=[cell[2]], mode="markers", name=name,
                                     marker={"size": 8, "color": colour}))
    plot_frames, sliders, menus = [], [], []
    if frames is not None and len(frames):
        f = np.asarray(frames)
        steps = np.arange(len(f)) if frame_steps is None else np.asarray(frame_steps)
        pick = np.unique(np.r_[np.linspace(0, len(f) - 1, min(max_frames, len(f))).round().astype(int), len(f) - 1])
        swarm_at = len(data)
        data.append(go.Scatter3d(x=f[0, :, 0], y=f[0, :, 1], z=f[0, :, 2], mode="markers",
                                 name=f"robots ({f.shape[1]})", marker={"size": 4, "color": "blue"}))
        for k in pick:
            plot_frames.append(go.Frame(name=str(int(steps[k])), traces=[swarm_at],
                                        data=[go.Scatter3d(x=f[k, :, 0], y=f[k, :, 1], z=f[k, :, 2])]))
        sliders = [{"steps": [{"label": str(int(steps[k])), "method": "animate",
                               "args": [[str(int(steps[k]))], {"mode": "immediate", "frame": {"duration": 0}}]}
                              for k in pick], "currentvalue": {"prefix": "step "}}]
        menus = [{"type": "buttons", "buttons": [
            {"label": "play", "method": "animate", "args": [None, {"frame": {"duration": 60}, "fromcurrent": True}]},
            {"label": "pause", "method": "animate", "args": [[None], {"mode": "immediate"}]}]}]
    zs, ys, xs = np.shape(blocked)
    fig = go.Figure(data=data, frames=plot_frames)
    fig.update_layout(title=title, sliders=sliders, updatemenus=menus, scene={
        "xaxis": {"range": [0, xs], "title": "x"}, "yaxis": {"range": [0, ys], "title": "y"},
        "zaxis": {"range": [0, zs], "title": "z"}, "aspectmode": "data"})
    return atomic_write_text(out, fig.to_html(include_plotlyjs=True, full_html=True))


#: Levels of the height ramps of the animation (obstacles in greys, robots blue to red).
_LEVELS = 48


def animation_palette() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(palette, obstacle_levels, robot_levels)``: the shared palette with two height ramps."""
    from .colours import with_ramp

    t = np.linspace(0, 1, _LEVELS)[:, None]
    greys = 200 - 150 * t * np.ones((1, 3))  # low obstacles light, high ones dark
    robots = (1 - t) * np.array([40, 90, 220]) + t * np.array([220, 40, 40])
    palette, idx = with_ramp(np.vstack([greys, robots]))
    return palette, idx[:_LEVELS], idx[_LEVELS:]


def voxel_frames(blocked: np.ndarray, frames: np.ndarray, *, path=None, scale: int | None = None) -> np.ndarray:
    """Palette-index images ``(F, Y * s, X * s)``: the world seen from above (x right, y down), each
    column shaded by the height of its highest obstacle, the path, and the robots coloured by ``z``."""
    from .colours import IDX

    _, obs_lv, bot_lv = animation_palette()
    zs, ys, xs = np.shape(blocked)
    s = scale or max(1, min(8, 512 // max(xs, ys)))
    top = np.where(np.asarray(blocked).any(axis=0), zs - 1 - np.argmax(np.asarray(blocked)[::-1], axis=0), -1)
    base = np.full((ys, xs), IDX["free"], dtype=np.uint8)
    has = top >= 0
    base[has] = obs_lv[(top[has] * (_LEVELS - 1)) // max(zs - 1, 1)]
    if path is not None and len(path):
        p = np.asarray(path)
        base[p[:, 1], p[:, 0]] = IDX["path"]
    f = np.asarray(frames)
    out = np.repeat(base[None], len(f), axis=0)
    k = np.repeat(np.arange(len(f)), f.shape[1])
    pts = f.reshape(-1, 3)
    # higher robots drawn last (on top)
    order = np.lexsort((pts[:, 2], k))
    pts, k = pts[order], k[order]
    out[k, pts[:, 1], pts[:, 0]] = bot_lv[(pts[:, 2] * (_LEVELS - 1)) // max(zs - 1, 1)]
    return np.repeat(np.repeat(out, s, axis=1), s, axis=2)


def write_voxel_animation(paths, blocked: np.ndarray, frames: np.ndarray, *, path=None, fps: float = 20.0,
                          max_frames: int = 400) -> list[Path]:
    """Write the animation (module notes) to each of ``paths`` (``.gif`` or ``.mp4``), at most
    ``max_frames`` frames evenly chosen, the last kept."""
    from .video import GifWriter, Mp4Writer

    palette, _, _ = animation_palette()
    f = np.asarray(frames)
    pick = np.unique(np.r_[np.linspace(0, len(f) - 1, min(max_frames, len(f))).round().astype(int), len(f) - 1])
    images = voxel_frames(blocked, f[pick], path=path)
    _, h, w = images.shape
    written = []
    for target in map(Path, paths):
        if target.suffix.lower() == ".gif":
            gif = GifWriter(target, (w, h), fps=fps, palette=palette)
            for im in images:
                gif.add(im, (0, 0, w, h))
            written.append(gif.close())
        elif target.suffix.lower() == ".mp4":
            with Mp4Writer(target, (w, h), fps=fps, palette=palette) as mp4:
                for im in images:
                    mp4.add(im, (0, 0, w, h))
            written.append(target)
        else:
            raise InputError(f"an animation is .gif or .mp4, got {target.suffix!r}", source=str(target))
    return written
