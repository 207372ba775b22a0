name: small-office
description: Open-plan office (the bundled example, made small).
domain:
  size:
  - 10.0
  - 8.0
  - 3.0
tag_region:
  minimum:
  - 0.5
  - 0.5
  - 0.5
  maximum:
  - 9.5
  - 7.5
  - 2.0
  counts:
  - 3
  - 2
  - 2
  layout: inclusive
anchor_places:
  areas:
  - plane: y-min
    extent:
      z:
      - 1.0
      - 2.8
    spacing: 2.0
  - plane: x-max
    extent:
      z:
      - 1.0
      - 2.8
    spacing: 2.0
  - plane: y-max
    extent:
      z:
      - 1.0
      - 2.8
    spacing: 2.0
  - plane: x-min
    extent:
      z:
      - 1.0
      - 2.8
    spacing: 2.0
arrangements:
- strategy: even-fill
- strategy: explicit
  label: corners-first
  options:
    layouts:
      4:
      - - 0
        - 0
      - - 10
        - 0
        - 1.0
      - - 10
        - 8
        - 2.8
      - - 0
        - 8
        - 1.0
      5:
      - - 0
        - 0
        - 2.8
      - - 10
        - 0
        - 1.0
      - - 10
        - 8
        - 2.8
      - - 0
        - 8
        - 1.0
      - - 5
        - 0
        - 2.0
anchors:
  minimum: 4
  maximum: 5
target:
  error_thresholds:
  - 0.3
  coverage: 0.9
devices:
- decawave-trek1000
- ubisense
simulation:
  repeats:
  - 3
  fusion:
  - mean-position
  solvers:
  - levenberg-marquardt
seed: 20240614
