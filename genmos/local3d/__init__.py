"""3D local search: octree belief, occupancy, occlusion-aware frustum observations, POMDP, planners."""
