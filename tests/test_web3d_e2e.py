"""The 3D view in a real headless browser: load the shipped voxel map through the page's file
input, see the world drawn by plotly.js (served by the app, no network), run pso and watch it
reach the goal."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from browser_support import ARTIFACTS, chromium, open_page, served

from swarmpath.planners.solve import dims_planners

ROOT = Path(__file__).parent.parent
CUP = ROOT / "examples" / "voxels" / "cup32.3dmap"


@pytest.fixture(scope="module")
def base_url(tmp_path_factory):
    with served(tmp_path_factory.mktemp("web3d-data"), figures=False) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    with chromium() as b:
        yield b


def test_a_voxel_map_is_shown_in_3d_and_pso_reaches_its_goal(browser, base_url):
    from playwright.sync_api import expect

    errors: list[str] = []
    outside: list[str] = []
    page = open_page(browser, base_url, errors)
    page.on("request", lambda r: outside.append(r.url) if not r.url.startswith((base_url, "data:", "blob:")) else None)
    page.get_by_test_id("file-input").set_input_files(str(CUP))

    expect(page.get_by_test_id("view3d")).to_be_visible(timeout=20_000)
    expect(page.get_by_test_id("arena-canvas")).to_be_hidden()
    expect(page.get_by_test_id("run3d-status")).to_contain_text("Ready to run", timeout=30_000)
    expect(page.get_by_test_id("v3-world")).to_contain_text("32 × 32 × 32 voxels")
    assert page.evaluate("typeof window.Plotly") == "object"
    page.wait_for_selector("[data-testid=plot3d] .main-svg")  # plotly drew its scene
    drawn = int(page.get_by_test_id("plot3d").get_attribute("data-voxels"))
    assert 0 < drawn <= 20_000
    options = page.locator("[data-testid=v3-planner] option").all_text_contents()
    assert set(options) == set(dims_planners(3)) and {"pso", "astar", "apf", "aco"} <= set(options)  # the registry's
    start, goal = page.get_by_test_id("v3-start").input_value(), page.get_by_test_id("v3-goal").input_value()
    assert len(start.split(",")) == 3 and len(goal.split(",")) == 3

    page.get_by_test_id("v3-planner").select_option("pso")
    page.get_by_test_id("v3-robots").fill("12")
    page.get_by_test_id("v3-delay").fill("100")
    page.get_by_test_id("v3-run").click()
    expect(page.get_by_test_id("run3d-status")).to_contain_text("Running: step", timeout=60_000)
    expect(page.get_by_test_id("run3d-status")).to_contain_text("Goal reached", timeout=90_000)
    state = page.evaluate("window.swarmpath3d.state()")
    assert state["success"] is True and state["robots"] == 12 and state["path"] > 1 and state["state"] == "done"
    page.wait_for_function("document.querySelector('[data-testid=plot3d]').dataset.step > 0")

    # what the page drew is the server's run: the robots' last cells and the path, in 3D
    info = page.request.get(f"{base_url}/api/runs/{state['id']}").json()
    assert info["result"]["success"] and info["dims"] == 3
    robots = page.evaluate("document.getElementById('plot3d').data[3]")
    assert len(robots["x"]) == 12 and len(robots["z"]) == 12
    path = page.evaluate("document.getElementById('plot3d').data[5]")
    assert [list(p) for p in zip(path["x"], path["y"], path["z"])] == info["path"]
    assert info["path"][-1] and len(info["path"][0]) == 3
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "web3d-run.png"))

    # back to the 2D builder: its canvas and arena as they were
    page.get_by_test_id("v3-close").click()
    expect(page.get_by_test_id("arena-canvas")).to_be_visible()
    assert page.evaluate("window.swarmpath.arena()")["width"] == 60
    assert not errors, json.dumps(errors)
    assert not outside, outside
