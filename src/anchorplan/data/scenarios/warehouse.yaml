name: warehouse
description: >-
  A 60 x 40 x 10 m warehouse (the bundled warehouse site): concrete outer walls, eight rows of
  2 x 40 m metal racks 8 m high with 2.5 m aisles, a loading-dock door. Anchors on the outer
  walls at 6 m and 9 m and on the ceiling grid; the placement search against an even fill of
  the same places. Ranges behind a rack come out long (UTIL: +0.38 m, σ 0.35 m behind metal), and a tag
  in an aisle sees few anchors in line of sight: with 8–10 anchors no arrangement reaches
  F(1 m) = 0.9 (about four anchors per aisle would be needed).
site: {file: ../sites/warehouse.yaml}
arrangements:
  - {strategy: even-fill, label: even-fill}
  - strategy: optimized
    label: optimized
    options: {finalists: 2, restarts: 0}
anchors: {minimum: 8, maximum: 10}
target:
  error_thresholds: [1.0]
  coverage: 0.9
devices:
  - name: dw1000-warehouse
    description: The decawave-trek1000 preset with a range limit of 40 m.
    accuracy: 0.10
    sigma_bin_edges: [0.0, 5.0, 10.0, 15.0, 20.0, 25.0]
    sigma: [0.020, 0.030, 0.040, 0.050, 0.060]
    max_range: 40.0
    source: decawave-trek1000 preset (see its source); max_range illustrative for a DW1000 line-of-sight link.
simulation:
  repeats: [20]
  bounded: true
seed: 20261215
