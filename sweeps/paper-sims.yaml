# Table I's occupancy-32 setting: POUCT simulations per step and octree size, 20 seeds each,
# and the two baselines as explicit points. Run it:  genmos sweep sweeps/paper-sims.yaml --workers 2
bench: paper
grid:
  num_sims: [200, 1000, 2000]
  octree_size: [16, 32]
points:
  - {planner: random}
  - {planner: greedy}
seeds: range(0, 20)
