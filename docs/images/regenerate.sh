#!/usr/bin/env bash
# Regenerates the pictures in docs/images/ (README "Pictures", docs/getting-started.md): one run of
# the full stack (LH+MH+SH, the scenarios' default modules) of each of the paper's four environments,
# 120 simulated seconds, seed 1; the forest_400 run's plots; and headless-Chromium screenshots of its
# replay page (2-D, and 3-D on Chromium's software WebGL, reduced to a palette with pngquant to stay
# small). Prints each run's metrics, so captions can be checked against them.
# Usage: bash docs/images/regenerate.sh [BUILD_DIR (default build)] [RUNS_DIR (default: a temporary
# directory, removed at the end)]   (from the source tree's root)
set -euo pipefail
command -v pngquant > /dev/null || { echo "regenerate.sh: needs pngquant (apt-get install pngquant)"; exit 1; }
cd "$(dirname "$0")/../.."
src=$PWD
build=${1:-build}
[[ $build == /* ]] || build=$src/$build
mrnav=$build/bin/mrnav
if [[ -n ${2:-} ]]; then
  mkdir -p "$2"
  runs=$(cd "$2" && pwd)
else
  runs=$(mktemp -d)
  trap 'rm -rf "$runs"' EXIT
fi
cd "$runs"
for s in forest_400 forest_0 maze_200 maze_0; do
  "$mrnav" run "$src/scenarios/$s.yaml" --duration 120 --out "runs/$s" --quiet
  "$mrnav" render "runs/$s" --out "$src/docs/images/$s.png"
  python3 - "runs/$s/summary.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
c = j["collisions"]
print(f'{j["scenario"]} [{j["modules"]}]: tasks {j["tasks"]}, completed {j["tasks_completed"]}, '
      f'collided {j["tasks_collided"]}, abandoned {j["tasks_abandoned"]}; collision episodes {c["episodes"]}: '
      f'static {c["static"]}, dynamic {c["dynamic"]}, teammate {c["teammate"]}, ground {c["ground"]}, '
      f'boundary {c["boundary"]}; deadlocked robots {j["robots_deadlocked"]}/{j["robots"]}; '
      f'deadlock reports {j["lh"]["deadlock_reports"]}; MH plans {j["mh"]["plans"]}, failed {j["mh"]["failures"]}; '
      f'clean {j["clean"]}; log hash {j["log_hash"]}')
PY
done
"$mrnav" plot runs/forest_400 --out plots
for p in clearance plan_events sh_intervention mh_plan_time; do cp "plots/$p.png" "$src/docs/images/forest_400_$p.png"; done
"$mrnav" replay runs/forest_400 --out replay.html
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
  --disable-component-update --disable-sync --hide-scrollbars --user-data-dir="$(mktemp -d -p "$runs")" \
  --screenshot="$src/docs/images/replay.png" --window-size=1100,800 --virtual-time-budget=2000 \
  "file://$runs/replay.html?t=84&play=1&speed=1&trail=20" 2> /dev/null
shot3d() {  # shot3d NAME URL_PARAMETERS: the 3-D view of the same moment
  chromium --headless --no-sandbox --disable-gpu --enable-unsafe-swiftshader --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync --hide-scrollbars \
    --user-data-dir="$(mktemp -d -p "$runs")" --screenshot="$runs/$1.png" --window-size=1300,820 \
    "file://$runs/replay.html?$2" 2> /dev/null
  pngquant --force --quality=70-95 --speed 1 --output "$src/docs/images/$1.png" "$runs/$1.png"
}
shot3d replay3d "view=3d&t=86&trail=20"
shot3d replay3d_closeup "view=3d&t=86&trail=20&cam=-3,-9,16,6,5.5,2"
ls -l "$src/docs/images/"*.png
