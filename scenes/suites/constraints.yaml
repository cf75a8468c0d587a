# The constraint-violation suite's scene: the left fingertip of the two-finger hand moves
# under Cartesian impedance (the right one holds where it is), first `Press` (a
# minimum-jerk tip offset, zero unless a case sets one), then `Move` (the case's
# trajectory) until Move's timeout ends the task in success. A case of
# scenes/suites/constraints.suite.yaml puts one constraint into Move by replacing its
# placeholder `probe`; every hard limit fires `limit_hit`, which shifts to `Retreat`
# (lift the tip back; task outcome `retreated`). `wall` is parked far away until a case
# moves it into the fingertip's path (the paper's Figure 3: the links meet an obstacle).
name: constraints
duration_s: 3
hand:
  urdf: ../hands/two_finger.urdf
  base: {position: [0, 0, 0.14], rpy: [0, 0, 0]}
  initial_q: {left_j1: -0.1, left_j2: 0.1, right_j1: -0.1, right_j2: 0.1}
  fingertip:
    friction: 1.0
    spinning_friction: 0.003
    contact: {stiffness: 3000, damping: 1}
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6}
obstacles:
  - name: wall
    shape: {type: box, size: [0.01, 0.06, 0.1]}
    pose: {position: [0.25, 0.25, 0.3]}
# physics at 1 kHz: the cheapest rate that keeps this scene's results (docs/simulation.md,
# "Rates and cost: the frontier")
physics: {rate_hz: 1000, solver_iterations: 50, seed: 1}
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  features:
    - {name: force_left, type: force_magnitude, finger: left}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Press, phases: [Press, Move, Retreat, Relax]}
    - name: Press
      fingers: [left, right]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.3, offset: {left: [0, 0, 0]}}
      timeout_s: 1
      exits:
        trajectory_done: Move
        timeout: Relax
    - name: Move
      fingers: [left, right]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      timeout_s: 1.5
      constraints:
        # the guard: the left shoulder never leaves its range
        - {name: guard, type: joint_position, joint: left_j1, hard: 1.5, event: limit_hit}
        # replaced by each case
        - {name: probe, type: joint_position, joint: left_j2, soft: 1.5, reaction: none}
      exits:
        limit_hit: Retreat
        timeout: {outcome: success}
    - name: Retreat
      description: a hard limit was crossed; lift the fingertip away
      fingers: [left, right]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.2, offset: {left: [-0.01, 0, 0.01]}}
      exits:
        trajectory_done: {outcome: retreated}
    - name: Relax
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
