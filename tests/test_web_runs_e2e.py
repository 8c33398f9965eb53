"""The server's runs survive a page reload, in a real headless browser (the fixtures of
``test_web_e2e.py``): start a run, reload the page, see the run listed with one finished
before it, watch it (its arena comes back on the canvas, its robots move) and cancel it."""

from __future__ import annotations

import time

from browser_support import ARTIFACTS, open_page
from test_web_e2e import base_url, browser, set_number  # noqa: F401  (fixtures)


def run_ids(page, base_url) -> dict[str, str]:  # noqa: F811
    return {r["id"]: r["state"] for r in page.request.get(base_url + "/api/runs").json()}


def test_runs_are_listed_after_a_reload_and_can_be_watched_and_cancelled(browser, base_url):  # noqa: F811
    from playwright.sync_api import expect

    errors: list[str] = []
    page = open_page(browser, base_url, errors)
    expect(page.get_by_test_id("arena-status")).to_contain_text("Ready to run", timeout=10_000)
    arena = page.evaluate("window.swarmpath.arena()")

    # a run that finishes at once, then a slow one, both from the page
    set_number(page, "param-delay", 0)
    page.get_by_test_id("run-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Goal reached", timeout=60_000)
    finished = page.evaluate("window.swarmpath.watching()")
    set_number(page, "param-delay", 250)
    set_number(page, "param-steps", 5000)
    page.get_by_test_id("run-button").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Running: step", timeout=30_000)
    slow = page.evaluate("window.swarmpath.watching()")
    assert slow != finished and run_ids(page, base_url)[slow] == "running"

    # reload: the page forgets its run, the server's list brings both back
    page.reload()
    page.wait_for_selector("body[data-ready=true]")
    assert page.evaluate("window.swarmpath.watching()") is None
    expect(page.get_by_test_id(f"run-state-{slow}")).to_have_text("running", timeout=10_000)
    expect(page.get_by_test_id(f"run-state-{finished}")).to_have_text("done")
    expect(page.get_by_test_id(f"run-cancel-{finished}")).to_have_count(0)  # a finished run has no cancel

    # another arena on the canvas; watching the slow run brings its arena back and streams its robots
    set_number(page, "arena-width", 50)
    assert page.evaluate("window.swarmpath.arena()")["width"] == 50
    page.get_by_test_id(f"run-watch-{slow}").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Running: step", timeout=10_000)
    assert page.evaluate("window.swarmpath.watching()") == slow
    assert page.evaluate("window.swarmpath.arena()") == arena
    expect(page.get_by_test_id(f"run-item-{slow}")).to_have_class("watching", timeout=5_000)
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "web-runs-watching.png"))

    # cancel it from the list: the stream ends, the list says so, the server's slot is free
    t = time.monotonic()
    page.get_by_test_id(f"run-cancel-{slow}").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Cancelled at step", timeout=10_000)
    expect(page.get_by_test_id(f"run-state-{slow}")).to_have_text("cancelled", timeout=10_000)
    assert time.monotonic() - t < 10
    assert run_ids(page, base_url)[slow] == "cancelled"

    # the finished one can be watched too: its path and its files
    page.get_by_test_id(f"run-watch-{finished}").click()
    expect(page.get_by_test_id("run-status")).to_contain_text("Goal reached", timeout=10_000)
    expect(page.get_by_test_id("download-result.json")).to_be_visible()
    assert errors == []
    page.close()
