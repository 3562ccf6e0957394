# Built-in scenarios (method.md section 2). A config may name one (`scenario: f`) or
# define its own inline with the same keys. Start coordinates are `c +- r`: a lattice
# point drawn uniformly from the integers in [c - r, c + r].
single:
  name: single
  board_cm: 30
  zone: {x: [12, 18], y: [12, 18]}
  goals: [[15, 11]]
  starts: perimeter
  min_spacing_cm: 0.0
a:
  name: a
  board_cm: 30
  zone: {x: [12, 18], y: [12, 18]}
  goals: [[11, 15], [15, 19], [19, 15], [15, 11]]
  starts:
    - {x: 1 +- 1, y: 15 +- 2.5}
    - {x: 15 +- 2.5, y: 29 +- 1}
    - {x: 29 +- 1, y: 15 +- 2.5}
    - {x: 15 +- 2.5, y: 1 +- 1}
  min_spacing_cm: 0.0
b:
  name: b
  board_cm: 30
  zone: {x: [12, 18], y: [12, 18]}
  goals: [[11, 15], [15, 19], [19, 15], [15, 11]]
  starts:
    - {x: 15 +- 2.5, y: 1 +- 1}
    - {x: 1 +- 1, y: 15 +- 2.5}
    - {x: 15 +- 2.5, y: 29 +- 1}
    - {x: 29 +- 1, y: 15 +- 2.5}
  min_spacing_cm: 0.0
c:
  name: c
  board_cm: 30
  zone: {x: [12, 18], y: [12, 18]}
  goals: [[11, 15], [15, 19], [19, 15], [15, 11]]
  starts:
    - {x: 29 +- 1, y: 15 +- 2.5}
    - {x: 15 +- 2.5, y: 1 +- 1}
    - {x: 1 +- 1, y: 15 +- 2.5}
    - {x: 15 +- 2.5, y: 29 +- 1}
  min_spacing_cm: 0.0
d:
  name: d
  board_cm: 30
  zone: {x: [12, 18], y: [12, 18]}
  goals: [[11, 15], [15, 19], [19, 15], [15, 11]]
  starts:
    - {x: 3 +- 1, y: 1 +- 1}
    - {x: 11 +- 1, y: 1 +- 1}
    - {x: 19 +- 1, y: 1 +- 1}
    - {x: 27 +- 1, y: 1 +- 1}
  min_spacing_cm: 0.0
e:
  name: e
  board_cm: 30
  zone: {x: [12, 18], y: [12, 18]}
  goals: [[11, 15], [15, 19], [19, 15], [15, 11]]
  starts:
    - {x: 3 +- 1, y: 1 +- 1}
    - {x: 11 +- 1, y: 1 +- 1}
    - {x: 3 +- 1, y: 29 +- 1}
    - {x: 11 +- 1, y: 29 +- 1}
  min_spacing_cm: 0.0
f:
  name: f
  board_cm: 30
  zone: {x: [12, 18], y: [12, 18]}
  goals: [[11, 15], [15, 19], [19, 15], [15, 11]]
  starts: perimeter
  min_spacing_cm: 10.0
