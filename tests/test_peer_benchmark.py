"""benchmarks/peers.py runs on small maps, with the peers or without them (a note, no failure), and its
lines say whether the lengths agree; benchmarks/game_maps.py writes MovingAI files whose optimal
lengths swarmpath reads back."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).parent / "data"
sys.path.insert(0, str(ROOT / "benchmarks"))

import game_maps  # noqa: E402
import peers  # noqa: E402


@pytest.fixture
def small_maps(tmp_path):
    for name in ("cave128.map", "rooms120.map"):
        for suffix in ("", ".scen"):
            (tmp_path / (name + suffix)).write_bytes((DATA / (name + suffix)).read_bytes())
    return tmp_path


def test_without_the_peers_it_notes_them_and_still_compares_with_scipy(small_maps, monkeypatch, capsys):
    monkeypatch.setattr(peers, "peer_module", lambda name: None)
    assert peers.main(["--maps", str(small_maps), "--quick", "--only", "pair", "--only", "2d"]) == 0
    out = capsys.readouterr().out
    assert "not installed (skipped): pyastar2d, scikit-image, scikit-fmm, networkx" in out
    rows = [ln for ln in out.splitlines() if ln.startswith("| single pair") or ln.startswith("| 2d field")]
    scipy_rows = [ln for ln in rows if "scipy dijkstra" in ln]
    assert len(scipy_rows) == 4 and all("| yes |" in ln for ln in scipy_rows)
    assert sum("not installed" in ln for ln in rows) == 2 * 2 + 2 * 2  # pyastar2d, networkx; fmm, skimage


def test_with_the_peers_pyastar2d_is_marked_as_playing_by_other_rules(small_maps, capsys):
    pytest.importorskip("pyastar2d")
    assert peers.main(["--maps", str(small_maps), "--quick", "--only", "pair"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if "| pyastar2d |" in ln)
    assert "cuts corners" in line


def test_the_game_maps_are_reproducible_and_their_scen_lengths_are_optimal(tmp_path):
    from swarmpath.search.geodesic import geodesic_distance
    from swarmpath.world.maps import read_movingai, read_scen

    a, b = game_maps.cave(96, 5), game_maps.cave(96, 5)
    assert np.array_equal(a, b) and 0.1 < a.mean() < 0.6
    rows = game_maps.scenario_rows(a, 4, seed=1)
    game_maps.write_scen(tmp_path / "c.map.scen", "c.map", a.shape, rows)
    for row in read_scen(tmp_path / "c.map.scen"):
        d = geodesic_distance(a, row.start)[row.goal[1], row.goal[0]]
        assert d == pytest.approx(row.optimal, abs=1e-7)
    assert game_maps.room_map(120, 2).shape == (120, 120)
    assert read_movingai(DATA / "cave128.map").shape == (128, 128)
