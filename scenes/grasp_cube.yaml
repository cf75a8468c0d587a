# The two-finger planar hand closes on a 40 mm, 75 g cube resting on a table, then holds
# it. A scripted chain: both fingers follow a minimum-jerk joint trajectory past the
# cube's faces (the joint impedance squeezes the cube), then hold for one second; the task
# ends in success after the hold. Soft fingertip skin makes contact transients physical
# (docs/simulation.md).
name: grasp_cube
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
    texture: {wavelength: 0.0005, amplitude: 5}
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6}
sensors:
  encoder: {resolution: 1e-5, noise: 1e-5}
  joint_torque: {noise: 0.001}
  tip_force: {bandwidth_hz: 200, noise: 0.005}
  skin_accel: {rate_hz: 4000, noise: 0.05, gain: 1}
  stress_rate: {bandwidth_hz: 200, noise: 0.5, contact_area: 5e-5}
physics: {rate_hz: 4000, solver_iterations: 50, seed: 1}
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
      description: both fingers close past the cube's faces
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
      description: keep squeezing for a second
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
