# The task of Hyde, Tremblay and Cutkosky (1995), Figure 1, on the planar two-finger hand:
# acquire a 40 mm, 75 g cube from the table, lift it, put it back down, let go.
#
#   Top:      Acquire -> Lift -> Replace -> Retract
#   Acquire:  one chain per finger, in parallel: open, extend toward the object; where the
#             object is expected the contact event's confidence passes its preparatory
#             threshold and the alert slows the fingertip to 1 cm/s; when the fingertip
#             feels it (contact event), halt the setpoint inside the object so that the
#             contact force ramps up to 0.8 N. A finger that feels nothing in time re-opens
#             and tries again (twice); then the task fails cleanly.
#   Lift:     cooperative object impedance: squeeze to 3 N, raise the object by 25 mm. An
#             object stripped from the grasp (the fingertips lose it) sends the task back
#             to the start of Acquire (once).
#   Replace:  lower the object; near the table the object_world_contact event's confidence
#             passes its preparatory threshold and the alert slows the object to a constant
#             approach velocity; the impact commits the event (the paper's Figure 4
#             detector), the contact phase lets the table take the object's weight and its
#             startup halts the object setpoint inside the table so that the object/world
#             force ramps to 2 N (the paper's Figure 5), without a bounce.
#   Retract:  release and open the fingers.
#
# `metrics.transition` names the Figure 5 transition that summary.json measures
# (docs/outputs.md: contact speed, impact, overshoot, settling, contact losses, ripple).
# Without the alert: --set task.phases.Lower.alerts={}
name: acquire_lift_replace
duration_s: 10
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
# a padded table: the impact of the object is a pulse of a few milliseconds
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6, contact: {stiffness: 20000, damping: 30}}
sensors:
  encoder: {resolution: 1e-5, noise: 1e-5}
  joint_torque: {noise: 0.001}
  tip_force: {bandwidth_hz: 200, noise: 0.005}
  skin_accel: {rate_hz: 4000, noise: 0.05, gain: 1}
  stress_rate: {bandwidth_hz: 200, noise: 0.5, contact_area: 5e-5}
# physics at 1 kHz with 100 solver iterations: the cheapest setting that keeps Figure 5,
# the three alerts and the seeded variants within their tolerances (at 50 iterations 8 of
# the 100 variants lose contact; docs/simulation.md, "Rates and cost: the frontier"). A
# control rate must divide it: at 400 Hz, run with --set physics.rate_hz=2000 (or 4000)
physics: {rate_hz: 1000, solver_iterations: 100, seed: 1}
metrics:
  transition: {phase: Place, object: object, force_n: 2.0}
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  features:
    - {name: force_left, type: force_magnitude, finger: left}
    - {name: force_right, type: force_magnitude, finger: right}
    - {name: skin_left, type: skin_accel_peak, finger: left}
    - {name: skin_right, type: skin_accel_peak, finger: right}
    # proximity, from the encoders: where each fingertip is along its approach (the tip
    # sphere's centre, x in B), and the grasp's height (z in B)
    - {name: tip_x_left, type: grasp_position, fingers: [left], axis: x}
    - {name: tip_x_right, type: grasp_position, fingers: [right], axis: x}
    - {name: grasp_height, type: grasp_position, fingers: [left, right], axis: z}
    # the object/world contact detector of the paper's Figure 4 (scenes/event_detection/
    # carry.yaml): short-time energies of the normal force (tip-frame x) and of the skin
    # acceleration, the largest over both fingers
    - {name: force_n_energy, type: force_energy, axes: x, window_s: 0.005, cutoff_hz: 20}
    - {name: skin_energy, type: skin_accel_energy, window_s: 0.005, cutoff_hz: 30}
    # context: what the object law commands
    - {name: speed_cmd, type: commanded_object_speed}
    - {name: accel_cmd, type: commanded_object_acceleration}
  # Each contact event has a proximity term beside its contact terms; the proximity term
  # alone reaches only the preparatory threshold. So the alert comes where the task expects
  # the contact, early enough for the slow-down to act before it, and the commit still
  # needs the contact. The fingertips' contact terms alone reach the commitment: an object
  # nearer than planned is alerted and committed by them. The table's do not: the skin's
  # band also takes in the jolts of a stalled remote loop, so the table contact commits
  # only where the table is expected (object_world_contact below).
  events:
    # a fingertip touches the object. Proximity: the tip's position comes from the
    # encoders, the cube's from the task's plan: at x = 0 in B (its faces at -+20 mm, the
    # tip sphere's centre then at -+28 mm; placed within -+10 mm). The term is full 6 mm
    # before the expected contact, the alert (0.15) 6.5 mm before it: 0.65 s at 1 cm/s.
    - name: contact_left
      preparatory: 0.15
      commitment: 0.8
      sensor:
        - {feature: force_left, cdf: {type: ramp, from: 0.03, to: 0.2}}
        - {feature: tip_x_left, weight: 0.25, cdf: {type: ramp, from: -0.036, to: -0.034}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    - name: contact_right
      preparatory: 0.15
      commitment: 0.8
      sensor:
        - {feature: force_right, cdf: {type: ramp, from: 0.03, to: 0.2}}
        - {feature: tip_x_right, weight: 0.25, cdf: {type: ramp, from: 0.036, to: 0.034}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    # the object is stripped from the grasp: it slides through both fingertips (the skin
    # feels the slip vibration) or both fingertips lose it
    - name: stripped
      preparatory: 0.3
      commitment: 0.45
      hysteresis: 0.1
      sensor:
        - {feature: force_left, weight: 1, cdf: {type: ramp, from: 0.4, to: 0.15}}
        - {feature: force_right, weight: 1, cdf: {type: ramp, from: 0.4, to: 0.15}}
        - {feature: skin_left, weight: 1, cdf: {type: ramp, from: 3, to: 15}}
        - {feature: skin_right, weight: 1, cdf: {type: ramp, from: 3, to: 15}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.05}}
    # the table under the object: Figure 4's detector (the skin's impact transient, the
    # normal force quiet: not a knock on the fingers), carry.yaml's force band; its skin
    # band starts higher (0.3 against carry's 0.02 (m/s^2)^2): lowering shakes the skin
    # more than carrying (0.06 in the alert's slow-down in simulation, 0.1-0.29 over CAN FD
    # in the test guest, where a band from 0.05 committed the table 5.5 mm above it); the
    # landing reads 9.
    # Weights skin 1, force 2, proximity 1.5: quiet it stands at 0.44 (the force term).
    # Proximity, where the table is expected: the grasp (encoders) 6.8 to 5.3 mm above the
    # height it had when it took the cube from the table (z = -0.1237 in B; the table top
    # is 0.14 m below the palm); the alert (0.72) at 5.5 mm (the term at 0.83): 2 mm of it
    # the blend, the rest room for a cube that sits lower or tilted in the grasp (a corner
    # of the 40 mm cube turned by 4 degrees hangs 1.4 mm lower). The impact adds the skin
    # and commits (0.9). The commit needs the proximity (the contact terms alone, 0.67,
    # reach neither threshold): over a remote loop a stalled tick jolts the grasp in mid
    # air, and the skin feels it as strongly as a landing (measured over CAN FD in the
    # test guest: skin energy 8 (m/s^2)^2 for 20 ms, 0.2-4 for 0.1 s after, 20 mm above
    # the table), which committed the table contact there. A table met more than 5.6 mm
    # early (the term under 0.7) is not committed: Lower times out into failure.
    # Context: 0.15 s into the phase (past the skin transient of its start), the object
    # commanded to move, steadily (the alert's 0.1 s blend decelerates at 0.38 m/s^2).
    - name: object_world_contact
      preparatory: 0.72
      commitment: 0.9
      sensor:
        - {feature: skin_energy, weight: 1, cdf: {type: trapezoid, points: [0.3, 0.6, 300, 380]}}
        - {feature: force_n_energy, weight: 2, cdf: {type: ramp, from: 0.05, to: 0.04}}
        - {feature: grasp_height, weight: 1.5, cdf: {type: ramp, from: -0.1170, to: -0.1185}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.15}}
        - {feature: speed_cmd, cdf: {type: ramp, from: 0.001, to: 0.002}}
        - {feature: accel_cmd, cdf: {type: ramp, from: 1.0, to: 0.5}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Acquire, phases: [Acquire, Lift, Replace, Retract, Relax]}

    # --- Acquire: one chain per finger -------------------------------------------------
    - name: Acquire
      type: manager
      description: both fingers reach the object and press on it, each on its own
      chains:
        - {name: left, entry: OpenL, phases: [OpenL, ExtendL, PressL, HeldL]}
        - {name: right, entry: OpenR, phases: [OpenR, ExtendR, PressR, HeldR]}
      exits:
        success: Lift
        failure: Relax
    - name: OpenL
      description: open the finger beside the object (free motion)
      fingers: [left]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.3, target: {left_j1: -0.15, left_j2: 0.15}}
      exits:
        trajectory_done: ExtendL
    - name: ExtendL
      description: the fingertip moves toward the object until it feels it
      fingers: [left]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0.04, 0, 0], duration_s: 0.85}
      alerts: {contact_left: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 2.5
      exits:
        contact_left: PressL
        timeout: {to: OpenL, retries: 2, exhausted: {outcome: failure}}
    - name: PressL
      description: halt the setpoint inside the object; the contact force ramps to 0.8 N
      fingers: [left]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      startup: {type: halt_inside, force_n: 0.8, duration_s: 0.15}
      exits:
        startup_done: HeldL
    - name: HeldL
      description: keep pressing until the other finger is there too
      fingers: [left]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      outcome: success
    - name: OpenR
      description: open the finger beside the object (free motion)
      fingers: [right]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.3, target: {right_j1: -0.15, right_j2: 0.15}}
      exits:
        trajectory_done: ExtendR
    - name: ExtendR
      description: the fingertip moves toward the object until it feels it
      fingers: [right]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [-0.04, 0, 0], duration_s: 0.85}
      alerts: {contact_right: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 2.5
      exits:
        contact_right: PressR
        timeout: {to: OpenR, retries: 2, exhausted: {outcome: failure}}
    - name: PressR
      description: halt the setpoint inside the object; the contact force ramps to 0.8 N
      fingers: [right]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      startup: {type: halt_inside, force_n: 0.8, duration_s: 0.15}
      exits:
        startup_done: HeldR
    - name: HeldR
      description: keep pressing until the other finger is there too
      fingers: [right]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      outcome: success

    # --- Lift: cooperative, free motion --------------------------------------------------
    # Lift and Lower control the object's orientation too (with two fingers, the
    # tip-to-tip line): without it a cube grasped off the fingers' centre turned in the
    # hand's plane as it was carried, landed on an edge, often before the alert had
    # slowed it, and bounced (49 of the 100 seeded variants of the test lost contact).
    # Lower's is soft (0.05 N m/rad): at Lift's 0.3 N m/rad the law resisted the table
    # turning the landed cube flat and the landing rang (ripple 0.48 N in the default run).
    # Rotation about the tip-to-tip line stays free: only the tips' torsional friction
    # holds it, and a cube placed off the finger plane still creeps by up to ~1.5 degrees
    # about it, lands on an edge slowly and then turns flat under the press.
    - name: Lift
      description: squeeze to 3 N, then raise the object 25 mm
      fingers: [left, right]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: true, mass: 0.075, squeeze_n: 0.8}
      startup: {type: force_ramp, to_n: 3.0, duration_s: 0.3}
      trajectory: {type: object_min_jerk, duration_s: 1.0, offset: [0, 0, 0.025]}
      timeout_s: 3
      exits:
        trajectory_done: Replace
        stripped: {to: Acquire, retries: 1, exhausted: Relax}
        timeout: Relax

    # --- Replace: cooperative, free motion then constrained by the table -----------------
    - name: Replace
      type: manager
      description: lower the object onto the table and press it there with 2 N
      chains:
        - {name: place, entry: Lower, phases: [Lower, Place]}
      exits:
        success: Retract
        failure: Relax
    - name: Lower
      description: carry the object down at 4 cm/s; near the table slow the grasp to 2 mm/s (the object, rolling on the fingertips, ~3.6 mm/s)
      fingers: [left, right]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: true, rot_stiffness: 0.05, rot_damping: 0.002, mass: 0.075, squeeze_n: 3.0}
      trajectory: {type: object_constant_velocity, velocity: [0, 0, -0.04], duration_s: 3}
      alerts: {object_world_contact: {type: approach_velocity, speed_m_per_s: 0.002, blend_s: 0.1}}
      timeout_s: 4
      exits:
        object_world_contact: Place
        timeout: {outcome: failure}
    # The table takes most of the object's weight at once (the law carries only 40 g of it:
    # mass 0.04), which keeps the object down through the impact's rebound; the setpoint
    # then goes 1.65 N / 300 N/m below the contact, so that the table carries 0.74 N (the
    # cube's weight) - 0.39 N + 1.65 N = 2 N. Dropping the whole weight at once (mass 0)
    # rang more (ripple 0.30 N against 0.22 N in the default run); carrying all of it let
    # the landings rebound (89 of the 100 seeded variants lost contact). The orientation is
    # left to the table (a flat face on it). A gentle squeeze loop (gain 0.2, 3 Hz) keeps
    # the grasp from ringing with the impact.
    - name: Place
      description: let the table take the weight, halt the object setpoint inside it; the object/world force ramps to 2 N
      fingers: [left, right]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: false, mass: 0.04, squeeze_n: 3.0, squeeze_gain: 0.2, squeeze_filter_hz: 3}
      startup: {type: halt_inside, force_n: 1.65, duration_s: 0.25, direction: [0, 0, -1]}
      trajectory: {type: hold, duration_s: 0.5}
      exits:
        trajectory_done: {outcome: success}

    # --- Retract: independent fingers, free motion ---------------------------------------
    - name: Retract
      description: release the object and open the fingers
      fingers: [left, right]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.6, offset: {left: [-0.025, 0, 0.01], right: [0.025, 0, 0.01]}}
      exits:
        trajectory_done: {outcome: success}

    # the safe phase, and where the task ends when it fails
    - name: Relax
      description: let the fingers go limp (gravity compensated)
      fingers: [left, right]
      law: {type: relax}
      outcome: failure
