"""genmos: generalized 3D multi-object search for robots with a movable camera.

The package is laid out by architecture:

- ``genmos.local3d``: the octree belief, occupancy octree, frustum observations and the 3D
  multi-object-search POMDP with its planners.
- ``genmos.global2d``: the 2D search over a large area whose *stay* action hands over to 3D.
- ``genmos.plugins``: hook specifications and discovery of robot drivers, detectors and priors.
"""

__version__ = "0.1.0"
