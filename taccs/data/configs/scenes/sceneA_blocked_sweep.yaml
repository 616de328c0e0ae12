# Scene A (taccs reference scenes, scripts/best_known.py and scripts/scene_difficulty.py): case 1 with one more
# obstacle, S1, a truss block standing where case 1's unconstrained optimum passes.
# WHAT IT TESTS: clearance is ACTIVE at the optimum (the planners must follow the constraint boundary).
# HOW ITS DIFFICULTY WAS SHOWN: see the DIFFICULTY block at the end of this file.
# All numbers in mm and deg, converted to SI by taccs.load_case. Everything else is case 1's (configs/case1.yaml).
name: sceneA_blocked_sweep
description: >
  Case 1 plus a truss block (S1) hanging across the swept volume of case 1's optimal motion:
  clearance is active at the optimum.
units: {length: mm, angle: deg, time: s}
robot: urdf/taccs.urdf   # relative to the repository root

# Table A1, all in frame 1. Boxes: 8 vertices in the table's order (1-4 bottom loop, 5-8 top loop);
# their faces follow from that order. Cylinders: centres of the end discs and radius; n_edges is the
# table's N_e, for reference (the envelope's edge count follows from epsilon, Section 3).
obstacles:
  - name: O1   # polygonal obstacle 1 (cases 1, 2)
    kind: box
    vertices:
      - [850, 450, 500]
      - [1150, 450, 500]
      - [1150, 750, 500]
      - [850, 750, 500]
      - [850, 450, 1300]
      - [1150, 450, 1300]
      - [1150, 750, 1300]
      - [850, 750, 1300]
  - name: O2   # polygonal obstacle 2 (cases 1, 2)
    kind: box
    vertices:
      - [1840, -660, 500]
      - [2160, -660, 500]
      - [2160, -340, 500]
      - [1840, -340, 500]
      - [1840, -660, 1500]
      - [2160, -660, 1500]
      - [2160, -340, 1500]
      - [1840, -340, 1500]
  - name: O3   # cylindrical obstacle 3 (cases 1, 2)
    kind: cylinder
    p1: [800, -500, 550]
    p2: [800, -500, 1300]
    radius: 200
    n_edges: 12
  - name: O4   # cylindrical obstacle 4 (cases 1, 2)
    kind: cylinder
    p1: [1800, 500, 550]
    p2: [1800, 500, 1500]
    radius: 200
    n_edges: 12
  - name: O5   # polygonal obstacle 5 (case 1): the target structure; the target point is 100 mm above its top
    kind: box
    vertices:
      - [2850, -150, 700]
      - [3150, -150, 700]
      - [3150, 150, 700]
      - [2850, 150, 700]
      - [2850, -150, 850]
      - [3150, -150, 850]
      - [3150, 150, 850]
      - [2850, 150, 850]
  - name: O6   # polygonal obstacle 6 (case 1)
    kind: box
    vertices:
      - [3580, -120, 700]
      - [3820, -120, 700]
      - [3820, 120, 700]
      - [3580, 120, 700]
      - [3580, -120, 1100]
      - [3820, -120, 1100]
      - [3820, 120, 1100]
      - [3580, 120, 1100]
  - name: O7   # cylindrical obstacle 7 (case 1)
    kind: cylinder
    p1: [3000, -550, 550]
    p2: [3000, -550, 1000]
    radius: 150
    n_edges: 12
  - name: O8   # cylindrical obstacle 8 (case 1)
    kind: cylinder
    p1: [3000, 550, 550]
    p2: [3000, 550, 1000]
    radius: 150
    n_edges: 12

  - name: S1   # scene A: a truss block across case 1's optimal sweep (arm-2 elbow at mid-motion of arm 1)
    kind: box
    vertices:
      - [1550, 200, 3850]
      - [1950, 200, 3850]
      - [1950, 900, 3850]
      - [1550, 900, 3850]
      - [1550, 200, 4250]
      - [1950, 200, 4250]
      - [1950, 900, 4250]
      - [1550, 900, 4250]

# Not in the paper (docs/decisions.md): the hull is a cylinder about the x axis; case 1's obstacles start
# at z = 550 on top of it. R1 and R2 are mounted on it and are not checked against it.
capsule:
  p1: [-3000, 0, 0]
  p2: [6000, 0, 0]
  radius: 550

# Table A1 "Target point 1". Orientation (docs/decisions.md): the paper's "same as the initial state" would
# put the last link inside O5, so the tool axis points into the target surface: R = Rx(180 deg), tool along -z.
# rpy = [roll, pitch, yaw] means R = Rz(yaw) Ry(pitch) Rx(roll), the convention of Eq. 2.
target:
  position: [3000, 0, 950]
  rotation: {rpy: [180, 0, 0]}

# Home pose: all 12 joints at 0 (arm 1 J1-J6, then arm 2 J1-J6); the robot stands straight up along +z.
start:
  q: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]

limits:
  joint_lower: -180   # joint range D, not in the paper (docs/decisions.md)
  joint_upper: 180
  v_max: 120          # deg/s, every joint (Table 4)
  a_max: 200          # deg/s^2, every joint (Table 4)
  T_max: 20           # s, T_A1 + T_A2 <= T_max (Table 4)

# Table 4: bounds of the layer-1 variables (pose of frame 2 in frame 1, Eq. 2); dx, dy, dz in mm, angles in deg.
bounds:
  dx: [1500, 3000]
  dy: [-1000, 1000]
  dz: [820, 2200]
  alpha: [-180, 180]
  beta: [-90, 90]
  gamma: [-180, 180]

# Not in the paper (docs/decisions.md): DI_thred, the envelope error epsilon, and the robot slice spacing, mm.
distance:
  clearance_threshold: 50
  epsilon: 5
  slice_spacing: 50

# Eqs. 8, 12, 13 as Table 4 computed them (docs/decisions.md): energy = joint path length (rad),
# w1 = w2 = 0.5 (time, energy), w' = 1.
objective:
  energy: path
  w1: 0.5
  w2: 0.5
  w_prime: 1.0

# Section 5's best settings. phi: v_max of a variable = phi x its range. Stop when the best objective changed
# by less than tol over patience successive iterations (tol in the objective's units), or after max_iter.
# c1, c2 and max_iter are not in the paper (docs/decisions.md).
pso:
  layer1: {w: 0.8, phi: 0.15, n_particles: 15, c1: 2.0, c2: 2.0, tol: 0.001, patience: 15, max_iter: 500}
  layer2: {w: 1.2, phi: 0.15, n_particles: 10, c1: 2.0, c2: 2.0, tol: 0.001, patience: 15, max_iter: 500}
  single: {w: 0.8, phi: 0.10, n_particles: 10, c1: 2.0, c2: 2.0, tol: 0.001, patience: 15, max_iter: 500}

# DIFFICULTY (measured on this file; rerun the commands to check):
# - The F optimum of case 1 (docs/results/best_known.json, case1, F = 9.661920; a family of equal-F
#   targets) is infeasible here: `python scripts/scene_difficulty.py configs/scenes/sceneA_blocked_sweep.yaml
#   --poses 0 --check-q docs/results/best_known.json:case1` prints clearance -187.99 mm (R15 inside S1)
#   for the committed case-1 target; an earlier member of the family gave -143.8 mm.
# - The scene still has solutions, and clearance decides its optimum: scripts/best_known.py finds
#   F = 9.705609 (+0.45 % over case 1) with S1 ACTIVE (R16-S1 at 50.02 mm, arm 1 at s = 0.50) and O6 at
#   50.3 mm; the nearby local optima 9.705951 and 9.706289 show how rugged the boundary is (1 of 15 local
#   solves reached the best in its run).
# - Random free straight motions: 252 of 33,344 random pose x IK-branch candidates (0.76 %; case 1: 1.46 %),
#   `python scripts/scene_difficulty.py configs/scenes/sceneA_blocked_sweep.yaml --poses 1000 --seed 0`
#   (docs/results/scenes/difficulty_sceneA_blocked_sweep.json).
