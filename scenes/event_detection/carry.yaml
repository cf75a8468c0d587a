# The paper's Figure 4 experiment (section 5): two fingers hold the 40 mm cube and carry
# it sideways (+x) at a set speed in a cooperative motion phase (`Carry`, object impedance),
# while four events are watched: object_world_contact, link_collision,
# mechanical_disturbance and object_slip. As written, nothing happens during the carry
# (the "none" case): the wall and the post sit out of reach and the strike and the pull
# come after the run. `dexphase experiment figure4` (docs/event-detection.md) makes
# each event happen by overriding a few values of the world, never of the task:
#   object_world_contact    obstacles.wall.pose.position  (a low wall ahead of the cube,
#                           sliding in along its waypoints before the carry)
#   link_collision          obstacles.post.pose.position  (a post ahead of the right finger)
#   mechanical_disturbance  disturbances.strike.t         (an upward impulse on the cube)
#   object_slip             disturbances.pull.t           (a downward pull beyond friction)
# and the speed (task.phases.Carry.trajectory.velocity), the object (a soft object adds
# objects.object.contact) and the noise seed (physics.seed); three variants make a smooth
# slip (objects.object.friction, disturbances.creep.t), a half strike
# (disturbances.strike.impulse) and a compliant post (obstacles.post.contact).
# The wall and the post are unknown to the controller's world model (`model: unknown`):
# every event is told by the sensors (force, skin and stress-rate energies, the
# momentum observer's joint-torque residual, also isolated to the links); the clearances,
# context, only gate the object events when the model does hold an obstacle
# (`--world-model known`).
name: carry
duration_s: 1.2
hand:
  urdf: ../hands/two_finger.urdf
  base: {position: [0, 0, 0.13], rpy: [0, 0, 0]}
  # the fingers bent (well conditioned for vertical motion), the tips 1 mm from the faces
  initial_q: {left_j1: -0.352, left_j2: 1.038, right_j1: -0.352, right_j2: 1.038}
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
    # a fine texture: sliding at 1 cm/s vibrates the skin at 50 Hz
    texture: {wavelength: 0.0002, amplitude: 40}
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6}
obstacles:
  # a low wall ahead of the cube's lower part, below the fingertips (object/world contact)
  - name: wall
    shape: {type: box, size: [0.01, 0.06, 0.018]}
    pose: {position: [0.3, 0, 0.009]}
    # the controller's world model does not hold it: only the sensors can tell
    model: unknown
  # a post ahead of the right finger's middle joint, above the cube (link collision)
  - name: post
    shape: {type: box, size: [0.01, 0.03, 0.03]}
    pose: {position: [0.3, 0, 0.08]}
    model: unknown
disturbances:
  # an upward strike on the cube (mechanical disturbance)
  - {name: strike, type: impulse, object: object, t: 100, impulse: [0, 0, 0.012]}
  # a pull down, beyond what the grasp's friction holds (object slip)
  - {name: pull, type: pull, object: object, t: 100, force: [0, 0, -8.0], duration: 10}
  # a pull that grows slowly from 0 (a half sine, 1.5 N at its middle): a smooth slip once
  # the cube's friction is lowered
  - {name: creep, type: force_profile, object: object, t: 100, force: [0, 0, -1.5], duration: 0.4}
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
  features:
    # context: what the object law commands
    - {name: speed_cmd, type: commanded_object_speed}
    - {name: accel_cmd, type: commanded_object_acceleration}
    # context: link clearance to what the world model holds, per finger (the encoders
    # and the model: +inf when the model holds nothing near)
    - {name: clear_left, type: link_clearance, finger: left}
    - {name: clear_right, type: link_clearance, finger: right}
    # sensors: short-time energies (docs/event-detection.md) of the normal force
    # (tip-frame x), of the skin acceleration and of the skin stress rate, the largest over
    # both fingers
    - {name: force_n_energy, type: force_energy, axes: x, window_s: 0.005, cutoff_hz: 20}
    - {name: skin_energy, type: skin_accel_energy, window_s: 0.005, cutoff_hz: 30}
    - {name: stress_energy, type: stress_rate_energy, window_s: 0.005, cutoff_hz: 5}
    # sensors: the joint-torque residual of the momentum observer, the largest over every
    # joint (N m)
    - {name: residual, type: torque_residual, gain_per_s: 200, cutoff_hz: 2}
    # sensors: the same observer isolated to the links: the fingertips' share taken where
    # it acts (the pad, along the law's push) and lagged as their 200 Hz force sensors lag,
    # shown on each finger's joints before its last one only (a contact on the proximal
    # link, at the knuckle, loads those and not the last joint) (N m)
    - {name: link_residual, type: torque_residual, gain_per_s: 200, cutoff_hz: 2, tip_force_bandwidth_hz: 200,
       tip_contact: pad, joints: proximal}
    # sensors: the object law's setpoint against the measured tips (m) and forces (N)
    - {name: pos_err_left, type: position_error, finger: left}
    - {name: pos_err_right, type: position_error, finger: right}
    - {name: force_err_left, type: force_error, finger: left}
    - {name: force_err_right, type: force_error, finger: right}
    # sensors: the load the fingertips carry along gravity (N; the cube's weight, 0.74 N,
    # at rest): a pull grows it before the cube slides
    - {name: load, type: grasp_load}
  # Every event: the carry must be under way (commanded speed, no commanded acceleration,
  # 65 ms into the phase); the object events also need every link clear of the obstacles
  # the world model holds (a link touching one explains any transient). Then sensor
  # terms, each a band of one feature: the weighted sum reaches the commitment only when
  # all of them agree (docs/event-detection.md, "Events").
  events:
    # the cube's lower part meets something: the skin vibrates (from a fraction of
    # (m/s^2)^2, soft and slow, to a few hundred) and the stress rate jumps, the normal
    # force hardly changes, no link takes a torque the fingertips do not explain, and the
    # fingers carry no more than the cube's weight (no pull)
    - name: object_world_contact
      preparatory: 0.8
      commitment: 0.9
      persistence_s: 0.002
      sensor:
        - {feature: skin_energy, weight: 1, cdf: {type: trapezoid, points: [0.02, 0.04, 1300, 1500]}}
        - {feature: force_n_energy, weight: 1, cdf: {type: ramp, from: 0.05, to: 0.04}}
        - {feature: residual, weight: 1, cdf: {type: ramp, from: 0.0032, to: 0.0022}}
        - {feature: stress_energy, weight: 1, cdf: {type: ramp, from: 4500, to: 8000}}
        - {feature: load, weight: 1, cdf: {type: ramp, from: 0.86, to: 0.83}}
      context: &carrying_clear
        - {feature: time_in_phase, cdf: {type: step, at: 0.065}}
        - {feature: speed_cmd, cdf: {type: ramp, from: 0.002, to: 0.005}}
        - {feature: accel_cmd, cdf: {type: ramp, from: 1.0, to: 0.5}}
        - {feature: clear_left, cdf: {type: ramp, from: 0.0004, to: 0.0012}}
        - {feature: clear_right, cdf: {type: ramp, from: 0.0004, to: 0.0012}}
    # a link meets something: a torque on a finger's proximal joints that the fingertips
    # do not explain (the momentum observer, isolated to the links), the skin not ringing
    # as under a strike, the normal force not jolted
    - name: link_collision
      preparatory: 0.8
      commitment: 0.9
      persistence_s: 0.002
      sensor:
        - {feature: link_residual, weight: 1, cdf: {type: ramp, from: 0.0013, to: 0.0017}}
        - {feature: skin_energy, weight: 1, cdf: {type: ramp, from: 950, to: 750}}
        - {feature: force_n_energy, weight: 1, cdf: {type: ramp, from: 0.05, to: 0.04}}
      context: &carrying
        - {feature: time_in_phase, cdf: {type: step, at: 0.065}}
        - {feature: speed_cmd, cdf: {type: ramp, from: 0.002, to: 0.005}}
        - {feature: accel_cmd, cdf: {type: ramp, from: 1.0, to: 0.5}}
    # a strike on the cube: the skin rings (over 1000) and the normal force jolts
    - name: mechanical_disturbance
      preparatory: 0.5
      commitment: 0.9
      sensor:
        - {feature: skin_energy, weight: 1, cdf: {type: ramp, from: 950, to: 1150}}
        - {feature: force_n_energy, weight: 1, cdf: {type: ramp, from: 0.012, to: 0.02}}
        - {feature: stress_energy, weight: 1, cdf: {type: ramp, from: 4.0e+6, to: 3.0e+6}}
      context: *carrying_clear
    # the cube slides: the skin vibrates (a fraction of (m/s^2)^2 for a slow slide, a few
    # hundred under a jolt, never the strike's ringing) while the fingers carry more than
    # the cube's weight (a pull beyond the grasp's friction)
    - name: object_slip
      preparatory: 0.5
      commitment: 0.9
      sensor:
        - {feature: skin_energy, weight: 1, cdf: {type: trapezoid, points: [0.05, 0.1, 950, 1150]}}
        - {feature: load, weight: 2, cdf: {type: ramp, from: 0.83, to: 0.87}}
      context: *carrying_clear
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Close, phases: [Close, Grasp, Lift, Carry, Stop, Relax]}
    - name: Close
      description: both fingers close on the cube's faces
      fingers: [left, right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory:
        type: min_jerk
        duration_s: 0.15
        target: {left_j1: -0.282, left_j2: 1.009, right_j1: -0.282, right_j2: 1.009}
      timeout_s: 1
      exits:
        trajectory_done: Grasp
        timeout: Relax
    - name: Grasp
      description: the object law takes the cube over and settles the squeeze
      fingers: [left, right]
      law: &carry_law {type: object_impedance, mass: 0.075, squeeze_n: 1.5}
      trajectory: {type: hold, duration_s: 0.1}
      exits:
        trajectory_done: Lift
    - name: Lift
      fingers: [left, right]
      law: *carry_law
      trajectory: {type: object_min_jerk, duration_s: 0.2, offset: [0, 0, 0.01]}
      exits:
        trajectory_done: Carry
    - name: Carry
      description: the cooperative motion phase of Figure 4, its four events watched
      fingers: [left, right]
      law: *carry_law
      trajectory: {type: object_constant_velocity, velocity: [0.02, 0, 0]}
      timeout_s: 0.6
      exits:
        object_world_contact: Stop
        link_collision: Stop
        mechanical_disturbance: Stop
        object_slip: Stop
        timeout: {outcome: success}
    - name: Stop
      description: an event was committed; hold where the object is
      fingers: [left, right]
      law: *carry_law
      trajectory: {type: hold}
      outcome: detected
    - name: Relax
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
