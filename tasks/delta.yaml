# yaml-language-server: $schema=../schemas/task.schema.json
#
# DELTA benchmark (paper Section V-B, Fig. 5): a delta robot picks three boxes from rotating
# carriers and puts each onto a moving conveyor. Closed kinematic chains + a time-variant
# environment: to pick or place, the cup must move with the carrier or the belt.
#
# Layout (world frame, z up, floor at z = 0):
#   - the delta hangs from a frame 1.2 m above the floor, robot axis = world z axis;
#   - three turntables (carriers, top at z = 0.22) stand on the +y side at 0.28 m from the axis,
#     at azimuth 30, 90 and 150 deg; each carries one box 5-6 cm off its centre;
#   - the conveyor (top at z = 0.22, 0.2 m wide) runs along +x at y = -0.3.
# The cup face then works at z = 0.28 (box tops), where the delta reaches a disc of ~0.44 m.
#
# DoF: 13 robot joints (3 shoulders, 6 passive elbow joints, 3 passive wrist joints, the tool
# axis) + 3 boxes x 6 = 31. Closures remove 2 x 3 (loops) + 3 (platform_level) of them.
name: delta
description: >
  A delta robot with a suction cup moves three boxes from rotating carriers onto a moving
  conveyor belt.
robots:
  - name: delta
    # Kinematics and dimensions: see the header of the URDF (R 0.20, L 0.35, l 0.80, r 0.06).
    urdf: {path: models/delta/delta.urdf}
    base: {xyz: [0, 0, 1.2]}
    joints:
      # velocity limits come from the URDF (shoulders 3 rad/s, passive joints 10 rad/s)
      limits: {acceleration: 6.0}
    grippers:
      - {name: cup, frame: suction_cup}   # z axis points down, out of the cup face

frames:
  # Turntables: each frame is the carrier's top face centre; it spins about world z
  # (angular.center defaults to the frame origin), so a box resting on it moves on a circle.
  - {name: carrier1, xyz: [0.2425, 0.14, 0.22], motion: {angular: {axis: [0, 0, 1], rate: 0.3}}}
  - {name: carrier2, xyz: [0.0, 0.28, 0.22], motion: {angular: {axis: [0, 0, 1], rate: -0.4}}}
  - {name: carrier3, xyz: [-0.2425, 0.14, 0.22], motion: {angular: {axis: [0, 0, 1], rate: 0.25}}}
  # Conveyor belt top surface: translates along +x at 5 cm/s. Its x position on the belt is
  # left free in the placement region below (the frame itself keeps moving away).
  - {name: belt, xyz: [0.0, -0.3, 0.22], motion: {linear: {velocity: [0.05, 0, 0]}}}

objects:
  # Three equal boxes, 7 x 5 x 6 cm; the object frame is the box centre.
  # Each rests on its own carrier (5-6 cm off the turntable centre, any yaw) at the start and
  # must end anywhere on the belt, across its width.
  - name: box1
    joint: {type: free}
    geometry: [{box: [0.07, 0.05, 0.06]}]
    handles:
      - {name: top, xyz: [0, 0, 0.03], rpy: [3.14159265, 0, 0]}   # top face, z into the box
    placements:
      on_carrier: {surface: carrier1, support: [carrier1_disc], offset: {xyz: [0, 0, 0.03]},
                   region: {x: [0.05, 0.06], y: [-0.01, 0.01]}}
      on_belt: {surface: belt, support: [conveyor], offset: {xyz: [0, 0, 0.03]}, region: {y: [-0.06, 0.06]}}
  - name: box2
    joint: {type: free}
    geometry: [{box: [0.07, 0.05, 0.06]}]
    handles:
      - {name: top, xyz: [0, 0, 0.03], rpy: [3.14159265, 0, 0]}
    placements:
      on_carrier: {surface: carrier2, support: [carrier2_disc], offset: {xyz: [0, 0, 0.03]},
                   region: {x: [0.05, 0.06], y: [-0.01, 0.01]}}
      on_belt: {surface: belt, support: [conveyor], offset: {xyz: [0, 0, 0.03]}, region: {y: [-0.06, 0.06]}}
  - name: box3
    joint: {type: free}
    geometry: [{box: [0.07, 0.05, 0.06]}]
    handles:
      - {name: top, xyz: [0, 0, 0.03], rpy: [3.14159265, 0, 0]}
    placements:
      on_carrier: {surface: carrier3, support: [carrier3_disc], offset: {xyz: [0, 0, 0.03]},
                   region: {x: [0.05, 0.06], y: [-0.01, 0.01]}}
      on_belt: {surface: belt, support: [conveyor], offset: {xyz: [0, 0, 0.03]}, region: {y: [-0.06, 0.06]}}

grasps:
  # The cup face on the box top, centred; both z axes point down. The tool axis (tool_rot,
  # continuous) matches the box's yaw, so the grasp is rigid.
  - {name: suck1, gripper: delta/cup, handle: box1/top, contacts: [delta/tool]}
  - {name: suck2, gripper: delta/cup, handle: box2/top, contacts: [delta/tool]}
  - {name: suck3, gripper: delta/cup, handle: box3/top, contacts: [delta/tool]}

loops:
  # Close legs 2 and 3 on the platform (leg 1 carries the platform in the URDF tree).
  - {name: leg2_closure, a: delta/forearm_2_tip, b: delta/platform_j2, type: point}
  - {name: leg3_closure, a: delta/forearm_3_tip, b: delta/platform_j3, type: point}

constraints:
  # Platform level, in every mode (no `when`). A real delta keeps its platform parallel to the
  # base through the parallelogram forearms; URDF trees and point loops cannot express that
  # (the URDF has one rod per leg and a passive spherical wrist on leg 1), so it is stated
  # here as an always-active orientation equality. With it, the three point-on-rod-length
  # conditions (leg 1 in the tree, legs 2 and 3 as loops) give exactly the delta's kinematics:
  # 3 translations of the platform, plus the tool axis.
  - name: platform_level
    orientation: {frame: delta/platform, relative_to: delta/base_link, rpy: [0, 0, 0], max_angle: 0.0}

obstacles:
  # Turntable discs ride on the carrier frames; their posts and the belt body stand still.
  - {name: carrier1_disc, parent: carrier1, geometry: [{cylinder: [0.1, 0.02], xyz: [0, 0, -0.01]}]}
  - {name: carrier2_disc, parent: carrier2, geometry: [{cylinder: [0.1, 0.02], xyz: [0, 0, -0.01]}]}
  - {name: carrier3_disc, parent: carrier3, geometry: [{cylinder: [0.1, 0.02], xyz: [0, 0, -0.01]}]}
  - name: carrier_posts
    geometry:
      - {cylinder: [0.03, 0.2], xyz: [0.2425, 0.14, 0.1]}
      - {cylinder: [0.03, 0.2], xyz: [0.0, 0.28, 0.1]}
      - {cylinder: [0.03, 0.2], xyz: [-0.2425, 0.14, 0.1]}
  - name: conveyor
    # 3 m long so placed boxes ride on it for the whole 60 s episode
    geometry: [{box: [3.0, 0.2, 0.22], xyz: [0.9, -0.3, 0.11]}]

collision:
  margin: 0.01
  # Contacts are declared where they happen: the cup in each grasp's `contacts`, the
  # carriers and the conveyor in each placement's `support`.

rules: {max_held: 1}   # 2^3 + 3 * 2^2 = 20 modes

start:
  mode: {box1: on_carrier, box2: on_carrier, box3: on_carrier}
  # Nominal start: platform centred 0.7 m below the base (cup 10 cm above the box tops),
  # loops closed and platform level (inverse kinematics, elbow-out branch).
  q:
    delta/shoulder_1: 0.1816
    delta/elbow_1_pitch: 0.4686
    delta/elbow_1_yaw: 0.0
    delta/shoulder_2: 0.1816
    delta/elbow_2_pitch: 0.4686
    delta/elbow_2_yaw: 0.0
    delta/shoulder_3: 0.1816
    delta/elbow_3_pitch: 0.4686
    delta/elbow_3_yaw: 0.0
    delta/wrist_x: 0.0
    delta/wrist_y: -0.6502
    delta/wrist_z: 0.0
    delta/tool_rot: 0.0
goal:
  mode: {box1: on_belt, box2: on_belt, box3: on_belt}
