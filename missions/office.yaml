# Hierarchical search for a toy cat on a generated 100 m^2 office floor: four rooms off a
# corridor, doorways of 0.9-1.2 m, desks with chairs, cabinets and shelves (the world file
# missions/worlds/office.yaml, written by `genmos world generate --area 100 --seed 1`; every
# spot in it is reachable and seen from some viewpoint the robot can reach: `genmos world check`).
# The robot starts in the corridor; the cat is on desk 1 in the south-east room
# (target_placement 0); the mug and the duck are on the floor but not searched for.
# A 2D global search over the floor plan hands over to 3D local searches (0.1 m voxels).
# Run it:  genmos run missions/office.yaml        (report and pictures in reports/office/)
name: office
seed: 0
robot:
  plugin: sim
  params:
    world: ./worlds/office.yaml
    target_placement: 0
    seed: 0
detector:
  plugin: sim
  params: {objects: [cat], min_pixels: 30}
targets:
  - {id: cat, size: [0.2, 0.2, 0.15], prior: support}  # it rests on something
area:
  bounds: {min: [0.0, 0.0, 0.0], max: [10.45, 9.55, 1.5]}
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
budget: {time_s: 600, steps: 200}
