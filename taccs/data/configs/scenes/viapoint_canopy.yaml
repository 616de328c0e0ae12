# TACCS scene viapoint_canopy: case 1's work site under a canopy.
# NOT blocked: straight motions exist but are few (the default method finds some; viapoint_canopy F 12.04).
# What the screen sees: with the default Sobol screen of the planners
# (taccs.planning.screening: every IK branch pair of 1024 frame-2 poses over the bounds box, kept when the
# target and the hand-over configuration are clear for the envelope and for Coal), 64 targets are
# clear, and none of them has straight motions whose envelope DI >= 50 mm at 17 samples per segment
# (scripts/bench_viapoints.py --show-blocked repeats the check). CAVEAT (measured later): the default method's
# larger screens (2048+ poses) and refinements do find a few free straight motions in the canopy scenes;
# scripts/bench_viapoints.py prints their F beside the via-point F.

name: viapoint_canopy
description: >
  Case 1 of Xu et al. 2024: target box O5 on top of the capsule, obstacles O1-O8 (Table A1).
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
  - name: C1   # canopy plate 650 mm above the target point
    kind: box
    vertices:
      - [2500, -700, 1600]
      - [3500, -700, 1600]
      - [3500, 700, 1600]
      - [2500, 700, 1600]
      - [2500, -700, 1650]
      - [3500, -700, 1650]
      - [3500, 700, 1650]
      - [2500, 700, 1650]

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
