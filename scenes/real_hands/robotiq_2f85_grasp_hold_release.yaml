# Robotiq's 2F-85 (../../../shared/hands/robotiq_2f_85, see README.md here), pointing
# down over a 50 x 40 x 60 mm, 100 g box on the table: one chain closes both pads on it
# together until both feel it, squeezes it with 4 N a pad, holds it 1.5 s (a pull of twice
# its weight upward in the middle of it) and opens.
#
# One motor, finger_joint [0, 0.725], drives both four-bar linkages through five mimic
# joints: the fingers `left` and `right` share the one dof, every phase commands both, and
# their J^T f sum on it. The base is fixed and the dof only closes the gripper, so it
# cannot lift the box: the pull stands in for carrying it. What the URDF needs:
# - joint_limits: three followers of multiplier -1 have the range [0, 0.8757] where their
#   leader takes them to [-0.725, 0]; as written the simulator holds them, and the
#   gripper, at 0 (the loader warns). The scene gives them [-0.8757, 0].
# - package_path: the meshes are package://robotiq_arg85_description/meshes/...
# - mesh.max_hull_vertices 512: the base link's hull has 408 vertices, the others 70-120.
# The URDF's tree leaves each linkage's loop open (the inner finger is not pinned to the
# outer one); the declared fingers list the outer knuckle and outer finger among their
# links, so that a contact on them is the finger's and they never collide with the inner
# finger where the real linkage is pinned (a finger's links do not collide).
# Pads: the inner finger's inner face, x = -7.8 mm of its frame, z 7 to 44 mm; declared
# centre z = 25 mm, normal -x (the pads stay parallel to the base). At q = 0 they are
# 78.5 mm apart; the URDF's right side is 0.5 mm shorter, so the right pad touches a
# centred box first. Closing, the pads swing down on an arc (8 mm over the box's 29 mm):
# the base is 0.183 m up so that they meet the box 35 mm over the table.
#
# Tuning: physics 4 kHz, 50 solver iterations, pad skin 5000 N/m, as the Franka's (at
# 1 kHz the pads' forces in Hold spread to 3.41 to 4.17 N; rigid pads, 3.76 to 4.36 N). The
# closing impedance is stiff along B's x only (400 N/m, 8 N s/m): a tip setpoint on a
# straight line would pull the arc back in z. The squeeze is normal_force toward the pads'
# centroid, 4 N s/m normal damping. Measured: both pads on the box all 1.5 s of Hold, at
# 3.72 to 4.29 N over its last second; the box moved up 0.04 mm by the pull, back at 30.0 mm and released. The
# pads' arc presses the box onto the table while they squeeze (the table carries about
# 3.4 N instead of the box's 1 N weight).
name: robotiq_2f85_grasp_hold_release
duration_s: 5.0
hand:
  urdf: ../../../shared/hands/robotiq_2f_85/robotiq_arg85_description.URDF
  package_path: [../../../shared/hands/robotiq_2f_85]
  # pointing down: B's z (the fingers' direction) is W's -z, B's x (the closing axis) is W's x
  base: {position: [0, 0, 0.183], rpy: [3.141592653589793, 0, 0]}
  palm_link: robotiq_85_base_link
  mesh: {max_hull_vertices: 512}  # the base link's hull has 408
  fingers:
    - {name: left, tip_link: left_inner_finger, tip_point: [-0.0078, 0, 0.025], pad_normal: [-1, 0, 0],
       links: [left_outer_knuckle, left_outer_finger, left_inner_knuckle]}
    - {name: right, tip_link: right_inner_finger, tip_point: [-0.0078, 0, 0.025], pad_normal: [-1, 0, 0],
       links: [right_outer_knuckle, right_outer_finger, right_inner_knuckle]}
  initial_q: {finger_joint: 0.0}
  joint_limits:
    left_inner_finger_joint: [-0.8757, 0]
    right_inner_knuckle_joint: [-0.8757, 0]
    right_outer_knuckle_joint: [-0.8757, 0]
  fingertip:
    friction: 1.0
    spinning_friction: 0.003
    contact: {stiffness: 5000, damping: 2}
objects:
  - name: object
    shape: {type: box, size: [0.05, 0.04, 0.06]}
    mass: 0.1
    pose: {position: [0, 0, 0.03], rpy: [0, 0, 0]}
    friction: 0.8
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6, contact: {stiffness: 20000, damping: 30}}
# during Hold, a pull of twice the box's weight upward: the pads must hold it down
disturbances:
  - {name: weight_reversed, type: pull, object: object, t: 1.7, duration: 0.9, force: [0, 0, 1.962]}
sensors:
  encoder: {resolution: 1e-6, noise: 1e-6}
  joint_torque: {noise: 0.001}
  tip_force: {bandwidth_hz: 200, noise: 0.005}
physics: {rate_hz: 4000, solver_iterations: 50, seed: 1}
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  features:
    - {name: force_left, type: force_magnitude, finger: left}
    - {name: force_right, type: force_magnitude, finger: right}
  events:
    # both pads feel the box (each finger's term is half of the confidence)
    - name: contact
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_left, weight: 1, cdf: {type: ramp, from: 0.05, to: 0.3}}
        - {feature: force_right, weight: 1, cdf: {type: ramp, from: 0.05, to: 0.3}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    # the box is out of the grasp: both pads lose it
    - name: dropped
      preparatory: 0.5
      commitment: 0.75
      hysteresis: 0.1
      sensor:
        - {feature: force_left, weight: 1, cdf: {type: ramp, from: 0.5, to: 0.1}}
        - {feature: force_right, weight: 1, cdf: {type: ramp, from: 0.5, to: 0.1}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.05}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Close, phases: [Close, Squeeze, Hold, Open, Relax]}
    - name: Close
      description: both pads move in at 2 cm/s until both feel the box (stiff along the closing axis only, the pads swing on an arc)
      fingers: [left, right]
      law: {type: cartesian_impedance, stiffness: [400, 0, 0], damping: [8, 0, 0]}
      trajectory: {type: constant_velocity_tip, velocity: {left: [-0.02, 0, 0], right: [0.02, 0, 0]}, duration_s: 1.5}
      alerts: {contact: {type: approach_velocity, speed_m_per_s: 0.005}}
      timeout_s: 2
      exits:
        contact: Squeeze
        timeout: {outcome: failure}
    - name: Squeeze
      description: push each pad toward the other, ramping to 4 N
      fingers: [left, right]
      law: {type: normal_force, toward: centroid, force_n: 4, stiffness: 0, damping: 0, normal_damping: 4}
      startup: {type: force_ramp, to_n: 4, duration_s: 0.3}
      trajectory: {type: hold, duration_s: 0.2}
      exits:
        trajectory_done: Hold
        dropped: Relax
    - name: Hold
      description: keep squeezing with 4 N for 1.5 s
      fingers: [left, right]
      law: {type: normal_force, toward: centroid, force_n: 4, stiffness: 0, damping: 0, normal_damping: 4}
      trajectory: {type: hold, duration_s: 1.5}
      exits:
        trajectory_done: Open
        dropped: Relax
    - name: Open
      description: let go of the box and open the pads 15 mm each
      fingers: [left, right]
      law: {type: cartesian_impedance, stiffness: [400, 0, 0], damping: [8, 0, 0]}
      trajectory: {type: min_jerk_tip, duration_s: 0.5, offset: {left: [0.015, 0, 0], right: [-0.015, 0, 0]}}
      exits:
        trajectory_done: {outcome: success}
    - name: Relax
      description: let the fingers go limp
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
