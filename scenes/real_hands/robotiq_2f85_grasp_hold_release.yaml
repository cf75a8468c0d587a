# Robotiq's 2F-85 (../../../shared/hands/robotiq_2f_85, see README.md here), pointing
# down over a 50 x 40 x 60 mm, 100 g box on the table: the two pads close on it together
# until both feel it, squeeze it, hold it against a pull of twice its weight, and open.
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
