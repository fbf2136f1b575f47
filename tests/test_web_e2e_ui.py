"""End to end, the page's smaller items (issue 21), in a real headless Chromium against a
real server, as :mod:`tests.test_web_e2e` does (same browser search, same skip unless
``GEARDYN_REQUIRE_BROWSER=1``):

no empty placeholder axes on load (a hint stands in each plot's place), the preset select
inside its panel, a clicked point's Omega shown rounded (and run exactly), spectrum ticks
without SI prefixes, HB and shooting branches in different styles with one legend entry for
the bifurcations, no jump lines on a cold sweep, a class legend on the bifurcation diagram,
and "Reset to preset" clearing the errors and the inspected point. A short sweep (a few
seconds); screenshots to ``tests/artifacts/web/``.
"""

from __future__ import annotations

import tempfile

from _browser import ARGS, CHROMIUM, NEAREST_JS
from _browser import shot as _shot

CLASSES = {"harmonic", "period-one-nonharmonic", "subharmonic", "quasi-periodic", "chaotic",
           "undetermined", "failed"}  # fmt: skip

#: legend entries of a plot: name, colour and width of the line (or marker colour)
LEGEND_JS = """(id) => document.getElementById(id)._fullData
  .filter((t) => t.showlegend !== false && t.visible !== false)
  .map((t) => ({name: t.name, color: t.line ? t.line.color : null,
                width: t.line ? t.line.width : null, dash: t.line ? t.line.dash : null}))"""


def test_page_items_of_issue_21_in_chromium(sync_playwright, server):
    with tempfile.TemporaryDirectory(prefix="geardyn-chromium-") as profile, \
            sync_playwright() as p:  # fmt: skip
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=ARGS, headless=True,
            viewport={"width": 1400, "height": 1500})  # fmt: skip
        errors = []
        page = ctx.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        try:
            _check(page, server)
        except BaseException:
            _shot(page, "ui-failure")
            raise
        finally:
            ctx.close()
        assert not errors, errors


def _box(page, sel):
    return page.evaluate("(s) => { const r = document.querySelector(s).getBoundingClientRect();"
                         " return {left: r.left, right: r.right}; }", sel)  # fmt: skip


def _check(page, server):
    page.goto(server)
    page.wait_for_selector("body[data-ready='1']", timeout=30_000)

    # on load: no plot has axes yet (no Plotly graph at all), a hint in each one's place
    assert page.evaluate("document.querySelectorAll('.main-svg').length") == 0
    for hint in ("plot-response-hint", "insp-plots-hint"):
        assert page.is_visible(f"#{hint}"), hint
    assert not page.is_visible("#plot-response") and not page.is_visible("#insp-plots")
    # the preset select (long option names) stays inside the system panel
    sel, panel = _box(page, "#preset"), _box(page, "#system-panel")
    assert panel["left"] <= sel["left"] and sel["right"] <= panel["right"], (sel, panel)
    _shot(page, "ui-1-load")

    # a short cold sweep (fig17: zero initial conditions), both ways: no jump lines
    page.select_option("#preset", "fig17")
    page.wait_for_function("document.getElementById('frequencies').textContent"
                           ".startsWith('0.7580')", timeout=10_000)  # fmt: skip
    assert page.input_value("#sw-warm") == "0"
    for k, v in {"#sw-start": "1.35", "#sw-stop": "1.55", "#sw-num": "9",
                 "#sw-transient": "100", "#sw-periods": "32"}.items():  # fmt: skip
        page.fill(k, v)
    page.click("#sw-run")
    page.wait_for_selector("#progress-text[data-status]", timeout=60_000)
    assert page.get_attribute("#progress-text", "data-status") == "done"
    layout = page.evaluate("""(() => { const l = document.getElementById('plot-response')
        ._fullLayout; return {dots: (l.shapes || []).filter((s) => s.line.dash === 'dot').length,
        texts: (l.annotations || []).map((a) => a.text)}; })()""")  # fmt: skip
    assert layout["dots"] == 0 and "jump" not in layout["texts"], layout
    assert page.text_content("#jumps") == ""

    # an HB and a shooting branch: two styles, and one legend entry for the bifurcations
    for method, name in (("hb", "harmonic balance"), ("shooting", "shooting")):
        page.select_option("#br-method", method)
        page.click("#br-run")
        page.wait_for_function("(n) => document.getElementById('plot-response')._fullData"
                               ".some((t) => (t.name || '').startsWith(n))", arg=name,
                               timeout=60_000)  # fmt: skip
        assert page.text_content("#br-error") == ""
    legend = page.evaluate(LEGEND_JS, "plot-response")
    names = [e["name"] for e in legend]
    hb = next(e for e in legend if e["name"] == "harmonic balance stable")
    sh = next(e for e in legend if e["name"] == "shooting stable")
    assert (hb["color"], hb["width"]) != (sh["color"], sh["width"])
    assert names.count("bifurcations") <= 1 and len(names) == len(set(names)), names

    # click the point nearest 1.40: the box shows 1.4 (not 1.4000000000000001)
    pos = page.evaluate(NEAREST_JS, 1.40)
    assert abs(pos["omega"] - 1.40) < 1e-9 and str(pos["omega"]) != "1.4"
    page.mouse.move(pos["px"], pos["py"])
    page.wait_for_timeout(150)
    page.mouse.click(pos["px"], pos["py"])
    page.wait_for_selector("#insp-class[data-ready='1']", timeout=15_000)
    assert page.input_value("#in-omega") == "1.4"
    assert page.is_visible("#insp-plots") and not page.is_visible("#insp-plots-hint")
    # the spectrum of a dimensionless amplitude: powers of ten, no SI prefix (100u, 10m)
    ticks = page.evaluate("Array.from(document.querySelectorAll('#plot-spectrum .ytick text'))"
                          ".map((t) => t.textContent)")  # fmt: skip
    assert ticks and not any(t.rstrip("\u200b").endswith(("u", "\u00b5", "m", "n", "p"))
                             for t in ticks), ticks  # fmt: skip
    _shot(page, "ui-2-sweep-branches-point")

    # the bifurcation diagram: a legend of the classes drawn
    page.click("#tab-maps")
    assert page.is_visible("#plot-bifurcation-hint") and page.is_visible("#plot-map-hint")
    page.fill("#bf-num", "7")
    page.click("#bf-run")
    page.wait_for_function("document.getElementById('bf-text').textContent"
                           ".startsWith('done')", timeout=60_000)  # fmt: skip
    names = [e["name"] for e in page.evaluate(LEGEND_JS, "plot-bifurcation")]
    assert names and set(names) <= CLASSES, names
    _shot(page, "ui-3-bifurcation")

    # errors, then "Reset to preset": the errors and the inspected point are gone
    page.click("#tab-response")
    page.fill("#f-zeta33", "-1")
    page.wait_for_function("document.getElementById('err-zeta33').textContent !== ''")
    page.click("#in-run")
    page.wait_for_function("document.getElementById('in-error').textContent !== ''")
    page.click("#reset-system")
    page.wait_for_function("document.getElementById('f-zeta33').value === '0.05' && "
                           "document.getElementById('frequencies').textContent"
                           ".startsWith('0.7580')", timeout=10_000)  # fmt: skip
    for eid in ("err-zeta33", "in-error", "system-error", "sw-error", "br-error"):
        assert page.text_content(f"#{eid}") == "", eid
    assert page.text_content("#insp-class") == "-" and page.text_content("#insp-where") == ""
    assert not page.is_visible("#insp-plots") and page.is_visible("#insp-plots-hint")
    assert "sel=" not in page.url
    _shot(page, "ui-4-reset")
