# Hallway 8 x 8 m: a 1.4 m corridor across the middle, three rooms partitioned off
# on either side, each opening onto the corridor through one door.
name: hallway_8
description: Hallway 8 x 8 m, a central corridor with three rooms on each side.
size: [8.0, 8.0]
wall_thickness: 0.1
walls:
  - {from: [0.0, 3.3], to: [8.0, 3.3],
     doors: [{at: 1.35, width: 1.0}, {at: 4.0, width: 1.0}, {at: 6.65, width: 1.0}]}
  - {from: [0.0, 4.7], to: [8.0, 4.7],
     doors: [{at: 1.35, width: 1.0}, {at: 4.0, width: 1.0}, {at: 6.65, width: 1.0}]}
  - {from: [2.7, 0.0], to: [2.7, 3.3]}
  - {from: [5.3, 0.0], to: [5.3, 3.3]}
  - {from: [2.7, 4.7], to: [2.7, 8.0]}
  - {from: [5.3, 4.7], to: [5.3, 8.0]}
obstacles:
  - {min: [0.5, 0.5], max: [1.3, 1.1]}
  - {min: [6.4, 6.8], max: [7.4, 7.4]}
features:
  - {id: 1, at: [1.35, 3.3], kind: entrance}
  - {id: 2, at: [4.0, 3.3], kind: entrance}
  - {id: 3, at: [6.65, 3.3], kind: entrance}
  - {id: 4, at: [1.35, 4.7], kind: entrance}
  - {id: 5, at: [4.0, 4.7], kind: entrance}
  - {id: 6, at: [6.65, 4.7], kind: entrance}
  - {id: 7, at: [0.6, 4.0], kind: corridor}
  - {id: 8, at: [7.4, 4.0], kind: corridor}
spawn:
  - {min: [0.3, 0.3], max: [2.4, 3.0]}
  - {min: [3.0, 0.3], max: [5.0, 3.0]}
  - {min: [5.6, 0.3], max: [7.7, 3.0]}
  - {min: [0.3, 3.6], max: [7.7, 4.4]}
  - {min: [0.3, 5.0], max: [2.4, 7.7]}
  - {min: [3.0, 5.0], max: [5.0, 7.7]}
  - {min: [5.6, 5.0], max: [7.7, 7.7]}
