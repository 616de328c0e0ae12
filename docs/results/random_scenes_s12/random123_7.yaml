name: random123_7
description: 'Case 1 of Xu et al. 2024: target box O5 on top of the capsule, obstacles
  O1-O8 (Table A1).

  '
units:
  length: mm
  angle: deg
  time: s
robot: urdf/taccs.urdf
obstacles:
- name: O1
  kind: box
  vertices:
  - - 850
    - 450
    - 500
  - - 1150
    - 450
    - 500
  - - 1150
    - 750
    - 500
  - - 850
    - 750
    - 500
  - - 850
    - 450
    - 1300
  - - 1150
    - 450
    - 1300
  - - 1150
    - 750
    - 1300
  - - 850
    - 750
    - 1300
- name: O2
  kind: box
  vertices:
  - - 1840
    - -660
    - 500
  - - 2160
    - -660
    - 500
  - - 2160
    - -340
    - 500
  - - 1840
    - -340
    - 500
  - - 1840
    - -660
    - 1500
  - - 2160
    - -660
    - 1500
  - - 2160
    - -340
    - 1500
  - - 1840
    - -340
    - 1500
- name: O3
  kind: cylinder
  p1:
  - 800
  - -500
  - 550
  p2:
  - 800
  - -500
  - 1300
  radius: 200
  n_edges: 12
- name: O4
  kind: cylinder
  p1:
  - 1800
  - 500
  - 550
  p2:
  - 1800
  - 500
  - 1500
  radius: 200
  n_edges: 12
- name: O5
  kind: box
  vertices:
  - - 2850
    - -150
    - 700
  - - 3150
    - -150
    - 700
  - - 3150
    - 150
    - 700
  - - 2850
    - 150
    - 700
  - - 2850
    - -150
    - 850
  - - 3150
    - -150
    - 850
  - - 3150
    - 150
    - 850
  - - 2850
    - 150
    - 850
- name: O6
  kind: box
  vertices:
  - - 3580
    - -120
    - 700
  - - 3820
    - -120
    - 700
  - - 3820
    - 120
    - 700
  - - 3580
    - 120
    - 700
  - - 3580
    - -120
    - 1100
  - - 3820
    - -120
    - 1100
  - - 3820
    - 120
    - 1100
  - - 3580
    - 120
    - 1100
- name: O7
  kind: cylinder
  p1:
  - 3000
  - -550
  - 550
  p2:
  - 3000
  - -550
  - 1000
  radius: 150
  n_edges: 12
- name: O8
  kind: cylinder
  p1:
  - 3000
  - 550
  - 550
  p2:
  - 3000
  - 550
  - 1000
  radius: 150
  n_edges: 12
- name: X0
  kind: box
  vertices:
  - - 660.4
    - -414.2
    - 1096.2
  - - 1358.5
    - -414.2
    - 1096.2
  - - 1358.5
    - 354.1
    - 1096.2
  - - 660.4
    - 354.1
    - 1096.2
  - - 660.4
    - -414.2
    - 1460.3
  - - 1358.5
    - -414.2
    - 1460.3
  - - 1358.5
    - 354.1
    - 1460.3
  - - 660.4
    - 354.1
    - 1460.3
- name: X1
  kind: box
  vertices:
  - - 2888.3
    - -777.1
    - 2089.8
  - - 3559.6
    - -777.1
    - 2089.8
  - - 3559.6
    - -197.7
    - 2089.8
  - - 2888.3
    - -197.7
    - 2089.8
  - - 2888.3
    - -777.1
    - 2396.2
  - - 3559.6
    - -777.1
    - 2396.2
  - - 3559.6
    - -197.7
    - 2396.2
  - - 2888.3
    - -197.7
    - 2396.2
capsule:
  p1:
  - -3000
  - 0
  - 0
  p2:
  - 6000
  - 0
  - 0
  radius: 550
target:
  position:
  - 3000
  - 0
  - 950
  rotation:
    rpy:
    - 180
    - 0
    - 0
start:
  q:
  - 0
  - 0
  - 0
  - 0
  - 0
  - 0
  - 0
  - 0
  - 0
  - 0
  - 0
  - 0
limits:
  joint_lower: -180
  joint_upper: 180
  v_max: 120
  a_max: 200
  T_max: 20
bounds:
  dx:
  - 1500
  - 3000
  dy:
  - -1000
  - 1000
  dz:
  - 820
  - 2200
  alpha:
  - -180
  - 180
  beta:
  - -90
  - 90
  gamma:
  - -180
  - 180
distance:
  clearance_threshold: 50
  epsilon: 5
  slice_spacing: 50
objective:
  energy: path
  w1: 0.5
  w2: 0.5
  w_prime: 1.0
pso:
  layer1:
    w: 0.8
    phi: 0.15
    n_particles: 15
    c1: 2.0
    c2: 2.0
    tol: 0.001
    patience: 15
    max_iter: 500
  layer2:
    w: 1.2
    phi: 0.15
    n_particles: 10
    c1: 2.0
    c2: 2.0
    tol: 0.001
    patience: 15
    max_iter: 500
  single:
    w: 0.8
    phi: 0.1
    n_particles: 10
    c1: 2.0
    c2: 2.0
    tol: 0.001
    patience: 15
    max_iter: 500
