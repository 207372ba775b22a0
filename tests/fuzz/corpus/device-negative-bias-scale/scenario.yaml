name: everything
domain:
  size:
  - 8.0
  - 6.0
  - 3.0
  origin:
  - 0.0
  - 0.0
  - 0.0
tag_region:
  minimum:
  - 1.0
  - 1.0
  - 0.5
  maximum:
  - 7.0
  - 5.0
  - 2.0
  spacing: 2.5
  layout: cell-centres
anchor_places:
  areas:
  - plane: ceiling
    counts:
    - 3
    - 3
  - plane: x-min
    extent:
      y:
      - 0.0
      - 6.0
      z:
      - 0.5
      - 2.5
  points:
  - - 4.0
    - 0.0
    - 1.0
arrangements:
- strategy: even-fill
  label: fill
  options:
    planes:
    - ceiling
    - x-min
    - point
anchors:
  minimum: 4
  maximum: 4
target:
  error_thresholds:
  - 0.3
  - 0.5
  coverage: 0.8
  cdf_thresholds:
  - 0.2
  - 0.4
  confidence_limits: wilson
  confidence: 0.9
devices:
- file: device.yaml
simulation:
  repeats:
  - 2
  - 3
  fusion:
  - mean-range
  - mean-position
  solvers:
  - levenberg-marquardt
  solver_options:
    levenberg-marquardt:
      multistart: true
      max_iterations: 40
      xtol: 1.0e-10
  bias_mode: per-measurement
  start: centroid
  bounded: true
  chunk_size: 500
energy:
  objective: energy
  anchor_energy: 0.001
  range_energy: 0.0005
  range_time: 0.003
  overhead_time: 0.0
seed: 7
