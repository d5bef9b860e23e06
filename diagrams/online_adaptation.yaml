# Named scenarios of the online-adaptation experiments (README "Scenarios").
# Select one with `srnn-drake run --scenario NAME`; every field not given
# here takes the default documented in srnn_drake/scenario.py.
# Positions are normalized workspace units: the square [-1, 1]^2. The robot
# (tool radius in m, start position, safety stop and what follows a stop) is
# the `station` section; `description` is listed by `srnn-drake run --help`.

# E1: four via points at the corners of a square, visited in a loop; one
# unknown obstacle blocks the right edge. 400 s = 500 segments of 0.8 s.
e1: &e1
  description: E1, the paper's experiment - square loop, unknown obstacle on the right edge
  random_seed: 0
  simulation_duration: 400.0
  via_points: [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]
  via_tolerance: 0.1
  # No via-point timeout: these experiments measure how long the arm stays
  # stuck (the default, 30 s, would skip the blocked via point and move on).
  via_timeout: null
  obstacles:
    - {center: [0.6, 0.0], radius: 0.2}
  learner:
    enabled: true

# E1 without learning: the arm keeps getting stuck at the obstacle.
e1_no_learning:
  <<: *e1
  description: E1 without learning - the arm keeps getting stuck at the obstacle
  learner:
    enabled: false

# A few seconds of E1, for smoke tests.
smoke:
  <<: *e1
  description: 8 s of E1, for smoke tests
  simulation_duration: 8.0

# Other layouts for the learning study (docs/learning.md); same parameters.
# A smaller obstacle on the top edge, the loop run the other way round.
layout_top_small:
  <<: *e1
  description: study layout - a smaller obstacle on the top edge, loop reversed
  via_points: [[0.6, 0.6], [-0.6, 0.6], [-0.6, -0.6], [0.6, -0.6]]
  obstacles:
    - {center: [0.0, 0.6], radius: 0.15}

# Three via points (a triangle); a large obstacle on its long edge.
layout_triangle:
  <<: *e1
  description: study layout - three via points, a large obstacle on the long edge
  via_points: [[-0.7, -0.6], [0.7, -0.6], [0.0, 0.7]]
  obstacles:
    - {center: [0.0, -0.6], radius: 0.22}

# Five via points (a pentagon); an obstacle on one edge.
layout_pentagon:
  <<: *e1
  description: study layout - five via points, an obstacle on one edge
  via_points: [[0.0, 0.75], [-0.71, 0.23], [-0.44, -0.61], [0.44, -0.61], [0.71, 0.23]]
  obstacles:
    - {center: [-0.575, -0.19], radius: 0.17}

# Two obstacles on opposite edges of the E1 square.
layout_two_obstacles:
  <<: *e1
  description: study layout - two obstacles on opposite edges of the E1 square
  obstacles:
    - {center: [0.6, 0.0], radius: 0.2}
    - {center: [-0.6, 0.0], radius: 0.18}

# E2: E1's obstacle plus a second, unknown one on the left edge. Start it
# from a model trained on E1 (`--model runs/.../model.npz`, or
# `srnn-drake experiment e2`, which trains E1 first).
e2:
  <<: *e1
  description: E2 - E1's obstacle plus a second unknown one; start from an E1 model (--model)
  obstacles:
    - {center: [0.6, 0.0], radius: 0.2}
    - {center: [-0.6, 0.0], radius: 0.18}

# No obstacles: with a good tracker nothing should ever be learned.
free_space:
  <<: *e1
  description: no obstacles, 200 s - a good tracker learns nothing
  simulation_duration: 200.0
  obstacles: []

# Crowded layouts (docs/learning.md "Lifelong learning"): where
# inhibition that spreads past an obstacle can close the way to a via point.
# Obstacles on both legs next to the via point (0.6, 0.6) of the E1 square.
crowd_corner:
  <<: *e1
  description: crowded - obstacles on both legs next to the corner via point (0.6, 0.6)
  obstacles:
    - {center: [0.6, 0.3], radius: 0.15}
    - {center: [0.3, 0.6], radius: 0.15}

# Obstacles on both legs next to the apex of the study triangle.
crowd_apex:
  <<: *e1
  description: crowded - obstacles on both legs next to the apex of a triangle
  via_points: [[-0.7, -0.6], [0.7, -0.6], [0.0, 0.7]]
  obstacles:
    - {center: [0.17, 0.39], radius: 0.14}
    - {center: [-0.17, 0.39], radius: 0.14}

# Two small obstacles on the right edge with a narrow gap between them
# (0.16 wide; the tool needs 0.06).
crowd_gap:
  <<: *e1
  description: crowded - two small obstacles on the right edge, a narrow gap between them
  obstacles:
    - {center: [0.6, 0.2], radius: 0.12}
    - {center: [0.6, -0.2], radius: 0.12}

# A via point close to an obstacle: 0.09 between the obstacle and the tool
# at the via point's tolerance.
crowd_via_near:
  <<: *e1
  description: crowded - a via point close to an obstacle
  obstacles:
    - {center: [0.6, 0.35], radius: 0.13}

# A centre obstacle where two legs cross (the square visited as a bow tie).
crowd_centre:
  <<: *e1
  description: crowded - a centre obstacle where two legs of a bow tie cross
  via_points: [[-0.6, -0.6], [0.6, 0.6], [0.6, -0.6], [-0.6, 0.6]]
  obstacles:
    - {center: [0.0, 0.0], radius: 0.2}

# E3, lifelong adaptation. The three single-change runs are the
# changed layout itself, started from the same seed's E1 model
# (`srnn-drake experiment e3` trains E1 and passes it; by hand: --model);
# without a model they are the fresh-network comparison.
# E1's obstacle removed: the old detour must fade.
e3_removed:
  <<: *e1
  description: E3 - E1's obstacle removed; start from an E1 model (--model)
  obstacles: []

# E1's obstacle removed and a fifth via point where it was: it must be
# reached. A via point not reached in 30 s is skipped, so the loop goes on.
e3_via_at_old:
  <<: *e1
  description: E3 - E1's obstacle removed, a via point where it was; start from an E1 model
  via_points: [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.0], [0.6, 0.6], [-0.6, 0.6]]
  via_timeout: 30.0
  obstacles: []

# E1's obstacle moved to the top edge: learned as fast as in E1.
e3_moved:
  <<: *e1
  description: E3 - E1's obstacle moved to the top edge; start from an E1 model (--model)
  obstacles:
    - {center: [0.0, 0.6], radius: 0.2}

# One 1200 s timeline from a fresh network: E1 for 300 s; the obstacle
# moved to the top edge; at 600 s removed, with a fifth via point where it
# was; at 900 s put back at its E1 place (obstacle 1: a put-back obstacle
# gets a new index) and the E1 via points restored.
e3_timeline:
  <<: *e1
  description: E3 - 1200 s timeline - E1, obstacle moved, removed with a via point there, put back
  simulation_duration: 1200.0
  via_timeout: 30.0
  events:
    - {time: 300.0, move_obstacle: 0, center: [0.0, 0.6]}
    - {time: 600.0, remove_obstacle: 0}
    - {time: 600.0, via_points: [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [0.0, 0.6],
                                 [-0.6, 0.6]]}
    - {time: 900.0, add_obstacle: {center: [0.6, 0.0], radius: 0.2}}
    - {time: 900.0, via_points: [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]}

# 3-D (issue 25, docs/threed.md). The workspace is a box: a square [-1, 1]^2
# times a depth along its normal, z in [-depth / 2, depth / 2] (normalized
# units). The box is the one the arm reaches with margin
# (docs/threed_reachability.md): a 40 x 40 cm square centred at z = 0.45 m,
# 20 cm deep (depth 1.0 at 0.20 m per unit), x = 0.55-0.75 m.
# E1 in 3-D: the E1 square tilted about the y axis out of the board plane
# (left edge at z = -0.3, right edge at z = +0.3); a sphere blocks the right
# edge. The state grid is 15 x 15 x 8 (network.depth_size by its rule).
e1_3d: &e1_3d
  <<: *e1
  description: E1 in 3-D - the square tilted out of the board plane, a sphere on its right edge
  via_points: [[-0.6, -0.6, -0.3], [0.6, -0.6, 0.3], [0.6, 0.6, 0.3], [-0.6, 0.6, -0.3]]
  obstacles:
    - {center: [0.6, 0.0, 0.3], radius: 0.2}
  station:
    workspace: {center: [0.65, 0.0, 0.45], half_size: 0.20, depth: 1.0}

# E2 in 3-D: E1_3d's sphere plus a second one on the left edge; start from an
# e1_3d model (--model).
e2_3d:
  <<: *e1_3d
  description: E2 in 3-D - e1_3d's sphere plus a second one on the left edge; start from an e1_3d model
  obstacles:
    - {center: [0.6, 0.0, 0.3], radius: 0.2}
    - {center: [-0.6, 0.0, -0.3], radius: 0.18}

# Crowded in 3-D: a sphere and a box on both legs next to the corner via
# point (0.6, 0.6, 0.3) of the tilted square.
crowd_corner_3d:
  <<: *e1_3d
  description: crowded 3-D - a sphere and a box on both legs next to the corner via point (0.6, 0.6, 0.3)
  obstacles:
    - {center: [0.6, 0.3, 0.3], radius: 0.15}
    - {center: [0.3, 0.6, 0.15], size: [0.26, 0.26, 0.26]}

# E4, the robot itself changes (issue 24, docs/faults.md): E1's loop, a joint
# fault at 100 s; planner, learner, IK and controller are not told.  The
# tracking stop (station.tracking_stop) is on because there are fault events.
# The limit: joint_4 (the elbow, which alone sets the shoulder-wrist distance)
# may bend at most 1.92 rad, the largest bend the healthy IK needs inside any
# via point's tolerance disc (rounded up to 0.01 rad), and no longer the other
# way (lower 0; the healthy IK uses 0.63-2.0 rad).  It removes 15 % of the
# board, a region at the bottom centre that the loop's bottom edge crosses
# (python -m srnn_drake.station.reachability --scenario e4_limit).
#
# Every E4 scenario plans and learns with four settings E1 does not use
# (docs/faults.md, "Fifth round"), chosen by rules, not by these runs' numbers:
# the lookahead's horizon covers a detour along half the board's perimeter
# (horizon_rule: board), since the region a fault removes can leave the way to
# the next via point round the whole board; each inhibited region is vetoed at
# its own level (veto_scope: region), since tracking stops learn shallower walls
# than contacts; the plan right after a stop enters nothing within the learning
# width (1.5 spacings) ahead of it (close_after_stop); and a stopped segment is
# learned before the next plan (learn_stopped: before_plan), as in 3-D.
e4_limit: &e4
  <<: *e1
  description: E4 - E1's loop, the elbow (joint_4) loses range at 100 s (at most 1.92 rad)
  planner: {horizon_rule: board, veto_scope: region, close_after_stop: 1.5}
  learner: {enabled: true, learn_stopped: before_plan}
  events:
    - {time: 100.0, joint_fault: {joint: joint_4, kind: limit, lower: 0.0, upper: 1.92}}

# The same fault from the start: the best the network could do.
e4_limit_from_start:
  <<: *e4
  description: E4 baseline - the elbow limit of e4_limit from t = 0
  events:
    - {time: 0.0, joint_fault: {joint: joint_4, kind: limit, lower: 0.0, upper: 1.92}}

# The lock: joint_6 (the wrist bend).  The same rule as the limit's: remove as
# much of the board as possible while every via point stays reachable.  Locked
# at the workspace centre's pose, only joint_3 (4.3 % of the board removed)
# and joint_6 (5.2 %) keep all four via points reachable with the fault
# (joints 1, 2, 4, 5 remove 21-99 % and a via point; docs/faults/lock_rule.py).
# Whatever the joint, the unmodified station tracks only 1-4 % of the board
# with a locked joint (docs/faults.md).
e4_lock:
  <<: *e4
  description: E4 - E1's loop, the wrist (joint_6) locks where it is at 100 s
  events:
    - {time: 100.0, joint_fault: {joint: joint_6, kind: lock}}

e4_lock_from_start:
  <<: *e4
  description: E4 baseline - the wrist lock of e4_lock from t = 0 (at the start pose)
  events:
    - {time: 0.0, joint_fault: {joint: joint_6, kind: lock}}

# The limit of e4_limit, repaired at 250 s; from then on the loop has a via
# point in the freed region ([0, -0.7]), which must be reached again.
e4_repair:
  <<: *e4
  description: E4 - the elbow limit of e4_limit at 100 s, repaired at 250 s with a via point in the freed region
  events:
    - {time: 100.0, joint_fault: {joint: joint_4, kind: limit, lower: 0.0, upper: 1.92}}
    - {time: 250.0, joint_fault: {joint: joint_4, kind: repaired}}
    - {time: 250.0, via_points: [[-0.6, -0.6], [0.0, -0.7], [0.6, -0.6], [0.6, 0.6],
                                 [-0.6, 0.6]]}
