# The paper's "three fingers hold while a fourth regrasps" (Hyde, Tremblay and Cutkosky
# 1995, parallel chains under a manager) on SimLab's Allegro hand (right; see README.md),
# set up as allegro_acquire_lift_replace.yaml: palm down, tilted 20 degrees, one chain per
# finger acquires a 45 x 120 x 60 mm, 80 g box and the four fingers lift it 25 mm under
# object impedance squeezing along the faces' normal (squeeze_axis, B's z). Then:
#
#   Regrasp:  a manager with two parallel chains on disjoint fingers:
#             hold3:   the index and middle fingers and the thumb hold the box under
#                      object impedance alone (the grasp and the squeeze are the three
#                      contacts'; the squeeze ramps from 2 N to 3 N a contact). The box
#                      stripped from them (two of the three lose it: stripped3) fails the
#                      manager.
#             regrasp: the ring finger backs 12 mm off its face (along its approach),
#                      moves 8 mm along the face toward the middle finger (B's +y), comes
#                      back until it feels the box (contact_ring), presses 0.8 N and
#                      reports success.
#   Hold4:    the four fingers hold it together again 0.5 s; then Replace puts it back on
#             the table and Retract lets go.
#
# The ring finger regrasps, not the index finger: the thumb sits between the index and
# middle fingers across the box (B's y 0.02 against 0.049 and 0), so those three squeeze
# it nearly without a twist; with the index finger away, the middle and ring fingers
# (y 0 and -0.049) twisted the box against the thumb and it slid 8 mm along its length.
# Hold, Hold3 and Hold4 hold the orientation three times stiffer than the default
# (rot_stiffness 1 N m/rad): each change of the holding fingers restarts the orientation
# setpoint from the fingertips (docs/control-laws.md) and the box turns to the new law's
# steady error; at 0.3 N m/rad it turned 2.8 degrees as the three took over and 6.2 by the
# end of Hold4, at 1 N m/rad 1.9 and 3.7.
#
# Directions are in B (W's up is [-0.9397, 0, -0.342] in B; the fingers approach the box
# along [0.342, 0, -0.9397], W's horizontal). tests/sim/regrasp_test.cpp measures the
# regrasp.
name: allegro_three_hold_one_regrasps
duration_s: 8.5
hand:
  urdf: ../../../shared/hands/allegro_simlab/allegro_hand_description_right.urdf
  # palm down: B's x (the palm normal) points down in W, the fingers (B's z) along W's x
  base: {position: [0, 0, 0.13], rpy: [0, 1.9198621771937625, 0]}
  fingers:
    - {name: index, tip_link: link_3.0_tip}
    - {name: middle, tip_link: link_7.0_tip}
    - {name: ring, tip_link: link_11.0_tip}
    - {name: thumb, tip_link: link_15.0_tip}
  initial_q: {joint_0.0: 0.0, joint_1.0: 0.25, joint_2.0: 1.1, joint_3.0: 0.8, joint_4.0: 0.0, joint_5.0: 0.25, joint_6.0: 1.1, joint_7.0: 0.8, joint_8.0: 0.0, joint_9.0: 0.25, joint_10.0: 1.1, joint_11.0: 0.8, joint_12.0: 1.396, joint_13.0: 0.3, joint_14.0: 0.5, joint_15.0: 0.6}
  fingertip:
    friction: 1.0
    spinning_friction: 0.003
    contact: {stiffness: 3000, damping: 1}
objects:
  - name: object
    shape: {type: box, size: [0.045, 0.12, 0.06]}
    mass: 0.08
    pose: {position: [-0.0075, 0, 0.03], rpy: [0, 0, 0]}
    friction: 0.8
table: {height: 0, size: [0.6, 0.6, 0.05], friction: 0.6, contact: {stiffness: 20000, damping: 30}}
sensors:
  encoder: {resolution: 1e-5, noise: 1e-5}
  joint_torque: {noise: 0.001}
  tip_force: {bandwidth_hz: 200, noise: 0.005}
# physics at 1 kHz: the cheapest rate that keeps this scene's results (docs/simulation.md,
# "Rates and cost: the frontier")
physics: {rate_hz: 1000, solver_iterations: 50, seed: 1}
task:
  root: Top
  safe_phase: Relax
  control_rate_hz: 1000
  features:
    - {name: force_index, type: force_magnitude, finger: index}
    - {name: force_middle, type: force_magnitude, finger: middle}
    - {name: force_ring, type: force_magnitude, finger: ring}
    - {name: force_thumb, type: force_magnitude, finger: thumb}
    - {name: grasp_height, type: grasp_position, fingers: [index, middle, ring, thumb], axis: x}
    - {name: load, type: grasp_load, fingers: [index, middle, ring, thumb], direction: [0.9397, 0, 0.342]}
  events:
    - name: contact_index
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_index, cdf: {type: ramp, from: 0.03, to: 0.2}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    - name: contact_middle
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_middle, cdf: {type: ramp, from: 0.03, to: 0.2}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    - name: contact_ring
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_ring, cdf: {type: ramp, from: 0.03, to: 0.2}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    - name: contact_thumb
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: force_thumb, cdf: {type: ramp, from: 0.03, to: 0.2}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
    # the object is stripped from the grasp: three of the four fingertips lose it (each
    # finger's term is a quarter of the confidence)
    - name: stripped
      preparatory: 0.5
      commitment: 0.75
      hysteresis: 0.1
      sensor:
        - {feature: force_index, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_middle, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_ring, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_thumb, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.05}}
    # the object is stripped from the three that hold it while the ring finger regrasps:
    # two of them lose it
    - name: stripped3
      preparatory: 0.5
      commitment: 0.66
      hysteresis: 0.1
      sensor:
        - {feature: force_index, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_middle, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
        - {feature: force_thumb, weight: 1, cdf: {type: ramp, from: 0.3, to: 0.1}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.05}}
    # the table under the object: the grasp is back near the height it had on the table
    # (B's x is down) and the fingers no longer carry the object's weight
    - name: object_world_contact
      preparatory: 0.3
      commitment: 0.8
      sensor:
        - {feature: grasp_height, weight: 0.4, cdf: {type: ramp, from: 0.074, to: 0.077}}
        - {feature: load, weight: 0.6, cdf: {type: ramp, from: 0.35, to: 0.1}}
      context:
        - {feature: time_in_phase, cdf: {type: step, at: 0.02}}
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: Acquire, phases: [Acquire, Lift, Hold, Regrasp, Hold4, Replace, Retract, Relax]}
    - name: Acquire
      type: manager
      description: every finger reaches the object and presses on it, each on its own
      chains:
        - {name: index, entry: OpenI, phases: [OpenI, ExtendI, PressI, HeldI]}
        - {name: middle, entry: OpenM, phases: [OpenM, ExtendM, PressM, HeldM]}
        - {name: ring, entry: OpenR, phases: [OpenR, ExtendR, PressR, HeldR]}
        - {name: thumb, entry: OpenT, phases: [OpenT, ExtendT, PressT, HeldT]}
      exits:
        success: Lift
        failure: Relax
    - name: OpenI
      description: pre-shape the finger beside the object (free motion)
      fingers: [index]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.3, target: {joint_0.0: 0.0, joint_1.0: 0.25, joint_2.0: 1.1, joint_3.0: 0.8}}
      exits:
        trajectory_done: ExtendI
    - name: ExtendI
      description: the fingertip moves toward the object until it feels it
      fingers: [index]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0.01026, 0, -0.02819], duration_s: 1.0}
      alerts: {contact_index: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_index: PressI
        timeout: {to: OpenI, retries: 2, exhausted: {outcome: failure}}
    - name: PressI
      description: halt the setpoint inside the object; the contact force ramps to 0.8 N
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
    - name: OpenM
      description: pre-shape the finger beside the object (free motion)
      fingers: [middle]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.3, target: {joint_4.0: 0.0, joint_5.0: 0.25, joint_6.0: 1.1, joint_7.0: 0.8}}
      exits:
        trajectory_done: ExtendM
    - name: ExtendM
      description: the fingertip moves toward the object until it feels it
      fingers: [middle]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0.01026, 0, -0.02819], duration_s: 1.0}
      alerts: {contact_middle: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_middle: PressM
        timeout: {to: OpenM, retries: 2, exhausted: {outcome: failure}}
    - name: PressM
      description: halt the setpoint inside the object; the contact force ramps to 0.8 N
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
    - name: OpenR
      description: pre-shape the finger beside the object (free motion)
      fingers: [ring]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.3, target: {joint_8.0: 0.0, joint_9.0: 0.25, joint_10.0: 1.1, joint_11.0: 0.8}}
      exits:
        trajectory_done: ExtendR
    - name: ExtendR
      description: the fingertip moves toward the object until it feels it
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0.01026, 0, -0.02819], duration_s: 1.0}
      alerts: {contact_ring: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_ring: PressR
        timeout: {to: OpenR, retries: 2, exhausted: {outcome: failure}}
    - name: PressR
      description: halt the setpoint inside the object; the contact force ramps to 0.8 N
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
    - name: OpenT
      description: pre-shape the finger beside the object (free motion)
      fingers: [thumb]
      law: {type: joint_impedance, kp: 2.0, kd: 0.05}
      trajectory: {type: min_jerk, duration_s: 0.3, target: {joint_12.0: 1.396, joint_13.0: 0.3, joint_14.0: 0.5, joint_15.0: 0.6}}
      exits:
        trajectory_done: ExtendT
    - name: ExtendT
      description: the fingertip moves toward the object until it feels it
      fingers: [thumb]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [-0.01026, 0, 0.02819], duration_s: 1.0}
      alerts: {contact_thumb: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_thumb: PressT
        timeout: {to: OpenT, retries: 2, exhausted: {outcome: failure}}
    - name: PressT
      description: halt the setpoint inside the object; the contact force ramps to 0.8 N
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
    - name: Lift
      description: squeeze to 2 N, then raise the object 25 mm (B's -x is up)
      fingers: [index, middle, ring, thumb]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: true, mass: 0.08, squeeze_n: 0.8, squeeze_axis: [0, 0, 1]}
      startup: {type: force_ramp, to_n: 2.0, duration_s: 0.3}
      trajectory: {type: object_min_jerk, duration_s: 1.0, offset: [-0.02349, 0, -0.008551]}
      timeout_s: 3
      exits:
        trajectory_done: Hold
        stripped: {to: Acquire, retries: 1, exhausted: Relax}
        timeout: Relax
    - name: Hold
      description: hold the object up with the four fingers
      fingers: [index, middle, ring, thumb]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: true, rot_stiffness: 1.0, rot_damping: 0.015, mass: 0.08, squeeze_n: 2.0, squeeze_axis: [0, 0, 1]}
      trajectory: {type: hold, duration_s: 0.5}
      exits:
        trajectory_done: Regrasp
        stripped: Relax
    - name: Regrasp
      type: manager
      description: index, middle and thumb hold the object while the ring finger moves to a new point on its face
      chains:
        - {name: hold3, entry: Hold3, phases: [Hold3]}
        - {name: regrasp, entry: LiftOffR, phases: [LiftOffR, ShiftR, ReachR, RepressR, ReheldR]}
      exits:
        success: Hold4
        failure: Relax
    - name: Hold3
      description: three fingers hold the object; the squeeze of each ramps to 3 N
      fingers: [index, middle, thumb]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: true, rot_stiffness: 1.0, rot_damping: 0.015, mass: 0.08, squeeze_n: 2.0, squeeze_axis: [0, 0, 1]}
      startup: {type: force_ramp, to_n: 3.0, duration_s: 0.15}
      trajectory: {type: hold}
      outcome: success
      exits:
        stripped3: {outcome: failure}
    - name: LiftOffR
      description: the ring fingertip backs 12 mm off the box's face, along its approach
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.3, offset: {ring: [-0.0041, 0, 0.01128]}}
      exits:
        trajectory_done: ShiftR
    - name: ShiftR
      description: in the air, the fingertip moves 8 mm along the face toward the middle finger
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.3, offset: {ring: [0, 0.008, 0]}}
      exits:
        trajectory_done: ReachR
    - name: ReachR
      description: back toward the face until the fingertip feels the box again
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: constant_velocity_tip, velocity: [0.01026, 0, -0.02819], duration_s: 1.0}
      alerts: {contact_ring: {type: approach_velocity, speed_m_per_s: 0.01}}
      timeout_s: 1.5
      exits:
        contact_ring: RepressR
        timeout: {outcome: failure}
    - name: RepressR
      description: halt the setpoint inside the box; the contact force ramps to 0.8 N
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      startup: {type: halt_inside, force_n: 0.8, duration_s: 0.15}
      exits:
        startup_done: ReheldR
    - name: ReheldR
      description: keep pressing at the new point
      fingers: [ring]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: hold}
      outcome: success
    - name: Hold4
      description: the four fingers hold the object together again
      fingers: [index, middle, ring, thumb]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: true, rot_stiffness: 1.0, rot_damping: 0.015, mass: 0.08, squeeze_n: 2.0, squeeze_axis: [0, 0, 1]}
      startup: {type: force_ramp, to_n: 2.0, duration_s: 0.15}
      trajectory: {type: hold, duration_s: 0.5}
      exits:
        trajectory_done: Replace
        stripped: Relax
    - name: Replace
      type: manager
      description: lower the object onto the table and press it there with 1 N
      chains:
        - {name: place, entry: Lower, phases: [Lower, Place]}
      exits:
        success: Retract
        failure: Relax
    - name: Lower
      description: carry the object down at 2 cm/s; near the table slow to 0.5 cm/s
      fingers: [index, middle, ring, thumb]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: true, mass: 0.08, squeeze_n: 2.0, squeeze_axis: [0, 0, 1]}
      trajectory: {type: object_constant_velocity, velocity: [0.01879, 0, 0.00684], duration_s: 3}
      alerts: {object_world_contact: {type: approach_velocity, speed_m_per_s: 0.005, blend_s: 0.05}}
      timeout_s: 4
      exits:
        object_world_contact: Place
        timeout: {outcome: failure}
    - name: Place
      description: halt the object setpoint inside the table; the object/world force ramps to 1 N
      fingers: [index, middle, ring, thumb]
      law: {type: object_impedance, stiffness: 300, damping: 6, orientation: true, mass: 0.08, squeeze_n: 2.0, squeeze_axis: [0, 0, 1]}
      startup: {type: halt_inside, force_n: 1.0, duration_s: 0.25, direction: [0.9397, 0, 0.342]}
      trajectory: {type: hold, duration_s: 0.5}
      exits:
        trajectory_done: {outcome: success}
    - name: Retract
      description: release the object and open the fingers
      fingers: [index, middle, ring, thumb]
      law: {type: cartesian_impedance, stiffness: 200, damping: 4}
      trajectory: {type: min_jerk_tip, duration_s: 0.6, offset: {index: [-0.01624, 0, 0.01537], middle: [-0.01624, 0, 0.01537], ring: [-0.01624, 0, 0.01537], thumb: [-0.002557, 0, -0.02221]}}
      exits:
        trajectory_done: {outcome: success}
    - name: Relax
      description: let the fingers go limp (gravity compensated)
      fingers: [index, middle, ring, thumb]
      law: {type: relax}
      outcome: failure
