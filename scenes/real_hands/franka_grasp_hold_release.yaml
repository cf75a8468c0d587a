# Franka Emika's Panda hand (../../../shared/hands/franka_hand, see README.md here),
# pointing down over a 40 x 50 x 60 mm, 100 g box on the table: one chain closes both
# fingers on it together until both feel it, squeezes it with 4 N a pad, holds it 1.5 s
# (a pull of twice its weight upward in the middle of it) and opens.
#
# The hand has one motor: panda_finger_joint2 mimics panda_finger_joint1, so the fingers
# `left` and `right` share the one dof, and every phase commands both (two chains, one per
# finger, are refused); the law's J^T f of each finger sum on the motor (8 N for 4 N a
# pad). Its base is fixed and its one dof only closes it, so it cannot lift the box: the
# pull stands in for carrying it. The URDF has no <inertial>: the fingers get 22 g each
# from their hulls (one warning). Pads: the finger mesh's inner face, y = 0 of the finger
# frame, z 36 to 54 mm along it; the declared pad centre is z = 45 mm, its normal -y
# (left) and +y (right, whose mesh is turned half a turn about z), 0.1034 m below the
# hand frame. The base 0.14 m up puts the pads at 27.6 to 45.6 mm over the table, the
# palm 14 mm above the box and the finger ends 28 mm over the table.
#
# Tuning: physics 1 kHz, 50 solver iterations (as the Allegro's; the Robotiq needs 4 kHz
# for its pad force); a soft pad skin of 5000 N/m (rigid pads hold too, their force
# ringing 3.80 to 4.20 N in Hold against 3.99 to 4.01 N with the skin);
# closing at 2 cm/s under a 400 N/m tip impedance, slowed to 5 mm/s at the first touch;
# the squeeze is normal_force toward the pads' centroid with no tangential stiffness (the
# fingers cannot move but along y) and 4 N s/m normal damping. Measured: both pads on the
# box all 1.5 s of Hold, at 3.99 to 4.01 N over its last second; the box not moved up
# (0.0 mm) by the pull, back at 30.0 mm and released at the end (tests/sim/real_hands_test.cpp).
name: franka_grasp_hold_release
duration_s: 5.0
hand:
  urdf: ../../../shared/hands/franka_hand/hand.urdf
  package_path: [../../../shared/hands/franka_hand]
  # pointing down: B's z (the fingers' direction) is W's -z, B's y is W's -y
  base: {position: [0, 0, 0.14], rpy: [3.141592653589793, 0, 0]}
  palm_link: panda_hand
  mesh: {max_hull_vertices: 128}  # the palm's hull has 102
  fingers:
    - {name: left, tip_link: panda_leftfinger, tip_point: [0, 0, 0.045], pad_normal: [0, -1, 0]}
    - {name: right, tip_link: panda_rightfinger, tip_point: [0, 0, 0.045], pad_normal: [0, 1, 0]}
  initial_q: {panda_finger_joint1: 0.04}
  fingertip:
    friction: 1.0
    spinning_friction: 0.003
    contact: {stiffness: 5000, damping: 2}
objects:
  - name: object
    shape: {type: box, size: [0.04, 0.05, 0.06]}
    mass: 0.1
    pose: {position: [0, 0, 0.03], rpy: [0, 0, 0]}
    friction: 0.8
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6, contact: {stiffness: 20000, damping: 30}}
# during Hold, a pull of twice the box's weight upward: the pads carry the box's weight (in
# reverse) as they would in the air, the table bears none of it
disturbances:
  - {name: weight_reversed, type: pull, object: object, t: 1.7, duration: 0.9, force: [0, 0, 1.962]}
sensors:
  encoder: {resolution: 1e-6, noise: 1e-6}
  joint_torque: {noise: 0.001}
  tip_force: {bandwidth_hz: 200, noise: 0.005}
# physics at 1 kHz: the cheapest rate that keeps this scene's results (docs/simulation.md,
# "Rates and cost: the frontier")
physics: {rate_hz: 1000, solver_iterations: 50, seed: 1}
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
      description: both fingers move in at 2 cm/s until both pads feel the box
      fingers: [left, right]
      law: {type: cartesian_impedance, stiffness: 400, damping: 8}
      trajectory: {type: constant_velocity_tip, velocity: {left: [0, -0.02, 0], right: [0, 0.02, 0]}, duration_s: 1.5}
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
      description: let go of the box and open the fingers 15 mm each
      fingers: [left, right]
      law: {type: cartesian_impedance, stiffness: 400, damping: 8}
      trajectory: {type: min_jerk_tip, duration_s: 0.5, offset: {left: [0, 0.015, 0], right: [0, -0.015, 0]}}
      exits:
        trajectory_done: {outcome: success}
    - name: Relax
      description: let the fingers go limp
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
