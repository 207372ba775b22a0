# A 60 x 40 x 10 m warehouse: concrete outer walls, eight rows of 2 x 40 m metal racks 8 m high
# with 2.5 m aisles, a loading dock door in the south wall (docs/sites.md).
outline: [[0, 0], [60, 0], [60, 40], [0, 40]]
height: 10.0
outer_walls:
  material: concrete
  thickness: 0.3
  openings:
    0: [{position: 26.0, width: 8.0, z: [0.0, 5.0]}]
obstacles:
  - {id: rack-1, polygon: [[10, 6.0], [50, 6.0], [50, 8.0], [10, 8.0]], z: [0, 8], material: metal}
  - {id: rack-2, polygon: [[10, 10.5], [50, 10.5], [50, 12.5], [10, 12.5]], z: [0, 8], material: metal}
  - {id: rack-3, polygon: [[10, 15.0], [50, 15.0], [50, 17.0], [10, 17.0]], z: [0, 8], material: metal}
  - {id: rack-4, polygon: [[10, 19.5], [50, 19.5], [50, 21.5], [10, 21.5]], z: [0, 8], material: metal}
  - {id: rack-5, polygon: [[10, 24.0], [50, 24.0], [50, 26.0], [10, 26.0]], z: [0, 8], material: metal}
  - {id: rack-6, polygon: [[10, 28.5], [50, 28.5], [50, 30.5], [10, 30.5]], z: [0, 8], material: metal}
  - {id: rack-7, polygon: [[10, 33.0], [50, 33.0], [50, 35.0], [10, 35.0]], z: [0, 8], material: metal}
  - {id: rack-8, polygon: [[10, 37.5], [50, 37.5], [50, 38.5], [10, 38.5]], z: [0, 8], material: metal}
tag_regions:
  - {heights: [1.0], spacing: 2.0}
anchor_places:
  walls:
    - {walls: outer, heights: [6.0, 9.0], spacing: 5.0}
  ceiling: {spacing: 5.0, drop: 0.2}
keep_out:
  - polygon: [[24, 0], [36, 0], [36, 3], [24, 3]]
    z: [0, 6]
