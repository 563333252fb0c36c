# Hallway 11 x 11 m: a 1.4 m corridor across the middle with a cross corridor at
# its centre, and rooms partitioned off on either side, each with one door.
name: hallway_11
description: Hallway 11 x 11 m, a T-shaped corridor system with six rooms on its sides.
size: [11.0, 11.0]
wall_thickness: 0.1
walls:
  - {from: [0.0, 4.8], to: [4.8, 4.8], doors: [{at: 1.6, width: 1.0}, {at: 3.6, width: 1.0}]}
  - {from: [6.2, 4.8], to: [11.0, 4.8], doors: [{at: 1.2, width: 1.0}, {at: 3.2, width: 1.0}]}
  - {from: [0.0, 6.2], to: [11.0, 6.2],
     doors: [{at: 1.8, width: 1.0}, {at: 5.5, width: 1.0}, {at: 9.2, width: 1.0}]}
  - {from: [4.8, 0.0], to: [4.8, 4.8]}
  - {from: [6.2, 0.0], to: [6.2, 4.8]}
  - {from: [2.6, 0.0], to: [2.6, 4.8]}
  - {from: [8.4, 0.0], to: [8.4, 4.8]}
  - {from: [3.7, 6.2], to: [3.7, 11.0]}
  - {from: [7.3, 6.2], to: [7.3, 11.0]}
obstacles:
  - {min: [0.6, 0.6], max: [1.6, 1.2]}
  - {min: [9.4, 9.6], max: [10.4, 10.2]}
  - {min: [5.0, 9.2], max: [6.0, 9.8]}
features:
  - {id: 1, at: [1.6, 4.8], kind: entrance}
  - {id: 2, at: [3.6, 4.8], kind: entrance}
  - {id: 3, at: [7.4, 4.8], kind: entrance}
  - {id: 4, at: [9.4, 4.8], kind: entrance}
  - {id: 5, at: [1.8, 6.2], kind: entrance}
  - {id: 6, at: [5.5, 6.2], kind: entrance}
  - {id: 7, at: [9.2, 6.2], kind: entrance}
  - {id: 8, at: [5.5, 5.5], kind: junction}
  - {id: 9, at: [5.5, 0.6], kind: corridor}
spawn:
  - {min: [0.3, 0.3], max: [2.3, 4.5]}
  - {min: [2.9, 0.3], max: [4.5, 4.5]}
  - {min: [5.1, 0.3], max: [5.9, 4.5]}
  - {min: [6.5, 0.3], max: [8.1, 4.5]}
  - {min: [8.7, 0.3], max: [10.7, 4.5]}
  - {min: [0.3, 5.1], max: [10.7, 5.9]}
  - {min: [0.3, 6.5], max: [3.4, 10.7]}
  - {min: [4.0, 6.5], max: [7.0, 10.7]}
  - {min: [7.6, 6.5], max: [10.7, 10.7]}
