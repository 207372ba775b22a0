name: paper-case-study
description: The paper's Section V, made small.
domain:
  size:
  - 15.0
  - 15.0
  - 3.0
tag_region:
  counts:
  - 3
  - 2
  - 2
  layout: cell-centres
arrangements:
- strategy: configuration-1
  options:
    heights:
    - - 0.75
    - 2.25
- strategy: configuration-2
  options:
    centre_heights:
    - 2.25
    - 0.75
    - 2.25
    - 0.75
    corner_heights:
    - 0.0
    - 3.0
anchors:
  minimum: 4
  maximum: 5
target:
  error_thresholds:
  - 0.6
  coverage: 0.9
  cdf_thresholds:
  - 0.1
  - 0.3
  - 0.6
  - 1.0
  confidence_limits: greenwood
devices:
- bespoon
simulation:
  repeats:
  - 2
  fusion:
  - mean-position
  solvers:
  - nelder-mead
  bias_mode: per-pair
  start: linear
  bounded: false
seed: 20230915
