"""The main job end to end: the output contract, determinism, and the shipped examples."""

import json
from pathlib import Path

import numpy as np
import pytest

import swarmpath
from swarmpath.cli import main
from swarmpath.outputs import MANIFEST
from swarmpath.path import is_valid_path
from swarmpath.swarm.motion import check_transition

ROOT = Path(__file__).parent.parent
EXAMPLES = sorted((ROOT / "examples" / "arenas").glob("*.toml"))
FIGURES = ("arena.png", "obstacle_matrix.png", "power_matrix.png", "path.png")


def run_cli(*args) -> int:
    return main(["run", *map(str, args), "--quiet"])


def test_outputs_contract(tmp_path):
    out = tmp_path / "o"
    assert run_cli(ROOT / "examples/arenas/open_field.toml", "--out", out, "--animate", "--seed", "3") == 0
    r = json.loads((out / "result.json").read_text())
    for key in ("success", "reason", "steps", "path", "path_length", "leader_trail", "robots", "seed",
                "field", "start", "goal", "wall_time_s", "parameters"):
        assert key in r
    assert r["success"] is True and r["reason"] == "goal" and r["seed"] == 3 and r["robots"] == 30
    assert len(r["leader_trail"]) == r["steps"] + 1
    assert r["path"][0] == r["start"]
    for p in ("inertia", "c1", "c2", "v_max", "field", "source_power", "ring_spacing", "record"):
        assert p in r["parameters"]
    t = np.load(out / "trajectory.npz")
    assert t["positions"].shape == (r["steps"] + 1, 30, 2) and t["positions"].dtype.kind == "i"
    assert t["blocked"].dtype == bool and t["blocked"].shape == (50, 50)
    assert t["leader"].shape == (r["steps"] + 1,)
    assert (t["positions"][np.arange(r["steps"] + 1), t["leader"]] == np.array(r["leader_trail"])).all()
    for f in FIGURES + ("swarm.gif",):
        assert (out / f).stat().st_size > 1000, f
    assert not list(out.glob(".*tmp*"))  # no temporary files left behind


def test_same_seed_identical_outputs(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    ex = ROOT / "examples/arenas/paper_figure1.toml"
    assert run_cli(ex, "--out", a, "--seed", "11", "--field", "ring", "--no-figures") == 0
    assert run_cli(ex, "--out", b, "--seed", "11", "--field", "ring", "--no-figures") == 0
    ra, rb = (json.loads((d / "result.json").read_text()) for d in (a, b))
    ra.pop("wall_time_s"), rb.pop("wall_time_s")
    assert ra == rb
    ta, tb = np.load(a / "trajectory.npz"), np.load(b / "trajectory.npz")
    for k in ta.files:
        assert (ta[k] == tb[k]).all()
    c = tmp_path / "c"
    assert run_cli(ex, "--out", c, "--seed", "12", "--field", "ring", "--no-figures") == 1  # stops short
    assert not (np.load(c / "trajectory.npz")["positions"].shape == ta["positions"].shape
                and (np.load(c / "trajectory.npz")["positions"] == ta["positions"]).all())


def test_start_and_goal_cells_replace_the_zones(tmp_path):
    out = tmp_path / "o"
    assert run_cli(ROOT / "examples/arenas/open_field.toml", "--out", out, "--start", "10,40",
                   "--goal", "40,5", "--goal-tolerance", "0", "--robots", "12", "--no-figures") == 0
    r = json.loads((out / "result.json").read_text())
    assert r["start"] == [10, 40] and r["goal"] == [40, 5] and r["path"][0] == [10, 40]
    assert r["path"][-1] == [40, 5] and r["success"]
    pos0 = np.load(out / "trajectory.npz")["positions"][0]
    assert [10, 40] in pos0.tolist()
    # robots start on the free cells nearest the start cell
    assert np.abs(pos0 - [10, 40]).max() <= 2


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
@pytest.mark.parametrize("field", ["ring", "geodesic"])
def test_every_example(path, field):
    res = swarmpath.run(path, field=field, seed=0)
    r = res.result
    blocked = res.problem.grid.blocked
    for k in range(1, len(r.frames)):
        assert check_transition(blocked, r.frames[k - 1], r.frames[k]) == []
    assert is_valid_path(r.path, blocked)
    if path.stem in ("open_field", "cluttered") or field == "geodesic":
        assert r.success, f"{path.stem} / {field}: {r.reason}"
    if path.stem == "cavity" and field == "ring":
        assert r.reason == "step_limit"  # the paper's known failure, fixed by the geodesic field


def test_unreachable_goal_is_reported_before_simulating(tmp_path, capsys):
    p = tmp_path / "walled.toml"
    p.write_text("""width = 20
height = 10
min_gap = 0
[start]
type = "rectangle"
x = 0
y = 0
width = 4
height = 4
[goal]
type = "rectangle"
x = 16
y = 6
width = 3
height = 3
[[obstacles]]
type = "rectangle"
x = 9
y = 0
width = 2
height = 10
""")
    assert run_cli(p, "--out", tmp_path / "o", "--robots", "10") == 2
    err = capsys.readouterr().err
    assert "cannot be reached" in err and str(p) in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args, words", [
    (["--robots", "0"], "--robots: must be an integer 1..1000000"),
    (["--c1", "5"], "--c1: must be in [1, 4]"),
    (["--inertia", "2"], "--inertia"),
    (["--start", "3"], "--start"),
    (["--start", "999,1", "--goal", "1,1"], "outside the grid"),
    (["--field", "magnetic"], "unknown field"),
    (["--planner", "ants"], "unknown planner"),
    (["--record", "sometimes"], "--record: must be all, leader, none or every:K"),
    (["--goal-tolerance", "-1"], "--goal-tolerance: must be in [0, 1e+06]"),
    (["--goal-tolerance", "1e308"], "--goal-tolerance: must be in [0, 1e+06]"),
    (["--goal-tolerance", "nan"], "--goal-tolerance"),
    (["--sensing", "1e9"], "--sensing: must be in [0, 1e+06]"),
    (["--sensing", "inf"], "--sensing"),
    (["--sensing", "0.5"], "--sensing: must be a range in cells >= 1"),
    (["--movers", "1000000000"], "--movers: must be an integer 0..1000000"),
    (["--movers", "100000"], "--movers"),
    (["--vicinity", "100000"], "--vicinity: must be an integer 0..64"),
    (["--steps", "0"], "--steps: must be an integer 1..10000000"),
    (["--steps", "1000000000000"], "--steps: must be an integer 1..10000000"),
    (["--seed", "-1"], "--seed"),
    (["--fps", "1e308", "--animate"], "--fps: must be a number > 0 and <= 100"),
    (["--frame-size", "big", "--animate"], "--frame-size: must be WIDTHxHEIGHT"),
    (["--v-max", "1e308"], "--v-max"),
    (["--init-speed", "1e308"], "--init-speed"),
])
def test_bad_options(tmp_path, capsys, args, words):
    assert run_cli(ROOT / "examples/arenas/open_field.toml", "--out", tmp_path / "o", *args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0] and "Traceback" not in err[0]


@pytest.mark.parametrize("argv, words", [
    (["run", "x.toml", "--nope"], "No such option: --nope"),
    (["nosuchcmd"], "No such command"),
    (["run", "x.toml", "--robots", "abc"], "--robots"),
    (["bench-sim", "--only", "nope"], "unknown figure group"),
])
def test_usage_errors_exit_2_without_traceback(capsys, argv, words):
    # typer >= 0.2x raises its own copy of click's exceptions (typer._click); both are usage errors
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


def test_interrupted_write_keeps_the_good_file(tmp_path, monkeypatch):
    from swarmpath import outputs

    target = tmp_path / "result.json"
    outputs.write_json(target, {"good": True})

    def boom(self, data):
        raise KeyboardInterrupt

    monkeypatch.setattr(Path, "write_bytes", boom)
    with pytest.raises(KeyboardInterrupt):
        outputs.write_json(target, {"good": False})
    monkeypatch.undo()
    assert json.loads(target.read_text()) == {"good": True}
    assert list(tmp_path.iterdir()) == [target]


def test_vicinity_and_the_deprecated_sensor_range(tmp_path, capsys):
    ex = ROOT / "examples/arenas/cavity.toml"
    assert run_cli(ex, "--out", tmp_path / "a", "--vicinity", "2", "--no-figures") == 0
    assert json.loads((tmp_path / "a/result.json").read_text())["matrix"]["vicinity_depth"] == 2
    assert run_cli(ex, "--out", tmp_path / "b", "--sensor-range", "2", "--no-figures") == 0
    assert "--sensor-range is deprecated" in capsys.readouterr().err
    a, b = (json.loads((tmp_path / d / "result.json").read_text()) for d in "ab")
    assert a["path"] == b["path"] and b["matrix"]["vicinity_depth"] == 2
    with pytest.warns(DeprecationWarning, match="vicinity_depth"):
        res = swarmpath.run(ex, sensor_range=2, figures=False)
    assert res.problem.grid.values.vicinity_depth == 2


def test_planner_options_by_flag_and_by_set_are_the_same(tmp_path):
    ex = ROOT / "examples/arenas/open_field.toml"
    assert run_cli(ex, "--out", tmp_path / "a", "--robots", "12", "--c2", "2.5", "--field", "ring", "--no-figures") == 0
    assert run_cli(ex, "--out", tmp_path / "b", "--set", "robots=12", "--set", "c2=2.5", "--set", "field=ring",
                   "--no-figures") == 0
    a, b = (json.loads((tmp_path / d / "result.json").read_text()) for d in "ab")
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b and a["parameters"]["robots"] == 12 and a["field"] == "ring"


def test_version_and_python_m(capsys):
    import subprocess
    import sys

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"swarmpath {swarmpath.__version__}"
    done = subprocess.run([sys.executable, "-m", "swarmpath", "--version"], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0 and done.stdout.strip() == f"swarmpath {swarmpath.__version__}"


def test_planners_lists_every_planner_and_its_schema(capsys):
    assert main(["planners"]) == 0
    text = capsys.readouterr().out
    assert "pso" in text and "--robots 30" in text and "an integer 1..1000000" in text
    assert main(["planners", "pso", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["name"] == "pso" and doc["options"]["properties"]["c1"]["maximum"] == 4
    assert main(["planners", "ants"]) == 2


# --------------------------------------------------------------------------- issue 16: figures and animations


def test_video_formats_fps_and_frame_size(tmp_path):
    from PIL import Image

    ex = ROOT / "examples/arenas/open_field.toml"
    out = tmp_path / "v"
    assert run_cli(ex, "--out", out, "--robots", "8", "--video", "both", "--fps", "10", "--frame-size", "480x360") == 0
    with Image.open(out / "swarm.gif") as im:
        assert im.size == (480, 360) and im.info["duration"] == 100
    assert (out / "swarm.mp4").stat().st_size > 1000 and (out / "convergence.png").stat().st_size > 1000
    res = swarmpath.run(ex, out=tmp_path / "m", robots=8, video="mp4", figures=False)
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == [MANIFEST, "result.json", "swarm.mp4",
                                                                   "trajectory.npz"]
    assert any(f.name == "swarm.mp4" for f in res.files)


@pytest.mark.parametrize("args, words", [
    (["--video", "avi"], "--video: must be gif, mp4 or both"),
    (["--frame-size", "12"], "--frame-size: must be WIDTHxHEIGHT"),
    (["--frame-size", "100x100", "--animate"], "--frame-size: each side must be 160..4096"),
    (["--fps", "0", "--animate"], "--fps: must be a number"),
    (["--video", "gif", "--record", "none"], "an animation needs recorded frames"),
])
def test_bad_animation_options_are_one_line(tmp_path, capsys, args, words):
    assert run_cli(ROOT / "examples/arenas/open_field.toml", "--out", tmp_path / "o", *args) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and words in err, err
    assert not (tmp_path / "o").exists()  # said before anything was planned or written
