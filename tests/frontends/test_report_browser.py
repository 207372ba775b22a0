"""report.html of the bundled small-office scenario (and of a validation) in a real browser
(Playwright + Debian's chromium).

Run alone with ``python -m pytest tests/frontends/test_report_browser.py``. Skipped where there
is no chromium unless ``ANCHORPLAN_REQUIRE_BROWSER=1`` (``.ci/run`` sets it, so CI fails instead).
``ANCHORPLAN_REPORT_SCREENSHOT=docs/img/report.png`` keeps the screenshot for the README.
"""

import io
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from anchorplan.frontends.cli import app

CHROMIUM = os.environ.get("ANCHORPLAN_CHROMIUM", "/usr/bin/chromium")
REQUIRED = os.environ.get("ANCHORPLAN_REQUIRE_BROWSER") == "1"
playwright = pytest.importorskip("playwright.sync_api") if not REQUIRED else __import__("playwright.sync_api").sync_api
if not Path(CHROMIUM).exists() and not REQUIRED:
    pytest.skip(f"no browser at {CHROMIUM}", allow_module_level=True)

#: Software WebGL: the CI machines have no GPU.
BROWSER_ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser") / "small-office"
    outcome = CliRunner().invoke(app, ["design", "small-office", "--out", str(out), "--no-figures", "--no-resume"])
    assert outcome.exit_code == 0, outcome.output
    return out


@pytest.fixture(scope="module")
def browser():
    with playwright.sync_playwright() as p:
        launched = p.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
        yield launched
        launched.close()


def open_report(browser, path):
    """A page with ``path`` loaded over file://, and everything it logged and requested while loading."""
    page = browser.new_page(viewport={"width": 1280, "height": 1000})
    log = {"console": [], "errors": [], "requests": []}
    page.on("console", lambda message: log["console"].append((message.type, message.text)))
    page.on("pageerror", lambda error: log["errors"].append(str(error)))
    page.on("request", lambda request: log["requests"].append(request.url))
    page.goto(path.as_uri())
    page.wait_for_selector("body[data-ready=true]", timeout=60_000)
    return page, log


@pytest.fixture(scope="module")
def opened(browser, folder):
    page, log = open_report(browser, folder / "report.html")
    yield page, log
    page.close()


def test_no_page_or_console_errors(opened):
    page, log = opened
    assert log["errors"] == []
    assert [text for kind, text in log["console"] if kind == "error"] == []


def test_no_request_leaves_the_file(opened):
    page, log = opened
    assert log["requests"]  # the page itself
    assert [url for url in log["requests"] if not url.startswith(("file:", "data:", "blob:"))] == []


def test_expected_number_of_plots(opened, folder):
    page, _ = opened
    comparisons = folder / "comparisons"
    maps = len(list(comparisons.glob("comparison*_map_*.csv")))
    means = len(list(comparisons.glob("comparison*_mean-error.csv")))
    by_device = pd.read_csv(comparisons / "mean-error_by-device.csv")["arrangement"].nunique()  # a panel per arrangement
    cdf = pd.read_csv(comparisons / "cdf-maps.csv")[["arrangement", "device"]].drop_duplicates().shape[0]
    thresholds = 1  # small-office: one error threshold, one F-against-N plot
    heatmaps = len({pd.read_csv(path).columns[-1] for path in folder.glob("heatmap_*.csv")})  # a plot per quantity
    expected = 1 + 1 + thresholds + maps + means + by_device + cdf + heatmaps  # 3-D view, ECDF, ...
    assert page.locator(".js-plotly-plot").count() == expected


def test_the_room_is_drawn_with_webgl(opened):
    page, _ = opened
    assert page.locator("#plot-3d canvas").count() >= 1
    has_gl = page.evaluate("""() => [...document.querySelectorAll('#plot-3d canvas')].some(
        c => ['webgl2', 'webgl', 'experimental-webgl'].some(kind => c.getContext(kind) !== null))""")
    assert has_gl


def anchors_drawn(page):
    return page.evaluate("""() => { const t = document.getElementById('plot-3d').data.find(d => d.name === 'anchors');
        return t.x.map((x, k) => [x, t.y[k], t.z[k]]); }""")


def test_changing_n_changes_the_anchors_drawn(opened, folder):
    page, _ = opened
    layouts = pd.read_csv(folder / "layouts.csv")
    arrangement = page.input_value("#select-arrangement")
    before = anchors_drawn(page)
    assert len(before) == int(page.input_value("#select-n_anchors"))
    page.select_option("#select-n_anchors", "6")
    after = anchors_drawn(page)
    expected = layouts[(layouts.arrangement == arrangement) & (layouts.n_anchors == 6)][["x", "y", "z"]].to_numpy()
    np.testing.assert_array_equal(np.array(after), expected)
    page.select_option("#select-n_anchors", str(len(before)))
    assert anchors_drawn(page) == before


def test_heat_map_selector_shows_each_arrangements_map(opened, folder):
    from anchorplan.analysis import heatmap_grid

    page, _ = opened
    arrangements = list(dict.fromkeys(pd.read_csv(folder / "combinations.csv")["arrangement"]))
    assert page.locator("#select-heatmap option").count() == 1 + len(arrangements)
    drawn = "() => document.getElementById('plot-heatmap-0').data.find(d => d.name === 'mean error [m]').z"
    for k, name in enumerate(["", *(f"_{a}" for a in arrangements)]):
        page.select_option("#select-heatmap", str(k))
        csv = pd.read_csv(folder / f"heatmap_mean-error{name}.csv")
        np.testing.assert_array_equal(np.array(page.evaluate(drawn), float), heatmap_grid(csv, "mean_error")[2])
    page.select_option("#select-heatmap", "0")


def shown_column(page, name):
    index = page.evaluate(f"() => [...document.querySelectorAll('#combinations-table thead th')].findIndex(th => th.dataset.column === '{name}')")
    return page.evaluate(f"() => [...document.querySelectorAll('#combinations-table tbody tr')].map(tr => tr.children[{index}].textContent)")


def test_the_table_sorts_and_filters(opened, folder):
    page, _ = opened
    table = pd.read_csv(folder / "combinations.csv")
    order = lambda rows: [int(c) for c in rows]  # noqa: E731
    header = page.locator("#combinations-table th[data-column=mean_error]")
    header.click()
    ascending = table.sort_values("mean_error", kind="stable")["combination"].tolist()
    assert order(shown_column(page, "combination")) == ascending
    header.click()
    assert order(shown_column(page, "combination")) == table.sort_values("mean_error", ascending=False, kind="stable")["combination"].tolist()
    page.fill("#table-filter", "ubisense")
    assert len(shown_column(page, "combination")) == int((table["device"] == "ubisense").sum())
    page.fill("#table-filter", "")
    assert len(shown_column(page, "combination")) == len(table)


def test_screenshot_is_not_blank(opened, tmp_path):
    from matplotlib.image import imread

    page, _ = opened
    page.evaluate("() => document.getElementById('room').scrollIntoView()")
    path = tmp_path / "report.png"
    page.screenshot(path=str(path), full_page=False)
    room = page.locator("#plot-3d").screenshot()
    pixels = imread(io.BytesIO(room))[..., :3]
    coloured = np.ptp(pixels, axis=2) > 0.15  # the viridis tag points and red anchors, not grey or white
    assert coloured.mean() > 0.002 and pixels.std() > 0.02
    keep = os.environ.get("ANCHORPLAN_REPORT_SCREENSHOT")
    if keep:
        Path(keep).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, keep)


def test_validation_report_in_the_browser(browser, tmp_path):
    out = tmp_path / "static"
    outcome = CliRunner().invoke(app, ["validate", "paper-static-validation", "--out", str(out), "--no-figures"])
    assert outcome.exit_code == 0, outcome.output
    page, log = open_report(browser, out / "report.html")
    assert log["errors"] == [] and [text for kind, text in log["console"] if kind == "error"] == []
    assert [url for url in log["requests"] if not url.startswith(("file:", "data:", "blob:"))] == []
    assert page.locator(".js-plotly-plot").count() == 2  # mean error ± U per point, the 3-D view
    assert page.locator("#plot-3d canvas").count() >= 1
    shown = page.evaluate("() => document.getElementById('plot-3d').data.find(d => d.name.endsWith('estimates')).x.length")
    assert shown == int((pd.read_csv(out / "static_localizations.csv")["source"] == "simulated").sum())
    page.close()
