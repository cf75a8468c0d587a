# The mimic test gripper (mimic_gripper.urdf: one actuated joint, `grip`, moves both
# fingers) closes on a fixed 30 mm block between its fingertips and holds it: both
# fingers hang on the one dof, so on CAN the left finger's node carries the joint and the
# right finger's node only its sensor frames (docs/can-protocol.md). Contact is an AND of
# both fingertips' forces. The gains are a gripper servo's, 800 N/m and 8 N s/m (the
# prismatic joint's CAN fields carry kp up to 12750 N/m and kd up to 127.5 N s/m on
# classic CAN, docs/can-protocol.md): the setpoint 14 mm past the faces, in series with
# the soft contact, squeezes the block with about 5 N on each fingertip (10.7 N on grip).
name: mimic_gripper_hold
duration_s: 3
hand:
  urdf: mimic_gripper.urdf
  base: {position: [0, 0, 0.3]}
  initial_q: {grip: 0.0}
  fingertip:
    friction: 1.0
    contact: {stiffness: 3000, damping: 1}
obstacles:
  - name: block
    shape: {type: box, size: [0.03, 0.03, 0.02]}
    pose: {position: [0, 0, 0.215]}
sensors:
  encoder: {resolution: 1e-5, noise: 1e-5}
  tip_force: {bandwidth_hz: 200, noise: 0.005}
physics: {rate_hz: 4000, solver_iterations: 30, seed: 1}
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  features:
    - {name: force_left, type: force_magnitude, finger: left}
    - {name: force_right, type: force_magnitude, finger: right}
  events:
    - name: contact
      preparatory: 0.4
      commitment: 0.9
      sensor:
        - {feature: force_left, cdf: {type: ramp, from: 0.02, to: 0.08}}
        - {feature: force_right, cdf: {type: ramp, from: 0.02, to: 0.08}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.05}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Close, phases: [Close, Hold, Relax]}
    - name: Close
      description: the gripper closes towards 14 mm past the block's faces
      fingers: [left, right]
      law: {type: joint_impedance, kp: 800, kd: 8}
      trajectory:
        type: min_jerk
        duration_s: 1.5
        target: {grip: 0.035}
      timeout_s: 2.5
      exits:
        contact: Hold
        timeout: Relax
    - name: Hold
      description: keep squeezing (the setpoint past the faces) for half a second
      fingers: [left, right]
      law: {type: joint_impedance, kp: 800, kd: 8}
      trajectory:
        type: min_jerk
        duration_s: 0.2
        target: {grip: 0.035}
      timeout_s: 0.5
      exits:
        timeout: {outcome: success}
    - name: Relax
      description: the safe phase, and where a close that finds no block ends
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
