# Office 11 x 11 m: a 3 x 3 grid of rooms (about 3.7 m square) joined by nine 1 m
# doors, so that some rooms are reached only through others; desks in four rooms.
name: office_11
description: Office 11 x 11 m, nine rooms joined by nine doors, desks in four rooms.
size: [11.0, 11.0]
wall_thickness: 0.1
walls:
  - {from: [0.0, 3.7], to: [11.0, 3.7], doors: [{at: 1.8, width: 1.0}, {at: 9.2, width: 1.0}]}
  - {from: [0.0, 7.3], to: [11.0, 7.3], doors: [{at: 5.5, width: 1.0}, {at: 9.2, width: 1.0}]}
  - {from: [3.7, 0.0], to: [3.7, 11.0],
     doors: [{at: 1.85, width: 1.0}, {at: 5.5, width: 1.0}, {at: 9.15, width: 1.0}]}
  - {from: [7.3, 0.0], to: [7.3, 11.0], doors: [{at: 1.85, width: 1.0}, {at: 9.15, width: 1.0}]}
obstacles:
  - {min: [0.6, 0.5], max: [1.8, 1.1]}
  - {min: [5.0, 5.0], max: [6.0, 6.0]}
  - {min: [9.0, 5.2], max: [10.4, 5.8]}
  - {min: [1.0, 9.8], max: [2.6, 10.4]}
features:
  - {id: 1, at: [1.8, 3.7], kind: doorway}
  - {id: 2, at: [9.2, 3.7], kind: doorway}
  - {id: 3, at: [5.5, 7.3], kind: doorway}
  - {id: 4, at: [9.2, 7.3], kind: doorway}
  - {id: 5, at: [3.7, 1.85], kind: doorway}
  - {id: 6, at: [3.7, 5.5], kind: doorway}
  - {id: 7, at: [3.7, 9.15], kind: doorway}
  - {id: 8, at: [7.3, 1.85], kind: doorway}
  - {id: 9, at: [7.3, 9.15], kind: doorway}
spawn:
  - {min: [0.3, 0.3], max: [3.4, 3.4]}
  - {min: [4.0, 0.3], max: [7.0, 3.4]}
  - {min: [7.6, 0.3], max: [10.7, 3.4]}
  - {min: [0.3, 4.0], max: [3.4, 7.0]}
  - {min: [4.0, 4.0], max: [7.0, 7.0]}
  - {min: [7.6, 4.0], max: [10.7, 7.0]}
  - {min: [0.3, 7.6], max: [3.4, 10.7]}
  - {min: [4.0, 7.6], max: [7.0, 10.7]}
  - {min: [7.6, 7.6], max: [10.7, 10.7]}
