# forest_400 with an imperfect prior map (the paper's imperfect prior knowledge): LH plans on a map
# that lacks 20 % of the pillars and has 10 pillars that are not there. The robots sense the true
# pillars within sensing.range_m and plan MH and SH on what they have sensed (docs/own-world.md,
# "Prior maps and local maps"); the collision checker uses the true world.
name: forest_400_prior
seed: 1
duration_s: 300
robots: 8
vehicle: hummingbird
modules: lh,mh,sh
world:
  kind: forest
  workspace_min: [-15, -15, 0]
  workspace_max: [15, 15, 6]
  dynamic:
    count: 400
    min_diagonal_m: 1.2
    max_diagonal_m: 1.6
    min_speed_mps: 0.25
    max_speed_mps: 0.35
  prior:
    missing_share: 0.2
    extra_count: 10
