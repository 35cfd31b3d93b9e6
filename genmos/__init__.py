"""genmos: generalized 3D multi-object search for robots with a movable camera.

The package is laid out by architecture:

- ``genmos.local3d``: the octree belief, occupancy octree, frustum observations and the 3D
  multi-object-search POMDP with its planners.
- ``genmos.global2d``: the 2D search over a large area whose *stay* action hands over to 3D.
- ``genmos.plugins``: hook specifications and discovery of robot drivers, detectors and priors.
"""

import os as _os

# The compiled line-of-sight kernels run on numba's OpenMP pool. By default its idle threads spin
# on their core, and beside another busy process (a robot's ROS stack) every short kernel call
# then waits for a thread that has no core: let idle threads sleep unless the user chose.
# libgomp reads this once, when it is loaded, which happens after genmos is imported.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
