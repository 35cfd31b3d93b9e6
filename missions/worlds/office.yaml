# A generated office floor: genmos world generate --area 100 --seed 1
# The format: docs/simulation.md, "World files".
description: 'office floor: 4 rooms off corridors, 10.45 m x 9.55 m (100 m^2)'
floor:
  min: [0.0, 0.0]
  max: [10.45, 9.55]
walls:
- start: [5.1, 0.0]
  end: [5.1, 3.7]
  doors:
  - {at: 1.35, width: 1.15}
- start: [0.0, 3.7]
  end: [10.45, 3.7]
  doors:
  - {at: 2.7, width: 1.0}
  - {at: 7.05, width: 1.15}
- start: [4.9, 5.85]
  end: [4.9, 9.55]
  doors:
  - {at: 2.9, width: 1.05}
- start: [0.0, 5.85]
  end: [10.45, 5.85]
  doors:
  - {at: 3.3, width: 1.0}
  - {at: 7.85, width: 1.1}
furniture:
- name: shelf 1
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [0.0, 2.55]
    max: [0.35, 3.55]
    height: 1.561
    boards: 3
    open: +x
- name: cabinet 1
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [2.5, 0.0]
    max: [3.45, 0.55]
    height: 0.933
    boards: 2
    open: +y
- name: shelf 2
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [0.25, 0.0]
    max: [1.45, 0.4]
    height: 1.649
    boards: 5
    open: +y
- name: cabinet 2
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [4.55, 2.25]
    max: [5.05, 3.2]
    height: 0.852
    boards: 3
    open: -x
- name: desk 1
  color: [0.8, 0.65, 0.45, 1]
  table:
    min: [8.15, 0.0]
    max: [9.65, 0.65]
    height: 0.728
- name: chair 1
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [8.9, 0.975]
    seat_height: 0.45
- name: desk 2
  color: [0.8, 0.65, 0.45, 1]
  table:
    min: [8.85, 2.9]
    max: [10.1, 3.65]
    height: 0.753
- name: chair 2
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [9.475, 2.575]
    seat_height: 0.45
- name: cabinet 3
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [6.6, 0.0]
    max: [7.35, 0.55]
    height: 0.888
    boards: 3
    open: +y
- name: shelf 3
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [5.15, 2.15]
    max: [5.5, 3.25]
    height: 1.287
    boards: 3
    open: +x
- name: desk 3
  color: [0.8, 0.65, 0.45, 1]
  table:
    min: [0.0, 8.0]
    max: [0.65, 9.5]
    height: 0.745
- name: chair 3
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [0.975, 8.75]
    seat_height: 0.45
- name: desk 4
  color: [0.8, 0.65, 0.45, 1]
  table:
    min: [1.3, 5.9]
    max: [2.6, 6.6]
    height: 0.739
- name: chair 4
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [1.95, 6.925]
    seat_height: 0.45
- name: cabinet 4
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [4.35, 6.1]
    max: [4.85, 7.05]
    height: 0.943
    boards: 2
    open: -x
- name: shelf 4
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [0.0, 6.0]
    max: [0.45, 7.25]
    height: 1.331
    boards: 4
    open: +x
- name: couch 1
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [5.349, 6.15]
    max: [6.2, 8.1]
    back: -x
- name: coffee table 1
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [7.1, 8.25]
    max: [7.95, 8.8]
    height: 0.477
- name: shelf 5
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [10.0, 6.15]
    max: [10.45, 7.65]
    height: 1.452
    boards: 3
    open: -x
- name: chair 5
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [8.875, 6.925]
    seat_height: 0.45
spots:
- name: on shelf 1, board 2
  on_top_of: shelf 1
  at: [0.175, 3.05]
  level: 1
- name: on shelf 1, board 3
  on_top_of: shelf 1
  at: [0.175, 3.05]
  level: 2
- name: inside cabinet 1
  inside: cabinet 1
  at: [2.975, 0.275]
  level: 0
- name: on cabinet 1
  on_top_of: cabinet 1
  at: [2.975, 0.275]
- name: on shelf 2, board 2
  on_top_of: shelf 2
  at: [0.85, 0.2]
  level: 1
- name: on shelf 2, board 3
  on_top_of: shelf 2
  at: [0.85, 0.2]
  level: 2
- name: on shelf 2, board 4
  on_top_of: shelf 2
  at: [0.85, 0.2]
  level: 3
- name: inside cabinet 2
  inside: cabinet 2
  at: [4.8, 2.725]
  level: 0
- name: on cabinet 2
  on_top_of: cabinet 2
  at: [4.8, 2.725]
- name: on desk 1
  on_top_of: desk 1
  at: [9.263, 0.217]
- name: under desk 1
  under: desk 1
  at: [8.9, 0.325]
- name: on chair 1
  on_top_of: chair 1
  at: [8.85, 0.975]
- name: on desk 2
  on_top_of: desk 2
  at: [9.841, 3.347]
- name: under desk 2
  under: desk 2
  at: [9.475, 3.275]
- name: on chair 2
  on_top_of: chair 2
  at: [9.425, 2.575]
- name: inside cabinet 3
  inside: cabinet 3
  at: [6.975, 0.275]
  level: 0
- name: on cabinet 3
  on_top_of: cabinet 3
  at: [6.975, 0.275]
- name: on shelf 3, board 2
  on_top_of: shelf 3
  at: [5.325, 2.7]
  level: 1
- name: on shelf 3, board 3
  on_top_of: shelf 3
  at: [5.325, 2.7]
  level: 2
- name: on desk 3
  on_top_of: desk 3
  at: [0.393, 8.776]
- name: under desk 3
  under: desk 3
  at: [0.325, 8.75]
- name: on chair 3
  on_top_of: chair 3
  at: [0.925, 8.75]
- name: on desk 4
  on_top_of: desk 4
  at: [1.578, 6.139]
- name: under desk 4
  under: desk 4
  at: [1.95, 6.25]
- name: on chair 4
  on_top_of: chair 4
  at: [1.9, 6.925]
- name: inside cabinet 4
  inside: cabinet 4
  at: [4.6, 6.575]
  level: 0
- name: on cabinet 4
  on_top_of: cabinet 4
  at: [4.6, 6.575]
- name: on shelf 4, board 2
  on_top_of: shelf 4
  at: [0.225, 6.625]
  level: 1
- name: on shelf 4, board 3
  on_top_of: shelf 4
  at: [0.225, 6.625]
  level: 2
- name: on shelf 4, board 4
  on_top_of: shelf 4
  at: [0.225, 6.625]
  level: 3
- name: on couch 1
  on_top_of: couch 1
  at: [5.799, 7.125]
- name: under couch 1
  under: couch 1
  at: [5.774, 7.125]
- name: behind couch 1
  behind: couch 1
  at: [5.149, 7.8]
- name: on coffee table 1
  on_top_of: coffee table 1
  at: [7.688, 8.568]
- name: under coffee table 1
  under: coffee table 1
  at: [7.525, 8.525]
- name: on shelf 5, board 2
  on_top_of: shelf 5
  at: [10.225, 6.9]
  level: 1
- name: on shelf 5, board 3
  on_top_of: shelf 5
  at: [10.225, 6.9]
  level: 2
- name: on chair 5
  on_top_of: chair 5
  at: [8.825, 6.925]
placements:
- {cat: on desk 1, mug: on cabinet 1, duck: on desk 3}
- {cat: 'on shelf 5, board 3', mug: 'on shelf 4, board 2', duck: on desk 2}
- {cat: 'on shelf 3, board 2', mug: 'on shelf 2, board 2', duck: on chair 2}
surfaces:
- min: [8.25, 0.1]
  max: [9.55, 0.55]
  on_top_of: desk 1
- min: [8.95, 3.0]
  max: [10.0, 3.55]
  on_top_of: desk 2
- min: [0.1, 8.1]
  max: [0.55, 9.4]
  on_top_of: desk 3
- min: [1.4, 6.0]
  max: [2.5, 6.5]
  on_top_of: desk 4
- min: [7.2, 8.35]
  max: [7.85, 8.7]
  on_top_of: coffee table 1
distractors: 5
start:
  position: [0.8, 4.775]
  height: 1.0
  yaw: 0.0
  pitch: 20.0
search_region:
  min: [0.0, 0.0, 0.0]
  max: [10.45, 9.55, 1.5]
