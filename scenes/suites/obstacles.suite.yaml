# The obstacle suite: the grasp-and-lift of lift.yaml among obstacles beside, above and
# in the path of the fingers and of the carried cube, at several distances, and moving
# obstacles that intrude during Lift. Each case expects either a clean pass (success,
# no link_collision) or the right event (link_collision into Retreat, task outcome
# `collision`; the cube meeting an obstacle shows as object/world force), and bounds the
# deepest link penetration from ground truth. Geometry (two_finger.urdf, base at z = 0.14):
# links are 8 mm in radius in the plane y = 0; closed on the cube the tips are at
# x = -+0.019, z = 0.018; lifting, they rise 20 mm and the elbows swing out to x = -+0.059.
# docs/suites.md describes the format.
name: obstacles
defaults:
  scene: lift.yaml
  timeout_s: 120
  expect:
    signals:
      gt_penetration.max: {max: 0.001}
cases:
  # nothing near: the reference
  - name: free
    expect: &clean
      outcome: success
      entered: [Close, Lift, Hold]
      never_entered: [Retreat, Relax]
      never_commits: [link_collision, object_world_contact]
      signals:
        gt_penetration.max: {max: 0.0}
        gt_object.object.z: {final_min: 0.035}

  # plates beside the fingers' plane, 4, 2 and 1 mm from the links, above the lifted cube
  - name: plates_beside
    sweep:
      grid:
        obstacles.plate_front.pose.position: [[0, 0.014, 0.093], [0, 0.012, 0.093], [0, 0.011, 0.093]]
    set:
      obstacles.plate_back.pose.position: [0, -0.014, 0.093]
    expect: *clean

  # posts beside the elbows' outward swing during Lift (elbow surface at x = -0.067)
  - name: post_beside_elbow
    sweep:
      grid:
        obstacles.post.pose.position: [[-0.085, 0, 0.07], [-0.078, 0, 0.07], [0.078, 0, 0.07]]
    expect: *clean
  - name: post_in_elbow_sweep
    sweep:
      grid:
        obstacles.post.pose.position: [[-0.068, 0, 0.07], [0.066, 0, 0.07]]
    expect: &collide_lift
      outcome: failure
      task_outcome: collision
      entered: [Close, Lift, Retreat]
      never_entered: [Hold]
      commits: [{event: link_collision, from: Lift, to: Retreat, after_s: 0.8}]

  # a thin post between the opening fingertip and the cube, at three distances
  - name: post_in_tip_path
    sweep:
      grid:
        obstacles.tip_post.pose.position: [[-0.034, 0, 0.02], [-0.029, 0, 0.02], [-0.025, 0, 0.02]]
    expect:
      outcome: failure
      task_outcome: collision
      never_entered: [Lift, Hold]
      commits: [{event: link_collision, from: Close, to: Retreat, within_s: 0.8}]

  # a bar above the cube, across the fingers' plane: clear of the lifted cube, or in its way
  - name: bar_above_clear
    sweep:
      grid:
        obstacles.bar.pose.position: [[0, 0, 0.075], [0, 0, 0.068]]
    expect: *clean
  - name: bar_in_object_path
    sweep:
      grid:
        obstacles.bar.pose.position: [[0, 0, 0.053], [0, 0, 0.048]]
    expect:
      task_outcome: blocked
      entered: [Lift]
      never_commits: [link_collision]
      commits: [{event: object_world_contact, from: Lift, to: Blocked}]
      signals:
        gt_object.object.world_force: {reaches: 0.3, from_s: 1.2}
        gt_object.object.z: {max: 0.047}

  # a post that moves into the left elbow's path during Lift, 0.2, 0.4 and 0.5 s into it
  # (timed from the phase, docs/scene-format.md "Phase-relative timing": the same moment of
  # the lift over a bus or after a slower Close; the waypoints' t count from `at`)
  - name: intruder_during_lift
    sweep:
      grid:
        obstacles.intruder.at: [{phase: Lift, after_s: 0.2}, {phase: Lift, after_s: 0.4}, {phase: Lift, after_s: 0.5}]
        obstacles.intruder.waypoints:
          - [{t: 0, position: [-0.12, 0, 0.07]}, {t: 0.4, position: [-0.062, 0, 0.07]}]
    expect: *collide_lift
  # ... and one that comes close and stops short (6 mm from the elbow)
  - name: intruder_stops_short
    set:
      obstacles.intruder.at: {phase: Lift, after_s: 0.2}
      obstacles.intruder.waypoints: [{t: 0, position: [-0.12, 0, 0.07]}, {t: 0.4, position: [-0.078, 0, 0.07]}]
    expect: *clean
  # a post that comes down toward the cube during Lift and stops above its lifted top
  - name: dropper_stops_above
    set:
      obstacles.intruder.at: {phase: Lift, after_s: 0.2}
      obstacles.intruder.waypoints: [{t: 0, position: [0, 0, 0.2]}, {t: 0.5, position: [0, 0, 0.11]}]
    expect: *clean

  # posts beside the elbows at random distances in the clear range (seeded)
  - name: post_random_clear
    sweep:
      random: {seed: 11, count: 2, ranges: {obstacles.post.pose.position.0: [-0.09, -0.077]}}
    set:
      obstacles.post.pose.position: [-0.08, 0, 0.07]
    expect: *clean
