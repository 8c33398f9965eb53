"""Every command in the README's code blocks, run as a newcomer would (from the repository root),
and every path in the README's and docs' commands found in the repository.

How each command of a ```sh block is checked (``how``):

* **run**: run fully, with the same arguments, in a scratch folder where ``examples/`` is the
  repository's (so the README's relative paths resolve and its outputs land in the scratch
  folder): ``swarmpath run``, ``convert``, ``generate``, ``planners``, ``warmup``, ``--version``
  (``swarmpath ...`` and ``python -m swarmpath ...`` through :func:`swarmpath.cli.main`, in this
  process) and ``python examples/env_policies.py`` (a child process);
* **bench, capped**: ``swarmpath bench`` with ``--sample 2 --jobs 1`` added: the same files and
  planners, two rows each, on one process (the README's rows are a benchmark, not a check);
* **help**: ``swarmpath serve`` (a server runs until stopped), ``examples/train_leader_ppo.py``
  (PPO trains for minutes) and a synopsis line (placeholders such as ``ARENA`` and ``[...]``): its
  ``--help`` exits 0, and every flag the line names is in that help;
* **parsed**: ``pip install -e .[EXTRA]`` (every extra named exists in pyproject.toml; re-installing
  is the environment's business), ``bash scripts/install-browser.sh`` (the script exists and
  ``bash -n`` accepts it) and ``python -m pytest`` (the whole suite, which contains this test: CI
  runs it).

The ```python blocks are executed in order, in one namespace, in the same scratch folder.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
#: scripts checked with --help only, and why
HELP_ONLY_SCRIPTS = {"examples/train_leader_ppo.py": "trains PPO for minutes"}
#: swarmpath commands checked with --help only, and why
HELP_ONLY_COMMANDS = {"serve": "a server runs until it is stopped"}
#: a word of a synopsis: a placeholder in capitals (ARENA, DIR, N) or an optional part in brackets
PLACEHOLDER = re.compile(r"^(\[.*|[A-Z][A-Z_]+(,[A-Z]+)*|.*\]|[A-Z]+=[A-Z]+)$")


def code_blocks(path: Path, lang: str) -> list[str]:
    """The text of every fenced block of ``path`` opened with ```` ```lang ````."""
    found = re.findall(r"^```(\w*)\n(.*?)^```", path.read_text(), flags=re.S | re.M)
    return [text for tag, text in found if tag == lang]


def commands(block: str) -> list[list[str]]:
    """The commands of a sh block: comments dropped, indented lines joined to the line above
    (a synopsis that goes on), ``&&`` splitting a line into its commands."""
    lines: list[str] = []
    for raw in block.splitlines():
        if raw[:1] in (" ", "\t") and lines:
            lines[-1] += " " + raw.strip()
        elif raw.strip():
            lines.append(raw)
    out = []
    for line in lines:
        words = shlex.split(line, comments=True)
        cmd: list[str] = []
        for w in [*words, "&&"]:
            if w == "&&":
                if cmd:
                    out.append(cmd)
                cmd = []
            else:
                cmd.append(w)
    return out


def how(cmd: list[str]) -> str:
    """``run``, ``bench``, ``help`` or ``parsed`` (the module notes say why)."""
    argv = swarmpath_argv(cmd)
    if argv is not None:
        if any(PLACEHOLDER.match(w) for w in argv[1:]) or (argv and argv[0] in HELP_ONLY_COMMANDS):
            return "help"
        return "bench" if argv[:1] == ["bench"] else "run"
    if cmd[0] == "pip" or cmd[0] == "bash" or cmd[:3] == ["python", "-m", "pytest"]:
        return "parsed"
    if cmd[0] == "python" and cmd[1] in HELP_ONLY_SCRIPTS:
        return "help"
    if cmd[0] == "python" and cmd[1].endswith(".py"):
        return "run"
    raise AssertionError(f"no rule for the README command {shlex.join(cmd)!r}: add one to tests/test_readme.py")


def swarmpath_argv(cmd: list[str]) -> list[str] | None:
    if cmd[0] == "swarmpath":
        return cmd[1:]
    if cmd[:3] == ["python", "-m", "swarmpath"]:
        return cmd[3:]
    return None


README_SH = [commands(b) for b in code_blocks(README, "sh")]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """A scratch folder where ``examples`` is the repository's: the README's relative paths resolve
    and the commands' outputs stay out of the repository."""
    here = tmp_path_factory.mktemp("readme")
    (here / "examples").symlink_to(ROOT / "examples")
    return here


def cli(argv: list[str], capsys) -> tuple[int, str]:
    from swarmpath.cli import main

    capsys.readouterr()
    rc = main(argv)
    got = capsys.readouterr()
    return rc, got.out + got.err


def check_parsed(cmd: list[str]) -> None:
    if cmd[0] == "pip":
        assert cmd[1] == "install" and cmd[2] == "-e", cmd
        spec = cmd[3]
        m = re.fullmatch(r"\.(?:\[([\w,-]+)\])?", spec)
        assert m, f"pip installs the checkout: {spec!r}"
        extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
        for extra in (m.group(1) or "").split(","):
            assert not extra or extra in extras, f"no extra {extra!r} in pyproject.toml"
    elif cmd[0] == "bash":
        script = ROOT / cmd[1]
        assert script.is_file(), script
        assert subprocess.run(["bash", "-n", str(script)], check=False).returncode == 0
    else:  # python -m pytest: the suite is there
        assert (ROOT / "tests" / "conftest.py").is_file()


def check_help(cmd: list[str], capsys) -> None:
    argv = swarmpath_argv(cmd)
    if argv is None:  # a script
        out = subprocess.run([sys.executable, str(ROOT / cmd[1]), "--help"], capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": str(ROOT / "src")}, check=False, timeout=120)
        assert out.returncode == 0, out.stderr
        text = out.stdout
    else:
        head = [w for w in argv if not w.startswith("-") and not PLACEHOLDER.match(w)][:1]
        planner = [argv[i + 1] for i, w in enumerate(argv[:-1]) if w == "--planner" and not PLACEHOLDER.match(argv[i + 1])]
        rc, text = cli([*head, *(["--planner", planner[0]] if planner else []), "--help"], capsys)
        assert rc == 0, text
    flags = {w.split("=")[0].strip("[]") for w in cmd if w.lstrip("[").startswith("--")}
    missing = sorted(f for f in flags if f not in text and f != "--help")
    assert not missing, f"{shlex.join(cmd)}: {missing} not in its --help"


@pytest.mark.parametrize("block", range(len(README_SH)), ids=[f"sh{k}" for k in range(len(README_SH))])
def test_readme_sh_block(block, workspace, capsys, monkeypatch):
    monkeypatch.chdir(workspace)
    monkeypatch.setenv("COLUMNS", "200")
    for cmd in README_SH[block]:
        kind = how(cmd)
        if kind == "parsed":
            check_parsed(cmd)
        elif kind == "help":
            check_help(cmd, capsys)
        elif swarmpath_argv(cmd) is not None:
            argv = swarmpath_argv(cmd)
            if kind == "bench":  # the README's own --sample, if any, gives way to 2
                argv = [w for i, w in enumerate(argv) if w != "--sample" and argv[i - 1] != "--sample"]
                argv = [*argv, "--sample", "2", "--jobs", "1"]
            rc, text = cli(argv, capsys)
            assert rc == 0, f"{shlex.join(cmd)}:\n{text}"
            if argv[0] == "run" and "--help" not in argv:
                assert re.search(r"(reached the goal|stopped: \w+) in \d+ steps; path \d+ cells, length [\d.]+", text)
        else:  # a script of the repository
            out = subprocess.run([sys.executable, *cmd[1:]], capture_output=True, text=True, cwd=workspace,
                                 env={**os.environ, "PYTHONPATH": str(ROOT / "src")}, check=False, timeout=300)
            assert out.returncode == 0, f"{shlex.join(cmd)}:\n{out.stderr}"


def test_readme_python_blocks_run(workspace, monkeypatch, capsys):
    monkeypatch.chdir(workspace)
    session = {"__name__": "readme"}  # one session: a later block may use what an earlier one made
    for code in code_blocks(README, "python"):
        exec(compile(code, "README.md python block", "exec"), session)
    assert (workspace / "my_arena.toml").is_file() and (workspace / "out" / "mine" / "result.json").is_file()


def test_every_readme_command_has_a_rule():
    kinds = [how(c) for block in README_SH for c in block]
    assert kinds.count("run") >= 8 and "help" in kinds and "parsed" in kinds


#: words of a command that name a file or folder of the repository
REPO_PATH = re.compile(r"^(examples|benchmarks|scripts|docs|tests|schema|src)/")


@pytest.mark.parametrize("doc", [README, *DOCS], ids=lambda p: p.name)
def test_commands_name_only_paths_in_the_repository(doc):
    blocks = code_blocks(doc, "sh") + code_blocks(doc, "python") + code_blocks(doc, "")
    words = [w for b in blocks for line in b.splitlines() for w in re.split(r"[\s\"'(),=]+", line) if w]
    for w in words:
        assert not w.startswith("../"), f"{doc.name}: {w} lies outside the repository"
        if REPO_PATH.match(w):
            path = ROOT / w.rstrip(".,:;")
            assert path.exists() or path.parent.name == "out", f"{doc.name}: {w} is not in the repository"
