# A minimal valid task: the two fingers of the planar hand close on a cube in two
# parallel chains (one per finger) under the Grasp manager, which runs under Top.
# A finger that touches nothing before its timeout reopens and tries again, twice;
# then the grasp fails and the hand relaxes.
name: two_finger_grasp
duration_s: 8
hand:
  urdf: ../hands/two_finger.urdf
  base: {position: [0, 0, 0.14], rpy: [0, 0, 0]}
  initial_q: {left_j1: -0.1, left_j2: 0.1, right_j1: -0.1, right_j2: 0.1}
objects:
  - name: object
    shape: {type: box, size: [0.04, 0.04, 0.04]}
    mass: 0.075
    pose: {position: [0, 0, 0.02], rpy: [0, 0, 0]}
    friction: 0.8
table: {height: 0, size: [0.6, 0.6, 0.05]}
physics: {rate_hz: 1000, seed: 1}  # 1 kHz keeps its results (docs/simulation.md, "Rates and cost")
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  features:
    - {name: force_left, type: force_magnitude, finger: left}
    - {name: force_right, type: force_magnitude, finger: right}
  events:
    - name: contact_left
      preparatory: 0.4
      commitment: 0.8
      hysteresis: 0.05
      sensor:
        - {feature: force_left, weight: 1, cdf: {type: ramp, from: 0.05, to: 0.3}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.01}}
    - name: contact_right
      preparatory: 0.4
      commitment: 0.8
      hysteresis: 0.05
      sensor:
        - {feature: force_right, weight: 1, cdf: {type: ramp, from: 0.05, to: 0.3}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.01}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Grasp, phases: [Grasp, Hold, Relax]}
    - name: Grasp
      type: manager
      description: both fingers close until each touches the object
      chains:
        - {name: left, entry: CloseL, phases: [CloseL, ReopenL, TouchL]}
        - {name: right, entry: CloseR, phases: [CloseR, ReopenR, TouchR]}
      exits:
        success: Hold
        failure: Relax
    - name: CloseL
      fingers: [left]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 1.0, target: {left_j1: 0.1, left_j2: 0.2}}
      alerts: {contact_left: {type: slow_down, factor: 0.2}}
      timeout_s: 2
      exits:
        contact_left: TouchL
        timeout: {to: ReopenL, retries: 2, exhausted: {outcome: failure}}
    - name: ReopenL
      fingers: [left]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.5, target: {left_j1: -0.1, left_j2: 0.1}}
      exits:
        trajectory_done: CloseL
    - name: TouchL
      fingers: [left]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: hold}
      outcome: success
    - name: CloseR
      fingers: [right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 1.0, target: {right_j1: 0.1, right_j2: 0.2}}
      alerts: {contact_right: {type: slow_down, factor: 0.2}}
      timeout_s: 2
      exits:
        contact_right: TouchR
        timeout: {to: ReopenR, retries: 2, exhausted: {outcome: failure}}
    - name: ReopenR
      fingers: [right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.5, target: {right_j1: -0.1, right_j2: 0.1}}
      exits:
        trajectory_done: CloseR
    - name: TouchR
      fingers: [right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: hold}
      outcome: success
    - name: Hold
      description: keep the grasp
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: hold}
      outcome: success
    - name: Relax
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
