# Two tables and a separating board (the paper's first Spot region, 9 m^2 x 1.5 m).
# The format: docs/simulation.md, "World files".
description: "two tables and a separating board, search region 3 m x 3 m x 1.5 m"
floor: {min: [0, 0], max: [4, 4]}
furniture:
  - name: white table
    model: {path: table/table.urdf, position: [1.3, 1.3]}
  - name: wooden table
    color: [0.55, 0.35, 0.2, 1]
    table: {min: [2.0, 2.35], max: [3.2, 3.05], height: 0.72}
  - name: board
    color: [0.9, 0.9, 0.85, 1]
    boxes: [{min: [0.9, 2.1, 0], max: [2.1, 2.13, 1.0]}]
spots:
  - {name: under the wooden table, under: wooden table, at: [2.7, 2.7]}
  - {name: on the white table, on_top_of: white table, at: [1.0, 1.5]}
  - {name: under the white table, under: white table, at: [1.6, 1.15]}
  - {name: on the wooden table, on_top_of: wooden table, at: [3.0, 2.55]}
  - {name: behind the board, position: [1.5, 2.35, 0]}
placements:
  - {cat: under the wooden table, mug: on the white table, duck: under the white table}
  - {cat: behind the board, mug: on the wooden table, duck: on the white table}
surfaces:
  - {min: [0.7, 0.9], max: [1.9, 1.7], on_top_of: white table}
  - {min: [2.1, 2.45], max: [3.1, 2.95], on_top_of: wooden table}
  - {min: [0.1, 3.6], max: [0.4, 3.9], z: 0}  # floor in the north-west corner
distractors: 4
start: {position: [3.3, 0.6], height: 1.0, yaw: 135, pitch: 25}
search_region: {min: [0.5, 0.5, 0], max: [3.5, 3.5, 1.5]}
