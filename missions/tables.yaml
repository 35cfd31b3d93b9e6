# Local 3D search for three objects among two tables and a separating board: the paper's first
# Spot region (9 m^2 x 1.5 m). The cat is on the floor under the wooden table, the mug on the
# white table, the duck under the white table (target_placement 0).
# Run it:  genmos run missions/tables.yaml
name: tables
seed: 0
robot:
  plugin: sim
  params:
    world: tables
    target_placement: 0
    seed: 0
detector:
  plugin: sim
  params: {min_pixels: 30}
targets:
  - {id: cat, size: [0.2, 0.2, 0.15], prior: occupancy}
  - {id: mug, size: [0.1, 0.13, 0.11], prior: occupancy}
  - {id: duck, size: [0.14, 0.13, 0.1], prior: occupancy}
area:
  bounds: {min: [0.5, 0.5, 0.0], max: [3.5, 3.5, 1.5]}
  point_cloud: robot
search:
  mode: local
  octree_size: 32
  resolution: 0.1
  occupancy_fill_height: true
  view_graph: {height_range: [0.3, 1.2], inflation: 0.1}
  planner: {kind: pouct, num_sims: 200, max_depth: 8}
  motion: {speed: 1.0, turn_speed: 49.85}  # 0.87 rad/s, as the sim robot turns
budget: {time_s: 240, steps: 80}
