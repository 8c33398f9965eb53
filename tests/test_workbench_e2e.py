"""The web workbench in a real headless browser (Playwright driving Debian's chromium).

Painting and erasing cells on a drawn arena and on a loaded MovingAI map, dragging the
start and the goal, the planner's search drawn live (A*'s and D* Lite's expanded cells,
the ant colony's pheromone, the fog of a sensing run), the comparison of planners on one
problem, the replay scrubber, a ``.scen`` file's row picker; and the fixes: a canvas that
keeps its place and size when a run starts, left-drag panning in the view tool, every
control reachable by keyboard with a visible focus ring and a name (axe-core finds no
serious or critical violation), the goal tolerance drawn, step counters that never pass
the limit, plurals.

Needs ``bash scripts/install-browser.sh`` (chromium, and axe-core in build/test-node). Without
them the tests are skipped, or fail when ``CI`` is set.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

import pytest
from browser_support import ARTIFACTS, chromium, missing, open_page, served  # noqa: F401

ROOT = Path(__file__).parent.parent
DATA = Path(__file__).parent / "data"
AXE = Path(os.environ.get("SWARMPATH_TEST_NODE", ROOT / "build" / "test-node")) / "node_modules" / "axe-core" / "axe.min.js"


@pytest.fixture(scope="module")
def base_url(tmp_path_factory):
    """The web app served by uvicorn on a free loopback port, in a thread (no figures: quicker runs)."""
    with served(tmp_path_factory.mktemp("web-data"), figures=False) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    with chromium() as b:
        yield b


@pytest.fixture
def page(browser, base_url):
    """A fresh page on the app, ready, with a new 60 x 40 arena; page errors fail the test."""
    errors: list[str] = []
    pg = open_page(browser, base_url, errors)
    yield pg
    pg.close()
    assert errors == []


def client(page, point) -> list[float]:
    return page.evaluate("([x, y]) => window.swarmpath.unitsToClient(x, y)", list(point))


def drag(page, a, b, steps: int = 6) -> None:
    """Drag on the canvas from arena point ``a`` to ``b`` (units) with the left button."""
    x0, y0 = client(page, a)
    x1, y1 = client(page, b)
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move(x1, y1, steps=steps)
    page.mouse.up()


def arena_on_page(page) -> dict:
    return page.evaluate("window.swarmpath.arena()")


def set_number(page, testid: str, value) -> None:
    box = page.get_by_test_id(testid)
    box.fill(str(value))
    box.press("Tab")


def raster_rows(arena: dict) -> list[str]:
    (layer,) = [o for o in arena["obstacles"] if o["type"] == "raster"]
    return layer["rows"]


def ready(page):
    from playwright.sync_api import expect

    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run", timeout=20_000)


def run_and_wait(page, text: str = "Goal reached", timeout: float = 60_000):
    from playwright.sync_api import expect

    page.get_by_test_id("run-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text(text, timeout=timeout)


def record_statuses(page) -> None:
    """Keep every text the run status shows in ``window.__statuses``."""
    page.evaluate("""() => {
        window.__statuses = [];
        const el = document.querySelector('[data-testid=run-status]');
        new MutationObserver(() => window.__statuses.push(el.textContent)).observe(el, {childList: true, characterData: true, subtree: true});
    }""")


def small_map(tmp_path):
    """A 48 x 32 MovingAI map: a border, two walls; and its blocked array."""
    import numpy as np

    from swarmpath.world.maps import write_movingai

    blocked = np.zeros((32, 48), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    blocked[:22, 16:19] = True
    blocked[10:, 31:34] = True
    return write_movingai(tmp_path / "walls.map", blocked), blocked


# --------------------------------------------------------------------------- fixes and accessibility
def axe_violations(page) -> list[dict]:
    if not AXE.is_file():
        missing(f"axe-core is not installed at {AXE}")
    page.add_script_tag(path=str(AXE))
    return page.evaluate("""async () => {
        const r = await axe.run(document, {resultTypes: ['violations']});
        return r.violations.map(v => ({id: v.id, impact: v.impact, nodes: v.nodes.map(n => n.target.join(' ')).slice(0, 5)}));
    }""")


def test_axe_finds_no_serious_or_critical_violation(page):
    page.get_by_test_id("sensing-box").locator("summary").click()  # the folded options too
    bad = [v for v in axe_violations(page) if v["impact"] in ("serious", "critical")]
    assert bad == []


def test_keyboard_reaches_load_file_with_a_visible_focus_ring(page):
    choosers = []
    page.on("filechooser", choosers.append)  # the file dialog is caught from now on
    page.locator("body").click(position={"x": 5, "y": 5})
    reached = []
    for _ in range(40):
        page.keyboard.press("Tab")
        reached.append(page.evaluate("document.activeElement.dataset.testid || document.activeElement.id"))
        if reached[-1] == "load-file":
            break
    assert reached[-1] == "load-file", reached
    ring = page.evaluate("""() => { const s = getComputedStyle(document.activeElement);
        return {style: s.outlineStyle, width: parseFloat(s.outlineWidth), colour: s.outlineColor}; }""")
    assert ring["style"] != "none" and ring["width"] >= 2, ring
    page.keyboard.press("Enter")
    deadline = time.monotonic() + 10
    while not choosers and time.monotonic() < deadline:
        page.wait_for_timeout(50)
    assert choosers and choosers[0].is_multiple()
    # every control has a name a screen reader reads out
    nameless = page.evaluate("""() => [...document.querySelectorAll('input, select, button, canvas')]
        .filter(el => !(el.labels && el.labels.length) && !el.getAttribute('aria-label') && !el.title && !el.textContent.trim())
        .map(el => el.id || el.dataset.testid)""")
    assert nameless == []


def test_the_canvas_keeps_its_place_when_a_run_starts_and_counts_one_robot(page):
    from playwright.sync_api import expect

    box = page.get_by_test_id("arena-canvas").bounding_box()
    assert box["y"] + box["height"] <= 900  # above the fold
    page.get_by_test_id("param-planner").select_option("astar")
    set_number(page, "param-delay", 20)
    ready(page)
    page.get_by_test_id("run-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Running", timeout=20_000)
    assert page.get_by_test_id("arena-canvas").bounding_box() == box
    expect(page.get_by_test_id("run-status")).to_contain_text("Goal reached", timeout=60_000)
    expect(page.get_by_test_id("download-result.json")).to_be_visible(timeout=30_000)
    assert page.get_by_test_id("arena-canvas").bounding_box() == box
    assert page.evaluate("window.scrollY") == 0
    status = page.get_by_test_id("run-status").text_content()
    assert "(1 robot, seed 0" in status and "1 robots" not in status


def test_left_drag_pans_in_the_view_tool_and_arrow_keys_pan(page):
    before = arena_on_page(page)
    for _ in range(2):
        page.get_by_test_id("zoom-in").click()
    v0 = page.evaluate("window.swarmpath.view()")
    page.get_by_test_id("tool-view").click()
    drag(page, (30, 20), (25, 17))
    v1 = page.evaluate("window.swarmpath.view()")
    assert v1["cx"] == pytest.approx(v0["cx"] + 5, abs=0.2) and v1["cy"] == pytest.approx(v0["cy"] + 3, abs=0.2)
    assert arena_on_page(page) == before  # nothing drawn
    page.get_by_test_id("arena-canvas").focus()
    page.keyboard.press("ArrowRight")
    assert page.evaluate("window.swarmpath.view()")["cx"] > v1["cx"] + 1


def test_the_goal_tolerance_is_drawn(page):
    from playwright.sync_api import expect

    set_number(page, "param-goal-tolerance", 6)
    expect(page.get_by_test_id("arena-status")).to_contain_text("goal tolerance 6 cells", timeout=20_000)
    t = page.evaluate("window.swarmpath.tolerance()")
    assert t["r"] == pytest.approx(6 * t["cellPx"])
    cx, cy = t["cell"]  # the goal cell: a cell of the goal circle (centre (54, 6), radius 3)
    assert (cx + 0.5 - 54) ** 2 + (cy + 0.5 - 6) ** 2 <= 9
    gx, gy = client(page, (t["cell"][0] + 0.5, t["cell"][1] + 0.5))
    assert abs(t["x"] - gx) < 1 and abs(t["y"] - gy) < 1


def test_step_counters_never_pass_the_limit(page):
    """An ant colony walks more steps than the map's step limit: the page counts its own budget."""
    page.get_by_test_id("param-planner").select_option("aco")
    set_number(page, "param-delay", 2)
    ready(page)
    limit = int(re.search(r"step limit (\d+)", page.get_by_test_id("arena-status").text_content()).group(1))
    record_statuses(page)
    run_and_wait(page, "Goal reached", timeout=90_000)
    statuses = page.evaluate("window.__statuses")
    steps = int(re.search(r"Goal reached in (\d+) steps", statuses[-1]).group(1))
    assert steps > limit  # the colony walks past the map's step limit: its budget is its own
    pairs = [(int(a), int(b)) for t in statuses for a, b in re.findall(r"step (\d+) of at most (\d+)", t)]
    assert all(a <= b for a, b in pairs), pairs
    assert any("of the planner's budget" in t for t in statuses), statuses[:5]
    width = page.evaluate("parseFloat(document.querySelector('[data-testid=progress-bar]').style.width)")
    assert width <= 100


# --------------------------------------------------------------------------- painting and erasing cells
def test_paint_and_erase_cells_on_a_drawn_arena(page):
    page.get_by_test_id("tool-rectangle").click()
    drag(page, (30.2, 10.2), (34.8, 14.8))  # a shape: cells 30..34, rows 10..14
    page.get_by_test_id("tool-paint").click()
    drag(page, (10.5, 20.5), (20.5, 20.5))
    rows = raster_rows(arena_on_page(page))
    assert len(rows) == 40 and len(rows[0]) == 60
    assert rows[20][10:21] == "@" * 11 and rows[20][9] == "." and rows[20][21] == "."
    assert sum(r.count("@") for r in rows) == 11
    set_number(page, "brush-size", 3)
    page.get_by_test_id("tool-erase").click()
    drag(page, (15.5, 20.5), (16.5, 20.5))  # a 3-cell brush: cells 14..17 of rows 19..21
    rows = raster_rows(arena_on_page(page))
    assert rows[20][10:21] == "@@@@....@@@"
    # erasing across the shape turns the shapes into cells, then frees them
    drag(page, (32.5, 12.5), (32.5, 12.5), steps=1)
    page.wait_for_function("() => window.swarmpath.arena().obstacles.length === 1")
    rows = raster_rows(arena_on_page(page))
    assert rows[12][31:34] == "..." and rows[10][30:35] == "@@@@@" and rows[12][30] == "@"
    from playwright.sync_api import expect

    expect(page.get_by_test_id("notice")).to_contain_text("turned into cells")
    ready(page)
    page.keyboard.press("Control+z")  # the erase over the shape comes back as the shape
    types = sorted(o["type"] for o in arena_on_page(page)["obstacles"])
    assert types == ["raster", "rectangle"]


def test_paint_and_erase_cells_on_a_loaded_movingai_map(page, tmp_path):
    from playwright.sync_api import expect

    path, blocked = small_map(tmp_path)
    page.get_by_test_id("file-input").set_input_files(str(path))
    expect(page.get_by_test_id("notice")).to_contain_text("Loaded the movingai map walls.map", timeout=10_000)
    page.get_by_test_id("tool-erase").click()
    drag(page, (17.5, 5.5), (17.5, 7.5))  # a door in the first wall
    page.get_by_test_id("tool-paint").click()
    drag(page, (40.5, 5.5), (44.5, 5.5))
    rows = raster_rows(arena_on_page(page))
    want = blocked.copy()
    want[5:8, 17] = False
    want[5, 40:45] = True
    got = [[c == "@" for c in r] for r in rows]
    assert got == want.tolist()
    ready(page)


# --------------------------------------------------------------------------- dragging start and goal
def test_drag_the_start_and_the_goal_with_any_tool(page):
    page.get_by_test_id("tool-rectangle").click()
    a0 = arena_on_page(page)
    drag(page, (5.5, 33.5), (15.5, 23.5))  # the start zone 2..9 x 30..37, moved by 10, -10
    a1 = arena_on_page(page)
    assert a1["start"] == {**a0["start"], "x": 12, "y": 20}
    assert a1["obstacles"] == []  # the drag moved the zone, drew nothing
    page.get_by_test_id("tool-paint").click()
    drag(page, (54, 6), (44, 12))
    assert arena_on_page(page)["goal"] == {"type": "circle", "cx": 44, "cy": 12, "radius": 3}
    assert arena_on_page(page)["obstacles"] == []
    page.keyboard.press("Control+z")
    assert arena_on_page(page)["goal"] == a0["goal"]
    ready(page)


# --------------------------------------------------------------------------- .scen upload and row picker
def test_scen_upload_sets_start_and_goal_from_a_row(page):
    from playwright.sync_api import expect

    from swarmpath.world.maps import read_scen

    page.get_by_test_id("file-input").set_input_files(str(DATA / "tiny.map.scen"))
    expect(page.get_by_test_id("notice")).to_contain_text("is for a 5 × 4 map", timeout=10_000)
    page.get_by_test_id("file-input").set_input_files(str(DATA / "rooms120.map"))
    expect(page.get_by_test_id("notice")).to_contain_text("Loaded the movingai map rooms120.map", timeout=10_000)
    page.get_by_test_id("file-input").set_input_files(str(DATA / "rooms120.map.scen"))
    expect(page.get_by_test_id("notice")).to_contain_text("16 problems from rooms120.map.scen", timeout=10_000)
    row = read_scen(DATA / "rooms120.map.scen")[2]
    page.get_by_test_id("scen-row").select_option(str(row.row))
    assert page.evaluate("window.swarmpath.points()") == {"start": list(row.start), "goal": list(row.goal)}
    a = arena_on_page(page)
    assert a["start"] == {"type": "rectangle", "x": row.start[0], "y": row.start[1], "width": 1, "height": 1}
    assert a["goal"] == {"type": "rectangle", "x": row.goal[0], "y": row.goal[1], "width": 1, "height": 1}
    expect(page.get_by_test_id("param-goal-tolerance")).to_have_value("0")
    expect(page.get_by_test_id("scen-note")).to_contain_text(f"Optimal length {row.optimal:.2f}")
    # A* from the row's start cell to its goal cell finds the optimal length
    page.get_by_test_id("param-planner").select_option("astar")
    set_number(page, "param-delay", 0)
    ready(page)
    run_and_wait(page)
    status = page.get_by_test_id("run-status").text_content()
    assert f"path {row.optimal:.2f} cells long" in status, status
    expect(page.get_by_test_id("replay-box")).to_be_visible(timeout=10_000)
    assert [v for v in axe_violations(page) if v["impact"] in ("serious", "critical")] == []  # the scenario, the replay
    # the start point is dragged with its zone (a ring on screen), by whole cells
    page.get_by_test_id("clear-run").click()
    page.get_by_test_id("tool-select").click()
    drag(page, (row.start[0] + 0.5, row.start[1] + 0.5), (row.start[0] + 2.5, row.start[1] + 0.5))
    assert page.evaluate("window.swarmpath.points()")["start"] == [row.start[0] + 2, row.start[1]]
    page.get_by_test_id("scen-clear").click()
    assert page.evaluate("window.swarmpath.points()") == {"start": None, "goal": None}
    # a row's cells are kept with the arena over a reload, and dropped with the map
    page.get_by_test_id("scen-row").select_option(str(row.row))
    page.reload()
    page.wait_for_selector("body[data-ready=true]")
    assert page.evaluate("window.swarmpath.points()") == {"start": list(row.start), "goal": list(row.goal)}
    ready(page)
    page.get_by_test_id("new-arena").click()
    assert page.evaluate("window.swarmpath.points()") == {"start": None, "goal": None}
    expect(page.get_by_test_id("scen-section")).to_be_hidden()


# --------------------------------------------------------------------------- comparison
def test_compare_planners_on_one_problem(page):
    from playwright.sync_api import expect

    page.get_by_test_id("example-arena").click()
    ready(page)
    boxes = page.get_by_test_id("compare-planners")
    for name in ("pso", "astar", "dstar-lite", "aco"):
        boxes.get_by_test_id(f"compare-{name}").check()
    page.get_by_test_id("compare-button").click()
    expect(page.get_by_test_id("compare-status")).to_contain_text("Compared 4 planners", timeout=120_000)
    rows = page.evaluate("window.swarmpath.compare()")
    listed = page.evaluate("[...document.querySelectorAll('#compare-planners input')].map(el => el.value)")
    assert [r["planner"] for r in rows] == [n for n in listed if n in ("pso", "astar", "dstar-lite", "aco")]
    assert len({r["colour"] for r in rows}) == 4
    for r in rows:
        res = r["result"]
        assert res is not None and res["success"], r
        cells = page.get_by_test_id(f"compare-row-{r['planner']}").locator("td").all_text_contents()
        assert cells == ["goal", str(res["steps"]), f"{res['path_length']:.2f}", f"{res['wall_time_s']:.2f} s"]
        assert r["path"][-1] and len(r["path"]) >= 2
    astar = next(r for r in rows if r["planner"] == "astar")["result"]
    # from the same start cell no planner beats the optimal search
    assert all(r["result"]["path_length"] >= astar["path_length"] - 1e-6 for r in rows if r["result"]["start"] == astar["start"])
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "workbench-compare.png"))
    assert [v for v in axe_violations(page) if v["impact"] in ("serious", "critical")] == []  # the table
    page.get_by_test_id("compare-clear").click()
    assert page.evaluate("window.swarmpath.compare()") is None


# --------------------------------------------------------------------------- replay
def test_replay_scrubber_of_a_finished_sensing_run(page):
    from playwright.sync_api import expect

    page.get_by_test_id("param-planner").select_option("dstar-lite")
    page.get_by_test_id("sensing-box").locator("summary").click()
    set_number(page, "param-sensing", 4)
    set_number(page, "param-delay", 0)
    ready(page)
    run_and_wait(page)
    expect(page.get_by_test_id("replay-box")).to_be_visible(timeout=10_000)
    end = page.evaluate("window.swarmpath.frame()")
    slider = page.get_by_test_id("replay")
    total = int(slider.get_attribute("max"))
    assert total == end["step"] > 10 and end["path"]
    slider.focus()
    page.keyboard.press("Home")
    first = page.evaluate("window.swarmpath.frame()")
    assert first["step"] == 0 and first["trail"] == 1 and not first["path"]
    start = arena_on_page(page)["start"]
    x, y = first["positions"][0]
    assert start["x"] <= x < start["x"] + start["width"] and start["y"] <= y < start["y"] + start["height"]
    expect(page.get_by_test_id("replay-step")).to_contain_text(f"step 0 of {total}")
    for _ in range(5):
        page.keyboard.press("ArrowRight")
    five = page.evaluate("window.swarmpath.frame()")
    assert five["step"] == 5 and five["trail"] == 6
    assert 0 < first["known"] < five["known"] < end["known"]  # the fog as it was at each step
    page.keyboard.press("End")
    assert page.evaluate("window.swarmpath.frame()") == end


# --------------------------------------------------------------------------- the search, live
def test_the_search_is_shown_live(page):
    """A*'s expanded cells while its path is walked, D* Lite's as it replans, the colony's pheromone."""
    import io

    import numpy as np
    from PIL import Image
    from playwright.sync_api import expect

    page.get_by_test_id("example-arena").click()
    page.get_by_test_id("param-planner").select_option("astar")
    page.get_by_test_id("param-expand").select_option("cells")
    set_number(page, "param-delay", 30)
    ready(page)
    record_statuses(page)
    page.get_by_test_id("run-button").click()
    # first the search spreads in the order A* expanded the cells, then the path is walked over it
    page.wait_for_function("""() => { const s = window.swarmpath.search(), f = window.swarmpath.frame();
        return s && s.name === 'expanded' && f && f.positions.length > 0; }""", timeout=20_000)
    fetched = page.evaluate("window.swarmpath.search().fetched")
    page.wait_for_function("n => window.swarmpath.search().fetched > n", arg=fetched, timeout=10_000)
    expect(page.get_by_test_id("run-status")).to_contain_text("Running")
    assert any("the search spreads" in t for t in page.evaluate("window.__statuses"))
    shot = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)
    violet = np.array([120, 60, 220])
    # expanded cells are tinted violet: the pixels of free cells near the start are
    x, y = client(page, (10.5, 29.5))
    near = shot[int(y) - 3:int(y) + 4, int(x) - 3:int(x) + 4].reshape(-1, 3)
    assert (np.abs(near - (255 + (violet - 255) * 110 / 255)) < 12).all(axis=1).any(), near[:3]
    expect(page.get_by_test_id("run-status")).to_contain_text("Goal reached", timeout=60_000)
    page.get_by_test_id("show-search").uncheck()
    page.get_by_test_id("show-search").check()

    # D* Lite: its expanded cells grow as it senses and replans
    page.get_by_test_id("clear-run").click()
    page.get_by_test_id("param-planner").select_option("dstar-lite")
    page.get_by_test_id("sensing-box").locator("summary").click()
    set_number(page, "param-sensing", 5)
    set_number(page, "param-delay", 40)
    ready(page)
    page.get_by_test_id("run-button").click()
    page.wait_for_function("() => { const s = window.swarmpath.search(); return s && s.name === 'expanded' && s.fetched >= 3; }",
                           timeout=30_000)
    assert page.evaluate("window.swarmpath.fog().known") > 0
    expect(page.get_by_test_id("run-status")).to_contain_text("Goal reached", timeout=60_000)

    # the ant colony: its pheromone, fetched again and again while it runs
    page.get_by_test_id("clear-run").click()
    set_number(page, "param-sensing", 0)
    page.get_by_test_id("param-planner").select_option("aco")
    set_number(page, "param-delay", 2)
    ready(page)
    page.get_by_test_id("run-button").click()
    page.wait_for_function("() => { const s = window.swarmpath.search(); return s && s.name === 'pheromone' && s.fetched >= 3; }",
                           timeout=60_000)
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "workbench-pheromone.png"))
    page.get_by_test_id("cancel-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Cancelled", timeout=20_000)
