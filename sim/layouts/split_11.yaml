# Split 11 x 11 m: three long barriers, open at alternate ends, make a serpentine
# from the bottom band to the top band, plus a stub wall in each of the middle bands.
name: split_11
description: Split 11 x 11 m, three barriers with 1.1 m gaps at alternate ends.
size: [11.0, 11.0]
wall_thickness: 0.1
walls:
  - {from: [0.0, 2.75], to: [9.85, 2.75]}
  - {from: [1.15, 5.5], to: [11.0, 5.5]}
  - {from: [0.0, 8.25], to: [9.85, 8.25]}
  - {from: [5.5, 2.75], to: [5.5, 4.0]}
  - {from: [5.5, 8.25], to: [5.5, 7.0]}
obstacles:
  - {min: [2.5, 1.0], max: [3.3, 1.6]}
  - {min: [7.5, 9.4], max: [8.3, 10.0]}
features:
  - {id: 1, at: [10.4, 2.75], kind: entrance}
  - {id: 2, at: [0.6, 5.5], kind: entrance}
  - {id: 3, at: [10.4, 8.25], kind: entrance}
  - {id: 4, at: [5.5, 4.6], kind: junction}
  - {id: 5, at: [5.5, 6.4], kind: junction}
spawn:
  - {min: [0.3, 0.3], max: [10.7, 2.45]}
  - {min: [0.3, 3.05], max: [10.7, 5.2]}
  - {min: [0.3, 5.8], max: [10.7, 7.95]}
  - {min: [0.3, 8.55], max: [10.7, 10.7]}
