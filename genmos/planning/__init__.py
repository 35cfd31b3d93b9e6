"""The level-agnostic search POMDP and its planners, shared by the 3D local and the 2D global
searches: actions, state, blackbox model, rollout policy, view tables, joint belief, planners.
A level provides views, cell beliefs and a visibility table (:mod:`genmos.planning.protocols`);
this package imports neither level."""
