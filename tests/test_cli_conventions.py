"""Command-line conventions: ``swarmpath run --planner X --help`` shows X's options only, each with
X's own help, while parsing still knows every planner's flags (an option X lacks is the run's own
one-line error); the summary line of a run gives success, steps, path length and wall time."""

import re
from pathlib import Path

import pytest

from swarmpath.cli import main
from swarmpath.planners import DEFAULT_PLANNER, get_spec, names

ROOT = Path(__file__).resolve().parents[1]
ARENA = ROOT / "examples" / "arenas" / "open_field.toml"


def _flags(planner: str) -> set[str]:
    return {"--" + k.replace("_", "-") for k in get_spec(planner).options.model_fields}


def _all_flags() -> set[str]:
    return set().union(*(_flags(p) for p in names()))


def _help(args, capsys, monkeypatch) -> str:
    monkeypatch.setenv("COLUMNS", "1000")  # one help line a flag: descriptions are not wrapped
    capsys.readouterr()
    assert main(args) == 0
    return capsys.readouterr().out


def _run_flags() -> set[str]:
    """The flags of ``swarmpath run`` itself (not generated from a planner)."""
    import inspect

    from swarmpath.cli import run_command

    out = set()
    for name, p in inspect.signature(run_command).parameters.items():
        decls = getattr(p.default, "param_decls", None)
        if decls is None:
            continue
        out |= {d.split("/")[0] for d in decls if d.startswith("--")} or {"--" + name.replace("_", "-")}
    return out


def _shown(text: str) -> set[str]:
    return set(re.findall(r"(?<![\w-])--[a-z0-9][a-z0-9-]*", text))


@pytest.mark.parametrize("planner", names())
def test_run_help_shows_the_planners_options_only_with_its_own_help(planner, capsys, monkeypatch):
    text = _help(["run", "--planner", planner, "--help"], capsys, monkeypatch)
    shown = _shown(text)
    own = _flags(planner)
    assert own <= shown
    others = (_all_flags() - own) & shown  # another planner's flag: only where the run has it too
    assert others <= _run_flags(), f"{planner}'s help shows {sorted(others - _run_flags())}"
    spec = get_spec(planner)
    for name, info in spec.options.model_fields.items():
        assert info.description in text, (planner, name)
    assert f"Options of {planner} " in text


def test_an_option_two_planners_share_shows_each_planners_help(capsys, monkeypatch):
    shared = [(n, a, b) for a in names() for b in names() if a < b
              for n in set(get_spec(a).options.model_fields) & set(get_spec(b).options.model_fields)
              if get_spec(a).options.model_fields[n].description != get_spec(b).options.model_fields[n].description]
    assert shared, "no two planners share an option with different help"
    for name, a, b in shared[:4]:
        da, db = (get_spec(p).options.model_fields[name].description for p in (a, b))
        text_a = _help(["run", "--planner", a, "--help"], capsys, monkeypatch)
        text_b = _help(["run", "--help", f"--planner={b}"], capsys, monkeypatch)  # either order, either form
        assert da in text_a and db not in text_a
        assert db in text_b and da not in text_b


def test_run_help_without_a_planner_shows_the_defaults(capsys, monkeypatch):
    text = _help(["run", "--help"], capsys, monkeypatch)
    assert _flags(DEFAULT_PLANNER) <= _shown(text)
    assert (_all_flags() - _flags(DEFAULT_PLANNER)) & _shown(text) <= _run_flags()
    assert "--planner NAME --help" in text


def test_bench_help_shows_the_options_of_every_planner_named(capsys, monkeypatch):
    text = _help(["bench", "--planner", "pso,astar", "--help"], capsys, monkeypatch)
    assert _flags("pso") | _flags("astar") <= _shown(text)
    assert (_all_flags() - _flags("pso") - _flags("astar")) & _shown(text) <= _run_flags()


def test_an_unknown_planner_in_help_is_one_line(capsys, monkeypatch):
    capsys.readouterr()
    assert main(["run", "--planner", "nosuch", "--help"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown planner 'nosuch'" in err[0] and "astar" in err[0]


def test_parsing_still_knows_every_flag(tmp_path, capsys):
    # a flag of another planner parses, and the run says in one line that astar has no such option
    assert main(["run", str(ARENA), "--planner", "astar", "--robots", "5", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--robots" in err[0] and "astar" in err[0]


@pytest.mark.parametrize("planner", ["pso", "astar"])
def test_the_summary_line_gives_success_steps_length_and_wall_time(planner, tmp_path, capsys):
    import json

    assert main(["run", str(ARENA), "--planner", planner, "--out", str(tmp_path), "--no-figures", "-q"]) == 0
    line = capsys.readouterr().out.strip()
    doc = json.loads((tmp_path / "result.json").read_text())
    m = re.fullmatch(r"(reached the goal|stopped: \w+) in (\d+) steps; path (\d+) cells, length ([\d.]+); "
                     r".*; wall time ([\d.]+) s; wrote .*/", line)
    assert m, line
    assert (m.group(1) == "reached the goal") == doc["success"]
    assert int(m.group(2)) == doc["steps"] and int(m.group(3)) == len(doc["path"])
    assert float(m.group(4)) == pytest.approx(doc["path_length"], abs=5e-4)
    assert float(m.group(5)) == pytest.approx(doc["wall_time_s"], abs=5e-3)
