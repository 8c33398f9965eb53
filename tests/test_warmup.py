"""The engine's first compile: told beforehand in one line, done ahead by ``swarmpath warmup``.

The cache is pointed at an empty folder with ``NUMBA_CACHE_DIR`` in a child process: numba
reads it when it is imported, so the parent's cache is never touched.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from swarmpath.warmup import NOTICE, kernels, uses_kernels

ROOT = Path(__file__).parent.parent
ARENA = ROOT / "examples/arenas/open_field.toml"


def child(code_or_args, cache: Path, *, cli: bool = False) -> subprocess.CompletedProcess:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    cmd = [sys.executable, "-m", "swarmpath.cli", *code_or_args] if cli else [sys.executable, "-c", code_or_args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=1800, check=False)


def test_kernels_are_found_and_inlined_ones_left_out():
    found = {k.name for k in kernels()}
    assert "search.octile_search" in found and "search.settled_moves" not in found  # inline="always"
    assert uses_kernels("pso") and uses_kernels("astar")


def test_a_planner_without_kernels_never_waits(monkeypatch):
    from swarmpath import planners
    from swarmpath.planners import PlannerSpec
    from swarmpath.planners.options import NoOptions

    def factory(options, hooks):  # a planner of plain Python: nothing to compile
        raise NotImplementedError

    planners.register(PlannerSpec("plain-test", NoOptions, factory, "test"))
    try:
        from swarmpath.warmup import engine_cached

        assert not uses_kernels("plain-test") and engine_cached("plain-test")
    finally:
        planners.unregister("plain-test")


def test_an_empty_cache_is_seen_before_any_call(tmp_path):
    out = child("from swarmpath.warmup import engine_cached, missing_kernels; "
                "print(engine_cached(), missing_kernels())", tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("False")
    assert not list(tmp_path.rglob("*.nbi"))  # nothing was compiled to find out


@pytest.mark.slow
def test_the_first_run_says_so_once_and_warmup_leaves_nothing_to_compile(tmp_path):
    first = child(["run", str(ARENA), "--out", str(tmp_path / "a"), "--robots", "8", "--no-figures"], tmp_path, cli=True)
    assert first.returncode == 0, first.stderr
    assert first.stderr.strip().splitlines() == [NOTICE]  # one line, nothing else (not a terminal: no spinner)
    again = child(["run", str(ARENA), "--out", str(tmp_path / "b"), "--robots", "8", "--no-figures"], tmp_path, cli=True)
    assert again.returncode == 0 and again.stderr.strip() == ""
    warm = child(["warmup"], tmp_path, cli=True)
    assert warm.returncode == 0 and "compiled already" in warm.stdout
    # and after it a run compiles nothing: on a big map, with two threads, with the ring field,
    # nor an episode of the learning environments
    # (every kernel of swarmpath.kernels that missed the disk cache in the child was compiled there)
    code = ("import numpy as np, swarmpath\n"
            "blocked = np.zeros((300, 300), bool); blocked[50:250, 150] = True\n"
            "swarmpath.run(swarmpath.world.sources.Source('m', 'map', blocked, None, 1.0), start=(5, 5),"
            " goal=(290, 290), robots=4500, steps=20)\n"
            f"swarmpath.run({str(ARENA)!r}, field='ring', record='none', figures=False)\n"
            "from swarmpath.env import parallel_env\n"  # and an episode of the environments, with sensing
            "env = parallel_env(family='rooms', robots=6, sensing=5.0, movers=2, max_steps=8)\n"
            "obs, _ = env.reset(seed=3)\n"
            "for _ in range(5):\n"
            "    env.step({a: 1 for a in env.agents})\n"
            "from swarmpath.warmup import kernels\n"
            "print(sorted(k.name for k in kernels() if sum(k.dispatcher.stats.cache_misses.values())))\n"
            "print(len([k for k in kernels() if sum(k.dispatcher.stats.cache_hits.values())]))\n")
    out = child(code, tmp_path)
    assert out.returncode == 0, out.stderr
    compiled, loaded = out.stdout.strip().splitlines()
    assert compiled == "[]" and int(loaded) > 20  # nothing compiled, and the kernels were loaded


def _without_env_extra(monkeypatch):
    """As on a machine without the ``env`` extra: gymnasium cannot be imported, nor swarmpath.env."""
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # ``import gymnasium`` raises ImportError
    for name in [m for m in sys.modules if m == "swarmpath.env" or m.startswith("swarmpath.env.")]:
        monkeypatch.delitem(sys.modules, name)


def test_a_part_whose_extra_is_absent_is_skipped_named_and_the_rest_recorded(monkeypatch, tmp_path):
    import swarmpath.warmup as w

    _without_env_extra(monkeypatch)
    manifest = tmp_path / w.MANIFEST
    monkeypatch.setattr(w, "_manifest_file", lambda found: manifest)
    env_parts = [p for p in w.tasks("pso") if p.extra == "env"]
    assert [p.absent() for p in env_parts] == [("gymnasium",)]
    with pytest.raises(ImportError):  # what the warm-up met before it looked at the extra
        env_parts[0].call()

    done = w.warmup(["pso"])
    assert not done.failed, done.failed
    assert [(s.planner, s.label, s.extra, s.absent) for s in done.skipped] == [
        ("pso", env_parts[0].label, "env", ("gymnasium",))]
    assert "pip install -e '.[env]'" in done.skipped[0].describe()
    doc = w.record()
    assert "pso" in doc["planners"] and doc["skipped"] == {"pso": [env_parts[0].label]}
    assert doc["compiled"] == list(done.compiled_names)
    assert w.engine_cached("pso")  # a run now says nothing: the swarm engine is recorded


def test_a_part_that_fails_is_named_and_its_planner_not_recorded(monkeypatch, tmp_path):
    import swarmpath.warmup as w

    manifest = tmp_path / w.MANIFEST
    monkeypatch.setattr(w, "_manifest_file", lambda found: manifest)

    def broken():
        raise RuntimeError("kernel under construction")

    monkeypatch.setattr(w, "tasks", lambda planner: [w.Part("a part", broken)] if planner == "astar"
                        else [w.Part("planner apf", lambda: None)])
    done = w.warmup(["astar", "apf"])
    assert [(f.planner, f.label) for f in done.failed] == [("astar", "a part")]
    assert "kernel under construction" in done.failed[0].error
    assert set(w.record()["planners"]) == {"apf"}


def test_warmup_names_the_parts_it_skipped(monkeypatch, tmp_path, capsys):
    import swarmpath.warmup as w
    from swarmpath.cli import main

    _without_env_extra(monkeypatch)
    monkeypatch.setattr(w, "_manifest_file", lambda found: tmp_path / w.MANIFEST)
    assert main(["warmup"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1] == ("skipped environments: moves, rewards, windows: needs the env extra "
                         "(gymnasium not installed; pip install -e '.[env]')")
