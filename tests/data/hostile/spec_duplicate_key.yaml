# HOSTILE INPUT (tests/test_hardening.py): a key given twice
# A tiny campaign to check that the planner, the process pool and the results folder work together
# (2 runs: case 1, bi-layer, seeds 0 and 1, short PSO runs, no polish). Not a reproduction of anything.
#   taccs campaign configs/campaigns/smoke.yaml --workers 2 --out results/smoke
format: taccs.campaign/1
name: smoke
units: {length: mm, angle: deg, time: s}   # units of the override values (none of these has a unit)
cases: [../../../configs/case1.yaml]
methods: [bilayer]
methods: [single]
seeds: [0, 1]
overrides:
  pso.layer1.n_particles: 8
  pso.layer1.max_iter: 8
  pso.layer2.max_iter: 8
  pso.layer1.patience: 3
  pso.layer2.patience: 3
  planner.polish: false      # a field of taccs.planning.plan.PlannerSettings
