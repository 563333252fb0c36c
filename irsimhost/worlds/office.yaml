# An office of 10 x 8 m for IR-SIM (https://github.com/hanruihua/ir-sim): a corridor
# along the middle (y 3.0 to 4.6), three rooms below it and two above, each entered by
# a 1 m door, and a few desks. Four differential-drive robots of Pioneer size (0.2 m
# radius, 0.5 m/s, 1.5 rad/s), each with a 360-degree 2D lidar at its centre, from
# which the groundcomm host derives its 16-transducer sonar ring.
#
# IR-SIM reads `world`, `robot` and `obstacle`, and hands `custom` back untouched: the
# groundcomm host (irsimhost) reads the markers and the goal from `custom.groundcomm`,
# since IR-SIM has no notion of a fiducial marker.
world:
  width: 10
  height: 8
  step_time: 0.1          # one IR-SIM step per control step: the port's 10 Hz (PORT-2)
  # rigid-body contacts: a robot that drives into a wall stalls against it and can back
  # away ("stop", IR-SIM's default, would freeze it for good at the first touch)
  collision_mode: contact

robot:
  - number: 4
    distribution: {name: manual}
    kinematics: {name: diff}
    shape: {name: circle, radius: 0.2}
    state:
      - [1.5, 1.5, 0.0]        # robot_0, the left room below the corridor
      - [5.0, 1.2, 1.5708]     # robot_1, the middle room below
      - [2.5, 6.4, -1.5708]    # robot_2, the left room above
      - [7.5, 6.4, 3.1416]     # robot_3, the right room above
    vel_min: [-0.5, -1.5]
    vel_max: [0.5, 1.5]
    color: cycle
    sensors:
      # 120 beams all round (3 degrees apart: ten in each 30-degree sonar cone), ranges
      # from the robot's centre; 5.2 m is the sonar's 5 m from the body plus the radius
      - {name: lidar2d, range_min: 0.05, range_max: 5.2, angle_range: 6.2308254, number: 120}
    plot: {show_trajectory: true}

obstacle:
  # Walls, 0.1 m thick, as rectangles centred on their line: state [x, y, heading].
  - number: 17
    distribution: {name: manual}
    static: true
    color: k
    shape:
      - {name: rectangle, length: 10.1, width: 0.1}   # outer, south
      - {name: rectangle, length: 10.1, width: 0.1}   # outer, north
      - {name: rectangle, length: 8.1, width: 0.1}    # outer, west
      - {name: rectangle, length: 8.1, width: 0.1}    # outer, east
      - {name: rectangle, length: 3.0, width: 0.1}    # between the south rooms, x = 3.5
      - {name: rectangle, length: 3.0, width: 0.1}    # between the south rooms, x = 6.5
      - {name: rectangle, length: 1.2, width: 0.1}    # corridor, south side: doors at
      - {name: rectangle, length: 2.3, width: 0.1}    #   x 1.2-2.2, 4.5-5.5, 7.8-8.8
      - {name: rectangle, length: 2.3, width: 0.1}
      - {name: rectangle, length: 1.2, width: 0.1}
      - {name: rectangle, length: 2.0, width: 0.1}    # corridor, north side: doors at
      - {name: rectangle, length: 4.0, width: 0.1}    #   x 2.0-3.0 and 7.0-8.0
      - {name: rectangle, length: 2.0, width: 0.1}
      - {name: rectangle, length: 3.4, width: 0.1}    # between the north rooms, x = 5.0
      - {name: rectangle, length: 1.2, width: 0.6}    # desk, north-west room
      - {name: rectangle, length: 1.2, width: 0.6}    # desk, north-east room
      - {name: rectangle, length: 0.6, width: 1.0}    # desk, south-east room
    state:
      - [5.0, 0.0, 0.0]
      - [5.0, 8.0, 0.0]
      - [0.0, 4.0, 1.5708]
      - [10.0, 4.0, 1.5708]
      - [3.5, 1.5, 1.5708]
      - [6.5, 1.5, 1.5708]
      - [0.6, 3.0, 0.0]
      - [3.35, 3.0, 0.0]
      - [6.65, 3.0, 0.0]
      - [9.4, 3.0, 0.0]
      - [1.0, 4.6, 0.0]
      - [5.0, 4.6, 0.0]
      - [9.0, 4.6, 0.0]
      - [5.0, 6.3, 1.5708]
      - [1.2, 7.3, 0.0]
      - [8.6, 7.3, 0.0]
      - [9.5, 1.0, 0.0]

custom:
  groundcomm:
    # Feature markers (PORT-4, kind "feature"): one at each door, as in the project's
    # own office layouts. Positions are world metres; ids are the markers' numbers.
    markers:
      - {id: 1, at: [1.7, 3.0]}
      - {id: 2, at: [5.0, 3.0]}
      - {id: 3, at: [8.3, 3.0]}
      - {id: 4, at: [2.5, 4.6]}
      - {id: 5, at: [7.5, 4.6]}
    # The goal marker (kind "goal"): the host shows it when the task begins.
    goal: {id: 0, at: [8.2, 1.0]}
