# yaml-language-server: $schema=../schemas/task.schema.json
#
# The small default task: a UR5 opens a lever that stands behind a low wall.
# The lever turns about the world y axis; "closed" leans it towards the robot, "open" away.
name: lever
description: A UR5 pushes a lever from closed to open, reaching over a low wall.
robots:
  - name: arm
    urdf: {package: example-robot-data, path: robots/ur_description/urdf/ur5_robot.urdf}
    base: {xyz: [0, 0, 0]}
    joints:
      limits: {velocity: 1.5, acceleration: 4.0}
      # a table-mounted cell: the upper arm stays above the table, no joint wraps around
      overrides:
        shoulder_pan_joint: {position: [-3.14, 3.14]}
        shoulder_lift_joint: {position: [-3.14, 0.0]}
        elbow_joint: {position: [-3.14, 3.14]}
        wrist_1_joint: {position: [-3.14, 3.14]}
        wrist_2_joint: {position: [-3.14, 3.14]}
        wrist_3_joint: {position: [-3.14, 3.14]}
    grippers:
      - {name: hand, frame: tool0}
objects:
  - name: lever
    joint: {type: revolute, parent: world, xyz: [0.45, 0.15, 0.1], axis: [0, 1, 0],
            limits: [-1.2, 1.2], velocity: 2.0}
    geometry:
      - {box: [0.03, 0.03, 0.3], xyz: [0, 0, 0.15]}
    handles:
      - {name: grip, xyz: [0, 0, 0.28]}
    placements:
      closed: {q: [-0.6]}
      open: {q: [0.6]}
grasps:
  # tool z axis pointing down onto the handle, 5 cm above it
  - {gripper: arm/hand, handle: lever/grip, xyz: [0, 0, 0.05], rpy: [3.14159265, 0, 0]}
obstacles:
  - name: wall
    geometry:
      - {box: [0.04, 0.6, 0.2], xyz: [0.3, 0.15, 0.1]}
collision: {margin: 0.02}
rules: {max_held: 1}
start:
  mode: {lever: closed}
  # elbow up, wrist pointing down: away from the wrist singularity at wrist_2 = 0
  q: {arm/shoulder_pan_joint: 0.3, arm/shoulder_lift_joint: -1.57, arm/elbow_joint: 1.57,
      arm/wrist_1_joint: -1.57, arm/wrist_2_joint: -1.57, arm/wrist_3_joint: 0.0}
goal: {mode: {lever: open}}
