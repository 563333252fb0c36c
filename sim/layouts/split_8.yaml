# Split 8 x 8 m: two long barriers, open at alternate ends, turn the trip from the
# bottom to the top into a zig-zag (travel end to end is strongly restricted).
name: split_8
description: Split 8 x 8 m, two barriers with 1 m gaps at alternate ends.
size: [8.0, 8.0]
wall_thickness: 0.1
walls:
  - {from: [0.0, 2.7], to: [6.95, 2.7]}
  - {from: [1.05, 5.3], to: [8.0, 5.3]}
obstacles:
  - {min: [3.6, 3.7], max: [4.4, 4.3]}
features:
  - {id: 1, at: [7.5, 2.7], kind: entrance}
  - {id: 2, at: [0.5, 5.3], kind: entrance}
  - {id: 3, at: [4.0, 1.35], kind: landmark}
  - {id: 4, at: [4.0, 6.65], kind: landmark}
spawn:
  - {min: [0.3, 0.3], max: [7.7, 2.4]}
  - {min: [0.3, 3.0], max: [7.7, 5.0]}
  - {min: [0.3, 5.6], max: [7.7, 7.7]}
