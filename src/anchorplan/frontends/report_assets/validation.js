// Draws the validation report's plots from the JSON block #report-data.
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("report-data").textContent);
  const S = D.summary, T = D.tables;
  const config = { displaylogo: false, responsive: true };
  const COLOURS = { measured: "#d62728", simulated: "#1f77b4" };

  // mean error ± U of every item, measured beside simulated
  const items = S.verdicts || [];
  const names = items.map((v) => `${v.kind} ${v.name}`);
  const traces = ["measured", "simulated"].filter((side) => items.some((v) => v[side] !== null)).map((side) => ({
    type: "scatter", mode: "markers", name: side, x: names, y: items.map((v) => v[side]),
    marker: { color: COLOURS[side], size: 8 }, error_y: { type: "data", array: items.map((v) => v[side + "_uncertainty"]) },
    hovertemplate: "%{x}: %{y:.3f} ± %{error_y.array:.3f} m<extra>" + side + "</extra>" }));
  Plotly.newPlot("plot-verdicts", traces, { margin: { t: 20 }, yaxis: { title: { text: "mean error (paths: cross-track offset) [m]" } } }, config);

  // 3-D view: anchors, true positions, estimates coloured by their error
  const anchors = Object.entries(S.anchors || {});
  const anchorTrace = { type: "scatter3d", mode: "markers+text", name: "anchors", text: anchors.map((a) => a[0]),
    x: anchors.map((a) => a[1][0]), y: anchors.map((a) => a[1][1]), z: anchors.map((a) => a[1][2]),
    marker: { size: 6, color: "#d62728", symbol: "diamond" }, hovertemplate: "%{text}: (%{x:.2f}, %{y:.2f}, %{z:.2f}) m<extra></extra>" };
  let sources = [], estimates = () => null, truth = null;
  if (T.static_localizations) {
    const L = T.static_localizations;
    sources = [...new Set(L.source)];
    estimates = (source) => { const idx = L.source.map((s, j) => (s === source ? j : -1)).filter((j) => j >= 0);
      return { x: idx.map((j) => L.x[j]), y: idx.map((j) => L.y[j]), z: idx.map((j) => L.z[j]), e: idx.map((j) => L.error[j]), label: idx.map((j) => L.point[j]) }; };
    const P = T.static_points;
    truth = { type: "scatter3d", mode: "markers+text", name: "tag points", text: P.point, x: P.x, y: P.y, z: P.z,
      marker: { size: 4, color: "black", symbol: "cross" }, hovertemplate: "%{text}<extra></extra>" };
  } else if (T.epochs) {
    const E = T.epochs;
    sources = Object.keys(E).filter((c) => c.endsWith("_error")).map((c) => c.slice(0, -6));
    estimates = (source) => ({ x: E[source + "_x"], y: E[source + "_y"], z: E[source + "_z"], e: E[source + "_error"], label: E.time.map((t) => `t = ${t} s`) });
    truth = { type: "scatter3d", mode: "lines", name: "trajectory", x: E.true_x, y: E.true_y, z: E.true_z, line: { color: "black", width: 3 }, hoverinfo: "skip" };
  }
  const select = document.createElement("select");
  select.id = "select-source";
  for (const s of sources) { const o = document.createElement("option"); o.value = s; o.textContent = s; select.appendChild(o); }
  const wrap = document.createElement("label");
  wrap.textContent = "localizations ";
  wrap.appendChild(select);
  document.getElementById("selectors").appendChild(wrap);
  function drawRoom() {
    const est = estimates(select.value);
    const data = [anchorTrace].concat(truth ? [truth] : []);
    if (est) data.push({ type: "scatter3d", mode: "markers", name: select.value + " estimates", x: est.x, y: est.y, z: est.z,
      customdata: est.label, marker: { size: 2, color: est.e, colorscale: "Viridis", cmin: 0, colorbar: { title: { text: "error [m]" } } },
      hovertemplate: "%{customdata}: error %{marker.color:.3f} m<extra></extra>" });
    Plotly.react("plot-3d", data, { margin: { l: 0, r: 0, t: 10, b: 0 }, legend: { x: 0, y: 1 }, uirevision: "room",
      scene: { aspectmode: "data", xaxis: { title: { text: "x [m]" } }, yaxis: { title: { text: "y [m]" } }, zaxis: { title: { text: "z [m]" } } } }, config);
  }
  select.addEventListener("change", drawRoom);
  drawRoom();

  // dynamic: the error against time
  if (T.epochs) {
    const E = T.epochs;
    const div = document.createElement("div");
    div.id = "plot-time";
    div.className = "plot";
    document.getElementById("time-plots").appendChild(div);
    Plotly.newPlot(div, sources.map((s) => ({ type: "scattergl", mode: "lines", name: s, x: E.time, y: E[s + "_error"], line: { color: COLOURS[s] } })),
      { title: { text: "localization error against time" }, margin: { t: 40 },
        xaxis: { title: { text: "time [s]" } }, yaxis: { title: { text: "error [m]" }, rangemode: "tozero" } }, config);
  }
  document.body.dataset.ready = "true";
})();
