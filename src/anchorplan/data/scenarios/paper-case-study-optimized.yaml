# The paper's room (Section V, Table III) with the placement search beside its two fixed
# configurations: where should the anchors go? Candidate places: the four walls on a 1-m grid at
# four heights (0, 1, 2, 3 m: floor and ceiling edges included, as configuration 2's corners are)
# and the ceiling on a 1.5-m grid. `optimized` searches them for every N, device and
# repeats with an analytic screen (Fisher information of the ranges under the device model),
# then confirms its best screened placements by Monte-Carlo with the same ranges as the rest of
# the design. Results: docs/placement.md.
name: paper-case-study-optimized
description: >-
  The paper's 15 x 15 x 3 m room and 216 tag points: configurations 1 and 2 against the
  placement search over the walls (1-m grid, 4 heights) and the ceiling, N = 4..12, DecaWave,
  BeSpoon, Ubisense, 100 repeats, Levenberg-Marquardt; thresholds 0.3 and 0.6 m.
domain:
  size: [15.0, 15.0, 3.0]
tag_region:
  counts: [6, 6, 6]
  layout: cell-centres
anchor_places:
  areas:
    # walls: x (or y) 0, 1, ..., 15 m along the wall; heights 0, 1, 2, 3 m
    - {plane: y-min, counts: [16, 4]}
    - {plane: x-max, counts: [16, 4]}
    - {plane: y-max, counts: [16, 4]}
    - {plane: x-min, counts: [16, 4]}
    # ceiling: 0.75, 2.25, ..., 14.25 m in x and y (a 1.5-m grid, 0.75 m from the walls)
    - {plane: ceiling, extent: {x: [0.75, 14.25], y: [0.75, 14.25]}, counts: [10, 10]}
arrangements:
  - strategy: configuration-1
    options:
      heights: [0.75, 2.25]
  - strategy: configuration-2
    options:
      centre_heights: [2.25, 0.75, 2.25, 0.75]
      corner_heights: [0.0, 3.0]
  - strategy: optimized
    options:
      objective: mean-error   # predicted mean error over the tag points
      finalists: 5            # best screened placements per N confirmed by Monte-Carlo
      restarts: 4
anchors:
  minimum: 4
  maximum: 12
target:
  error_thresholds: [0.3, 0.6]
  coverage: 0.9
  cdf_thresholds: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
devices: [decawave-trek1000, bespoon, ubisense]
simulation:
  repeats: [100]
  fusion: [mean-position]
  solvers: [levenberg-marquardt]
  bias_mode: per-pair
  start: linear
seed: 20230915
