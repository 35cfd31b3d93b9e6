# A generated home floor: genmos world generate --area 400 --seed 3
# The format: docs/simulation.md, "World files".
description: 'home floor: 15 rooms off corridors, 17.95 m x 22.3 m (400 m^2)'
floor:
  min: [0.0, 0.0]
  max: [17.95, 22.3]
walls:
- start: [1.75, 11.15]
  end: [17.95, 11.15]
- start: [1.75, 0.0]
  end: [1.75, 4.7]
- start: [5.45, 0.0]
  end: [5.45, 4.7]
- start: [9.75, 0.0]
  end: [9.75, 4.7]
- start: [14.15, 0.0]
  end: [14.15, 4.7]
  doors:
  - {at: 2.85, width: 0.9}
- start: [1.75, 4.7]
  end: [17.95, 4.7]
  doors:
  - {at: 1.6, width: 0.95}
  - {at: 6.5, width: 1.1}
  - {at: 10.75, width: 1.1}
  - {at: 15.25, width: 1.0}
- start: [1.75, 6.45]
  end: [1.75, 11.15]
- start: [5.75, 6.45]
  end: [5.75, 11.15]
- start: [10.25, 6.45]
  end: [10.25, 11.15]
- start: [13.55, 6.45]
  end: [13.55, 11.15]
- start: [1.75, 6.45]
  end: [17.95, 6.45]
  doors:
  - {at: 2.4, width: 0.95}
  - {at: 5.65, width: 1.1}
  - {at: 10.75, width: 0.95}
  - {at: 13.85, width: 1.15}
- start: [1.75, 11.15]
  end: [1.75, 15.85]
- start: [7.7, 11.15]
  end: [7.7, 15.85]
- start: [12.05, 11.15]
  end: [12.05, 15.85]
- start: [1.75, 15.85]
  end: [17.95, 15.85]
  doors:
  - {at: 1.4, width: 1.05}
  - {at: 7.5, width: 1.15}
  - {at: 11.95, width: 1.1}
- start: [1.75, 17.6]
  end: [1.75, 22.3]
- start: [5.8, 17.6]
  end: [5.8, 22.3]
- start: [9.85, 17.6]
  end: [9.85, 22.3]
- start: [13.65, 17.6]
  end: [13.65, 22.3]
  doors:
  - {at: 2.3, width: 0.95}
- start: [1.75, 17.6]
  end: [17.95, 17.6]
  doors:
  - {at: 1.25, width: 1.15}
  - {at: 7.25, width: 1.1}
  - {at: 9.7, width: 0.9}
  - {at: 13.5, width: 0.95}
furniture:
- name: desk 1
  color: [0.8, 0.65, 0.45, 1]
  table:
    min: [3.9, 0.0]
    max: [5.3, 0.75]
    height: 0.748
- name: chair 1
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [4.6, 1.075]
    seat_height: 0.45
- name: shelf 1
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [1.8, 1.95]
    max: [2.15, 3.3]
    height: 1.669
    boards: 5
    open: +x
- name: couch 1
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [4.2, 2.05]
    max: [5.095, 3.95]
    back: +x
- name: cabinet 1
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [5.5, 1.7]
    max: [6.05, 2.8]
    height: 0.819
    boards: 2
    open: +x
- name: shelf 2
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [6.75, 0.0]
    max: [7.75, 0.4]
    height: 1.695
    boards: 5
    open: +y
- name: couch 2
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [11.55, 0.417]
    max: [13.25, 1.25]
    back: -y
- name: coffee table 1
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [10.95, 2.1]
    max: [11.8, 2.7]
    height: 0.476
- name: shelf 3
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [9.85, 4.2]
    max: [11.2, 4.65]
    height: 1.245
    boards: 4
    open: -y
- name: cabinet 2
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [9.8, 0.0]
    max: [10.65, 0.6]
    height: 0.818
    boards: 3
    open: +y
- name: couch 3
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [16.7, 0.05]
    max: [17.554, 2.1]
    back: +x
- name: coffee table 2
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [15.25, 3.1]
    max: [16.3, 3.65]
    height: 0.433
- name: shelf 4
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [14.25, 0.0]
    max: [15.55, 0.45]
    height: 1.664
    boards: 5
    open: +y
- name: cabinet 3
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [5.15, 8.0]
    max: [5.7, 8.7]
    height: 0.852
    boards: 2
    open: -x
- name: shelf 5
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [3.05, 10.75]
    max: [4.45, 11.1]
    height: 1.66
    boards: 5
    open: -y
- name: couch 4
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [8.95, 8.25]
    max: [9.838, 10.3]
    back: +x
- name: coffee table 3
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [7.35, 8.1]
    max: [8.2, 8.6]
    height: 0.448
- name: shelf 6
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [5.8, 9.95]
    max: [6.25, 10.85]
    height: 1.433
    boards: 3
    open: +x
- name: cabinet 4
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [5.8, 6.6]
    max: [6.25, 7.65]
    height: 0.917
    boards: 3
    open: +x
- name: desk 2
  color: [0.8, 0.65, 0.45, 1]
  table:
    min: [11.5, 10.45]
    max: [12.85, 11.1]
    height: 0.722
- name: chair 2
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [12.175, 10.125]
    seat_height: 0.45
- name: shelf 7
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [13.1, 7.55]
    max: [13.5, 8.55]
    height: 1.427
    boards: 3
    open: -x
- name: couch 5
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [10.654, 6.7]
    max: [11.55, 8.45]
    back: -x
- name: counter 1
  color: [0.85, 0.85, 0.8, 1]
  boxes:
  - min: [17.35, 7.4, 0.0]
    max: [17.95, 9.85, 0.9]
- name: cabinet 5
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [13.6, 6.65]
    max: [14.05, 7.8]
    height: 0.825
    boards: 2
    open: +x
- name: chair 3
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [15.275, 9.575]
    seat_height: 0.45
- name: table 1
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [4.7, 12.5]
    max: [5.95, 13.35]
    height: 0.725
- name: chair 4
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [5.325, 12.175]
    seat_height: 0.45
- name: chair 5
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [5.325, 13.675]
    seat_height: 0.45
- name: cabinet 6
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [1.8, 12.0]
    max: [2.3, 12.6]
    height: 0.75
    boards: 3
    open: +x
- name: shelf 8
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [4.2, 15.45]
    max: [5.75, 15.8]
    height: 1.837
    boards: 3
    open: -y
- name: couch 6
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [8.124, 12.6]
    max: [8.95, 14.35]
    back: -x
- name: coffee table 4
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [9.8, 12.9]
    max: [10.85, 13.5]
    height: 0.468
- name: shelf 9
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [9.95, 11.2]
    max: [11.15, 11.55]
    height: 1.242
    boards: 3
    open: +y
- name: cabinet 7
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [10.25, 15.35]
    max: [11.2, 15.8]
    height: 0.938
    boards: 3
    open: -y
- name: table 2
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [14.1, 13.3]
    max: [15.6, 14.2]
    height: 0.752
- name: chair 6
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [14.85, 12.975]
    seat_height: 0.45
- name: chair 7
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [14.85, 14.525]
    seat_height: 0.45
- name: chair 8
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [15.925, 13.75]
    seat_height: 0.45
- name: cabinet 8
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [17.4, 14.95]
    max: [17.95, 15.7]
    height: 0.764
    boards: 3
    open: -x
- name: shelf 10
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [13.75, 11.2]
    max: [14.85, 11.65]
    height: 1.748
    boards: 4
    open: +y
- name: couch 7
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [3.3, 21.1]
    max: [5.4, 21.937]
    back: +y
- name: coffee table 5
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [4.2, 18.85]
    max: [5.05, 19.4]
    height: 0.428
- name: shelf 11
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [1.8, 19.3]
    max: [2.15, 20.75]
    height: 1.85
    boards: 5
    open: +x
- name: counter 2
  color: [0.85, 0.85, 0.8, 1]
  boxes:
  - min: [6.4, 21.7, 0.0]
    max: [8.7, 22.3, 0.9]
- name: table 3
  color: [0.55, 0.35, 0.2, 1]
  table:
    min: [7.1, 19.5]
    max: [8.45, 20.4]
    height: 0.727
- name: chair 9
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [7.775, 19.175]
    seat_height: 0.45
- name: chair 10
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [7.775, 20.725]
    seat_height: 0.45
- name: chair 11
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [8.775, 19.95]
    seat_height: 0.45
- name: cabinet 9
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [6.8, 17.65]
    max: [7.65, 18.15]
    height: 0.766
    boards: 2
    open: +y
- name: desk 3
  color: [0.8, 0.65, 0.45, 1]
  table:
    min: [11.25, 21.55]
    max: [12.7, 22.3]
    height: 0.74
- name: chair 12
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [11.975, 21.225]
    seat_height: 0.45
- name: shelf 12
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [9.9, 20.05]
    max: [10.25, 21.35]
    height: 1.292
    boards: 4
    open: +x
- name: desk 4
  color: [0.8, 0.65, 0.45, 1]
  table:
    min: [13.7, 20.7]
    max: [14.35, 22.05]
    height: 0.743
- name: chair 13
  color: [0.55, 0.35, 0.2, 1]
  chair:
    position: [14.675, 21.375]
    seat_height: 0.45
- name: shelf 13
  color: [0.8, 0.65, 0.45, 1]
  shelf:
    min: [17.55, 17.85]
    max: [17.95, 19.25]
    height: 1.695
    boards: 3
    open: -x
- name: couch 8
  color: [0.25, 0.3, 0.45, 1]
  couch:
    min: [15.7, 21.0]
    max: [17.75, 21.836]
    back: +y
- name: cabinet 10
  color: [0.6, 0.6, 0.62, 1]
  shelf:
    min: [13.75, 17.65]
    max: [14.6, 18.15]
    height: 0.95
    boards: 2
    open: +y
spots:
- name: on desk 1
  on_top_of: desk 1
  at: [4.285, 0.395]
- name: under desk 1
  under: desk 1
  at: [4.6, 0.375]
- name: on chair 1
  on_top_of: chair 1
  at: [4.55, 1.075]
- name: on shelf 1, board 2
  on_top_of: shelf 1
  at: [1.975, 2.625]
  level: 1
- name: on shelf 1, board 3
  on_top_of: shelf 1
  at: [1.975, 2.625]
  level: 2
- name: on shelf 1, board 4
  on_top_of: shelf 1
  at: [1.975, 2.625]
  level: 3
- name: on shelf 1, board 5
  on_top_of: shelf 1
  at: [1.975, 2.625]
  level: 4
- name: on couch 1
  on_top_of: couch 1
  at: [4.645, 3.0]
- name: under couch 1
  under: couch 1
  at: [4.647, 3.0]
- name: behind couch 1
  behind: couch 1
  at: [5.247, 2.35]
- name: inside cabinet 1
  inside: cabinet 1
  at: [5.775, 2.25]
  level: 0
- name: on cabinet 1
  on_top_of: cabinet 1
  at: [5.775, 2.25]
- name: on shelf 2, board 2
  on_top_of: shelf 2
  at: [7.25, 0.2]
  level: 1
- name: on shelf 2, board 3
  on_top_of: shelf 2
  at: [7.25, 0.2]
  level: 2
- name: on shelf 2, board 4
  on_top_of: shelf 2
  at: [7.25, 0.2]
  level: 3
- name: on couch 2
  on_top_of: couch 2
  at: [12.4, 0.867]
- name: under couch 2
  under: couch 2
  at: [12.4, 0.833]
- name: behind couch 2
  behind: couch 2
  at: [11.85, 0.208]
- name: on coffee table 1
  on_top_of: coffee table 1
  at: [11.169, 2.375]
- name: under coffee table 1
  under: coffee table 1
  at: [11.375, 2.4]
- name: on shelf 3, board 2
  on_top_of: shelf 3
  at: [10.525, 4.425]
  level: 1
- name: on shelf 3, board 3
  on_top_of: shelf 3
  at: [10.525, 4.425]
  level: 2
- name: on shelf 3, board 4
  on_top_of: shelf 3
  at: [10.525, 4.425]
  level: 3
- name: inside cabinet 2
  inside: cabinet 2
  at: [10.225, 0.3]
  level: 0
- name: on cabinet 2
  on_top_of: cabinet 2
  at: [10.225, 0.3]
- name: on couch 3
  on_top_of: couch 3
  at: [17.104, 1.075]
- name: under couch 3
  under: couch 3
  at: [17.127, 1.075]
- name: behind couch 3
  behind: couch 3
  at: [17.752, 0.35]
- name: on coffee table 2
  on_top_of: coffee table 2
  at: [15.807, 3.292]
- name: under coffee table 2
  under: coffee table 2
  at: [15.775, 3.375]
- name: on shelf 4, board 2
  on_top_of: shelf 4
  at: [14.9, 0.225]
  level: 1
- name: on shelf 4, board 3
  on_top_of: shelf 4
  at: [14.9, 0.225]
  level: 2
- name: on shelf 4, board 4
  on_top_of: shelf 4
  at: [14.9, 0.225]
  level: 3
- name: inside cabinet 3
  inside: cabinet 3
  at: [5.425, 8.35]
  level: 0
- name: on cabinet 3
  on_top_of: cabinet 3
  at: [5.425, 8.35]
- name: on shelf 5, board 2
  on_top_of: shelf 5
  at: [3.75, 10.925]
  level: 1
- name: on shelf 5, board 3
  on_top_of: shelf 5
  at: [3.75, 10.925]
  level: 2
- name: on shelf 5, board 4
  on_top_of: shelf 5
  at: [3.75, 10.925]
  level: 3
- name: on shelf 5, board 5
  on_top_of: shelf 5
  at: [3.75, 10.925]
  level: 4
- name: on couch 4
  on_top_of: couch 4
  at: [9.388, 9.275]
- name: under couch 4
  under: couch 4
  at: [9.394, 9.275]
- name: behind couch 4
  behind: couch 4
  at: [10.019, 8.55]
- name: on coffee table 3
  on_top_of: coffee table 3
  at: [7.735, 8.438]
- name: under coffee table 3
  under: coffee table 3
  at: [7.775, 8.35]
- name: on shelf 6, board 2
  on_top_of: shelf 6
  at: [6.025, 10.4]
  level: 1
- name: on shelf 6, board 3
  on_top_of: shelf 6
  at: [6.025, 10.4]
  level: 2
- name: inside cabinet 4
  inside: cabinet 4
  at: [6.025, 7.125]
  level: 0
- name: on cabinet 4
  on_top_of: cabinet 4
  at: [6.025, 7.125]
- name: on desk 2
  on_top_of: desk 2
  at: [11.907, 10.706]
- name: under desk 2
  under: desk 2
  at: [12.175, 10.775]
- name: on chair 2
  on_top_of: chair 2
  at: [12.125, 10.125]
- name: on shelf 7, board 2
  on_top_of: shelf 7
  at: [13.3, 8.05]
  level: 1
- name: on shelf 7, board 3
  on_top_of: shelf 7
  at: [13.3, 8.05]
  level: 2
- name: on couch 5
  on_top_of: couch 5
  at: [11.104, 7.575]
- name: under couch 5
  under: couch 5
  at: [11.102, 7.575]
- name: behind couch 5
  behind: couch 5
  at: [10.477, 8.15]
- name: on counter 1
  on_top_of: counter 1
  at: [17.65, 8.603]
- name: inside cabinet 5
  inside: cabinet 5
  at: [13.825, 7.225]
  level: 0
- name: on cabinet 5
  on_top_of: cabinet 5
  at: [13.825, 7.225]
- name: on chair 3
  on_top_of: chair 3
  at: [15.225, 9.575]
- name: on table 1
  on_top_of: table 1
  at: [5.327, 13.041]
- name: under table 1
  under: table 1
  at: [5.325, 12.925]
- name: on chair 4
  on_top_of: chair 4
  at: [5.275, 12.175]
- name: on chair 5
  on_top_of: chair 5
  at: [5.275, 13.675]
- name: inside cabinet 6
  inside: cabinet 6
  at: [2.05, 12.3]
  level: 0
- name: on cabinet 6
  on_top_of: cabinet 6
  at: [2.05, 12.3]
- name: on shelf 8, board 2
  on_top_of: shelf 8
  at: [4.975, 15.625]
  level: 1
- name: on couch 6
  on_top_of: couch 6
  at: [8.574, 13.475]
- name: under couch 6
  under: couch 6
  at: [8.537, 13.475]
- name: behind couch 6
  behind: couch 6
  at: [7.937, 14.05]
- name: on coffee table 4
  on_top_of: coffee table 4
  at: [10.685, 13.161]
- name: under coffee table 4
  under: coffee table 4
  at: [10.325, 13.2]
- name: on shelf 9, board 2
  on_top_of: shelf 9
  at: [10.55, 11.375]
  level: 1
- name: on shelf 9, board 3
  on_top_of: shelf 9
  at: [10.55, 11.375]
  level: 2
- name: inside cabinet 7
  inside: cabinet 7
  at: [10.725, 15.575]
  level: 0
- name: on cabinet 7
  on_top_of: cabinet 7
  at: [10.725, 15.575]
- name: on table 2
  on_top_of: table 2
  at: [14.389, 13.645]
- name: under table 2
  under: table 2
  at: [14.85, 13.75]
- name: on chair 6
  on_top_of: chair 6
  at: [14.8, 12.975]
- name: on chair 7
  on_top_of: chair 7
  at: [14.8, 14.525]
- name: on chair 8
  on_top_of: chair 8
  at: [15.875, 13.75]
- name: inside cabinet 8
  inside: cabinet 8
  at: [17.675, 15.325]
  level: 0
- name: on cabinet 8
  on_top_of: cabinet 8
  at: [17.675, 15.325]
- name: on shelf 10, board 2
  on_top_of: shelf 10
  at: [14.3, 11.425]
  level: 1
- name: on shelf 10, board 3
  on_top_of: shelf 10
  at: [14.3, 11.425]
  level: 2
- name: on couch 7
  on_top_of: couch 7
  at: [4.35, 21.487]
- name: under couch 7
  under: couch 7
  at: [4.35, 21.518]
- name: behind couch 7
  behind: couch 7
  at: [5.1, 22.118]
- name: on coffee table 5
  on_top_of: coffee table 5
  at: [4.614, 19.001]
- name: under coffee table 5
  under: coffee table 5
  at: [4.625, 19.125]
- name: on shelf 11, board 2
  on_top_of: shelf 11
  at: [1.975, 20.025]
  level: 1
- name: on shelf 11, board 3
  on_top_of: shelf 11
  at: [1.975, 20.025]
  level: 2
- name: on shelf 11, board 4
  on_top_of: shelf 11
  at: [1.975, 20.025]
  level: 3
- name: on counter 2
  on_top_of: counter 2
  at: [7.573, 22.0]
- name: on table 3
  on_top_of: table 3
  at: [7.752, 19.759]
- name: under table 3
  under: table 3
  at: [7.775, 19.95]
- name: on chair 9
  on_top_of: chair 9
  at: [7.725, 19.175]
- name: on chair 10
  on_top_of: chair 10
  at: [7.725, 20.725]
- name: on chair 11
  on_top_of: chair 11
  at: [8.725, 19.95]
- name: inside cabinet 9
  inside: cabinet 9
  at: [7.225, 17.9]
  level: 0
- name: on cabinet 9
  on_top_of: cabinet 9
  at: [7.225, 17.9]
- name: on desk 3
  on_top_of: desk 3
  at: [11.486, 21.744]
- name: under desk 3
  under: desk 3
  at: [11.975, 21.925]
- name: on chair 12
  on_top_of: chair 12
  at: [11.925, 21.225]
- name: on shelf 12, board 2
  on_top_of: shelf 12
  at: [10.075, 20.7]
  level: 1
- name: on shelf 12, board 3
  on_top_of: shelf 12
  at: [10.075, 20.7]
  level: 2
- name: on shelf 12, board 4
  on_top_of: shelf 12
  at: [10.075, 20.7]
  level: 3
- name: on desk 4
  on_top_of: desk 4
  at: [14.003, 21.163]
- name: under desk 4
  under: desk 4
  at: [14.025, 21.375]
- name: on chair 13
  on_top_of: chair 13
  at: [14.625, 21.375]
- name: on shelf 13, board 2
  on_top_of: shelf 13
  at: [17.75, 18.55]
  level: 1
- name: on couch 8
  on_top_of: couch 8
  at: [16.725, 21.386]
- name: under couch 8
  under: couch 8
  at: [16.725, 21.418]
- name: behind couch 8
  behind: couch 8
  at: [17.45, 22.068]
- name: inside cabinet 10
  inside: cabinet 10
  at: [14.175, 17.9]
  level: 0
- name: on cabinet 10
  on_top_of: cabinet 10
  at: [14.175, 17.9]
placements:
- {cat: 'on shelf 4, board 2', mug: behind couch 8, duck: on couch 2}
- {cat: 'on shelf 9, board 2', mug: on cabinet 3, duck: on couch 5}
- {cat: on chair 7, mug: under desk 3, duck: on couch 5}
surfaces:
- min: [4.0, 0.1]
  max: [5.2, 0.65]
  on_top_of: desk 1
- min: [11.05, 2.2]
  max: [11.7, 2.6]
  on_top_of: coffee table 1
- min: [15.35, 3.2]
  max: [16.2, 3.55]
  on_top_of: coffee table 2
- min: [7.45, 8.2]
  max: [8.1, 8.5]
  on_top_of: coffee table 3
- min: [11.6, 10.55]
  max: [12.75, 11.0]
  on_top_of: desk 2
- min: [4.8, 12.6]
  max: [5.85, 13.25]
  on_top_of: table 1
- min: [9.9, 13.0]
  max: [10.75, 13.4]
  on_top_of: coffee table 4
- min: [14.2, 13.4]
  max: [15.5, 14.1]
  on_top_of: table 2
- min: [4.3, 18.95]
  max: [4.95, 19.3]
  on_top_of: coffee table 5
- min: [7.2, 19.6]
  max: [8.35, 20.3]
  on_top_of: table 3
- min: [11.35, 21.65]
  max: [12.6, 22.2]
  on_top_of: desk 3
- min: [13.8, 20.8]
  max: [14.25, 21.95]
  on_top_of: desk 4
distractors: 6
start:
  position: [2.55, 5.575]
  height: 1.0
  yaw: 0.0
  pitch: 20.0
search_region:
  min: [0.0, 0.0, 0.0]
  max: [17.95, 22.3, 1.5]
