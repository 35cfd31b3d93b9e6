# Local 3D search in a kitchen corner with a countertop, a shelf and a couch: the paper's second
# Spot region (7.5 m^2 x 2.2 m), where Spot found a toy cat under the couch in under a minute.
# The cat is under the couch, the mug at the countertop corner (target_placement 0).
# Run it:  genmos run missions/kitchen.yaml
name: kitchen
seed: 0
robot:
  plugin: sim
  params:
    world: kitchen
    target_placement: 0
    seed: 0
detector:
  plugin: sim
  params: {min_pixels: 30}
targets:
  - {id: cat, size: [0.2, 0.2, 0.15], prior: occupancy}
  - {id: mug, size: [0.1, 0.13, 0.11], prior: occupancy}
area:
  bounds: {min: [0.45, 0.25, 0.0], max: [3.45, 2.75, 2.2]}
  point_cloud: robot
search:
  mode: local
  octree_size: 32
  resolution: 0.1
  occupancy_fill_height: true
  view_graph: {height_range: [0.3, 1.2], inflation: 0.1}
  planner: {kind: pouct, num_sims: 200, max_depth: 8}
  motion: {speed: 1.0, turn_speed: 49.85}  # 0.87 rad/s, as the sim robot turns
budget: {time_s: 180, steps: 60}
