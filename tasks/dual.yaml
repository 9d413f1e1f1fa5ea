# yaml-language-server: $schema=../schemas/task.schema.json
#
# DUAL benchmark (paper Section V-B, Fig. 5): two arms hand a cube through a 30 cm x 30 cm
# window in a wall. The left arm picks the cube from the left table, both hold it in the
# window (handover), and the right arm puts it on the right table.
#
# Layout (world frame, z up, floor at z = 0):
#   - the wall is the plane x = 0 (4 cm thick, 1.4 m wide, 1 m high); the window spans
#     y in [-0.15, 0.15], z in [0.30, 0.60] (centre at z = 0.45);
#   - two Franka Panda arms stand on the floor 0.58 m either side of the wall, facing it;
#   - the left table (top at z = 0.15) is at x = -0.45, y = -0.40; the right one mirrors it
#     at x = 0.45, y = 0.40.
# DoF: 2 x 7 arm joints (fingers locked open) + cube 6 = 20.
name: dual
description: >
  Two Panda arms hand a 7 cm cube through a 30 cm x 30 cm window in a wall, from a table on
  one side to a table on the other.
robots:
  - name: left
    urdf: {package: example-robot-data, path: robots/panda_description/urdf/panda.urdf}
    base: {xyz: [-0.58, 0, 0]}                 # faces +x, towards the wall
    joints: &panda_joints
      active: [panda_joint1, panda_joint2, panda_joint3, panda_joint4,
               panda_joint5, panda_joint6, panda_joint7]
      # the gripper is not a degree of freedom of the task: fingers fixed fully open (8 cm)
      locked: {panda_finger_joint1: 0.04, panda_finger_joint2: 0.04}
      # slower than the URDF's 2.2-2.6 rad/s: at 200 Hz the constraints' third-order terms
      # (~|q̇|³) are what keeps a held cube off its grasp pose, and they shrink with speed
      limits: {velocity: 1.5, acceleration: 4.0}
    grippers:
      # panda_hand_tcp: between the finger tips, z = approach direction, fingers close along y
      - {name: hand, frame: panda_hand_tcp}
  - name: right
    urdf: {package: example-robot-data, path: robots/panda_description/urdf/panda.urdf}
    base: {xyz: [0.58, 0, 0], rpy: [0, 0, 3.14159265]}   # faces -x, towards the wall
    joints: *panda_joints
    grippers:
      - {name: hand, frame: panda_hand_tcp}

frames:
  # Table tops (surface frames: z is the surface normal).
  - {name: table_left, xyz: [-0.45, -0.40, 0.15]}
  - {name: table_right, xyz: [0.45, 0.40, 0.15]}

objects:
  - name: cube
    # The free joint's roll-pitch-yaw coordinates are singular at pitch ±90°, and the cube
    # ends turned by −90° about y (on_right below). Its joint frame is turned by −45° about
    # y, so the upright start and the turned end both sit at pitch ±45°, away from the
    # singularity. At rpy 0 the held cube's rpy rates and accelerations near the end
    # exceeded their bounds while the arms were within theirs, and the grasp gave way.
    joint: {type: free, rpy: [0, -0.78539816, 0]}
    geometry: [{box: [0.07, 0.07, 0.07]}]     # frame at the cube's centre
    # Two handles on two adjacent faces, so that both hands fit on the cube at once:
    # each handle frame is where the gripper's TCP goes, z pointing into the cube, y along
    # which the fingers close. The TCP sits 5 mm inside the face, the finger pads hold the
    # outer 1.5 cm of the cube.
    handles:
      - {name: top, xyz: [0, 0, 0.03], rpy: [3.14159265, 0, 0]}      # from +z, fingers on ±y
      - {name: side, xyz: [0.03, 0, 0], rpy: [0, -1.57079633, 0]}    # from +x, fingers on ±y
    placements:
      # Upright on the left table (top handle up), anywhere in the middle 20 cm, any yaw.
      on_left: {surface: table_left, support: [left_table], offset: {xyz: [0, 0, 0.035]},
                region: {x: [-0.1, 0.1], y: [-0.1, 0.1]}}
      # On the right table with the side face up: the right hand holds the side handle, so
      # it puts the cube down turned by 90 deg about the cube's y axis.
      on_right: {surface: table_right, support: [right_table], offset: {xyz: [0, 0, 0.035], rpy: [0, -1.57079633, 0]},
                 region: {x: [-0.1, 0.1], y: [-0.1, 0.1]}}
    max_grasps: 2                              # the handover holds it with both hands

grasps:
  # Each arm has one grasp (the TCP on the handle frame). The left hand only takes the top,
  # the right hand only the side; in the window both approach from above at about 45 deg.
  - {name: left_top, gripper: left/hand, handle: cube/top,
     contacts: [left/panda_leftfinger, left/panda_rightfinger]}
  - {name: right_side, gripper: right/hand, handle: cube/side,
     contacts: [right/panda_leftfinger, right/panda_rightfinger]}

obstacles:
  # The wall as four boxes around the window.
  - {name: wall_below, geometry: [{box: [0.04, 1.4, 0.30], xyz: [0, 0, 0.15]}]}
  - {name: wall_above, geometry: [{box: [0.04, 1.4, 0.40], xyz: [0, 0, 0.80]}]}
  - {name: wall_neg_y, geometry: [{box: [0.04, 0.55, 0.30], xyz: [0, -0.425, 0.45]}]}
  - {name: wall_pos_y, geometry: [{box: [0.04, 0.55, 0.30], xyz: [0, 0.425, 0.45]}]}
  # The tables: 30 x 30 cm, 15 cm high, hanging below their top-surface frames.
  - {name: left_table, parent: table_left, geometry: [{box: [0.3, 0.3, 0.15], xyz: [0, 0, -0.075]}]}
  - {name: right_table, parent: table_right, geometry: [{box: [0.3, 0.3, 0.15], xyz: [0, 0, -0.075]}]}

collision:
  # 1 cm: in the handover the two hands' finger pads are 1.4 cm apart.
  margin: 0.01
  # Contacts are declared where they happen: the fingers in each grasp's `contacts`, the
  # tables in each placement's `support`.

rules: {max_held: 1}   # one object at most; the cube may still be in both hands (max_grasps)

start:
  mode: {cube: on_left}
  # Nominal start: both arms in the Panda "ready" pose, hands 27 cm in front of the wall.
  q:
    left/panda_joint1: 0.0
    left/panda_joint2: -0.785
    left/panda_joint3: 0.0
    left/panda_joint4: -2.356
    left/panda_joint5: 0.0
    left/panda_joint6: 1.571
    left/panda_joint7: 0.785
    right/panda_joint1: 0.0
    right/panda_joint2: -0.785
    right/panda_joint3: 0.0
    right/panda_joint4: -2.356
    right/panda_joint5: 0.0
    right/panda_joint6: 1.571
    right/panda_joint7: 0.785
    # the cube upright at the centre of the left table (top at z = 0.15, cube 7 cm)
    cube/x: -0.45
    cube/y: -0.40
    cube/z: 0.185
goal:
  mode: {cube: on_right}
