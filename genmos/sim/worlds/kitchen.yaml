# A kitchen corner: countertop, shelf, couch (the paper's second Spot region, 7.5 m^2 x 2.2 m).
# The format: docs/simulation.md, "World files".
description: "kitchen corner: countertop, shelf and couch, search region 3 m x 2.5 m x 2.2 m"
floor: {min: [0, 0], max: [3.5, 3.0]}
furniture:
  - name: countertop
    color: [0.85, 0.85, 0.8, 1]
    boxes: [{min: [0.3, 2.4, 0], max: [2.3, 3.0, 0.9]}]
  - name: shelf
    color: [0.8, 0.65, 0.45, 1]
    shelf: {min: [3.1, 1.2], max: [3.5, 2.4], height: 1.8, boards: 5, open: "-x"}
  - name: couch
    color: [0.25, 0.3, 0.45, 1]
    couch: {min: [0.3, 0.0], max: [2.1, 0.85], back: "-y"}
spots:
  - {name: under the couch, under: couch, at: [1.2, 0.5]}
  - {name: on the countertop corner, on_top_of: countertop, at: [2.15, 2.55]}
  - {name: on the shelf, on_top_of: shelf, at: [3.3, 1.8], level: 2}
  - {name: on the couch, on_top_of: couch, at: [0.8, 0.55]}
placements:
  - {cat: under the couch, mug: on the countertop corner, duck: on the shelf}
  - {cat: on the shelf, mug: on the couch, duck: on the countertop corner}
surfaces:
  - {min: [0.4, 2.5], max: [1.9, 2.9], on_top_of: countertop}
  - {min: [3.1, 0.1], max: [3.4, 0.4], z: 0}  # floor in the south-east corner
distractors: 4
start: {position: [2.5, 1.6], height: 0.9, yaw: 180, pitch: 25}
search_region: {min: [0.45, 0.25, 0], max: [3.45, 2.75, 2.2]}
