"""End to end: the explorer in a real headless Chromium (Debian's ``chromium``, driven by
Playwright), against a real server (uvicorn on a free loopback port).

Open the page, choose fig17, sweep Omega 1.3-1.6 both ways and watch the progress, click
the point nearest 1.40 and check that the inspection panel shows a chaotic class with a
positive Lyapunov exponent (Fig. 17 of Kahraman & Singh: chaos at Omega_h = 1.40 from zero
initial conditions); reload the page's URL and see the same point again; draw a bifurcation
diagram and a regime map. Screenshots of each view go to ``tests/artifacts/web/``
(git-ignored). The two timings the issue asks for (first sweep point after the click,
orbit after clicking a point) are printed, not asserted.

Where no browser can be found (``GEARDYN_CHROMIUM``, else ``/usr/bin/chromium``, else a
``chromium`` on the PATH) the test is SKIPPED with a one-line reason, unless the environment
demands a browser (``GEARDYN_REQUIRE_BROWSER=1``: ``.ci/run`` sets it after installing Debian's
``chromium``, so CI still fails without one).
"""

from __future__ import annotations

import tempfile
import time

from _browser import ARGS, CHROMIUM, NEAREST_JS
from _browser import shot as _shot

#: record every text the progress line shows (the test watches it fill in)
WATCH_JS = """() => {
  window.progressSeen = [];
  const el = document.getElementById('progress-text');
  new MutationObserver(() => window.progressSeen.push(el.textContent))
    .observe(el, {childList: true, characterData: true, subtree: true});
}"""


def test_fig17_sweep_click_chaos_in_chromium(sync_playwright, server):
    with tempfile.TemporaryDirectory(prefix="geardyn-chromium-") as profile, \
            sync_playwright() as p:  # fmt: skip
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=ARGS, headless=True,
            viewport={"width": 1400, "height": 1500}, accept_downloads=True)
        errors = []
        page = ctx.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        try:
            _explore(page, ctx, server, errors)
        except BaseException:
            _shot(page, "failure")  # what the page showed when it failed
            raise
        finally:
            ctx.close()


def _explore(page, ctx, server, errors):
    """What the test does in the browser, step by step."""
    page.goto(server)
    page.wait_for_selector("body[data-ready='1']", timeout=30_000)

    # the system: fig17, its linear frequencies shown (Table 1, k-hat = 5)
    page.select_option("#preset", "fig17")
    page.wait_for_function("document.getElementById('frequencies').textContent"
                           ".startsWith('0.7580')", timeout=10_000)  # fmt: skip
    assert page.input_value("#sw-warm") == "0"  # Fig. 17: zero initial conditions
    # a field's error shows beside it, with the API's message, and clears when fixed
    page.fill("#f-zeta33", "-1")
    page.wait_for_function("document.getElementById('err-zeta33').textContent !== ''")
    assert page.text_content("#err-zeta33").startswith("`zeta33` must be")
    page.fill("#f-zeta33", "0.05")
    page.wait_for_function("document.getElementById('err-zeta33').textContent === ''")

    # the sweep, both ways, watched as it fills in
    page.fill("#sw-start", "1.3")
    page.fill("#sw-stop", "1.6")
    page.fill("#sw-num", "61")  # (enough work that the first poll sees it running)
    page.select_option("#sw-direction", "both")
    page.fill("#sw-transient", "300")
    page.fill("#sw-periods", "128")
    page.evaluate(WATCH_JS)
    t_click = time.perf_counter()
    page.click("#sw-run")
    page.wait_for_function("window.geardynTimings.first_point_ms !== null && "
                           "window.geardynTimings.first_point_ms !== undefined",
                           timeout=30_000)  # fmt: skip
    t_first_seen = time.perf_counter() - t_click
    page.wait_for_selector("#progress-text[data-status]", timeout=60_000)
    assert page.get_attribute("#progress-text", "data-status") == "done"
    assert page.text_content("#progress-text").startswith("done: 122 / 122 points")
    seen = page.evaluate("window.progressSeen")
    assert any(s.startswith("running:") for s in seen), seen
    n_drawn = page.evaluate("""document.getElementById('plot-response')._fullData
        .filter((t) => t.customdata).reduce((n, t) => n + t.x.length, 0)""")
    assert n_drawn == 122
    _shot(page, "1-frequency-response")

    # click the point nearest 1.40: the inspection shows chaos, lambda > 0
    pos = page.evaluate(NEAREST_JS, 1.40)
    assert abs(pos["omega"] - 1.40) < 1e-9
    page.mouse.move(pos["px"], pos["py"])
    page.wait_for_timeout(150)
    page.mouse.click(pos["px"], pos["py"])
    page.wait_for_selector("#insp-class[data-ready='1']", timeout=15_000)
    assert page.text_content("#insp-class") == "chaotic"
    lam = float(page.get_attribute("#insp-lyap", "data-value"))
    assert lam > 0
    assert "single-sided impact" in page.text_content("#insp-regime")
    timings = page.evaluate("window.geardynTimings")
    _shot(page, "2-point-inspection")
    print(f"timings (2-core machine shared with other sessions, under load): first sweep "
          f"point drawn {timings['first_point_ms']:.0f} ms after the click (seen by the "
          f"test after {1000 * t_first_seen:.0f} ms); clicked point's orbit drawn "
          f"{timings['orbit_ms']:.0f} ms after the click, all four inspection plots "
          f"{timings['inspect_ms']:.0f} ms (answer received after "
          f"{timings['inspect_fetch_ms']:.0f} ms, server compute "
          f"{1000 * timings['inspect_compute_s']:.0f} ms); Lyapunov {lam:.4f}")

    # the URL keeps the state: a new page at it shows the same point again
    url = page.url
    assert "preset=fig17" in url and "sel=" in url
    page2 = ctx.new_page()
    page2.goto(url)
    page2.wait_for_selector("#insp-class[data-ready='1']", timeout=30_000)
    assert page2.text_content("#insp-class") == "chaotic"
    assert page2.input_value("#sw-num") == "61"
    page2.close()

    # downloads of what is on screen
    with page.expect_download() as dl:
        page.click("#dl-sweep-csv")
    assert dl.value.suggested_filename.endswith(".csv")
    with page.expect_download() as dl:
        page.click("#dl-sweep-png")
    assert dl.value.suggested_filename.endswith(".png")

    # maps: a bifurcation diagram and a regime map, clickable the same way
    page.click("#tab-maps")
    page.fill("#bf-num", "31")
    page.click("#bf-run")
    page.wait_for_function("document.getElementById('bf-text').textContent"
                           ".startsWith('done')", timeout=60_000)  # fmt: skip
    page.fill("#mp-x-num", "8")
    page.fill("#mp-y-num", "4")
    page.click("#mp-run")
    page.wait_for_function("document.getElementById('mp-text').textContent"
                           ".startsWith('done: 32 / 32')", timeout=60_000)  # fmt: skip
    _shot(page, "3-maps")
    box = page.locator("#plot-map .nsewdrag").first.bounding_box()
    page.mouse.move(box["x"] + box["width"] * 0.4, box["y"] + box["height"] * 0.9)
    page.wait_for_timeout(150)
    page.evaluate("document.getElementById('insp-class').dataset.ready = '0'")
    page.mouse.click(box["x"] + box["width"] * 0.4, box["y"] + box["height"] * 0.9)
    page.wait_for_selector("#insp-class[data-ready='1']", timeout=15_000)
    assert page.text_content("#insp-where").startswith("map cell")
    _shot(page, "4-map-cell-inspection")

    # a long sweep shows its ETA, and the cancel button stops it
    page.click("#tab-response")
    page.fill("#sw-num", "401")
    page.fill("#sw-transient", "20000")
    page.click("#sw-run")
    page.wait_for_function("document.getElementById('progress-text').textContent"
                           ".includes('ETA')", timeout=30_000)  # fmt: skip
    page.click("#sw-cancel")
    page.wait_for_selector("#progress-text[data-status='cancelled']", timeout=30_000)
    assert page.text_content("#progress-text").startswith("cancelled:")

    # the system in SI units (from_physical): frequencies of the SI data shown
    page.click("#mode-si")
    page.wait_for_selector("#f-k_h")
    page.fill("#f-k_h", "-5")
    page.wait_for_function("document.getElementById('err-k_h').textContent !== ''")
    assert "`k_h`" in page.text_content("#err-k_h")
    page.fill("#f-k_h", "2e8")
    page.wait_for_function("document.getElementById('err-k_h').textContent === '' && "
                           "document.getElementById('frequencies').textContent"
                           ".startsWith('0.7580')", timeout=10_000)  # fmt: skip
    _shot(page, "5-system-si")
    assert not errors, errors
