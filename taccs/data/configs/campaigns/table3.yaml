# Table 3 of Xu et al. 2024 (Section 5): the single and the bi-layer planner, 30 runs each, on both cases.
# The paper reports the mean / population std / c_v of the convergence (wall) time over the 30 runs.
#   taccs campaign configs/campaigns/table3.yaml --workers 2 --out results/table3 [--best-known FILE]
# Case files are relative to this file; every setting not overridden here is the case file's (Section 5's PSO
# settings, docs/decisions.md defaults).
format: taccs.campaign/1
name: table3
description: >
  Table 3: convergence time of Algorithm A1 (single) and A2 (bi-layer), 30 seeds, cases 1 and 2.
units: {length: mm, angle: deg, time: s}   # units of override values (none here)
cases: [../case1.yaml, ../case2.yaml]
methods: [single, bilayer]
seeds: {start: 0, count: 30}
