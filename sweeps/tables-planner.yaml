# POUCT simulations x prior on the tables mission, 10 seeds each (40 missions).
# Run it:  genmos sweep sweeps/tables-planner.yaml --workers 2     (results: sweeps/tables-planner.csv)
mission: ../missions/tables.yaml
grid:
  search.planner.num_sims: [200, 1000]
  targets[0].prior: [uniform, occupancy]
seeds: range(0, 10)
fixed:
  budget.steps: 40
