"""The web app end to end in a real headless browser (Playwright driving Debian's chromium).

Draw an obstacle by dragging, place the start and goal zones, run, see the
swarm reach the goal on the page, save the arena, load it back and get the
same arena; on a 768 x 768 map, zoom (wheel, buttons, pinch), pan, move the
view through the mini-map, place both zones on free cells and run with the
view following the swarm. Screenshots go to ``test-artifacts/``.

Needs ``bash scripts/install-browser.sh`` (chromium at /usr/bin/chromium, or
$CHROMIUM). Without a browser the test is skipped, or fails when ``CI`` is set.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from browser_support import ARTIFACTS, chromium, served
from swarmpath.world.arena_file import arena_from_dict, load_arena

ROOT = Path(__file__).parent.parent


@pytest.fixture(scope="module")
def base_url(tmp_path_factory):
    """The web app served by uvicorn on a free loopback port, in a thread."""
    with served(tmp_path_factory.mktemp("web-data")) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    with chromium() as b:
        yield b


def drag(page, a: tuple[float, float], b: tuple[float, float]) -> None:
    """Drag on the canvas from arena point ``a`` to ``b`` (units), as a user would with the mouse."""
    x0, y0 = page.evaluate("([x, y]) => window.swarmpath.unitsToClient(x, y)", list(a))
    x1, y1 = page.evaluate("([x, y]) => window.swarmpath.unitsToClient(x, y)", list(b))
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move((x0 + x1) / 2, (y0 + y1) / 2, steps=4)
    page.mouse.move(x1, y1, steps=4)
    page.mouse.up()


def arena_on_page(page) -> dict:
    return page.evaluate("window.swarmpath.arena()")


def set_number(page, testid: str, value) -> None:
    box = page.get_by_test_id(testid)
    box.fill(str(value))
    box.press("Tab")  # the change event fires when the field loses focus


def test_draw_run_save_reload(browser, base_url, tmp_path):
    from playwright.sync_api import expect

    ARTIFACTS.mkdir(exist_ok=True)
    page = browser.new_page(viewport={"width": 1440, "height": 900}, accept_downloads=True)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(base_url + "/")
    page.wait_for_selector("body[data-ready=true]")
    expect(page.get_by_test_id("help")).to_contain_text("drag on the canvas")

    # a 40 x 24 arena: the default goal now lies outside, and the page says so
    set_number(page, "arena-width", 40)
    set_number(page, "arena-height", 24)
    expect(page.get_by_test_id("arena-status")).to_contain_text("outside the arena", timeout=10_000)

    # draw a wall by dragging, then place the zones
    page.get_by_test_id("tool-rectangle").click()
    drag(page, (16.2, 0.2), (19.8, 14.2))
    page.get_by_test_id("tool-start").click()
    drag(page, (1.2, 15.2), (6.8, 21.8))
    page.get_by_test_id("tool-goal").click()
    drag(page, (33.2, 2.2), (37.8, 6.8))
    want = {
        "width": 40, "height": 24,
        "obstacles": [{"type": "rectangle", "x": 16, "y": 0, "width": 4, "height": 14}],
        "start": {"type": "rectangle", "x": 1, "y": 15, "width": 6, "height": 7},
        "goal": {"type": "rectangle", "x": 33, "y": 2, "width": 5, "height": 5},
    }
    drawn = arena_on_page(page)
    assert {k: drawn[k] for k in want} == want
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run", timeout=10_000)

    # undo and redo the goal zone
    page.get_by_test_id("undo").click()
    assert arena_on_page(page)["goal"]["type"] == "circle"
    page.get_by_test_id("redo").click()
    assert arena_on_page(page) == drawn

    # the obstacle matrix overlay comes from the server without an error
    page.get_by_test_id("overlay-obstacle").check()
    page.wait_for_timeout(500)
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run")

    # the planner's options form is generated from its declaration
    expect(page.get_by_test_id("param-planner")).to_have_value("pso")
    expect(page.get_by_test_id("param-robots")).to_have_value("30")
    expect(page.get_by_test_id("param-field")).to_have_value("geodesic")
    assert page.get_by_test_id("param-c1").get_attribute("max") == "4"

    # run and watch the swarm reach the goal
    set_number(page, "param-delay", 10)
    page.get_by_test_id("run-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Goal reached", timeout=60_000)
    link = page.get_by_test_id("download-result.json")
    expect(link).to_be_visible(timeout=60_000)
    result = json.loads(page.request.get(base_url + link.get_attribute("href")).body())
    assert result["success"] is True and result["robots"] == 30
    expect(page.get_by_test_id("download-swarm.gif")).to_be_visible()
    page.screenshot(path=str(ARTIFACTS / "web-e2e-run.png"))

    # save the arena file, start a new arena, load the file back: the same arena
    with page.expect_download() as download:
        page.get_by_test_id("save-arena").click()
    saved = tmp_path / download.value.suggested_filename
    download.value.save_as(saved)
    assert saved.suffix == ".toml"
    arena = load_arena(saved)
    assert arena == arena_from_dict(drawn)
    page.get_by_test_id("new-arena").click()
    assert arena_on_page(page)["width"] == 60
    page.get_by_test_id("file-input").set_input_files(str(saved))
    expect(page.get_by_test_id("notice")).to_contain_text("Loaded the arena", timeout=10_000)
    assert arena_from_dict(arena_on_page(page)) == arena
    page.get_by_test_id("arena-doc").locator("summary").click()
    expect(page.get_by_test_id("arena-json")).to_contain_text('"obstacles"')  # filled when the panel opens
    assert arena_from_dict(json.loads(page.get_by_test_id("arena-json").text_content())) == arena
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run", timeout=10_000)
    page.screenshot(path=str(ARTIFACTS / "web-e2e-reloaded.png"))
    assert errors == []
    page.close()


def test_shape_tools_select_move_resize_delete(browser, base_url):
    from playwright.sync_api import expect

    page = browser.new_page(viewport={"width": 1440, "height": 900})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(base_url + "/")
    page.wait_for_selector("body[data-ready=true]")
    page.get_by_test_id("new-arena").click()

    page.get_by_test_id("tool-circle").click()
    drag(page, (30.2, 20.2), (34.2, 20.2))
    page.get_by_test_id("tool-triangle").click()
    drag(page, (40.2, 25.2), (45.8, 31.8))
    page.get_by_test_id("tool-polygon").click()
    set_number(page, "polygon-sides", 5)
    drag(page, (10.2, 10.2), (13.2, 10.2))
    for point in ((20, 30), (24, 30), (22, 34)):  # a polygon clicked vertex by vertex
        page.mouse.click(*page.evaluate("([x, y]) => window.swarmpath.unitsToClient(x, y)", list(point)))
    page.keyboard.press("Enter")
    obstacles = arena_on_page(page)["obstacles"]
    assert obstacles[0] == {"type": "circle", "cx": 30, "cy": 20, "radius": 4}
    assert obstacles[1] == {"type": "triangle", "vertices": [[40, 32], [46, 32], [43, 25]]}
    assert obstacles[2]["type"] == "polygon" and len(obstacles[2]["vertices"]) == 5
    assert obstacles[2]["vertices"][0] == [10, 7]
    assert obstacles[3] == {"type": "polygon", "vertices": [[20, 30], [24, 30], [22, 34]]}

    # select the circle, move it, resize it by its corner handle, edit its radius
    page.get_by_test_id("tool-select").click()
    drag(page, (30, 20), (36, 22))
    assert arena_on_page(page)["obstacles"][0] == {"type": "circle", "cx": 36, "cy": 22, "radius": 4}
    expect(page.get_by_test_id("selection-panel")).to_contain_text("circle, obstacle 0")
    drag(page, (40, 26), (42, 28))
    assert arena_on_page(page)["obstacles"][0] == {"type": "circle", "cx": 37, "cy": 23, "radius": 5}
    page.screenshot(path=str(ARTIFACTS / "web-e2e-editing.png"))
    set_number(page, "sel-radius", 3)
    assert arena_on_page(page)["obstacles"][0]["radius"] == 3

    # delete with the button and with the Delete key; undo and redo
    page.get_by_test_id("delete-shape").click()
    assert len(arena_on_page(page)["obstacles"]) == 3
    page.mouse.click(*page.evaluate("() => window.swarmpath.unitsToClient(43, 30)"))
    page.keyboard.press("Delete")
    assert [o["type"] for o in arena_on_page(page)["obstacles"]] == ["polygon", "polygon"]
    page.keyboard.press("Control+z")
    page.get_by_test_id("undo").click()
    assert len(arena_on_page(page)["obstacles"]) == 4
    page.get_by_test_id("redo").click()
    assert len(arena_on_page(page)["obstacles"]) == 3

    # a circular goal zone; a finer grid
    page.get_by_test_id("zone-shape").select_option("circle")
    page.get_by_test_id("tool-goal").click()
    drag(page, (54.2, 6.2), (57.2, 6.2))
    assert arena_on_page(page)["goal"] == {"type": "circle", "cx": 54, "cy": 6, "radius": 3}
    set_number(page, "arena-resolution", 2)
    expect(page.get_by_test_id("grid-size")).to_contain_text("Grid 120 × 80 cells")
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run", timeout=10_000)
    assert errors == []
    page.close()


def test_map_upload_overlays_pause_resume_cancel(browser, base_url, tmp_path):
    import numpy as np
    from playwright.sync_api import expect

    from swarmpath.world.maps import write_movingai

    blocked = np.zeros((32, 48), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    blocked[:22, 16:19] = True
    blocked[10:, 31:34] = True
    path = write_movingai(tmp_path / "maze.map", blocked)

    page = browser.new_page(viewport={"width": 1440, "height": 900})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(base_url + "/")
    page.wait_for_selector("body[data-ready=true]")
    page.get_by_test_id("file-input").set_input_files(str(path))
    expect(page.get_by_test_id("notice")).to_contain_text("Loaded the movingai map maze.map", timeout=10_000)
    expect(page.get_by_test_id("map-layer")).to_contain_text("48 × 32 cells")
    expect(page.get_by_test_id("arena-width")).to_be_disabled()
    arena = arena_on_page(page)
    assert arena["obstacles"][0]["type"] == "raster" and arena["width"] == 48
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run", timeout=10_000)
    page.get_by_test_id("overlay-power").check()
    page.wait_for_timeout(500)
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run")

    set_number(page, "param-delay", 150)
    page.get_by_test_id("run-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Running", timeout=10_000)
    page.get_by_test_id("pause-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Paused", timeout=10_000)
    expect(page.get_by_test_id("pause-button")).to_contain_text("Resume")
    page.screenshot(path=str(ARTIFACTS / "web-e2e-map-paused.png"))
    page.get_by_test_id("pause-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Running", timeout=10_000)
    page.get_by_test_id("cancel-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Cancelled", timeout=10_000)
    expect(page.get_by_test_id("run-button")).to_be_enabled()
    page.get_by_test_id("remove-map").click()
    expect(page.get_by_test_id("arena-width")).to_be_enabled()
    assert arena_on_page(page)["obstacles"] == []
    assert errors == []
    page.close()


def big_map(tmp_path, n: int = 768):
    """A ``n`` x ``n`` MovingAI map of 4 x 4 blocks (18% blocked) with a free square round
    (40, 40) and one round (704, 704), connected; and its blocked array."""
    import numpy as np

    from swarmpath.world.maps import write_movingai

    rng = np.random.default_rng(0)
    blocked = np.kron(rng.random((n // 4, n // 4)) < 0.18, np.ones((4, 4), bool))
    blocked[28:52, 28:52] = False
    blocked[n - 76:n - 52, n - 76:n - 52] = False
    return write_movingai(tmp_path / "big.map", blocked), blocked


def view(page) -> dict:
    return page.evaluate("window.swarmpath.view()")


def wheel_at(page, point, delta: float, times: int = 1) -> None:
    """Turn the mouse wheel over arena ``point`` (units): negative ``delta`` zooms in."""
    for _ in range(times):
        x, y = page.evaluate("([x, y]) => window.swarmpath.unitsToClient(x, y)", list(point))
        page.mouse.move(round(x), round(y))  # chromium's wheel events carry whole pixels
        page.mouse.wheel(0, delta)


def minimap_click(page, point, size: int = 768) -> None:
    """Click the mini-map at arena ``point`` (units of a ``size`` x ``size`` arena)."""
    box = page.get_by_test_id("minimap").bounding_box()
    page.mouse.click(box["x"] + box["width"] * point[0] / size, box["y"] + box["height"] * point[1] / size)


def test_zoom_pan_minimap_zones_on_a_large_map_and_a_followed_run(browser, base_url, tmp_path):
    from playwright.sync_api import expect

    ARTIFACTS.mkdir(exist_ok=True)
    path, blocked = big_map(tmp_path)
    page = browser.new_page(viewport={"width": 1440, "height": 900})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(base_url + "/")
    page.wait_for_selector("body[data-ready=true]")
    expect(page.get_by_test_id("minimap")).to_be_hidden()  # a 60 x 40 arena needs none
    page.get_by_test_id("file-input").set_input_files(str(path))
    expect(page.get_by_test_id("notice")).to_contain_text("Loaded the movingai map big.map", timeout=20_000)
    expect(page.get_by_test_id("map-layer")).to_contain_text("768 × 768 cells")
    expect(page.get_by_test_id("minimap")).to_be_visible()
    expect(page.get_by_test_id("zoom-level")).to_have_text("100%")
    fitted = view(page)
    assert fitted["zoom"] == 1 and fitted["cellPx"] < 1.5  # the whole map: a cell is about a pixel

    # zoom in with the wheel over the start's square: the point under the pointer stays put
    before = page.evaluate("() => window.swarmpath.unitsToClient(40, 40)")
    wheel_at(page, (40, 40), -400, times=4)
    after = page.evaluate("() => window.swarmpath.unitsToClient(40, 40)")
    assert abs(before[0] - after[0]) < 2 and abs(before[1] - after[1]) < 2
    page.get_by_test_id("zoom-in").click()
    zoomed = view(page)
    assert zoomed["cellPx"] >= 8, zoomed
    assert page.get_by_test_id("zoom-level").text_content() != "100%"

    # pan with the middle button, then with space + drag; the view moves, the arena does not change
    x, y = page.evaluate("([x, y]) => window.swarmpath.unitsToClient(x, y)", [zoomed["cx"], zoomed["cy"]])
    page.mouse.move(x, y)
    page.mouse.down(button="middle")
    page.mouse.move(x + 80, y + 40, steps=4)
    page.mouse.up(button="middle")
    moved = view(page)
    assert moved["cx"] < zoomed["cx"] - 1 and moved["cy"] < zoomed["cy"] - 1
    page.keyboard.down(" ")
    page.mouse.move(x + 80, y + 40)
    page.mouse.down()
    page.mouse.move(x, y, steps=4)
    page.mouse.up()
    page.keyboard.up(" ")
    back = view(page)
    assert abs(back["cx"] - zoomed["cx"]) < 1 and abs(back["cy"] - zoomed["cy"]) < 1
    assert arena_on_page(page)["obstacles"][0]["type"] == "raster"

    # place the start zone on free cells, zoomed in on them (the mini-map centres the view): snapped to cells
    page.get_by_test_id("zoom-fit").click()
    minimap_click(page, (40, 40))
    wheel_at(page, (40, 40), -400, times=3)
    assert view(page)["cellPx"] >= 15
    page.get_by_test_id("tool-start").click()
    drag(page, (36.3, 36.4), (43.7, 43.6))
    start = arena_on_page(page)["start"]
    assert start == {"type": "rectangle", "x": 36, "y": 36, "width": 8, "height": 8}
    assert not blocked[36:44, 36:44].any()
    page.screenshot(path=str(ARTIFACTS / "web-e2e-zoom-start.png"))

    # fit, then jump to the goal's corner through the mini-map, and place the goal there
    page.get_by_test_id("zoom-fit").click()
    assert view(page)["zoom"] == 1
    minimap_click(page, (704, 704))
    there = view(page)
    assert there["zoom"] > 1 and abs(there["cx"] - 704) < 3 and abs(there["cy"] - 704) < 3
    page.get_by_test_id("tool-goal").click()
    drag(page, (700.2, 700.3), (707.8, 707.7))
    goal = arena_on_page(page)["goal"]
    assert goal == {"type": "rectangle", "x": 700, "y": 700, "width": 8, "height": 8}
    assert not blocked[700:708, 700:708].any()
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run", timeout=20_000)
    page.screenshot(path=str(ARTIFACTS / "web-e2e-zoom-goal.png"))

    # run, zoomed in on the start, following the swarm: the view moves with it
    page.get_by_test_id("zoom-fit").click()
    minimap_click(page, (40, 40))
    wheel_at(page, (40, 40), -400, times=2)
    expect(page.get_by_test_id("follow-swarm")).to_be_checked()
    set_number(page, "param-delay", 8)
    page.get_by_test_id("run-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Running", timeout=20_000)
    first = view(page)
    # followed: the view's centre moves with the swarm while it runs
    page.wait_for_function("([x, y]) => { const v = window.swarmpath.view(); return Math.hypot(v.cx - x, v.cy - y) > 20; }",
                           arg=[first["cx"], first["cy"]], timeout=120_000)
    assert view(page)["zoom"] > 1
    page.screenshot(path=str(ARTIFACTS / "web-e2e-zoom-run.png"))
    expect(page.get_by_test_id("run-status")).to_contain_text("Goal reached", timeout=180_000)
    expect(page.get_by_test_id("download-swarm.gif")).to_be_visible(timeout=60_000)
    page.get_by_test_id("zoom-fit").click()
    page.screenshot(path=str(ARTIFACTS / "web-e2e-zoom-done.png"))
    assert errors == []
    page.close()


def test_pinch_zooms_on_a_trackpad_and_a_touch_screen(browser, base_url):
    page = browser.new_page(viewport={"width": 1440, "height": 900}, has_touch=True)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(base_url + "/")
    page.wait_for_selector("body[data-ready=true]")
    page.get_by_test_id("new-arena").click()
    before = arena_on_page(page)
    # a trackpad pinch is a wheel with ctrlKey, in small steps
    x, y = page.evaluate("() => window.swarmpath.unitsToClient(30, 20)")
    page.mouse.move(x, y)
    page.keyboard.down("Control")
    page.mouse.wheel(0, -60)
    page.keyboard.up("Control")
    page.wait_for_function("() => window.swarmpath.view().zoom > 1.5")
    page.get_by_test_id("zoom-fit").click()
    # two fingers moving apart on a touch screen
    cdp = page.context.new_cdp_session(page)

    def touch(kind, spread):
        points = [] if kind == "touchEnd" else [{"x": x - spread, "y": y, "id": 0}, {"x": x + spread, "y": y, "id": 1}]
        cdp.send("Input.dispatchTouchEvent", {"type": kind, "touchPoints": points})

    touch("touchStart", 40)
    for spread in (60, 80, 100, 120):
        touch("touchMove", spread)
    touch("touchEnd", 0)
    zoom = view(page)["zoom"]
    assert 2.2 < zoom < 3.8, zoom  # the fingers went three times further apart
    assert arena_on_page(page) == before  # a pinch draws nothing
    assert errors == []
    page.close()


def test_a_sensing_run_shows_the_fog_lifting_and_the_movers(browser, base_url):
    """dstar-lite with a sensing range of 4 cells and 3 random movers: the canvas is fogged where
    the robot has not sensed, the fog lifts as it moves, the movers are drawn, belief.png is offered."""
    import io

    import numpy as np
    from PIL import Image
    from playwright.sync_api import expect

    ARTIFACTS.mkdir(exist_ok=True)
    page = browser.new_page(viewport={"width": 1440, "height": 900})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(base_url + "/")
    page.wait_for_selector("body[data-ready=true]")
    page.get_by_test_id("new-arena").click()  # 60 x 40, start bottom left, goal top right
    page.get_by_test_id("param-planner").select_option("dstar-lite")
    expect(page.get_by_test_id("sensing-note")).to_contain_text("plans locally")
    page.get_by_test_id("sensing-box").locator("summary").click()
    set_number(page, "param-sensing", 4)
    page.get_by_test_id("param-sensor-model").select_option("disc")
    set_number(page, "param-movers", 3)
    set_number(page, "param-delay", 40)
    page.get_by_test_id("show-search").uncheck()  # the fog's colours alone (the search drawn over them: test_workbench_e2e)
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run", timeout=10_000)
    page.get_by_test_id("run-button").click()
    page.wait_for_function("() => window.swarmpath.fog() && window.swarmpath.fog().known > 0", timeout=30_000)
    early = page.evaluate("window.swarmpath.fog()")
    expect(page.get_by_test_id("run-status")).to_contain_text("of the map known")
    page.wait_for_timeout(600)
    page.screenshot(path=str(ARTIFACTS / "web-e2e-fog-running.png"))
    expect(page.get_by_test_id("run-status")).to_contain_text("Goal reached", timeout=60_000)
    expect(page.get_by_test_id("download-belief.png")).to_be_visible(timeout=60_000)
    late = page.evaluate("window.swarmpath.fog()")
    assert 0 < early["known"] < late["known"] < late["cells"] == 60 * 40  # the fog lifts, never all of it
    assert page.evaluate("window.swarmpath.movers()") == 3
    shot = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)
    page.screenshot(path=str(ARTIFACTS / "web-e2e-fog-done.png"))

    def pixel(x, y):
        cx, cy = page.evaluate("([x, y]) => window.swarmpath.unitsToClient(x, y)", [x, y])
        return shot[round(cy), round(cx)]

    fogged = pixel(57.5, 37.5)  # the far corner: never sensed
    assert (np.abs(fogged - [218, 218, 221]) <= 6).all(), fogged  # the fog grey over white
    assert (pixel(11.5, 31.5) >= 250).all()  # beside the start, sensed at the first steps: white
    assert ((shot == [140, 80, 20]).all(axis=2)).sum() >= 3  # the movers, in their colour
    assert errors == []
    page.close()
