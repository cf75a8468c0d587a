# The constraint-violation suite: each case puts one constraint into the Move phase of
# constraints.yaml (replacing its placeholder `probe`) and provokes it. Soft cases check
# the phase's reaction: the violation is recorded with its value and limit, the setpoint
# backs away (back_off) or stops (hold), Move is never left before its timeout and the
# joints stay below their effort limits (3 and 2 N m: no actuator saturation). Hard cases
# check the declared phase shift: the hard violation is recorded and fires `limit_hit`,
# which moves the task from Move to Retreat (task outcome `retreated`).
# The left fingertip starts at x = -0.046, z = 0.015 (W); `wall` in its path has its face
# at x = -0.030 (the paper's Figure 3: further setpoint motion into the obstacle raises
# the impedance force).
name: constraints
defaults:
  scene: constraints.yaml
  timeout_s: 120
cases:
  # --- impedance force: the links press on the wall ---------------------------------
  - name: impedance_force_soft_back_off
    set: &wall_push
      obstacles.wall.pose.position: [-0.025, 0, 0.06]
      task.phases.Move.trajectory: {type: constant_velocity_tip, velocity: {left: [0.02, 0, 0]}, duration_s: 1.2}
      task.phases.Move.constraints.probe: {name: imp, type: impedance_force, soft: 1.0, reaction: back_off}
    expect: &soft
      outcome: success
      entered: [Press, Move]
      never_entered: [Retreat]
      commits: [{event: timeout, from: Move, to: "outcome:success"}]
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 1.0}]
      never_violated: [{constraint: guard}]
      signals:
        gt_tau.left_j1: {abs_max: 2.9}
        gt_tau.left_j2: {abs_max: 1.9}
  - name: impedance_force_soft_hold
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe: {name: imp, type: impedance_force, soft: 1.0, reaction: hold}
    expect: *soft
  - name: impedance_force_hard
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe:
        {name: imp, type: impedance_force, soft: 1.0, hard: 2.0, reaction: none, event: limit_hit}
    expect: &hard
      outcome: failure
      task_outcome: retreated
      entered: [Press, Move, Retreat]
      commits: [{event: limit_hit, from: Move, to: Retreat}]
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 2.0}]
  - name: impedance_force_soft_then_hard
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe:
        {name: imp, type: impedance_force, soft: 1.0, hard: 2.0, reaction: none, event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: soft, limit: 1.0}, {constraint: imp, kind: hard, limit: 2.0}]
  # --- fingertip force (a feature constraint) pressing on the wall -------------------
  - name: feature_force_soft_back_off
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe: {name: imp, type: feature, feature: force_left, soft: 0.8, reaction: back_off}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 0.8}]
  - name: feature_force_hard
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe:
        {name: imp, type: feature, feature: force_left, hard: 1.5, reaction: none, event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 1.5}]
  # --- joint torque while pressing on the wall ----------------------------------------
  - name: joint_torque_soft_back_off
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe: {name: imp, type: joint_torque, joint: left_j1, soft: 0.08, reaction: back_off}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 0.08}]
  - name: joint_torque_hard
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe:
        {name: imp, type: joint_torque, joint: left_j1, hard: 0.12, reaction: none, event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 0.12}]
  # --- link clearance to the wall (FCL) -----------------------------------------------
  - name: link_clearance_soft_hold
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe:
        {name: imp, type: link_clearance, finger: left, obstacle: wall, soft: 0.004, below: true, reaction: hold}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 0.004}]
      signals:
        gt_penetration.max: {max: 0.0}
  - name: link_clearance_hard
    set:
      <<: *wall_push
      task.phases.Move.constraints.probe:
        {name: imp, type: link_clearance, finger: left, obstacle: wall, soft: 0.004, hard: 0.002, below: true,
         reaction: none, event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 0.002}]
      signals:
        gt_penetration.max: {max: 0.0}
  # --- setpoint acceleration: a fast tip move (no wall) ---------------------------------
  - name: setpoint_acceleration_soft_hold
    set: &fast_move
      task.phases.Move.trajectory: {type: min_jerk_tip, duration_s: 0.15, offset: {left: [0.01, 0, 0]}}
      task.phases.Move.constraints.probe: {name: imp, type: setpoint_acceleration, soft: 1.0, reaction: hold}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 1.0}]
  - name: setpoint_acceleration_hard
    set:
      <<: *fast_move
      task.phases.Move.constraints.probe:
        {name: imp, type: setpoint_acceleration, hard: 1.5, reaction: none, event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 1.5}]
  # --- joint position: the tip moves +x, the shoulder flexes past its limit -------------
  - name: joint_position_soft_hold
    set: &reach
      task.phases.Move.trajectory: {type: constant_velocity_tip, velocity: {left: [0.02, 0, 0]}, duration_s: 1.2}
      task.phases.Move.constraints.probe: {name: imp, type: joint_position, joint: left_j1, soft: -0.02, reaction: hold}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: -0.02}]
      signals:
        gt_q.left_j1: {max: 0.0}
  - name: joint_position_hard
    set:
      <<: *reach
      task.phases.Move.constraints.probe:
        {name: imp, type: joint_position, joint: left_j1, hard: -0.02, reaction: none, event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: -0.02}]
  # --- workspace box: the tip may not pass x = -0.035 (B) --------------------------------
  - name: workspace_soft_hold
    set:
      <<: *reach
      task.phases.Move.constraints.probe:
        {name: imp, type: workspace, finger: left, min: [-0.2, -0.1, -0.2], max: [-0.035, 0.1, 0], soft: 0,
         reaction: hold}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 0}]
      signals:
        gt_q.left_j1: {max: 0.0}
  - name: workspace_hard
    set:
      <<: *reach
      task.phases.Move.constraints.probe:
        {name: imp, type: workspace, finger: left, min: [-0.2, -0.1, -0.2], max: [-0.035, 0.1, 0], soft: 0,
         hard: 0.002, reaction: none, event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 0.002}]
  # --- friction cone: press the tip on the wall, then drag it up along the wall ----------
  - name: friction_cone_soft_back_off
    set: &drag
      obstacles.wall.pose.position: [-0.025, 0, 0.06]
      task.phases.Press.trajectory: {type: min_jerk_tip, duration_s: 0.3, offset: {left: [0.012, 0, 0]}}
      task.phases.Move.trajectory: {type: constant_velocity_tip, velocity: {left: [0, 0, 0.02]}, duration_s: 1.0}
      task.phases.Move.constraints.probe:
        {name: imp, type: friction_cone, finger: left, normal: [1, 0, 0], soft: 0.3, reaction: back_off}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 0.3}]
  - name: friction_cone_hard
    set:
      <<: *drag
      task.phases.Move.constraints.probe:
        {name: imp, type: friction_cone, finger: left, normal: [1, 0, 0], soft: 0.3, hard: 0.4, reaction: none,
         event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 0.4}]
  # --- contact normal force: too hard a push into the wall -------------------------------
  - name: normal_force_high_soft_back_off
    set: &push_down
      obstacles.wall.pose.position: [-0.025, 0, 0.06]
      task.phases.Press.trajectory: {type: min_jerk_tip, duration_s: 0.3, offset: {left: [0.01, 0, 0]}}
      task.phases.Move.trajectory: {type: min_jerk_tip, duration_s: 0.5, offset: {left: [0.015, 0, 0]}}
      task.phases.Move.constraints.probe:
        {name: imp, type: contact_normal_force, finger: left, normal: [1, 0, 0], soft: 1.0, reaction: back_off}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 1.0}]
  - name: normal_force_high_hard
    set:
      <<: *push_down
      task.phases.Move.constraints.probe:
        {name: imp, type: contact_normal_force, finger: left, normal: [1, 0, 0], hard: 1.5, reaction: none,
         event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 1.5}]
  # --- contact normal force: the contact is lost (the lower end of the range) ------------
  - name: normal_force_low_soft_hold
    set: &lift_off
      obstacles.wall.pose.position: [-0.025, 0, 0.06]
      task.phases.Press.trajectory: {type: min_jerk_tip, duration_s: 0.3, offset: {left: [0.012, 0, 0]}}
      task.phases.Move.trajectory: {type: min_jerk_tip, duration_s: 0.5, offset: {left: [-0.015, 0, 0]}}
      task.phases.Move.constraints.probe:
        {name: imp, type: contact_normal_force, finger: left, normal: [1, 0, 0], soft: 0.4, below: true,
         reaction: hold}
    expect:
      <<: *soft
      violated: [{constraint: imp, kind: soft, phase: Move, limit: 0.4}]
  - name: normal_force_low_hard
    set:
      <<: *lift_off
      task.phases.Move.constraints.probe:
        {name: imp, type: contact_normal_force, finger: left, normal: [1, 0, 0], soft: 0.4, hard: 0.2, below: true,
         reaction: none, event: limit_hit}
    expect:
      <<: *hard
      violated: [{constraint: imp, kind: hard, phase: Move, limit: 0.2}]
