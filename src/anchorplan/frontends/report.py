"""``report.html``: one self-contained, interactive file to hand over with a design.

Built from a results folder (:func:`~anchorplan.frontends._report_data.load_results`), so the
design run and ``anchorplan report DIR`` write the same bytes. plotly.js is embedded once, the
data as one JSON block, the page script after them: opened from disk it requests nothing.
The static parts (recommendation, warnings, Tables IV–V, scenario) are HTML; the plots and the
combinations table are drawn by ``report_assets/report.js`` from the JSON block.
"""

from __future__ import annotations

import html
import json
import math
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

from anchorplan.frontends._report_data import load_results, report_data

ASSETS = Path(__file__).with_name("report_assets")
REPORT_NAME = "report.html"


@lru_cache(maxsize=1)
def plotly_js() -> str:
    """plotly.js (minified) from the ``plotly`` package."""
    import importlib.util

    spec = importlib.util.find_spec("plotly")
    if spec is None or spec.origin is None:
        raise RuntimeError("report.html needs the 'plotly' package (pip install plotly), or pass --no-report")
    return (Path(spec.origin).parent / "package_data" / "plotly.min.js").read_text(encoding="utf-8")


def _json_for_script(data: Any) -> str:
    """JSON safe inside a <script> element: no '</' can end it early."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False, ensure_ascii=False).replace("</", "<\\/")


def _si(value: float, unit: str) -> str:
    """A value in its unit or milli-unit, whichever reads better (0.204 J → 204 mJ)."""
    return f"{value:.3g} {unit}" if value >= 1 or value == 0 else f"{1e3 * value:.3g} m{unit}"


def _percent(value: float | None) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{100 * value:.1f} %"


def _metres(value: float | None) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.3f} m"


def recommendation_html(data: dict[str, Any]) -> str:
    """The recommendation per error threshold: N, coordinates, F with limits, errors, cost, reason."""
    meta, parts = data["meta"], []
    for best in data["recommendations"]:
        met = "target met" if best["target_met"] else "target NOT met"
        rows = "".join(f"<tr><td>A{k + 1}</td>" + "".join(f"<td>{c:.3f}</td>" for c in p) + "</tr>"
                       for k, p in enumerate(best["anchor_positions"]))
        parts.append(f"""
<div class="recommendation {'met' if best['target_met'] else 'missed'}" data-threshold="{best['threshold']:g}">
<h3>ε<sub>th</sub> = {best['threshold']:g} m: {met}</h3>
<p class="headline"><b class="n-anchors">{best['n_anchors']} anchors</b>, arrangement <b>{html.escape(best['arrangement'])}</b>,
device <b>{html.escape(best['device'])}</b>, {best['n_repeats']} repeats ({html.escape(best['fusion'])}),
solver {html.escape(best['solver'])} (combination {best['combination']})</p>
<ul>
<li>F({best['threshold']:g} m) = <b>{_percent(best['fraction'])}</b> ({_percent(best['fraction_low'])}, {_percent(best['fraction_up'])})
at {100 * meta['confidence']:g} % confidence; required {100 * meta['coverage']:g} %</li>
<li>mean error {_metres(best['mean_error'])}, 95th percentile {_metres(best['p95_error'])}</li>
<li>energy {_si(best['energy'], 'J')}, time {_si(best['time'], 's')} per localization</li>
<li>why: {html.escape(best['reason'])}</li>
</ul>
<table class="anchors"><thead><tr><th>anchor</th><th>x [m]</th><th>y [m]</th><th>z [m]</th></tr></thead><tbody>{rows}</tbody></table>
</div>""")
    warnings = data["warnings"]
    if warnings:
        items = "".join(f"<li>{html.escape(w)}</li>" for w in warnings)
        parts.append(f'<details class="warnings"><summary>{len(warnings)} warnings</summary><ul>{items}</ul></details>')
    else:
        parts.append('<p class="warnings">No warnings.</p>')
    return "\n".join(parts)


def _fraction_cell(f: float | None, low: float | None, up: float | None) -> str:
    return "—" if f is None else f"{f:.1f} ({low:.1f}, {up:.1f})"


def paper_tables_html(data: dict[str, Any]) -> str:
    """Tables IV–V, the paper's F (F_low, F_up) [%] beside this run's; empty when not the case study."""
    paper = data["paper"]
    if paper is None:
        return ""
    rows = paper["rows"]
    out = [f'<section id="paper-tables"><h2>Tables IV–V: F (F<sub>low</sub>, F<sub>up</sub>) [%] at '
           f'ε<sub>th</sub> = {paper["threshold"]:g} m, the paper\'s beside ours</h2>']
    for number in dict.fromkeys(rows["table"]):
        index = [i for i, t in enumerate(rows["table"]) if t == number]
        devices = list(dict.fromkeys(rows["device"][i] for i in index))
        head = "".join(f"<th>{html.escape(d)} paper</th><th>{html.escape(d)} ours</th>" for d in devices)
        body = []
        for n in dict.fromkeys(rows["n_anchors"][i] for i in index):
            cells = "".join(
                f"<td>{_fraction_cell(rows['paper_F'][i], rows['paper_F_low'][i], rows['paper_F_up'][i])}</td>"
                f"<td>{_fraction_cell(rows['F'][i], rows['F_low'][i], rows['F_up'][i])}</td>"
                for i in index if rows["n_anchors"][i] == n)
            body.append(f"<tr><td>{n}</td>{cells}</tr>")
        arrangement = rows["arrangement"][index[0]]
        out.append(f'<h3>Table {number} ({html.escape(arrangement)})</h3><table class="paper"><thead><tr><th>N</th>{head}'
                   f'</tr></thead><tbody>{"".join(body)}</tbody></table>')
    return "\n".join(out) + "</section>"


def page_start(title: str, css: str) -> str:
    """The head of a report page (plotly.js embedded) up to its open ``<header>``; ``title`` escaped."""
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style>
<script>{plotly_js()}</script>
</head>
<body>
<header><h1>{title}</h1>
"""


def render_report(data: dict[str, Any]) -> str:
    """The whole page as one string."""
    meta = data["meta"]
    css = (ASSETS / "report.css").read_text(encoding="utf-8")
    script = (ASSETS / "report.js").read_text(encoding="utf-8")
    title = html.escape(f"{meta['scenario']}: anchorplan design report")
    return page_start(title, css) + f"""<p>{html.escape(meta['description'])}</p>
<p class="meta">anchorplan {html.escape(meta['version'])} · seed {meta['seed']} · {meta['n_tags']} tag points ·
{meta['n_combinations']} combinations · objective: {html.escape(meta['objective'])}</p>
<nav><a href="#recommendation">recommendation</a> · <a href="#room">3-D view</a> · <a href="#heatmaps">heat maps</a> ·
<a href="#curves">ECDF and F(N)</a> · <a href="#comparisons">comparisons</a> · <a href="#cdf-maps">CDF maps</a> · <a href="#table">combinations</a> ·
<a href="#scenario">scenario</a></nav></header>
<main>
<section id="recommendation"><h2>Recommendation</h2>
{recommendation_html(data)}
</section>
<section id="room"><h2>The room: anchors and tag points coloured by their error</h2>
<div id="selectors"></div>
<p id="room-caption" class="caption"></p>
<div id="plot-3d" class="plot tall"></div>
</section>
<section id="heatmaps"><h2>Over the plan: error, F(ε<sub>th</sub>) and anchors per location</h2>
<p class="caption">Each cell is a tag location (x, y), its tag heights pooled: mean and 95th-percentile error over
the localized heights, F the share of heights within ε<sub>th</sub> (a failed localization counts against it);
black cells: no height localized. Red triangles: the anchors.</p>
<p id="heatmap-selector"></p>
<p id="heatmap-caption" class="caption"></p>
<div id="heatmap-plots"></div></section>
<section id="curves"><h2>Empirical CDF of the error and F(ε<sub>th</sub>) against N</h2>
<div id="curve-plots"></div></section>
<section id="comparisons"><h2>Comparisons (paper Figs. 13–15): verdicts by E<sub>n</sub> and mean error ± U</h2>
<p class="caption">Green: x better; yellow: compatible (E<sub>n</sub> ≤ 1); red: y better; grey: no verdict.
Bars: ± U = {meta['coverage_factor']:g}·s/√n (mean over the tag points); bands: ± {meta['coverage_factor']:g}·s (single tag points).</p>
<div id="comparison-plots"></div></section>
<section id="cdf-maps"><h2>CDF maps (paper Figs. 16–17): F(ε<sub>th</sub>) [%] by N and threshold</h2>
<div id="cdf-plots"></div></section>
{paper_tables_html(data)}
<section id="table"><h2>Combinations</h2>
<p><label>filter: <input id="table-filter" type="search" placeholder="e.g. ubisense"></label>
<span id="table-count"></span> · click a column heading to sort</p>
<div class="table-scroll"><table id="combinations-table"><thead></thead><tbody></tbody></table></div></section>
<section id="scenario"><h2>Scenario as resolved</h2>
<pre id="scenario-yaml">{html.escape(data['scenario_yaml'])}</pre></section>
</main>
<script type="application/json" id="report-data">{_json_for_script(data)}</script>
<script>{script}</script>
</body>
</html>
"""


def build_report(folder: str | Path) -> str:
    """``report.html``'s text for a results folder."""
    return render_report(report_data(load_results(folder)))


def write_report(folder: str | Path) -> Path:
    """Write ``folder/report.html`` from the results files in ``folder``; returns its path."""
    return write_whole(Path(folder) / REPORT_NAME, build_report(folder))


def write_whole(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` so that ``path`` is the complete old file or the complete new
    one, never a part (``anchorplan report DIR`` rewrites a report in place: a full disk or a
    Ctrl-C must not leave half of one)."""
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    try:
        partial.write_text(text, encoding="utf-8")
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)
    return path
