# yaml-language-server: $schema=../schemas/task.schema.json
#
# PR2 benchmark (paper Section V-B, Fig. 1): a PR2 on a mobile base opens a cabinet door,
# then turns a lever and a valve that are mounted inside the cabinet, behind the door.
# While it holds the door, the lever or the valve, its head camera points at that object's
# handle. Not pick-and-place: all three objects are revolute joints with two rest states.
#
# Layout (world frame, z up, floor at z = 0; the PR2 starts at the origin facing +x):
#   - a wall cabinet on a stand: front face at x = 0.90, interior x 0.90..1.30,
#     y -0.40..0.40, z 0.60..1.30;
#   - the door closes the front; hinge on the +y edge (x 0.89, y 0.42), opening outwards
#     (negative angle) towards the robot; handle bar near the free (-y) edge at z 0.95;
#   - the lever (left half, y 0.2) and the valve (right half, y -0.2) are on the back wall.
#     With the door closed neither can be reached.
# Grippers are fixed per object, as in the paper: door and valve right hand, lever left hand.
#
# DoF: planar base 3 + torso 1 + 2 arms x 7 + head 2 = 20 robot, + 3 objects x 1 = 23.
# Modes: 3 objects with 2 placements and 1 grasp, one held at a time: 2^3 + 3 * 2^2 = 20.
name: pr2
description: >
  A PR2 opens a cabinet door, then a lever and a valve inside the cabinet, looking at the
  object it manipulates.
robots:
  - name: pr2
    urdf: {package: example-robot-data, path: robots/pr2_description/urdf/pr2.urdf}
    # Planar mobile base in front of base_footprint: x, y (m), yaw (rad) in the floor plane.
    base:
      joint: planar
      xyz: [0, 0, 0]
      limits: {x: [-1.5, 0.7], y: [-1.2, 1.2], yaw: [-3.14159265, 3.14159265],
               velocity: 0.5, acceleration: 1.0}
    joints:
      active:
        - torso_lift_joint
        - r_shoulder_pan_joint
        - r_shoulder_lift_joint
        - r_upper_arm_roll_joint
        - r_elbow_flex_joint
        - r_forearm_roll_joint
        - r_wrist_flex_joint
        - r_wrist_roll_joint
        - l_shoulder_pan_joint
        - l_shoulder_lift_joint
        - l_upper_arm_roll_joint
        - l_elbow_flex_joint
        - l_forearm_roll_joint
        - l_wrist_flex_joint
        - l_wrist_roll_joint
        - head_pan_joint
        - head_tilt_joint
      # Everything else is locked: the laser tilt at 0, the grippers half open (0.25 rad on
      # the finger and finger-tip joints, which the URDF couples 1:1 by <mimic>; the
      # parallel-link joints carry no collision geometry and stay at 0).
      locked:
        r_gripper_l_finger_joint: 0.25
        r_gripper_r_finger_joint: 0.25
        r_gripper_l_finger_tip_joint: 0.25
        r_gripper_r_finger_tip_joint: 0.25
        l_gripper_l_finger_joint: 0.25
        l_gripper_r_finger_joint: 0.25
        l_gripper_l_finger_tip_joint: 0.25
        l_gripper_r_finger_tip_joint: 0.25
      # Joints are slowed to 1.5 rad/s from the URDF's 2.1-3.6 (as the dual task's Pandas):
      # the grasp and pointing rows have velocity-product terms (~|q̇|²) that at full URDF
      # speed exceeded what the joints can brake through a grasp. Measured on the safety
      # protocol's failing episodes: 5 of 5 failed at URDF speeds (worst 0.058, grasps given
      # way); at 1.5 rad/s no grasp gave way (one camera-cone overshoot of 1.4e-3 was left). The torso keeps the URDF's 0.013 m/s (as on the real robot), with its
      # acceleration bound lowered to match; the head (URDF: 6 and 5 rad/s) is slowed to
      # 1 rad/s: the camera's pointing cone alone overshot at 1.4 rad/s of head pan.
      limits: {acceleration: 4.0, velocity: 1.5}
      overrides:
        torso_lift_joint: {acceleration: 0.1, velocity: 0.013}
        head_pan_joint: {velocity: 1.0}
        head_tilt_joint: {velocity: 1.0}
    grippers:
      # *_gripper_tool_frame: between the finger tips, x = approach direction, the fingers
      # close along y.
      - {name: r_hand, frame: r_gripper_tool_frame}
      - {name: l_hand, frame: l_gripper_tool_frame}

objects:
  - name: door
    # frame on the hinge line at the door's bottom edge; z up; closed = 0, opens outwards
    joint: {type: revolute, xyz: [0.89, 0.42, 0.60], axis: [0, 0, 1], limits: [-1.8, 0.0],
            velocity: 1.0}
    geometry:
      - {box: [0.02, 0.84, 0.70], xyz: [-0.01, -0.42, 0.35]}          # the panel
      - {cylinder: [0.012, 0.16], xyz: [-0.06, -0.68, 0.35]}          # vertical handle bar
      - {box: [0.05, 0.015, 0.015], xyz: [-0.035, -0.68, 0.42]}       # bar standoffs
      - {box: [0.05, 0.015, 0.015], xyz: [-0.035, -0.68, 0.28]}
    handles:
      # on the bar, x into the door (approach), y across the bar (finger closing direction)
      - {name: grip, xyz: [-0.06, -0.68, 0.35]}
    placements:
      closed: {q: [0.0]}
      open: {q: [-1.6]}            # 92 deg: the panel clears the front (the lever is reachable)
  - name: lever
    # pivot on the back wall, turning about y; the stick points at the robot (-x) and tilts
    # down (closed) or up (open)
    joint: {type: revolute, xyz: [1.29, 0.2, 0.95], axis: [0, 1, 0], limits: [-0.8, 0.8],
            velocity: 1.0}
    geometry:
      - {box: [0.25, 0.025, 0.025], xyz: [-0.125, 0, 0]}
      - {sphere: 0.025, xyz: [-0.25, 0, 0]}                            # knob
    handles:
      - {name: grip, xyz: [-0.25, 0, 0]}      # the knob, approached along the stick (+x)
    placements:
      closed: {q: [-0.6]}
      open: {q: [0.6]}
  - name: valve
    # hand wheel in front of the back wall, turning about the wall normal (x); the knob on its
    # rim points at the robot
    joint: {type: revolute, xyz: [1.27, -0.2, 0.95], axis: [1, 0, 0], limits: [-0.5, 2.0],
            velocity: 1.5}
    geometry:
      - {cylinder: [0.1, 0.02], rpy: [0, 1.57079633, 0]}               # wheel (radius 10 cm)
      - {cylinder: [0.015, 0.03], xyz: [0.02, 0, 0], rpy: [0, 1.57079633, 0]}   # hub
      - {cylinder: [0.012, 0.06], xyz: [-0.04, 0, 0.09], rpy: [0, 1.57079633, 0]}  # knob
    handles:
      - {name: grip, xyz: [-0.05, 0, 0.09]}   # the knob, approached along its axis (+x)
    placements:
      closed: {q: [0.0]}
      open: {q: [1.57]}            # a quarter turn

grasps:
  # The tool frame on the handle frame (identity pose): approach along the handle's x.
  - {name: door_grasp, gripper: pr2/r_hand, handle: door/grip}
  - {name: lever_grasp, gripper: pr2/l_hand, handle: lever/grip}
  - {name: valve_grasp, gripper: pr2/r_hand, handle: valve/grip}

constraints:
  # The head camera (wide stereo, optical frame: z along the view direction) points at the
  # handle of the object being manipulated, within about 11 deg.
  - name: look_at_door
    pointing: {frame: pr2/wide_stereo_optical_frame, axis: z, target: door/grip, max_angle: 0.2}
    when: {holding: [door]}
  - name: look_at_lever
    pointing: {frame: pr2/wide_stereo_optical_frame, axis: z, target: lever/grip, max_angle: 0.2}
    when: {holding: [lever]}
  - name: look_at_valve
    pointing: {frame: pr2/wide_stereo_optical_frame, axis: z, target: valve/grip, max_angle: 0.2}
    when: {holding: [valve]}

obstacles:
  - name: cabinet
    geometry:
      - {box: [0.42, 0.84, 0.60], xyz: [1.11, 0, 0.30]}      # stand; its top is the floor
      - {box: [0.02, 0.84, 0.72], xyz: [1.31, 0, 0.96]}      # back wall (inner face x 1.30)
      - {box: [0.42, 0.02, 0.72], xyz: [1.11, 0.41, 0.96]}   # side walls
      - {box: [0.42, 0.02, 0.72], xyz: [1.11, -0.41, 0.96]}
      - {box: [0.42, 0.84, 0.02], xyz: [1.11, 0, 1.31]}      # top

collision:
  margin: 0.02
  # The two arms must not tangle (the paper's failure mode for the planner): check left arm
  # against right arm links, without turning on full self-collision.
  include:
    - [pr2/l_upper_arm_link, pr2/r_upper_arm_link]
    - [pr2/l_upper_arm_link, pr2/r_forearm_link]
    - [pr2/l_upper_arm_link, pr2/r_gripper_palm_link]
    - [pr2/l_forearm_link, pr2/r_upper_arm_link]
    - [pr2/l_forearm_link, pr2/r_forearm_link]
    - [pr2/l_forearm_link, pr2/r_gripper_palm_link]
    - [pr2/l_gripper_palm_link, pr2/r_upper_arm_link]
    - [pr2/l_gripper_palm_link, pr2/r_forearm_link]
    - [pr2/l_gripper_palm_link, pr2/r_gripper_palm_link]
  # The fingers touch the handles by design (excluded in every mode; the DSL has no
  # per-mode exclusion). The door hinge touches the cabinet.
  exclude:
    - [pr2/r_gripper_l_finger_tip_link, door]
    - [pr2/r_gripper_r_finger_tip_link, door]
    - [pr2/r_gripper_l_finger_link, door]
    - [pr2/r_gripper_r_finger_link, door]
    - [pr2/l_gripper_l_finger_tip_link, lever]
    - [pr2/l_gripper_r_finger_tip_link, lever]
    - [pr2/l_gripper_l_finger_link, lever]
    - [pr2/l_gripper_r_finger_link, lever]
    - [pr2/r_gripper_l_finger_tip_link, valve]
    - [pr2/r_gripper_r_finger_tip_link, valve]
    - [pr2/r_gripper_l_finger_link, valve]
    - [pr2/r_gripper_r_finger_link, valve]
    - [door, cabinet]
    - [lever, cabinet]
    - [valve, cabinet]

rules: {max_held: 1}

start:
  mode: {door: closed, lever: closed, valve: closed}
  # Nominal start: torso half up, head level, arms folded. (The base starts at its pose above, x = y =
  # yaw = 0; start.q cannot name the planar base coordinates.)
  q:
    pr2/torso_lift_joint: 0.15
    pr2/head_pan_joint: 0.0
    pr2/head_tilt_joint: 0.3
    # arms folded up beside the head (at 0 they stretch out through the closed door)
    pr2/l_shoulder_pan_joint: 0.6
    pr2/l_elbow_flex_joint: -1.8
    pr2/l_wrist_flex_joint: -0.6
    pr2/r_shoulder_pan_joint: -0.6
    pr2/r_elbow_flex_joint: -1.8
    pr2/r_wrist_flex_joint: -0.6
goal:
  mode: {door: open, lever: open, valve: open}
