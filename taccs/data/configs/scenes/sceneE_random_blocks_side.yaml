# Scene E (taccs reference scenes): case 2 with three more boxes, X0-X2, drawn at random by
# `python scripts/smoke_random_scenes.py --base configs/case2.yaml --scenes 6 --seed 2027 --keep DIR` (its
# scene 3, random2027_3), not designed by hand.
# WHAT IT TESTS: a basin that few starts reach. At the best known (F 10.4313) the motion's clearance is not
# active (62.8 mm), but the screens' starts mostly refine to other optima: about half the rounds of the
# search miss it, and the next basin is 2.0 % above it (10.6440, where the independent search ended).
# Session 12, 10 seeds: the default reached the best known on 6, single on 7; on the others their first two
# rounds agreed on 10.6440 (docs/results/README.md).
# HOW ITS DIFFICULTY WAS SHOWN: see the DIFFICULTY block at the end of this file.
# All numbers in mm and deg, converted to SI by taccs.load_case. Everything else is case 2's (configs/case2.yaml).
name: sceneE_random_blocks_side
description: >
  Case 2 plus three boxes drawn at random (X0-X2): the optimum lies in a basin that few starts reach.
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
  - name: O9   # polygonal obstacle 9 (case 2): the target structure, on the capsule side tilted 45 deg
    kind: box
    vertices:
      - [2850, 388.91, 601.04]
      - [3150, 388.91, 601.04]
      - [3150, 601.04, 388.91]
      - [2850, 601.04, 388.91]
      - [2850, 494.97, 707.11]
      - [3150, 494.97, 707.11]
      - [3150, 707.11, 494.97]
      - [2850, 707.11, 494.97]
  - name: O10  # polygonal obstacle 10 (case 2)
    kind: box
    vertices:
      - [3580, 410.12, 579.83]
      - [3820, 410.12, 579.83]
      - [3820, 579.83, 410.12]
      - [3580, 579.83, 410.12]
      - [3580, 692.97, 862.67]
      - [3820, 692.97, 862.67]
      # CORRECTED (docs/decisions.md, Obstacle 10's vertex): Table A1 prints vertex 7 as (3580, 862.67, 692.97), identical to
      # vertex 8. The box is an extrusion along x from 3580 to 3820 (vertices 1-4 and 5-6 pair up that way),
      # so vertex 7 is vertex 8 moved to x = 3820, as vertex 3 is vertex 4 moved to x = 3820.
      # tests/data/case2_published_o10.yaml keeps the published row; the loader refuses it.
      - [3820, 862.67, 692.97]
      - [3580, 862.67, 692.97]
  - name: O11  # cylindrical obstacle 11 (case 2), axis along (0, 1, 1)/sqrt(2)
    kind: cylinder
    p1: [3000, 0, 777.82]
    p2: [3000, 318.2, 1096.02]
    radius: 150
    n_edges: 12
  - name: O12  # cylindrical obstacle 12 (case 2), axis along (0, 1, 1)/sqrt(2)
    kind: cylinder
    p1: [3000, 777.82, 0]
    p2: [3000, 1096.02, 318.2]
    radius: 150
    n_edges: 12
  - name: X0   # random box (smoke_random_scenes --base configs/case2.yaml seed 2027, scene 3)
    kind: box
    vertices:
      - [2300.1, -1138.5, 573]
      - [2654.4, -1138.5, 573]
      - [2654.4, -837.6, 573]
      - [2300.1, -837.6, 573]
      - [2300.1, -1138.5, 1204.7]
      - [2654.4, -1138.5, 1204.7]
      - [2654.4, -837.6, 1204.7]
      - [2300.1, -837.6, 1204.7]
  - name: X1   # random box (smoke_random_scenes --base configs/case2.yaml seed 2027, scene 3)
    kind: box
    vertices:
      - [1418.9, 357.3, 2246.8]
      - [2021.9, 357.3, 2246.8]
      - [2021.9, 743.7, 2246.8]
      - [1418.9, 743.7, 2246.8]
      - [1418.9, 357.3, 2851]
      - [2021.9, 357.3, 2851]
      - [2021.9, 743.7, 2851]
      - [1418.9, 743.7, 2851]
  - name: X2   # random box (smoke_random_scenes --base configs/case2.yaml seed 2027, scene 3)
    kind: box
    vertices:
      - [3031.7, -380.7, 1648.3]
      - [3374.2, -380.7, 1648.3]
      - [3374.2, 207.9, 1648.3]
      - [3031.7, 207.9, 1648.3]
      - [3031.7, -380.7, 1939.6]
      - [3374.2, -380.7, 1939.6]
      - [3374.2, 207.9, 1939.6]
      - [3031.7, 207.9, 1939.6]

# docs/decisions.md, The capsule (not in the paper): the hull is a cylinder about the x axis; case 2's obstacles stand on the
# plane 550 mm from the x axis, tilted 45 deg. R1 and R2 are mounted on it and are not checked against it.
capsule:
  p1: [-3000, 0, 0]
  p2: [6000, 0, 0]
  radius: 550

# Table A1 "Target point 2", kept as published (docs/decisions.md, Other slips in the paper's text: 78.3 mm from O9's top face).
# Orientation (docs/decisions.md, Target orientation): the tool axis points into the target surface, R = Rx(135 deg), so the
# tool axis is -(0, 1, 1)/sqrt(2), normal to the capsule side at 45 deg.
# rpy = [roll, pitch, yaw] means R = Rz(yaw) Ry(pitch) Rx(roll), the convention of Eq. 2.
target:
  position: [3000, 636.4, 676.4]
  rotation: {rpy: [135, 0, 0]}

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
  dx: [1500, 2800]
  dy: [-200, 1800]
  dz: [800, 1880]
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
# - The F optimum of case 2 (docs/results/best_known.json, case2, F = 9.944653) is infeasible here:
#   `python scripts/scene_difficulty.py configs/scenes/sceneE_random_blocks_side.yaml --poses 0 --check-q
#   docs/results/best_known.json:case2` prints clearance -252.36 mm (R11 inside X1).
# - scripts/best_known.py's own routes (20,000 samples, 12 starts, DE, 8 hops; no candidates) end at
#   F = 10.643960 (R12-X1 active at 50.00 mm, 8 of 20 local solves); the default method's plan, verified from
#   scratch by the same script, is F = 10.431332 (2.0 % lower; least exact clearance 62.8 mm);
#   docs/results/best_known.md, run 11.
