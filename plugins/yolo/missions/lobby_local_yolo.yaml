# Local 3D search for the toy cat in the pybullet lobby with the genmos-yolo detector (the
# shipped lobby model on RGB; depth lifts its boxes to 3D). The region is a 3.2 m x 3.2 m x
# 1.5 m corner of the lobby holding the tall chair (the cat is on it: target_placement 0) and
# part of the shelf; the robot starts at its south edge. Swap the detector block for
# `{plugin: sim, params: {objects: [cat], min_pixels: 30}}` to compare with the simulated one.
# Run it:  genmos run plugins/yolo/missions/lobby_local_yolo.yaml
name: lobby-local-yolo
seed: 0
robot:
  plugin: sim
  params:
    world: lobby
    target_placement: 0
    seed: 0
    start: [3.0, 1.5, 1.0, 90.0, 20.0]
detector:
  plugin: yolo
  params: {objects: [cat]}
targets:
  - {id: cat, size: [0.2, 0.2, 0.15], prior: occupancy}
area:
  bounds: {min: [1.8, 1.2, 0.0], max: [5.0, 4.4, 1.5]}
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
