name: random57_0
description: 'Case 2 of Xu et al. 2024: target box O9 on the capsule''s side, obstacles
  O1-O4 and O9-O12 (Table A1).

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
- name: O9
  kind: box
  vertices:
  - - 2850
    - 388.91
    - 601.04
  - - 3150
    - 388.91
    - 601.04
  - - 3150
    - 601.04
    - 388.91
  - - 2850
    - 601.04
    - 388.91
  - - 2850
    - 494.97
    - 707.11
  - - 3150
    - 494.97
    - 707.11
  - - 3150
    - 707.11
    - 494.97
  - - 2850
    - 707.11
    - 494.97
- name: O10
  kind: box
  vertices:
  - - 3580
    - 410.12
    - 579.83
  - - 3820
    - 410.12
    - 579.83
  - - 3820
    - 579.83
    - 410.12
  - - 3580
    - 579.83
    - 410.12
  - - 3580
    - 692.97
    - 862.67
  - - 3820
    - 692.97
    - 862.67
  - - 3820
    - 862.67
    - 692.97
  - - 3580
    - 862.67
    - 692.97
- name: O11
  kind: cylinder
  p1:
  - 3000
  - 0
  - 777.82
  p2:
  - 3000
  - 318.2
  - 1096.02
  radius: 150
  n_edges: 12
- name: O12
  kind: cylinder
  p1:
  - 3000
  - 777.82
  - 0
  p2:
  - 3000
  - 1096.02
  - 318.2
  radius: 150
  n_edges: 12
- name: X0
  kind: box
  vertices:
  - - 1858.4
    - 893.6
    - 1129.3
  - - 2270.5
    - 893.6
    - 1129.3
  - - 2270.5
    - 1153.8
    - 1129.3
  - - 1858.4
    - 1153.8
    - 1129.3
  - - 1858.4
    - 893.6
    - 1564.0
  - - 2270.5
    - 893.6
    - 1564.0
  - - 2270.5
    - 1153.8
    - 1564.0
  - - 1858.4
    - 1153.8
    - 1564.0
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
  - 636.4
  - 676.4
  rotation:
    rpy:
    - 135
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
  - 2800
  dy:
  - -200
  - 1800
  dz:
  - 800
  - 1880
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
