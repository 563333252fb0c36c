# Office 8 x 8 m: four 4 x 4 m rooms around a central wall cross, each joined to
# its two neighbours by a 1 m door (like the partitioned domain of the paper's Fig 14.1).
# A door's `at` is the distance of its centre from the wall's `from` end.
name: office_8
description: Office 8 x 8 m, four rooms joined by four doors, a desk in two rooms.
size: [8.0, 8.0]
wall_thickness: 0.1
walls:
  - {from: [0.0, 4.0], to: [8.0, 4.0], doors: [{at: 1.6, width: 1.0}, {at: 6.4, width: 1.0}]}
  - {from: [4.0, 0.0], to: [4.0, 4.0], doors: [{at: 2.0, width: 1.0}]}
  - {from: [4.0, 4.0], to: [4.0, 8.0], doors: [{at: 2.2, width: 1.0}]}
obstacles:
  - {min: [0.8, 6.4], max: [1.8, 7.0]}
  - {min: [6.2, 0.9], max: [7.2, 1.5]}
features:
  - {id: 1, at: [1.6, 4.0], kind: doorway}
  - {id: 2, at: [6.4, 4.0], kind: doorway}
  - {id: 3, at: [4.0, 2.0], kind: doorway}
  - {id: 4, at: [4.0, 6.2], kind: doorway}
spawn:
  - {min: [0.3, 0.3], max: [3.7, 3.7]}
  - {min: [4.3, 0.3], max: [7.7, 3.7]}
  - {min: [0.3, 4.3], max: [3.7, 7.7]}
  - {min: [4.3, 4.3], max: [7.7, 7.7]}
