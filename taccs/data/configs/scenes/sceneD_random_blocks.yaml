# Scene D (taccs reference scenes): case 1 with three more boxes, X0-X2, drawn at random by
# `python scripts/smoke_random_scenes.py --base configs/case1.yaml --scenes 8 --seed 123 --keep DIR` (its
# scene 4, random123_4), not designed by hand.
# WHAT IT TESTS: an obstacle nobody placed decides the optimum, and the constrained refinements' budget does
# too: with the paper methods' former smaller budget (6 refinements with the clearance per search, 3 per
# blocked kinematic optimum) single ended at F 10.4882 (+4.3 %) on seeds 0, 2 and 3 of 4, with the default
# method's budget at 10.0540 on all four (session 12).
# HOW ITS DIFFICULTY WAS SHOWN: see the DIFFICULTY block at the end of this file.
# All numbers in mm and deg, converted to SI by taccs.load_case. Everything else is case 1's (configs/case1.yaml).
name: sceneD_random_blocks
description: >
  Case 1 plus three boxes drawn at random (X0-X2): the clearance is active at the optimum.
units: {length: mm, angle: deg, time: s}
robot: urdf/taccs.urdf   # beside this file, else the shipped URDF (taccs/data/urdf)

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
  - name: X0   # random box (smoke_random_scenes seed 123, scene 4)
    kind: box
    vertices:
      - [1405.5, -1686.4, 641]
      - [1883.3, -1686.4, 641]
      - [1883.3, -1226.7, 641]
      - [1405.5, -1226.7, 641]
      - [1405.5, -1686.4, 882.7]
      - [1883.3, -1686.4, 882.7]
      - [1883.3, -1226.7, 882.7]
      - [1405.5, -1226.7, 882.7]
  - name: X1   # random box (smoke_random_scenes seed 123, scene 4)
    kind: box
    vertices:
      - [1231.1, -1707.2, 1076.8]
      - [1759.7, -1707.2, 1076.8]
      - [1759.7, -1273.7, 1076.8]
      - [1231.1, -1273.7, 1076.8]
      - [1231.1, -1707.2, 1771.3]
      - [1759.7, -1707.2, 1771.3]
      - [1759.7, -1273.7, 1771.3]
      - [1231.1, -1273.7, 1771.3]
  - name: X2   # random box (smoke_random_scenes seed 123, scene 4)
    kind: box
    vertices:
      - [2224.7, -1024.6, 1979.8]
      - [2704.4, -1024.6, 1979.8]
      - [2704.4, -378.9, 1979.8]
      - [2224.7, -378.9, 1979.8]
      - [2224.7, -1024.6, 2502.1]
      - [2704.4, -1024.6, 2502.1]
      - [2704.4, -378.9, 2502.1]
      - [2224.7, -378.9, 2502.1]

# docs/decisions.md, The capsule (not in the paper): the hull is a cylinder about the x axis; case 1's obstacles start
# at z = 550 on top of it. R1 and R2 are mounted on it and are not checked against it.
capsule:
  p1: [-3000, 0, 0]
  p2: [6000, 0, 0]
  radius: 550

# Table A1 "Target point 1". Orientation (docs/decisions.md, Target orientation): the paper's "same as the initial state" would
# put the last link inside O5, so the tool axis points into the target surface: R = Rx(180 deg), tool along -z.
# rpy = [roll, pitch, yaw] means R = Rz(yaw) Ry(pitch) Rx(roll), the convention of Eq. 2.
target:
  position: [3000, 0, 950]
  rotation: {rpy: [180, 0, 0]}

# Home pose: all 12 joints at 0 (arm 1 J1-J6, then arm 2 J1-J6); the robot stands straight up along +z.
start:
  q: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]

limits:
  joint_lower: -180   # joint range D, not in the paper (docs/decisions.md, Joint ranges and limits)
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

# Not in the paper (docs/decisions.md, Thresholds): DI_thred, the envelope error epsilon, and the robot slice spacing, mm.
distance:
  clearance_threshold: 50
  epsilon: 5
  slice_spacing: 50

# Eqs. 8, 12, 13 as Table 4 computed them (docs/decisions.md, Energy term): energy = joint path length (rad),
# w1 = w2 = 0.5 (time, energy), w' = 1.
objective:
  energy: path
  w1: 0.5
  w2: 0.5
  w_prime: 1.0

# Section 5's best settings. phi: v_max of a variable = phi x its range. Stop when the best objective changed
# by less than tol over patience successive iterations (tol in the objective's units), or after max_iter.
# c1, c2 and max_iter are not in the paper (docs/decisions.md, PSO defaults).
pso:
  layer1: {w: 0.8, phi: 0.15, n_particles: 15, c1: 2.0, c2: 2.0, tol: 0.001, patience: 15, max_iter: 500}
  layer2: {w: 1.2, phi: 0.15, n_particles: 10, c1: 2.0, c2: 2.0, tol: 0.001, patience: 15, max_iter: 500}
  single: {w: 0.8, phi: 0.10, n_particles: 10, c1: 2.0, c2: 2.0, tol: 0.001, patience: 15, max_iter: 500}

# DIFFICULTY (measured on this file; rerun the commands to check):
# - The F optimum of case 1 (docs/results/best_known.json, case1, F = 9.661920) is infeasible here:
#   `python scripts/scene_difficulty.py configs/scenes/sceneD_random_blocks.yaml --poses 0 --check-q
#   docs/results/best_known.json:case1` prints clearance -48.07 mm (R15 inside X2).
# - The scene has solutions and clearance decides its optimum: scripts/best_known.py reaches F = 10.054009
#   (+4.1 % over case 1) on its own routes, and 10.053970 from the default method's plan (R22-O6 active at
#   50.01 mm); docs/results/best_known.md, run 10.
# - Random free straight motions: 100 of 33,344 random pose x IK-branch candidates (0.30 %; case 1: 1.46 %),
#   `python scripts/scene_difficulty.py configs/scenes/sceneD_random_blocks.yaml --poses 1000 --seed 0`
#   (docs/results/scenes/difficulty_sceneD_random_blocks.json).
