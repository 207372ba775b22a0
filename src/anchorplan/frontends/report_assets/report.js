// Draws the report's plots and the combinations table from the JSON block #report-data.
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("report-data").textContent);
  const meta = D.meta;
  const columns = D.combinations.columns;
  const col = Object.fromEntries(columns.map((c, i) => [c, i]));
  const rows = D.combinations.rows;
  const value = (row, name) => row[col[name]];
  const label = (t) => String(Number(t.toPrecision(6)));  // Python's f"{t:g}" for these thresholds
  const config = { displaylogo: false, responsive: true };
  const COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];
  const firstThreshold = meta.error_thresholds[0];
  const best = D.recommendations[0];

  function newPlot(container, id, cls) {
    const div = document.createElement("div");
    div.id = id;
    div.className = "plot" + (cls ? " " + cls : "");
    container.appendChild(div);
    return div;
  }
  const variantText = (c, v) => (c === "repeats" ? v + " repeats" : String(v));
  const rowLabel = (row, cols) => cols.map((c) => variantText(c, value(row, c))).join(", ");

  // --- 3-D view ------------------------------------------------------------------------------
  const selectable = ["arrangement", "n_anchors", "device", "repeats", "solver", "fusion"]
    .filter((c) => c === "n_anchors" || new Set(rows.map((r) => value(r, c))).size > 1);
  const selected = {};
  const selectors = document.getElementById("selectors");
  const bestRow = rows.find((r) => value(r, "combination") === best.combination) || rows[0];
  for (const c of selectable) {
    const wrap = document.createElement("label");
    wrap.textContent = (c === "n_anchors" ? "N" : c) + " ";
    const select = document.createElement("select");
    select.id = "select-" + c;
    const values = [...new Set(rows.map((r) => value(r, c)))];
    if (c === "n_anchors" || c === "repeats") values.sort((a, b) => a - b);
    for (const v of values) {
      const option = document.createElement("option");
      option.value = String(v);
      option.textContent = String(v);
      select.appendChild(option);
    }
    select.value = String(value(bestRow, c));
    selected[c] = select.value;
    select.addEventListener("change", () => { selected[c] = select.value; drawRoom(); });
    wrap.appendChild(select);
    selectors.appendChild(wrap);
  }

  function roomEdges() {
    const [lo, hi] = meta.domain;
    const x = [], y = [], z = [];
    const corner = (i) => [i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]];
    for (let i = 0; i < 8; i++) for (let bit = 1; bit < 8; bit <<= 1) if (!(i & bit)) {
      const a = corner(i), b = corner(i | bit);
      x.push(a[0], b[0], null); y.push(a[1], b[1], null); z.push(a[2], b[2], null);
    }
    return { type: "scatter3d", mode: "lines", x, y, z, line: { color: "#999", width: 2 }, hoverinfo: "skip", name: "room" };
  }

  function drawRoom() {
    const div = document.getElementById("plot-3d");
    const index = rows.findIndex((r) => selectable.every((c) => String(value(r, c)) === selected[c]));
    const caption = document.getElementById("room-caption");
    if (index < 0) {
      caption.textContent = "No combination with these values.";
      return;
    }
    const row = rows[index];
    const combination = value(row, "combination");
    const errors = D.errors[combination];
    const anchors = D.anchors[index];
    const fLabel = label(firstThreshold);
    const F = value(row, "F_" + fLabel);
    caption.textContent = `combination ${combination}: ${rowLabel(row, ["arrangement", "device", "repeats", "fusion", "solver"])}, ` +
      `N = ${value(row, "n_anchors")}; F(${fLabel} m) = ${(100 * F).toFixed(1)} %, mean error ${value(row, "mean_error").toFixed(3)} m`;
    div.dataset.combination = String(combination);
    const tags = {
      type: "scatter3d", mode: "markers", name: "tag points",
      x: D.tags.map((p) => p[0]), y: D.tags.map((p) => p[1]), z: D.tags.map((p) => p[2]),
      customdata: errors.map((e, k) => [k, e === null ? "failed" : e.toFixed(3)]),
      marker: { size: 3.5, color: errors.map((e) => (e === null ? NaN : e)), colorscale: "Viridis", cmin: 0,
                colorbar: { title: { text: "error [m]" } } },
      hovertemplate: "tag %{customdata[0]}: (%{x:.2f}, %{y:.2f}, %{z:.2f}) m<br>error %{customdata[1]} m<br>" +
        `F(${fLabel} m) of this combination: ${(100 * F).toFixed(1)} %<extra></extra>`,
    };
    const anchorTrace = {
      type: "scatter3d", mode: "markers+text", name: "anchors",
      x: anchors.map((p) => p[0]), y: anchors.map((p) => p[1]), z: anchors.map((p) => p[2]),
      text: anchors.map((_, k) => "A" + (k + 1)), textposition: "top center",
      marker: { size: 6, color: "#d62728", symbol: "diamond" },
      hovertemplate: "%{text}: (%{x:.3f}, %{y:.3f}, %{z:.3f}) m<extra></extra>",
    };
    const layout = { margin: { l: 0, r: 0, t: 10, b: 0 }, uirevision: "room", legend: { x: 0, y: 1 },
      scene: { aspectmode: "data", xaxis: { title: { text: "x [m]" } }, yaxis: { title: { text: "y [m]" } }, zaxis: { title: { text: "z [m]" } } } };
    Plotly.react(div, [roomEdges(), anchorTrace, tags], layout, config);
  }
  drawRoom();

  // --- heat maps over the plan -----------------------------------------------------------------
  const H = D.heatmaps;
  const heatmapPlots = document.getElementById("heatmap-plots");
  function planTraces() {
    const traces = [];
    const ring = (points, name, color, width) => ({ type: "scatter", mode: "lines", x: points.map((p) => p[0]),
      y: points.map((p) => p[1]), line: { color, width }, hoverinfo: "skip", name, showlegend: false });
    H.plan.outline.forEach((points) => traces.push(ring(points, "outline", "black", 2)));
    H.plan.walls.forEach((w) => traces.push(ring(w.points, w.material, w.colour, Math.max(1.5, 20 * w.thickness))));
    H.plan.openings.forEach((o) => traces.push(ring(o, "opening", "white", 4)));
    H.plan.obstacles.forEach((o) => traces.push({ ...ring([...o.points, o.points[0]], o.material, o.colour, 1),
      fill: "toself", fillcolor: o.colour, opacity: 0.5 }));
    H.plan.keep_out.forEach((z) => traces.push({ ...ring([...z, z[0]], "keep-out", "#d62728", 1.5), line: { color: "#d62728", width: 1.5, dash: "dash" } }));
    return traces;
  }
  let heatmapChoice = 0;
  function drawHeatmaps() {
    const conf = H.configurations[heatmapChoice];
    document.getElementById("heatmap-caption").textContent = `combination ${conf.combination}, ${conf.title}`;
    H.quantities.forEach((q, i) => {
      const grid = q.grids[heatmapChoice];
      const isError = q.quantity.endsWith("_error");
      const cell = {
        type: "heatmap", x: grid.x, y: grid.y, z: grid.z, zmin: q.limits[0], zmax: q.limits[1], colorscale: "Viridis",
        reversescale: isError, colorbar: { title: { text: q.label } }, name: q.label,
        hovertemplate: `(%{x:.2f}, %{y:.2f}) m: ${q.label.replace(/ \[.*\]$/, "")} = %{z${isError ? ":.3f" : q.quantity.startsWith("F_") ? ":.2f" : ""}}<extra></extra>` };
      const anchors = { type: "scatter", mode: "markers+text", name: "anchors", x: conf.anchors.map((p) => p[0]),
        y: conf.anchors.map((p) => p[1]), text: conf.anchors.map((_, k) => "A" + (k + 1)), textposition: "top right",
        marker: { symbol: "triangle-up", size: 11, color: "#d62728", line: { color: "white", width: 1 } },
        hovertemplate: "%{text}: (%{x:.3f}, %{y:.3f}) m<extra></extra>" };
      const div = document.getElementById("plot-heatmap-" + i) || newPlot(heatmapPlots, "plot-heatmap-" + i, "half");
      const failed = { type: "heatmap", x: grid.x, y: grid.y, z: grid.failed, zmin: 0, zmax: 1, showscale: false,
        colorscale: [[0, "black"], [1, "black"]], hovertemplate: "(%{x:.2f}, %{y:.2f}) m: no height localized<extra></extra>" };
      Plotly.react(div, [failed, cell, ...planTraces(), anchors], {
        title: { text: q.label }, margin: { t: 40 }, showlegend: false,
        xaxis: { title: { text: "x [m]" }, constrain: "domain" }, yaxis: { title: { text: "y [m]" }, scaleanchor: "x" } }, config);
    });
  }
  if (H.configurations.length > 1) {
    const wrap = document.createElement("label");
    wrap.textContent = "maps of ";
    const select = document.createElement("select");
    select.id = "select-heatmap";
    H.configurations.forEach((c, k) => {
      const option = document.createElement("option");
      option.value = String(k);
      option.textContent = c.title;
      select.appendChild(option);
    });
    select.addEventListener("change", () => { heatmapChoice = Number(select.value); drawHeatmaps(); });
    wrap.appendChild(select);
    document.getElementById("heatmap-selector").appendChild(wrap);
  }
  drawHeatmaps();

  // --- ECDF curves and F against N -------------------------------------------------------------
  const curves = document.getElementById("curve-plots");
  const others = meta.varying.filter((c) => c !== "device");
  const nValues = [...new Set(rows.map((r) => value(r, "n_anchors")))].sort((a, b) => a - b);
  const ecdfTraces = rows.map((row) => {
    const curve = D.ecdf[value(row, "combination")] || { error: [], F: [] };
    const n = value(row, "n_anchors");
    const shade = nValues.length > 1 ? nValues.indexOf(n) / (nValues.length - 1) : 0;
    return { type: "scatter", mode: "lines", line: { shape: "hv", width: 1.2, color: `hsl(${260 - 200 * shade}, 70%, 45%)` },
      x: curve.error, y: curve.F, name: `N=${n}, ${rowLabel(row, ["device"].concat(others))}`,
      hovertemplate: "ε = %{x:.3f} m, F = %{y:.3f}<extra>%{fullData.name}</extra>" };
  });
  const thresholdLines = meta.error_thresholds.map((t) => ({ type: "line", x0: t, x1: t, yref: "paper", y0: 0, y1: 1, line: { dash: "dot", color: "grey" } }));
  Plotly.newPlot(newPlot(curves, "plot-ecdf"), ecdfTraces, {
    title: { text: "Empirical CDF of the localization error (click legend entries to hide curves)" },
    xaxis: { title: { text: "localization error ‖ε‖ [m]" }, rangemode: "tozero" }, yaxis: { title: { text: "F(ε) [-]" }, range: [0, 1.02] },
    shapes: thresholdLines.concat([{ type: "line", xref: "paper", x0: 0, x1: 1, y0: meta.coverage, y1: meta.coverage, line: { dash: "dot", color: "red" } }]),
    margin: { t: 40 },
  }, config);

  D.coverage_curves.forEach((entry, i) => {
    const data = entry.data;
    const names = [...new Set(data.variant)];
    const traces = names.map((name, k) => {
      const idx = data.variant.map((v, j) => (v === name ? j : -1)).filter((j) => j >= 0);
      const offset = (k - 0.5 * (names.length - 1)) * 0.06;
      return { type: "scatter", mode: "lines+markers", name, line: { color: COLOURS[k % COLOURS.length] },
        x: idx.map((j) => data.n_anchors[j] + offset), y: idx.map((j) => 100 * data.F[j]),
        error_y: { type: "data", symmetric: false, array: idx.map((j) => 100 * (data.F_up[j] - data.F[j])),
                   arrayminus: idx.map((j) => 100 * (data.F[j] - data.F_low[j])) },
        hovertemplate: "N = %{x:.0f}: F = %{y:.1f} %<extra>%{fullData.name}</extra>" };
    });
    const rec = D.recommendations.find((r) => r.threshold === entry.threshold);
    if (rec) traces.push({ type: "scatter", mode: "markers", name: "recommended", x: [rec.n_anchors], y: [100 * rec.fraction],
      marker: { symbol: "star", size: 16, color: "gold", line: { color: "black", width: 1 } } });
    Plotly.newPlot(newPlot(curves, "plot-coverage-" + i), traces, {
      title: { text: `F(${label(entry.threshold)} m) with its ${100 * meta.confidence} % limits against N` },
      xaxis: { title: { text: "number of anchors N [-]" }, dtick: 1 }, yaxis: { title: { text: `F(${label(entry.threshold)} m) [%]` }, range: [-2, 102] },
      shapes: [{ type: "line", xref: "paper", x0: 0, x1: 1, y0: 100 * meta.coverage, y1: 100 * meta.coverage, line: { dash: "dot", color: "red" } }],
      margin: { t: 40 },
    }, config);
  });

  // --- comparisons -----------------------------------------------------------------------------
  const VERDICT = { "-1": "y better", 0: "compatible", 1: "x better", 2: "no verdict" };
  const verdictScale = [[0, "#d62728"], [0.25, "#d62728"], [0.25, "#f2d22e"], [0.5, "#f2d22e"], [0.5, "#2ca02c"], [0.75, "#2ca02c"], [0.75, "#bbbbbb"], [1, "#bbbbbb"]];
  const comparisons = document.getElementById("comparison-plots");

  function meanTraces(data, by) {
    const names = [...new Set(data[by])];
    const traces = [];
    names.forEach((name, k) => {
      const idx = data[by].map((v, j) => (v === name ? j : -1)).filter((j) => j >= 0);
      const colour = COLOURS[k % COLOURS.length];
      const n = idx.map((j) => data.n_anchors[j]);
      const upper = idx.map((j) => data.mean_error[j] + data.expanded_spread[j]);
      const lower = idx.map((j) => Math.max(data.mean_error[j] - data.expanded_spread[j], 0));
      traces.push({ type: "scatter", mode: "lines", x: n.concat(n.slice().reverse()), y: upper.concat(lower.reverse()), fill: "toself",
        fillcolor: colour, opacity: 0.12, line: { width: 0 }, hoverinfo: "skip", showlegend: false });
      const offset = (k - 0.5 * (names.length - 1)) * 0.08;
      traces.push({ type: "scatter", mode: "lines+markers", name: variantText(by, name), line: { color: colour },
        x: n.map((v) => v + offset), y: idx.map((j) => data.mean_error[j]),
        error_y: { type: "data", array: idx.map((j) => data.expanded_uncertainty[j]) },
        customdata: idx.map((j) => [data.expanded_uncertainty[j], data.expanded_spread[j]]),
        hovertemplate: "N = %{x:.0f}: %{y:.3f} ± %{customdata[0]:.3f} m (±k·s %{customdata[1]:.3f} m)<extra>%{fullData.name}</extra>" });
    });
    return traces;
  }
  const meanLayout = (title) => ({ title: { text: title }, margin: { t: 40 },
    xaxis: { title: { text: "number of anchors N [-]" }, dtick: 1 }, yaxis: { title: { text: "mean localization error ‖ε‖ [m]" }, rangemode: "tozero" } });

  D.comparison.forEach((panel, i) => {
    const context = panel.context ? ", " + panel.context : "";
    panel.maps.forEach((map, j) => {
      const text = map.verdict.map((r, a) => r.map((v, b) => {
        const en = map.E_n[a][b];
        return `${VERDICT[v].replace("x", map.x).replace("y", map.y)}; E_n = ${en === null ? "—" : en.toFixed(2)}`;
      }));
      Plotly.newPlot(newPlot(comparisons, `plot-map-${i}-${j}`, "half"), [{
        type: "heatmap", x: map.n_x.map(String), y: map.n_y.map(String), z: map.verdict, text, zmin: -1.5, zmax: 2.5,
        colorscale: verdictScale, showscale: false, xgap: 1, ygap: 1,
        hovertemplate: `N ${map.x} = %{x}, N ${map.y} = %{y}: %{text}<extra></extra>` }], {
        title: { text: `${map.x} (x) vs ${map.y} (y)${context}` }, margin: { t: 40 },
        xaxis: { title: { text: `number of anchors, ${map.x} [-]` }, type: "category" },
        yaxis: { title: { text: `number of anchors, ${map.y} [-]` }, type: "category", scaleanchor: "x" } }, config);
    });
    Plotly.newPlot(newPlot(comparisons, `plot-mean-${i}`, "half"), meanTraces(panel.mean, "arrangement"),
      meanLayout(`mean error by arrangement${context}`), config);
  });
  D.mean_by.forEach((group, i) => group.panels.forEach((panel, j) => {
    Plotly.newPlot(newPlot(comparisons, `plot-meanby-${i}-${j}`, "half"), meanTraces(panel.data, group.by),
      meanLayout(`mean error by ${group.by}: ${panel.context}`), config);
  }));

  // --- CDF maps --------------------------------------------------------------------------------
  const cdfPlots = document.getElementById("cdf-plots");
  D.cdf_maps.forEach((panel, i) => {
    Plotly.newPlot(newPlot(cdfPlots, "plot-cdf-" + i, "half"), [{
      type: "heatmap", x: panel.n_anchors.map(String), y: panel.thresholds.map(label),
      z: panel.F.map((r) => r.map((f) => (f === null ? null : 100 * f))), zmin: 0, zmax: 100, colorscale: "Viridis",
      colorbar: { title: { text: "F [%]" } }, hovertemplate: "N = %{x}, ε_th = %{y} m: F = %{z:.1f} %<extra></extra>" }], {
      title: { text: `${panel.arrangement}, ${panel.label}` }, margin: { t: 40 },
      xaxis: { title: { text: "number of anchors N [-]" }, type: "category" }, yaxis: { title: { text: "ε_th [m]" }, type: "category" } }, config);
  });

  // --- combinations table ----------------------------------------------------------------------
  const shown = D.combinations.shown;
  const table = document.getElementById("combinations-table");
  const head = document.createElement("tr");
  let sortColumn = null, ascending = true;
  for (const c of shown) {
    const th = document.createElement("th");
    th.textContent = c;
    th.dataset.column = c;
    th.addEventListener("click", () => { ascending = sortColumn === c ? !ascending : true; sortColumn = c; fillTable(); });
    head.appendChild(th);
  }
  table.tHead.appendChild(head);
  const filter = document.getElementById("table-filter");
  filter.addEventListener("input", fillTable);
  const cellText = (v) => (v === null ? "" : typeof v === "number" && !Number.isInteger(v) ? v.toPrecision(4) : String(v));

  function fillTable() {
    const words = filter.value.toLowerCase().split(/\s+/).filter(Boolean);
    let list = rows.filter((r) => { const line = shown.map((c) => String(value(r, c))).join(" ").toLowerCase(); return words.every((w) => line.includes(w)); });
    if (sortColumn !== null) {
      const k = col[sortColumn], sign = ascending ? 1 : -1;
      list = list.slice().sort((a, b) => {
        const x = a[k], y = b[k];
        if (x === y) return 0;
        if (x === null) return 1;
        if (y === null) return -1;
        return (typeof x === "number" && typeof y === "number" ? x - y : String(x).localeCompare(String(y))) * sign;
      });
    }
    for (const th of head.children) th.className = th.dataset.column === sortColumn ? (ascending ? "sorted-asc" : "sorted-desc") : "";
    const body = document.createElement("tbody");
    for (const r of list) {
      const tr = document.createElement("tr");
      tr.dataset.combination = String(value(r, "combination"));
      for (const c of shown) {
        const td = document.createElement("td");
        const v = value(r, c);
        td.textContent = cellText(v);
        if (typeof v !== "number") { td.className = "text"; td.title = td.textContent; }  // long warnings: full text on hover
        tr.appendChild(td);
      }
      body.appendChild(tr);
    }
    table.replaceChild(body, table.tBodies[0]);
    document.getElementById("table-count").textContent = `${list.length} of ${rows.length} combinations`;
  }
  fillTable();
  document.body.dataset.ready = "true";
})();
