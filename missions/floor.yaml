# Hierarchical search for a toy cat on a generated 400 m^2 home floor: fifteen rooms off two
# corridors joined by a spine corridor, doorways of 0.9-1.2 m, couches, tables and chairs,
# cabinets, shelves, counters (the world file missions/worlds/floor.yaml, written by
# `genmos world generate --area 400 --seed 3`; every spot in it is reachable and seen from some
# viewpoint the robot can reach: `genmos world check`). The robot starts at the west end of
# the south corridor; the cat is on the second board of shelf 4 (target_placement 0).
# A 2D global search over the floor plan hands over to 3D local searches (0.1 m voxels); the
# budget is 1,200 s of search time, as `genmos bench floor` gives a 400 m^2 floor.
# Run it:  genmos run missions/floor.yaml        (report and pictures in reports/floor/)
name: floor
seed: 0
robot:
  plugin: sim
  params:
    world: ./worlds/floor.yaml
    target_placement: 0
    seed: 0
detector:
  plugin: sim
  params: {objects: [cat], min_pixels: 30}
targets:
  - {id: cat, size: [0.2, 0.2, 0.15], prior: support}  # it rests on something
area:
  bounds: {min: [0.0, 0.0, 0.0], max: [17.95, 22.3, 1.5]}
  point_cloud: robot
search:
  mode: hierarchical
  view_graph: {height_range: [0.3, 1.2], inflation: 0.1}
  planner: {kind: pouct, num_sims: 200, max_depth: 8}
  motion: {speed: 1.0, turn_speed: 49.85}  # 0.87 rad/s, as the sim robot turns
  hierarchical:
    cell_size: 0.3
    local_octree_size: 32
    local_resolution: 0.1
budget: {time_s: 1200, steps: 400}
