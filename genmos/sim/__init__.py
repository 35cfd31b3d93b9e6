"""The pybullet simulation: scenes (lobby, tables, kitchen), a Spot-like robot and a detector.

Modules: :mod:`~genmos.sim.scenarios` (the scenes as data), :mod:`~genmos.sim.world` (building
and rendering them in pybullet), :mod:`~genmos.sim.navigation` (where the base can walk),
:mod:`~genmos.sim.render` (camera maths), :mod:`~genmos.sim.robot` (the robot driver),
:mod:`~genmos.sim.detector` (the detector), :mod:`~genmos.sim.params` (their parameters),
:mod:`~genmos.sim.plugin` (the plugin hooks). See docs/simulation.md.
"""
