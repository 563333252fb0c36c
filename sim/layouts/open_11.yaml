# Open 11 x 11 m arena: the baseline with no partitions.
name: open_11
description: Open 11 x 11 m arena (baseline), three small obstacles and five landmarks.
size: [11.0, 11.0]
wall_thickness: 0.1
walls: []
obstacles:
  - {min: [3.0, 7.5], max: [3.7, 8.2]}
  - {min: [7.4, 3.0], max: [8.1, 3.7]}
  - {min: [7.6, 7.6], max: [8.2, 8.2]}
features:
  - {id: 1, at: [5.5, 5.5], kind: landmark}
  - {id: 2, at: [2.0, 2.0], kind: landmark}
  - {id: 3, at: [9.0, 2.0], kind: landmark}
  - {id: 4, at: [2.0, 9.0], kind: landmark}
  - {id: 5, at: [9.0, 9.0], kind: landmark}
spawn:
  - {min: [0.3, 0.3], max: [10.7, 10.7]}
