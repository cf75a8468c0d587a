# A compact grasp-and-lift for the suites: the two-finger hand closes on the 40 mm cube
# (joint impedance, as grasp_cube.yaml), lifts it 20 mm in joint space (the tips rise at
# constant x: the joint targets are the inverse kinematics of the closed tips raised by
# 20 mm), holds it, and ends in success. Every phase watches the links' clearance to the
# obstacles (FCL) and the force the world exerts on the fingers' skin: a link that
# touches an obstacle commits `link_collision` and the task retreats into `Retreat`
# (outcome failure). The obstacles are parked out of reach; the obstacle suite
# (obstacles.suite.yaml) moves them into place with --set.
name: lift
duration_s: 3.5
hand:
  urdf: ../hands/two_finger.urdf
  base: {position: [0, 0, 0.14], rpy: [0, 0, 0]}
  initial_q: {left_j1: -0.1, left_j2: 0.1, right_j1: -0.1, right_j2: 0.1}
  fingertip:
    friction: 1.0
    spinning_friction: 0.003
    contact: {stiffness: 3000, damping: 1}
objects:
  - name: object
    shape: {type: box, size: [0.04, 0.04, 0.04]}
    mass: 0.075
    pose: {position: [0, 0, 0.02], rpy: [0, 0, 0]}
    friction: 0.8
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6}
obstacles:
  # parked out of reach (x, y >= 0.25 m); the obstacle suite moves them into place
  - name: post
    shape: {type: cylinder, radius: 0.005, length: 0.08}
    pose: {position: [0.25, 0.25, 0.04]}
  - name: tip_post
    shape: {type: cylinder, radius: 0.002, length: 0.03}
    pose: {position: [0.25, 0.30, 0.02]}
  - name: plate_front
    shape: {type: box, size: [0.16, 0.004, 0.054]}
    pose: {position: [0.25, 0.35, 0.093]}
  - name: plate_back
    shape: {type: box, size: [0.16, 0.004, 0.054]}
    pose: {position: [0.25, 0.40, 0.093]}
  - name: bar
    shape: {type: box, size: [0.016, 0.06, 0.006]}
    pose: {position: [0.25, 0.45, 0.1]}
  # kinematic: held at its first waypoint until a case gives it a path
  - name: intruder
    shape: {type: cylinder, radius: 0.005, length: 0.08}
    pose: {position: [0.30, 0.25, 0.04]}
    waypoints:
      - {t: 0, position: [0.30, 0.25, 0.04]}
      - {t: 10, position: [0.30, 0.25, 0.04]}
# physics at 1 kHz: the cheapest rate that keeps this scene's results (docs/simulation.md,
# "Rates and cost: the frontier")
physics: {rate_hz: 1000, solver_iterations: 50, seed: 1}
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  features:
    # what the controller's world model (the obstacles and the table) says of both
    # fingers' links: context, not a sensor (docs/scene-format.md, "Roles")
    - {name: clear, type: link_clearance, fingers: [left, right]}
    - {name: load, type: grasp_load, fingers: [left, right]}
  events:
    # a link of either finger within 0.5 mm of (or into) an obstacle or the table, as the
    # world model places them: a guarded move on the model alone (no sensor terms)
    - name: link_collision
      preparatory: 0.4
      commitment: 0.45
      hysteresis: 0.05
      context:
        - {feature: clear, cdf: {type: step, at: 0.0005, falling: true}}
    # the lifted cube meets something above it: the fingertips carry much more than its
    # weight (0.74 N)
    - name: object_world_contact
      preparatory: 0.5
      commitment: 0.9
      sensor:
        - {feature: load, cdf: {type: ramp, from: 1.2, to: 2.0}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.05}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Close, phases: [Close, Lift, Hold, Blocked, Retreat, Relax]}
    - name: Close
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory:
        type: min_jerk
        duration_s: 0.8
        target: {left_j1: 0.1, left_j2: 0.2, right_j1: 0.1, right_j2: 0.2}
      timeout_s: 2
      exits:
        link_collision: Retreat
        trajectory_done: Lift
        timeout: Relax
    - name: Lift
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory:
        type: min_jerk
        duration_s: 1.0
        target: {left_j1: -0.3196, left_j2: 1.2342, right_j1: -0.3196, right_j2: 1.2342}
      timeout_s: 2
      exits:
        link_collision: Retreat
        object_world_contact: Blocked
        trajectory_done: Hold
        timeout: Relax
    - name: Hold
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: hold}
      timeout_s: 0.5
      exits:
        link_collision: Retreat
        timeout: {outcome: success}
    - name: Blocked
      description: the cube met an obstacle above it; stop the lift where it is
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: hold, duration_s: 0.3}
      exits:
        trajectory_done: {outcome: blocked}
    - name: Retreat
      description: a link touched an obstacle; open the fingers and stop
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory:
        type: min_jerk
        duration_s: 0.3
        target: {left_j1: -0.1, left_j2: 0.1, right_j1: -0.1, right_j2: 0.1}
      exits:
        trajectory_done: {outcome: collision}
    - name: Relax
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
