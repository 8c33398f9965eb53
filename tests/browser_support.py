"""What the browser tests share: the web app served in a thread, a headless Chromium, and the
page set-up (Playwright driving Debian's chromium at /usr/bin/chromium, or $CHROMIUM).

Without a browser or the web extra a test is skipped, or fails when ``CI`` is set.
"""

from __future__ import annotations

import os
import socket
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import pytest

ROOT = Path(__file__).parent.parent
ARTIFACTS = ROOT / "test-artifacts"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def missing(what: str) -> None:
    """Skip (or, under CI, fail) a test whose browser or extra is not installed."""
    message = f"{what}; run `bash scripts/install-browser.sh` and `pip install -e '.[test]'`"
    if os.environ.get("CI"):
        pytest.fail(message, pytrace=False)
    pytest.skip(message)


@contextmanager
def served(data_dir: Path, **settings) -> Iterator[str]:
    """The web app (``WebSettings(data_dir=..., **settings)``) served by uvicorn on a free loopback
    port in a thread; yields its base URL."""
    try:
        import uvicorn

        from swarmpath.web import WebSettings, create_app
    except ImportError as e:
        missing(f"the web extra is not installed ({e.name} is missing)")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app = create_app(WebSettings(data_dir=data_dir, **settings))
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            pytest.fail("the web app did not start", pytrace=False)
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(10)


@contextmanager
def chromium():
    """A headless Chromium driven by Playwright."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("playwright is not installed")
    if not Path(CHROMIUM).is_file():
        missing(f"chromium is not installed at {CHROMIUM}")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


def open_page(browser, base_url: str, errors: list[str]):
    """A page on the app, ready, with a new 60 x 40 arena; page errors go to ``errors``."""
    page = browser.new_page(viewport={"width": 1440, "height": 900})
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(base_url + "/")
    page.wait_for_selector("body[data-ready=true]")
    page.get_by_test_id("new-arena").click()
    return page
