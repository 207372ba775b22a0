"""``report.html`` of a validation (``anchorplan validate``): measured against simulated, in one page.

Built from the validation folder's files only (``validation.json`` and the CSV tables that
:func:`anchorplan.validation.write_validation_files` writes, the numbers behind its figures),
like the design report; plotly.js embedded once, no request when opened from disk.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import pandas as pd

from anchorplan._errors import InputError
from anchorplan.frontends._report_data import plain_frame
from anchorplan.frontends.report import ASSETS, REPORT_NAME, _json_for_script, page_start, write_whole

#: CSV tables embedded when present (``static_localizations.csv`` and ``epochs.csv`` feed the 3-D view).
TABLES = ("static_points.csv", "static_localizations.csv", "waypoints.csv", "paths.csv", "epochs.csv")


def validation_report_data(folder: str | Path) -> dict[str, Any]:
    """Everything the validation report draws: ``validation.json`` and the embedded tables [m, s]."""
    folder = Path(folder)
    summary_path = folder / "validation.json"
    if not summary_path.is_file():
        raise InputError("RESULTS_DIR", str(folder), "not a validation results folder: missing validation.json")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    tables = {name.removesuffix(".csv"): plain_frame(pd.read_csv(folder / name)) for name in TABLES if (folder / name).is_file()}
    return {"summary": summary, "tables": tables, "version": _version()}


def _verdicts_html(verdicts: list[dict[str, Any]], k: float) -> str:
    def number(value: Any) -> str:
        return "—" if value is None else f"{value:.3f}"

    def verdict(value: Any) -> str:
        return "—" if value is None else ("compatible" if value else "NOT compatible")

    rows = "".join(
        f"<tr><td class=text>{html.escape(str(v['kind']))}</td><td class=text>{html.escape(str(v['name']))}</td>"
        f"<td>{number(v['measured'])}</td><td>{number(v['measured_uncertainty'])}</td><td>{number(v['simulated'])}</td>"
        f"<td>{number(v['simulated_uncertainty'])}</td><td>{number(v['normalized_error'])}</td><td class=text>{verdict(v['compatible'])}</td></tr>"
        for v in verdicts)
    return ('<p class="caption">Points, waypoints and overall: mean localization error; paths: the fitted '
            'cross-track offset. U: expanded uncertainty; compatible when E<sub>n</sub> ≤ 1.</p>'
            f'<table id="verdicts"><thead><tr><th>kind</th><th>name</th><th>measured [m]</th><th>U [m]</th>'
            f'<th>simulated [m]</th><th>U [m]</th><th>E<sub>n</sub> [-]</th><th>verdict (k = {k:g})</th></tr></thead>'
            f"<tbody>{rows}</tbody></table>")


def render_validation_report(data: dict[str, Any]) -> str:
    """The whole validation page as one string."""
    summary = data["summary"]
    css = (ASSETS / "report.css").read_text(encoding="utf-8")
    script = (ASSETS / "validation.js").read_text(encoding="utf-8")
    title = html.escape(f"{summary['experiment']}: anchorplan validation report")
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in summary.get("notes", ()))
    device = summary["device"]["name"] if isinstance(summary.get("device"), dict) else summary.get("device")
    sim = summary.get("simulation", {})
    return page_start(title, css) + f"""<p>{html.escape(summary.get('description', ''))}</p>
<p class="meta">anchorplan {html.escape(data['version'])} · {html.escape(str(summary['kind']))} experiment · device {html.escape(str(device))} ·
solver {html.escape(str(summary.get('solver')))} · {sim.get('repeats', '—')} repeats, {sim.get('bias_realisations', '—')} bias realisations,
seed {sim.get('seed', '—')}</p>
<ul class="notes">{notes}</ul></header>
<main>
<section id="verdicts-section"><h2>Measured against simulated: mean error ± U and E<sub>n</sub></h2>
{_verdicts_html(summary.get('verdicts', []), summary.get('coverage_factor', float('nan')))}
<div id="plot-verdicts" class="plot"></div></section>
<section id="room"><h2>The site: anchors and localizations coloured by their error</h2>
<div id="selectors"></div>
<div id="plot-3d" class="plot tall"></div></section>
<section id="time"><div id="time-plots"></div></section>
<section id="summary"><h2>validation.json</h2><pre>{html.escape(json.dumps(summary, indent=2, ensure_ascii=False))}</pre></section>
</main>
<script type="application/json" id="report-data">{_json_for_script(data)}</script>
<script>{script}</script>
</body>
</html>
"""


def write_validation_report(folder: str | Path) -> Path:
    """Write ``folder/report.html`` from the validation files in ``folder``; returns its path."""
    return write_whole(Path(folder) / REPORT_NAME, render_validation_report(validation_report_data(folder)))


def _version() -> str:
    import anchorplan

    return anchorplan.__version__
