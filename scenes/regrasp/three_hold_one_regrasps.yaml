# The paper's "three fingers hold while a fourth regrasps" (Hyde, Tremblay and Cutkosky
# 1995, parallel chains under a manager) on the four-finger hand: acquire a 40 x 40 x 50 mm,
# 100 g box from the table with all four fingers, lift it, then, with the box in the air,
# move the index finger to a new point on its face while the other three hold it:
#
#   Top:      Acquire -> Lift -> Hold -> Regrasp -> Hold4 -> Replace -> Retract
#   Acquire:  one chain per finger, in parallel: pre-shape, extend toward the box until the
#             fingertip feels it (contact event), halt the setpoint inside it (0.8 N).
#   Lift:     the four fingers under cooperative object impedance squeeze to 2 N each and
#             raise the grasp 20 mm (the box rises about 25 mm: the fingertips roll up
#             its faces as the fingers curl); Hold keeps it there 0.5 s.
#   Regrasp:  a manager with two parallel chains on disjoint fingers:
#             hold3:   middle, thumb and ring hold the box under object impedance alone:
#                      the grasp matrix and the squeeze are the three contacts', so each
#                      carries a third of the weight instead of a quarter, and the squeeze
#                      ramps from 2 N to 3 N a contact (the grip of four carried by three).
#                      The box stripped from the three (their skins feel it slide, or
#                      they lose it: stripped3) fails the manager and the task.
#             regrasp: the index finger lifts off its face (12 mm, fingertip impedance),
#                      slides 8 mm along it in the air (+x in B), comes back toward the
#                      face until it feels it (contact_index commits), halts inside it
#                      (0.8 N) and reports success; a finger that finds nothing in time
#                      fails the manager and the task.
#             The manager succeeds when both chains have: Hold3 reports success on
#             entry and holds on until ReheldI reports it too.
#   Hold4:    the four fingers hold the box together again (object impedance over four,
#             2 N a contact) for 0.5 s.
#   Replace:  lower the box onto the table (slowed by the object_world_contact alert), press
#             it there with 1 N; Retract lets go and opens the fingers.
#
# Frames: B is the palm, z up; middle at +x, index at +y, thumb at -x, ring at -y (B's
# axes are W's: the palm is not rotated). tests/sim/regrasp_test.cpp measures the regrasp
# (the box's drift, the index finger's lift-off and new contact, the three fingers' forces)
# over seeded variants.
name: three_hold_one_regrasps
duration_s: 8
hand:
  urdf: ../hands/four_finger.urdf
  base: {position: [0, 0, 0.14], rpy: [0, 0, 0]}
  initial_q: {middle_abd: 0, middle_j1: -0.1, middle_j2: 0.1, index_abd: 0, index_j1: -0.1, index_j2: 0.1, thumb_abd: 0, thumb_j1: -0.1, thumb_j2: 0.1, ring_abd: 0, ring_j1: -0.1, ring_j2: 0.1}
  fingertip:
    friction: 1.0
    spinning_friction: 0.003
    contact: {stiffness: 3000, damping: 1}
objects:
  - name: object
    shape: {type: box, size: [0.04, 0.04, 0.05]}
    mass: 0.1
    pose: {position: [0, 0, 0.025], rpy: [0, 0, 0]}
    friction: 0.8
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6, contact: {stiffness: 20000, damping: 30}}
sensors:
  encoder: {resolution: 1e-5, noise: 1e-5}
  joint_torque: {noise: 0.001}
  tip_force: {bandwidth_hz: 200, noise: 0.005}
  skin_accel: {rate_hz: 4000, noise: 0.05, gain: 1}
# physics at 1 kHz: the cheapest rate that keeps this scene's results (docs/simulation.md,
# "Rates and cost: the frontier")
physics: {rate_hz: 1000, solver_iterations: 50, seed: 1}
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  features:
    - {name: force_middle, type: force_magnitude, finger: middle}
    - {name: force_index, type: force_magnitude, finger: index}
    - {name: force_thumb, type: force_magnitude, finger: thumb}
    - {name: force_ring, type: force_magnitude, finger: ring}
    - {name: skin_middle, type: skin_accel_peak, finger: middle}
    - {name: skin_thumb, type: skin_accel_peak, finger: thumb}
    - {name: skin_ring, type: skin_accel_peak, finger: ring}
    - {name: grasp_height, type: grasp_position, fingers: [middle, index, thumb, ring], axis: z}
    - {name: load, type: grasp_load, fingers: [middle, index, thumb, ring]}
  events:
    - name: contact_middle
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_middle, cdf: {type: ramp, from: 0.03, to: 0.2}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    - name: contact_index
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_index, cdf: {type: ramp, from: 0.03, to: 0.2}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    - name: contact_thumb
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_thumb, cdf: {type: ramp, from: 0.03, to: 0.2}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    - name: contact_ring
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_ring, cdf: {type: ramp, from: 0.03, to: 0.2}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    # the box is stripped from the four: three of the fingertips lose it (each finger's term
    # is a quarter of the confidence)
    - name: stripped
      preparatory: 0.5
      commitment: 0.75
      hysteresis: 0.1
      sensor:
        - {feature: force_middle, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_index, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_thumb, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_ring, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.05}}
    # ... and from the three that hold it while the index finger regrasps: it slides through
    # them (their skins feel the slip vibration) or they lose it
    - name: stripped3
      preparatory: 0.3
      commitment: 0.45
      hysteresis: 0.1
      sensor:
        - {feature: force_middle, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_thumb, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_ring, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: skin_middle, weight: 1, cdf: {type: ramp, from: 3, to: 15}}
        - {feature: skin_thumb, weight: 1, cdf: {type: ramp, from: 3, to: 15}}
        - {feature: skin_ring, weight: 1, cdf: {type: ramp, from: 3, to: 15}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.05}}
    # the table under the box: the grasp is back near the height it had on the table and
    # the fingers no longer carry the box's weight
    - name: object_world_contact
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: grasp_height, weight: 0.4, cdf: {type: ramp, from: -0.1105, to: -0.1125}}
        - {feature: load, weight: 0.6, cdf: {type: ramp, from: 0.45, to: 0.15}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Acquire, phases: [Acquire, Lift, Hold, Regrasp, Hold4, Replace, Retract, Relax]}

    # --- Acquire: one chain per finger -------------------------------------------------
    - name: Acquire
      type: manager
      description: every finger reaches the box and presses on it, each on its own
      chains:
        - {name: middle, entry: OpenM, phases: [OpenM, ExtendM, PressM, HeldM]}
        - {name: index, entry: OpenI, phases: [OpenI, ExtendI, PressI, HeldI]}
        - {name: thumb, entry: OpenT, phases: [OpenT, ExtendT, PressT, HeldT]}
        - {name: ring, entry: OpenR, phases: [OpenR, ExtendR, PressR, HeldR]}
      exits:
        success: Lift
        failure: Relax
    - name: OpenM
      description: pre-shape the finger beside the box (free motion)
      fingers: [middle]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.2, target: {middle_abd: 0, middle_j1: -0.1, middle_j2: 0.1}}
      exits:
        trajectory_done: ExtendM
    - name: ExtendM
      description: the fingertip moves toward the box until it feels it
      fingers: [middle]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [-0.04, 0, 0], duration_s: 0.85}
      alerts: {contact_middle: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_middle: PressM
        timeout: {to: OpenM, retries: 2, exhausted: {outcome: failure}}
    - name: PressM
      description: halt the setpoint inside the box; the contact force ramps to 0.8 N
      fingers: [middle]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      startup: {type: halt_inside, force_n: 0.8, duration_s: 0.15}
      exits:
        startup_done: HeldM
    - name: HeldM
      description: keep pressing until the other fingers are there too
      fingers: [middle]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      outcome: success
    - name: OpenI
      description: pre-shape the finger beside the box (free motion)
      fingers: [index]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.2, target: {index_abd: 0, index_j1: -0.1, index_j2: 0.1}}
      exits:
        trajectory_done: ExtendI
    - name: ExtendI
      description: the fingertip moves toward the box until it feels it
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0, -0.04, 0], duration_s: 0.85}
      alerts: {contact_index: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_index: PressI
        timeout: {to: OpenI, retries: 2, exhausted: {outcome: failure}}
    - name: PressI
      description: halt the setpoint inside the box; the contact force ramps to 0.8 N
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      startup: {type: halt_inside, force_n: 0.8, duration_s: 0.15}
      exits:
        startup_done: HeldI
    - name: HeldI
      description: keep pressing until the other fingers are there too
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      outcome: success
    - name: OpenT
      description: pre-shape the finger beside the box (free motion)
      fingers: [thumb]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.2, target: {thumb_abd: 0, thumb_j1: -0.1, thumb_j2: 0.1}}
      exits:
        trajectory_done: ExtendT
    - name: ExtendT
      description: the fingertip moves toward the box until it feels it
      fingers: [thumb]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0.04, 0, 0], duration_s: 0.85}
      alerts: {contact_thumb: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_thumb: PressT
        timeout: {to: OpenT, retries: 2, exhausted: {outcome: failure}}
    - name: PressT
      description: halt the setpoint inside the box; the contact force ramps to 0.8 N
      fingers: [thumb]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      startup: {type: halt_inside, force_n: 0.8, duration_s: 0.15}
      exits:
        startup_done: HeldT
    - name: HeldT
      description: keep pressing until the other fingers are there too
      fingers: [thumb]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      outcome: success
    - name: OpenR
      description: pre-shape the finger beside the box (free motion)
      fingers: [ring]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.2, target: {ring_abd: 0, ring_j1: -0.1, ring_j2: 0.1}}
      exits:
        trajectory_done: ExtendR
    - name: ExtendR
      description: the fingertip moves toward the box until it feels it
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0, 0.04, 0], duration_s: 0.85}
      alerts: {contact_ring: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_ring: PressR
        timeout: {to: OpenR, retries: 2, exhausted: {outcome: failure}}
    - name: PressR
      description: halt the setpoint inside the box; the contact force ramps to 0.8 N
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      startup: {type: halt_inside, force_n: 0.8, duration_s: 0.15}
      exits:
        startup_done: HeldR
    - name: HeldR
      description: keep pressing until the other fingers are there too
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      outcome: success

    # --- Lift and Hold: the four fingers, cooperative ------------------------------------
    - name: Lift
      description: squeeze to 2 N a contact, then raise the box 20 mm
      fingers: [middle, index, thumb, ring]
      law: {type: object_impedance, stiffness: 300, damping: 6, mass: 0.1, squeeze_n: 0.8}
      startup: {type: force_ramp, to_n: 2.0, duration_s: 0.3}
      trajectory: {type: object_min_jerk, duration_s: 0.8, offset: [0, 0, 0.02]}
      timeout_s: 3
      exits:
        trajectory_done: Hold
        stripped: {to: Acquire, retries: 1, exhausted: Relax}
        timeout: Relax
    - name: Hold
      description: hold the box up with four fingers
      fingers: [middle, index, thumb, ring]
      law: {type: object_impedance, stiffness: 300, damping: 6, mass: 0.1, squeeze_n: 2.0}
      trajectory: {type: hold, duration_s: 0.5}
      exits:
        trajectory_done: Regrasp
        stripped: Relax

    # --- Regrasp: three hold, one moves, in parallel -------------------------------------
    - name: Regrasp
      type: manager
      description: middle, thumb and ring hold the box while the index finger moves to a new point on its face
      chains:
        - {name: hold3, entry: Hold3, phases: [Hold3]}
        - {name: regrasp, entry: LiftOffI, phases: [LiftOffI, ShiftI, ReachI, RepressI, ReheldI]}
      exits:
        success: Hold4
        failure: Relax
    - name: Hold3
      description: three fingers hold the box; the squeeze of each ramps to 3 N
      fingers: [middle, thumb, ring]
      law: {type: object_impedance, stiffness: 300, damping: 6, mass: 0.1, squeeze_n: 2.0}
      startup: {type: force_ramp, to_n: 3.0, duration_s: 0.15}
      trajectory: {type: hold}
      outcome: success
      exits:
        stripped3: {outcome: failure}
    - name: LiftOffI
      description: the index fingertip leaves the box's face (+y in B), 12 mm
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.3, offset: {index: [0, 0.012, 0]}}
      exits:
        trajectory_done: ShiftI
    - name: ShiftI
      description: in the air, the fingertip moves 8 mm along the face (+x in B)
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.3, offset: {index: [0.008, 0, 0]}}
      exits:
        trajectory_done: ReachI
    - name: ReachI
      description: back toward the face until the fingertip feels the box again
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0, -0.03, 0], duration_s: 0.8}
      alerts: {contact_index: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.2
      exits:
        contact_index: RepressI
        timeout: {outcome: failure}
    - name: RepressI
      description: halt the setpoint inside the box; the contact force ramps to 0.8 N
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      startup: {type: halt_inside, force_n: 0.8, duration_s: 0.15}
      exits:
        startup_done: ReheldI
    - name: ReheldI
      description: keep pressing at the new point
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      outcome: success

    # --- Hold4: the four fingers together again ------------------------------------------
    - name: Hold4
      description: the four fingers hold the box together again
      fingers: [middle, index, thumb, ring]
      law: {type: object_impedance, stiffness: 300, damping: 6, mass: 0.1, squeeze_n: 2.0}
      startup: {type: force_ramp, to_n: 2.0, duration_s: 0.15}
      trajectory: {type: hold, duration_s: 0.5}
      exits:
        trajectory_done: Replace
        stripped: Relax

    # --- Replace and Retract -------------------------------------------------------------
    - name: Replace
      type: manager
      description: lower the box onto the table and press it there with 1 N
      chains:
        - {name: place, entry: Lower, phases: [Lower, Place]}
      exits:
        success: Retract
        failure: Relax
    - name: Lower
      description: carry the box down at 2 cm/s; near the table slow to 0.5 cm/s
      fingers: [middle, index, thumb, ring]
      law: {type: object_impedance, stiffness: 300, damping: 6, mass: 0.1, squeeze_n: 2.0}
      trajectory: {type: object_constant_velocity, velocity: [0, 0, -0.02], duration_s: 2}
      alerts: {object_world_contact: {type: approach_velocity, speed_m_per_s: 0.005, blend_s: 0.05}}
      timeout_s: 3
      exits:
        object_world_contact: Place
        timeout: {outcome: failure}
    - name: Place
      description: halt the box's setpoint inside the table; the object/world force ramps to 1 N
      fingers: [middle, index, thumb, ring]
      law: {type: object_impedance, stiffness: 300, damping: 6, mass: 0.1, squeeze_n: 2.0}
      startup: {type: halt_inside, force_n: 1.0, duration_s: 0.25, direction: [0, 0, -1]}
      trajectory: {type: hold, duration_s: 0.3}
      exits:
        trajectory_done: {outcome: success}
    - name: Retract
      description: release the box and open the fingers
      fingers: [middle, index, thumb, ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.5, offset: {middle: [0.015, 0, 0.005], index: [0, 0.015, 0.005], thumb: [-0.015, 0, 0.005], ring: [0, -0.015, 0.005]}}
      exits:
        trajectory_done: {outcome: success}

    # the safe phase, and where the task ends when it fails
    - name: Relax
      description: let the fingers go limp (gravity compensated)
      fingers: [middle, index, thumb, ring]
      law: {type: relax}
      outcome: failure
