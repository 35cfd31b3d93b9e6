"""Missions: a YAML file naming a robot, a detector and targets, run as a py_trees behaviour tree.

- :mod:`genmos.mission.schema`: the file format (the agent sections and the error messages are
  :mod:`genmos.spec`'s).
- :mod:`genmos.mission.build`: plugin and file checks, the mission's agent (through
  :mod:`genmos.factory`, local or remote).
- :mod:`genmos.mission.behaviours`: the behaviours and the tree.
- :mod:`genmos.mission.runner`: ticking the tree to the end; :mod:`genmos.mission.report`: the report.
- :mod:`genmos.mission.steplog`: each step as it ends, to observers (``steps.jsonl``);
  :mod:`genmos.mission.recording`: the rerun recording (``search.rrd``);
  :mod:`genmos.mission.pictures`: the report's pictures; :mod:`genmos.mission.agentview`: what
  they read from an agent; :mod:`genmos.mission.show`: ``genmos show``.
"""
