# The lobby mission (missions/lobby.yaml) with the genmos-yolo detector instead of the sim one:
# the shipped lobby model sees RGB, depth lifts its boxes to 3D.
# Hierarchical search for a toy cat in a 5 m x 5 m lobby (couch, table, small table, tall chair,
# shelf, scattered distractors), as in the paper's lobby demonstration: a 2D global search over
# the floor plan that hands over to 3D local searches (0.1 m voxels) where it chooses to stay.
# The cat is on the tall chair (target_placement 0); the mug and the duck are in the room but
# not searched for. The budget is 300 s of search time (planning + updates + observing + moves).
# Run it:  genmos run plugins/yolo/missions/lobby_yolo.yaml
name: lobby-yolo
seed: 0
robot:
  plugin: sim
  params:
    world: lobby
    target_placement: 0
    seed: 0
detector:
  plugin: yolo
  # a 2D hit beyond the depth range (1.5 m) is placed along its rays by the cat's size
  params: {objects: [cat], object_sizes: {cat: [0.2, 0.2, 0.15]}}
targets:
  - {id: cat, size: [0.2, 0.2, 0.15], prior: occupancy}
area:
  bounds: {min: [0.0, 0.0, 0.0], max: [5.0, 5.0, 1.5]}
  point_cloud: robot
search:
  mode: hierarchical
  # the shipped model's cat class on 400 held-out renders (genmos_yolo/models/lobby_yolo.json):
  # alpha and beta derived from them, and a Find needs the belief's confirmation, so one false
  # detection does not end the search
  detector_model: {precision: 0.94, recall: 0.82}
  view_graph: {height_range: [0.3, 1.2], inflation: 0.1}
  planner: {kind: pouct, num_sims: 200, max_depth: 8}
  motion: {speed: 1.0, turn_speed: 49.85}  # 0.87 rad/s, as the sim robot turns
  hierarchical:
    cell_size: 0.3
    local_octree_size: 32
    local_resolution: 0.1
budget: {time_s: 300, steps: 150}
# the start pose's frame before the first plan: the cat is often in sight there, beyond the
# depth range, and its beyond-depth rays tell the search where to go first
look_first: true
