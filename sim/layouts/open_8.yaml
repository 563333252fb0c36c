# Open 8 x 8 m arena: the baseline with no partitions. Free space is the box
# [0, 8] x [0, 8]; the boundary walls are implied by `size`.
name: open_8
description: Open 8 x 8 m arena (baseline), two small obstacles and five landmarks.
size: [8.0, 8.0]
wall_thickness: 0.1
walls: []
obstacles:
  - {min: [2.2, 5.4], max: [2.8, 6.0]}
  - {min: [5.2, 2.0], max: [5.8, 2.6]}
features:
  - {id: 1, at: [4.0, 4.0], kind: landmark}
  - {id: 2, at: [1.5, 1.5], kind: landmark}
  - {id: 3, at: [6.5, 1.5], kind: landmark}
  - {id: 4, at: [1.5, 6.5], kind: landmark}
  - {id: 5, at: [6.5, 6.5], kind: landmark}
spawn:
  - {min: [0.3, 0.3], max: [7.7, 7.7]}
