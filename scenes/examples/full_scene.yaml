# Every key of the scene format, each set to a value other than its default where it
# has one (docs/scene-format.md describes them). The task pushes an object against a
# moving post and lets go when knocked; it is meant for the loader's tests, not as a
# demonstration of good grasping.
name: every_key
duration_s: 12.5
hand:
  urdf: ../hands/two_finger.urdf
  base: {position: [0.01, -0.02, 0.2], rpy: [0.1, 0.2, 0.3]}
  fingers:
    - {name: left, tip_link: left_tip}
    - {name: right, tip_link: right_tip}
  initial_q: {left_j1: 0.3, right_j2: -0.25}
  fingertip:
    friction: 1.2
    spinning_friction: 0.004
    contact: {stiffness: 3000, damping: 1.5}
objects:
  - name: object
    shape: {type: box, size: [0.04, 0.05, 0.06]}
    mass: 0.075
    pose: {position: [0, 0, 0.03], rpy: [0, 0, 1.5]}
    friction: 0.7
    spinning_friction: 0.001
    rolling_friction: 0.0005
    restitution: 0.1
    contact: {stiffness: 2500, damping: 2}
    texture: {wavelength: 0.001, amplitude: 4}
  - name: ball
    shape: {type: sphere, radius: 0.02}
    pose: {position: [0.2, 0, 0.02]}
  - name: can
    shape: {type: cylinder, radius: 0.03, length: 0.1}
  - name: pill
    shape: {type: capsule, radius: 0.01, length: 0.04}
table:
  height: 0.01
  size: [0.8, 0.7, 0.04]
  center: [0.1, -0.1]
  friction: 0.55
  contact: {stiffness: 50000, damping: 10}
  texture: {wavelength: 0.002, amplitude: 3}
obstacles:
  - name: post
    shape: {type: cylinder, radius: 0.01, length: 0.1}
    pose: {position: [0.1, 0, 0.05]}
    friction: 0.4
    contact: {stiffness: 10000, damping: 5}
    waypoints:
      - {t: 0, position: [0.1, 0, 0.05]}
      - {t: 1.5, position: [0.15, 0, 0.05]}
  - name: wall
    shape: {type: box, size: [0.01, 0.3, 0.2]}
    pose: {position: [-0.2, 0, 0.1]}
sensors:
  encoder: {resolution: 2e-5, noise: 1e-4}
  joint_torque: {noise: 0.002}
  tip_force: {bandwidth_hz: 150, noise: 0.01}
  skin_accel: {rate_hz: 5000, noise: 0.05, gain: 0.9}
  stress_rate: {bandwidth_hz: 180, noise: 0.5, contact_area: 4e-5}
disturbances:
  - {name: knock, type: impulse, object: object, t: 2.0, impulse: [0.01, 0, 0], point: [0, 0, 0.01]}
  - {name: strip, type: pull, object: object, t: 3.0, duration: 0.5, force: [0, 0, -5]}
  - {name: wobble, type: force_profile, object: ball, t: 4.0, duration: 1.0, force: [0.5, 0, 0]}
physics: {rate_hz: 5000, gravity: [0, 0, -9.8], solver_iterations: 80, seed: 42}
task:
  root: Main
  safe_phase: Relax
  control_rate_hz: 500
  features:
    - {name: force_left, type: force_magnitude, finger: left}
    - {name: push_x, type: force_component, finger: right, axis: x}
    - {name: q_left, type: joint_position, joint: left_j1}
  events:
    - name: contact_left
      preparatory: 0.3
      commitment: 0.7
      hysteresis: 0.1
      sensor:
        - {feature: force_left, weight: 3, cdf: {type: ramp, from: 0.05, to: 0.3}}
        - {feature: push_x, weight: 1, cdf: {type: sigmoid, center: 0.2, scale: 0.05}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02, falling: false}}
    - name: knocked
      preparatory: 0.5
      commitment: 0.95
      sensor:
        - {feature: push_x, weight: 1, cdf: {type: trapezoid, points: [0.1, 0.2, 0.4, 0.5]}}
        - {feature: q_left, weight: 0.5, cdf: {type: piecewise_linear, x: [0, 0.5, 1], y: [0, 0.25, 1]}}
  phases:
    - name: Main
      type: manager
      description: the top of the task
      timeout_s: 11
      chains:
        - {name: main, entry: Approach, phases: [Approach, Push, Relax]}
    - name: Approach
      description: the left finger extends toward the object
      fingers: [left]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 1.0, target: {left_j1: 0.5}}
      startup: {type: hold, duration_s: 0.1}
      alerts: {contact_left: {type: slow_down, factor: 0.2}}
      constraints:
        - {name: j1_limit, type: joint_position, joint: left_j1, soft: 1.4, hard: 1.5, below: false, event: j1_over, reaction: hold}
        - {name: j1_floor, type: joint_position, joint: left_j1, soft: -1.0, below: true}
      timeout_s: 3
      exits:
        contact_left: Push
        j1_over: Relax
        timeout: {to: Approach, retries: 2, exhausted: Relax}
    - name: Push
      fingers: [left, right]
      law: {type: joint_impedance, kp: 3.0, kd: 0.1}
      trajectory: {type: constant_velocity, velocity: {right_j1: 0.1}, duration_s: 2}
      startup: {type: gain_ramp, duration_s: 0.2, from: 0.3}
      exits:
        knocked: {outcome: failure}
        trajectory_done: {to: Relax}
        startup_done: {outcome: pushed, retries: 0, exhausted: {outcome: failure}}
      outcome: success
    - name: Relax
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
