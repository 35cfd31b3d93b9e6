# The 5 m x 5 m lobby of the paper's hierarchical demonstration (cat on a tall chair).
# The format: docs/simulation.md, "World files".
description: "5 m x 5 m lobby: couch, table, small table, tall chair, shelf"
floor: {min: [0, 0], max: [5, 5]}
furniture:
  - name: couch
    color: [0.25, 0.3, 0.45, 1]
    couch: {min: [0.4, 3.6], max: [2.4, 4.4], back: "+y"}
  - name: table
    model: {path: table/table.urdf, position: [1.3, 1.4]}
  - name: small table
    model: {path: table_square/table_square.urdf, position: [3.9, 0.9]}
  - name: tall chair
    color: [0.55, 0.35, 0.2, 1]
    chair: {position: [3.9, 2.7]}
  - name: shelf
    color: [0.8, 0.65, 0.45, 1]
    shelf: {min: [4.55, 3.6], max: [4.95, 4.8], height: 1.4, open: "-x"}
spots:
  - {name: on the tall chair, on_top_of: tall chair, at: [3.87, 2.7]}
  - {name: under the couch, under: couch, at: [1.6, 3.9]}
  - {name: behind the couch, position: [1.0, 4.7, 0]}
  - {name: on the table, on_top_of: table, at: [1.0, 1.6]}
  - {name: under the table, under: table, at: [1.6, 1.3]}
  - {name: on the small table, on_top_of: small table, at: [3.9, 0.9]}
  - {name: on the shelf, on_top_of: shelf, at: [4.75, 4.2], level: 1}
  - {name: beside the shelf, position: [4.7, 3.3, 0]}
placements:  # target -> spot; index 0 is the paper's setting
  - {cat: on the tall chair, mug: on the table, duck: under the couch}
  - {cat: under the couch, mug: on the shelf, duck: on the small table}
  - {cat: behind the couch, mug: on the small table, duck: under the table}
  - {cat: on the shelf, mug: on the table, duck: beside the shelf}
surfaces:  # where distractors lie, away from the walkways (the base treats every object as an obstacle)
  - {min: [0.7, 1.0], max: [1.9, 1.8], on_top_of: table}
  - {min: [3.7, 0.7], max: [4.1, 1.1], on_top_of: small table}
  - {min: [4.65, 3.7], max: [4.85, 4.7], on_top_of: shelf, level: 2}
  - {min: [0.1, 2.2], max: [0.25, 3.4], z: 0}  # floor along the west wall
  - {min: [4.5, 0.1], max: [4.9, 0.3], z: 0}  # floor in the south-east corner
distractors: 6
start: {position: [2.8, 0.45], height: 1.0, yaw: 90, pitch: 20}
search_region: {min: [0, 0, 0], max: [5, 5, 1.5]}
