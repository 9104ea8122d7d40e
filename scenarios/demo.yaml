# A quick demo: four Hummingbirds in a small forest with a few rotating boxes, one simulated minute.
# Run: build/bin/mrnav run scenarios/demo.yaml --out runs/demo
name: demo
seed: 1
duration_s: 60
robots: 4
vehicle: hummingbird
modules: lh,mh,sh       # the full stack: long-, medium- and short-horizon modules
world:
  kind: forest
  workspace_min: [-8, -8, 0]
  workspace_max: [8, 8, 4]
  forest:
    num_pillars: 16
  dynamic:
    count: 10
    max_diagonal_m: 1.4
