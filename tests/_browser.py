"""What the explorer's browser tests share: finding Chromium (``GEARDYN_CHROMIUM``, else
``/usr/bin/chromium``, else ``chromium`` on the PATH), skipping with one line where there is
none unless the environment demands it (``GEARDYN_REQUIRE_BROWSER=1``, as ``.ci/run`` sets),
a real server on a free loopback port, screenshots, and the script that locates a plotted
sweep point."""

from __future__ import annotations

import os
import shutil
import socket
import threading
import time
from pathlib import Path

import pytest


def _find_chromium() -> str:
    if os.environ.get("GEARDYN_CHROMIUM"):
        return os.environ["GEARDYN_CHROMIUM"]
    if os.path.exists("/usr/bin/chromium"):
        return "/usr/bin/chromium"
    return shutil.which("chromium") or shutil.which("chromium-browser") or "/usr/bin/chromium"


CHROMIUM = _find_chromium()
#: the environment demands the browser test (``.ci/run`` sets it): missing is a failure
REQUIRED = os.environ.get("GEARDYN_REQUIRE_BROWSER", "") not in ("", "0")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--disable-dev-shm-usage"]  # (containers often have a tiny /dev/shm)
ARTIFACTS = Path(__file__).parent / "artifacts" / "web"

#: pixel position of the plotted sweep point nearest an Omega (read from Plotly's axes)
NEAREST_JS = """(target) => {
  const gd = document.getElementById('plot-response');
  let best = null;
  for (const tr of gd._fullData) {
    if (!tr.customdata) continue;
    tr.x.forEach((x, i) => { const d = Math.abs(x - target);
      if (best === null || d < best.d) best = {d, x, y: tr.y[i]}; });
  }
  const xa = gd._fullLayout.xaxis, ya = gd._fullLayout.yaxis, r = gd.getBoundingClientRect();
  return {omega: best.x, px: r.left + xa._offset + xa.l2p(best.x),
          py: r.top + ya._offset + ya.l2p(best.y)};
}"""


def _missing(reason: str):
    """Skip with one line, or fail where the environment demands the browser test."""
    (pytest.fail if REQUIRED else pytest.skip)(reason)


def browser_or_fail():
    """Playwright's ``sync_playwright``, or a skip / failure naming what is missing."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("playwright is not installed (it comes with pip install '.[test]')")
    if not os.path.exists(CHROMIUM):
        _missing(f"no browser at {CHROMIUM}: apt-get install chromium, or set GEARDYN_CHROMIUM")
    return sync_playwright


@pytest.fixture
def sync_playwright():
    """Playwright's entry point, checked before the server starts (a skip costs no compile)."""
    return browser_or_fail()


@pytest.fixture
def server():
    """The explorer (uvicorn) on a free loopback port; its URL."""
    import uvicorn  # (the web extra, in the test extra: missing is a failure, not a skip)

    from geardyn.web import create_app

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    srv = uvicorn.Server(uvicorn.Config(create_app(), host="127.0.0.1", port=port,
                                        log_level="warning"))  # fmt: skip
    t = threading.Thread(target=srv.run, daemon=True, name="geardyn-e2e-server")
    t.start()
    t0 = time.monotonic()
    while not srv.started:
        assert time.monotonic() - t0 < 30 and t.is_alive(), "server did not start"
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}/"
    srv.should_exit = True
    t.join(15)


def shot(page, name):
    """A full-page screenshot to ``tests/artifacts/web/NAME.png`` (git-ignored)."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page.screenshot(path=str(path), full_page=True)
    print(f"screenshot: {path}")
