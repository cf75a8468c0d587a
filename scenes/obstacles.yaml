# The grasp of grasp_cube.yaml among obstacles placed close to the fingers' paths: two
# plates beside the fingers' plane, posts outside the fingers' sweep, a bar above the
# cube, and one post that moves past the right finger (kinematic, along its waypoints).
# None of them blocks the grasp; they load the broadphase and the skin sensors see any
# brush against them.
name: obstacles
duration_s: 5
hand:
  urdf: hands/two_finger.urdf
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
  # plates 4 mm from the fingers' sides (finger links are 8 mm in radius, at y = 0)
  - name: plate_front
    shape: {type: box, size: [0.16, 0.004, 0.06]}
    pose: {position: [0, 0.014, 0.07]}
  - name: plate_back
    shape: {type: box, size: [0.16, 0.004, 0.06]}
    pose: {position: [0, -0.014, 0.07]}
  # posts just outside the fingers' opening sweep
  - name: post_left
    shape: {type: cylinder, radius: 0.005, length: 0.08}
    pose: {position: [-0.075, 0, 0.05]}
  - name: post_right
    shape: {type: cylinder, radius: 0.005, length: 0.08}
    pose: {position: [0.075, 0, 0.05]}
  # a bar across, between the cube's top and the palm
  - name: bar
    shape: {type: box, size: [0.02, 0.06, 0.006]}
    pose: {position: [0, 0, 0.06]}
  # a post that passes behind the right finger and back
  - name: sweeper
    shape: {type: cylinder, radius: 0.004, length: 0.05}
    pose: {position: [0.06, -0.03, 0.035]}
    waypoints:
      - {t: 0, position: [0.06, -0.03, 0.035]}
      - {t: 1.5, position: [0.06, -0.022, 0.035]}
      - {t: 3.0, position: [0.06, -0.03, 0.035]}
# physics at 1 kHz: the cheapest rate that keeps this scene's results (docs/simulation.md,
# "Rates and cost: the frontier")
physics: {rate_hz: 1000, solver_iterations: 50, seed: 1}
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Close, phases: [Close, Hold, Relax]}
    - name: Close
      description: both fingers close past the cube's faces, between the obstacles
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory:
        type: min_jerk
        duration_s: 1.0
        target: {left_j1: 0.1, left_j2: 0.2, right_j1: 0.1, right_j2: 0.2}
      timeout_s: 3
      exits:
        trajectory_done: Hold
        timeout: Relax
    - name: Hold
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: hold}
      timeout_s: 1.0
      exits:
        timeout: {outcome: success}
    - name: Relax
      description: the safe phase, and where a stalled close ends
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
