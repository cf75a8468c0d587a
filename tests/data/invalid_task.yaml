# The valid scene with one error (tests/apps/cli_test.py checks where it is reported): Reach's
# contact exit leads to a phase that does not exist.
name: invalid_task
duration_s: 3.0
hand:
  urdf: ../../scenes/hands/two_finger.urdf
objects:
  - name: object
    shape: {type: box, size: [0.04, 0.04, 0.04]}
    mass: 0.05
    pose: {position: [0.0, 0.0, -0.1]}
task:
  features:
    - {name: left_force, type: force_magnitude, finger: left}
  events:
    - name: contact
      sensor:
        - {feature: left_force, cdf: {type: ramp, from: 0.05, to: 0.3}}
    - name: slip
      sensor:
        - {feature: left_force, cdf: {type: ramp, from: 0.2, to: 0.01}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: left, entry: Reach, phases: [Reach, Grasp, Done]}
        - {name: right, entry: RightHold, phases: [RightHold]}
    - name: Reach
      fingers: [left]
      timeout_s: 2.0
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 1.0, target: {left_j1: 0.3}}
      exits:
        contact: NoSuchPhase
        timeout: {outcome: missed}
    - name: Grasp
      fingers: [left]
      timeout_s: 0.5
      law: {type: joint_impedance}
      trajectory: {type: hold}
      exits:
        slip: {to: Reach, retries: 2, exhausted: {outcome: dropped}}
        timeout: Done
    - name: Done
      fingers: [left]
      outcome: success
      law: {type: joint_impedance}
      trajectory: {type: hold}
    - name: RightHold
      fingers: [right]
      outcome: success
      law: {type: joint_impedance}
      trajectory: {type: hold}
