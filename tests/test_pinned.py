"""Today's results, pinned: the reorganised code gives main's ``result.json``,
``trajectory.npz`` and bench rows (``scripts/pin_results.py`` wrote them from
commit 40ed458, before the reorganisation).

What changed on purpose, and only that: ``matrix.sensor_range`` is called
``matrix.vicinity_depth``; ``result.json`` gained ``stats`` and the PSO
parameters ``engine``; bench rows gained the columns ``planner`` and
``iterations``. On an arena with a start zone (``paper_figure1``,
``paper_figure1_ring``, ``cluttered_every5``, ``cavity_vicinity``) the swarm's
path runs from the zone's one start cell, ``Problem.start_point``, the cell
every planner starts from, instead of from the first leader's cell: ``start``,
``path``, ``path_length`` and the trajectory's ``path`` were pinned anew for
that, the swarm's motion (steps, positions, trail) is main's.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import pin_results  # noqa: E402

PINNED = json.loads((ROOT / "tests" / "data" / "pinned_results.json").read_text())
NEEDS_MAPS = pytest.mark.skipif(not (pin_results.MAPS / "rmtst01.map").exists(), reason="benchmark map not available")


def as_of_main(doc: dict) -> dict:
    """A result document of today in the form main wrote it."""
    doc = json.loads(json.dumps(doc))
    doc["matrix"]["sensor_range"] = doc["matrix"].pop("vicinity_depth")
    doc.pop("stats")
    doc["parameters"].pop("engine")
    assert doc.pop("dims") == 2  # the dimension, a key added since
    return doc


@NEEDS_MAPS
@pytest.mark.parametrize("name", sorted(pin_results.RUNS))
def test_runs_are_main_s(name, tmp_path):
    now = pin_results.run_case(name, tmp_path)
    want = PINNED["runs"][name]
    assert as_of_main(now["result"]) == want["result"]
    assert now["trajectory"] == want["trajectory"]


@NEEDS_MAPS
@pytest.mark.parametrize("field", ["geodesic", "ring"])
def test_bench_rows_are_main_s(field, tmp_path):
    from swarmpath.bench import COLUMNS

    rows = [dict(zip(COLUMNS, r)) for r in pin_results.bench_rows(field, tmp_path)]
    # main's columns: map, row, bucket, ..., steps, reason (the wall time left out)
    pinned = ("map", "row", "bucket", "start_x", "start_y", "goal_x", "goal_y", "optimal", "success", "path_length",
              "ratio", "steps", "reason")
    old = [[r[c] for c in pinned] for r in rows]
    assert {(r["planner"], r["iterations"], r["dims"], r["start_z"], r["goal_z"]) for r in rows} == {("pso", "", "2", "", "")}
    assert old == PINNED["bench"][field]
