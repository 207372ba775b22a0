name: office-floor
description: >-
  A 40 x 25 x 3 m office floor (the bundled drawing office-floor.dxf): a 3 m corridor along x
  between 0.2 m concrete walls, five rooms south of it and four north split by plasterboard
  partitions, concrete outer walls, one door per room. A DW1000-class device whose direct path
  is lost beyond 30 m or 25 dB of wall attenuation (a 0.2 m concrete wall takes about 29 dB,
  a partition about 5 dB). Two arrangements: anchors only in the corridor (even-fill over the
  explicit corridor places) and the placement search over every wall face.
site:
  plan:
    file: ../sites/office-floor.dxf
    layers:
      OUTLINE: {kind: outline}
      WALLS-CONCRETE: {kind: wall, material: concrete, thickness: 0.2}
      WALLS-PARTITION: {kind: wall, material: plasterboard, thickness: 0.1}
      DOORS: {kind: door}
  height: 3.0
  outer_walls: {material: concrete, thickness: 0.3}
  tag_regions:
    - {heights: [1.0], spacing: 2.0}
  anchor_places:
    walls:
      - {walls: all, heights: [2.5], spacing: 3.0}
    # the corridor places, on the corridor walls' faces (y = 11.1 and 13.9 m), staggered
    points:
      [[1.5, 11.15, 2.5],
      [3.4, 13.85, 2.5],
      [5.3, 11.15, 2.5],
      [7.2, 13.85, 2.5],
      [9.1, 11.15, 2.5],
      [11.0, 13.85, 2.5],
      [12.9, 11.15, 2.5],
      [14.8, 13.85, 2.5],
      [16.7, 11.15, 2.5],
      [18.6, 13.85, 2.5],
      [20.5, 11.15, 2.5],
      [22.4, 13.85, 2.5],
      [24.3, 11.15, 2.5],
      [26.2, 13.85, 2.5],
      [28.1, 11.15, 2.5],
      [30.0, 13.85, 2.5],
      [31.9, 11.15, 2.5],
      [33.8, 13.85, 2.5],
      [35.7, 11.15, 2.5],
      [37.6, 13.85, 2.5]]
arrangements:
  - strategy: even-fill
    label: corridor-only
    options: {planes: [point]}
  - strategy: optimized
    label: optimized
    options: {finalists: 2, restarts: 0}
anchors: {minimum: 16, maximum: 18}
target:
  error_thresholds: [0.5]
  coverage: 0.9
devices:
  - name: dw1000-indoor
    description: The decawave-trek1000 preset with a range limit of 30 m and a link margin of 25 dB.
    accuracy: 0.10
    sigma_bin_edges: [0.0, 5.0, 10.0, 15.0, 20.0, 25.0]
    sigma: [0.020, 0.030, 0.040, 0.050, 0.060]
    max_range: 30.0
    link_margin: 25.0
    source: decawave-trek1000 preset (see its source); max_range and link_margin illustrative for DW1000 indoor links.
simulation:
  repeats: [20]
  bounded: true
seed: 20261215
