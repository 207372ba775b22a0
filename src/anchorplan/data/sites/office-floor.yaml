# The office floor of examples/make_office_floor.py: 40 x 25 x 3 m, concrete outer and corridor
# walls, plasterboard partitions, a door per room (docs/sites.md).
plan:
  file: office-floor.dxf
  layers:
    OUTLINE: {kind: outline}
    WALLS-CONCRETE: {kind: wall, material: concrete, thickness: 0.2}
    WALLS-PARTITION: {kind: wall, material: plasterboard, thickness: 0.1}
    DOORS: {kind: door}
height: 3.0
outer_walls: {material: concrete, thickness: 0.3}
tag_regions:
  - {heights: [1.0], spacing: 1.0}
anchor_places:
  walls:
    - {walls: all, heights: [2.5], spacing: 2.0}
