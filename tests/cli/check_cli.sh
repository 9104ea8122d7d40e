#!/usr/bin/env bash
# Command-line behaviour of the mrnav program: bad input exits with status 2 and a message naming
# the file, line and key; a short run writes summary.json with the documented keys.
# Usage: check_cli.sh MRNAV_BINARY SOURCE_DIR
set -u
mrnav=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

expect() {  # expect NAME STATUS PATTERN -- command...
  local name=$1 status=$2 pattern=$3
  shift 4
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [[ $rc -ne $status ]]; then
    echo "FAIL $name: exit status $rc, expected $status; output:"; echo "$out"; failures=$((failures + 1)); return
  fi
  if [[ -n $pattern ]] && ! grep -qE -- "$pattern" <<<"$out"; then
    echo "FAIL $name: output does not match /$pattern/:"; echo "$out"; failures=$((failures + 1)); return
  fi
  echo "ok   $name"
}

printf 'name: t\nrobts: 3\n' > "$tmp/unknown.yaml"
expect unknown-key 2 "unknown.yaml:2:1: unknown key 'robts'.*did you mean 'robots'" -- "$mrnav" run "$tmp/unknown.yaml"

printf 'name: t\nworld:\n  dynamic:\n    count: many\n' > "$tmp/type.yaml"
expect wrong-type 2 "type.yaml:4:12: key 'world.dynamic.count': expected an integer" -- "$mrnav" run "$tmp/type.yaml"

printf 'duration_s: -5\n' > "$tmp/range.yaml"
expect out-of-range 2 "range.yaml:1:13: key 'duration_s': expected a number in \(0, 10000000\]" -- "$mrnav" run "$tmp/range.yaml"

printf 'world: [1, 2\n' > "$tmp/syntax.yaml"
expect yaml-syntax 2 "syntax.yaml:" -- "$mrnav" run "$tmp/syntax.yaml"

expect missing-file 2 "no_such_file.yaml" -- "$mrnav" run "$tmp/no_such_file.yaml"
expect bad-modules 2 "unknown module 'xh'" -- "$mrnav" run "$src/scenarios/demo.yaml" --modules lh,xh
printf 'vehicle: blimp\n' > "$tmp/vehicle.yaml"
expect bad-vehicle 2 "blimp" -- "$mrnav" run "$tmp/vehicle.yaml"
expect no-command 2 "" -- "$mrnav"
expect help 0 "run" -- "$mrnav" --help
expect help-lists-check 0 "check .*scenario files as 'run' would" -- "$mrnav" --help
expect check-help 0 "--max-memory-gb" -- "$mrnav" check --help

# mrnav check: what run checks, nothing run. The four inputs that used to crash, blow up, hang or
# run without a word: exit 2 naming the key (timeout: a hang fails instead of stalling the test).
printf 'world:\n  dynamic:\n    count: 2000000\n' > "$tmp/dyn2m.yaml"
printf 'world:\n  dynamic:\n    count: 500000\n' > "$tmp/dyn500k.yaml"
printf 'world:\n  kind: maze\n  maze:\n    cell_size_m: 0.01\n' > "$tmp/maze.yaml"
printf 'robots: 1\nscript:\n  - start: [100, 100, 100]\n' > "$tmp/start.yaml"
printf 'robots: 1\nscript:\n  - start: [0, 0, 1]\n    goals: [[0, 0, -5]]\n' > "$tmp/goal.yaml"
for verb in check run; do
  expect $verb-dynamic-2m 2 "dyn2m.yaml:3:12: key 'world.dynamic.count': expected an integer in \[0, 1000000\]" -- timeout 10 "$mrnav" $verb "$tmp/dyn2m.yaml"
  expect $verb-dynamic-500k 2 "dyn500k.yaml:3:5: key 'world.dynamic.count': the run would need about .* GB of memory .*--max-memory-gb" -- timeout 10 "$mrnav" $verb "$tmp/dyn500k.yaml" --max-memory-gb 16
  expect $verb-maze-cells 2 "maze.yaml:4:5: key 'world.maze.cell_size_m'" -- timeout 10 "$mrnav" $verb "$tmp/maze.yaml"
  expect $verb-script-start 2 "start.yaml:3:5: key 'script\[0\].start': .*outside the workspace" -- timeout 10 "$mrnav" $verb "$tmp/start.yaml"
  expect $verb-script-goal 2 "goal.yaml:4:13: key 'script\[0\].goals\[0\]': .*outside the workspace" -- timeout 10 "$mrnav" $verb "$tmp/goal.yaml"
done
expect check-ok 0 "^ok .*demo.yaml: demo: forest, 16 static boxes, 10 dynamic obstacles, 4 robots" -- "$mrnav" check "$src/scenarios/demo.yaml"
expect check-several 2 "1 of 2 scenario files failed" -- "$mrnav" check "$src/scenarios/demo.yaml" "$tmp/maze.yaml"
expect check-flag 2 "key 'robots'.*set by --robots" -- "$mrnav" check "$src/scenarios/demo.yaml" --robots 9000
expect check-memory-flag 2 "--max-memory-gb" -- "$mrnav" check "$src/scenarios/demo.yaml" --max-memory-gb 0.001
expect out-unwritable 2 "--out .*: cannot create the directory" -- "$mrnav" run "$src/scenarios/demo.yaml" --duration 0.1 --out /proc/mrnav_no

expect short-run 0 "log hash" -- "$mrnav" run "$src/scenarios/demo.yaml" --duration 2 --robots 2 --out "$tmp/run"
for key in scenario seed modules sim_time_s wall_time_s real_time_factor finished clean robots tasks \
           tasks_collided tasks_completed tasks_abandoned tasks_unfinished robots_deadlocked robots_starved \
           avg_navigation_duration_s collisions episodes ground boundary min_clearance_m log_hash timing messages \
           per_robot; do
  if ! grep -q "\"$key\":" "$tmp/run/summary.json" 2>/dev/null; then
    echo "FAIL summary.json has no key '$key'"; failures=$((failures + 1))
  fi
done
[[ -s $tmp/run/events.log && -s $tmp/run/scenario.yaml ]] || { echo "FAIL run files missing"; failures=$((failures + 1)); }
# The effective scenario written next to the run loads back and reproduces the run's log.
expect rerun-from-saved-scenario 0 "" -- "$mrnav" run "$tmp/run/scenario.yaml" --out "$tmp/run2" --quiet
h1=$(grep -o '"log_hash": "[0-9a-f]*"' "$tmp/run/summary.json")
h2=$(grep -o '"log_hash": "[0-9a-f]*"' "$tmp/run2/summary.json" 2>/dev/null)
if [[ "$h1" != "$h2" || -z "$h1" ]]; then echo "FAIL saved scenario reproduces the log: '$h1' vs '$h2'"; failures=$((failures + 1)); else echo "ok   same log hash from the saved scenario"; fi

# Worlds of the user's own (docs/own-world.md): CSV errors at the CSV's line and column, in check
# and run; export-map writes an OctoMap file that an octomap scenario loads (paths relative to it).
mkdir -p "$tmp/own"
printf 'world:\n  kind: boxes\n  boxes_file: bad.csv\n' > "$tmp/own/csv.yaml"
printf 'minx,miny,minz,maxx,maxy,maxz\n0,0,0,1,1,1\n2,2,0,3,x,1\n' > "$tmp/own/bad.csv"
for verb in check run; do
  expect $verb-csv-field 2 "bad.csv:3:9: key 'world.boxes_file': maxy: expected a finite number \[m\], got 'x'" -- timeout 10 "$mrnav" $verb "$tmp/own/csv.yaml"
done
printf 'world:\n  kind: boxes\n  boxes_file: none.csv\n' > "$tmp/own/nofile.yaml"
expect check-csv-missing 2 "nofile.yaml:3:3: key 'world.boxes_file': .*none.csv: file not found" -- "$mrnav" check "$tmp/own/nofile.yaml"
expect export-map-bad-extension 2 "expected a file name ending in .bt" -- "$mrnav" export-map "$src/scenarios/demo.yaml" --out "$tmp/own/map.png"
expect export-map 0 "wrote .*demo.bt: 16 static boxes of the forest world" -- "$mrnav" export-map "$src/scenarios/demo.yaml" --out "$tmp/own/demo.bt"
printf 'world:\n  kind: octomap\n  octomap_file: demo.bt\n  workspace_min: [-10, -10, 0]\n  workspace_max: [10, 10, 4]\n' > "$tmp/own/om.yaml"
expect check-octomap-world 0 "^ok .*om.yaml: .*: octomap, 16 static boxes" -- "$mrnav" check "$tmp/own/om.yaml"
printf 'world:\n  kind: octomap\n  octomap_file: demo.bt\n  workspace_min: [-2, -2, 0]\n' > "$tmp/own/small.yaml"
expect check-octomap-outside 2 "small.yaml:3:3: key 'world.octomap_file': .*not inside the workspace" -- "$mrnav" check "$tmp/own/small.yaml"
expect check-shipped-own-worlds 0 "octomap, 70 static boxes" -- "$mrnav" check "$src/scenarios/boxes_csv.yaml" "$src/scenarios/octomap_forest.yaml"

# docs/scenario-reference.md is generated by `mrnav reference` and must be current.
if ! diff -q <("$mrnav" reference) "$src/docs/scenario-reference.md" > /dev/null; then
  echo "FAIL docs/scenario-reference.md is stale: regenerate it with 'build/bin/mrnav reference > docs/scenario-reference.md'"
  failures=$((failures + 1))
else
  echo "ok   docs/scenario-reference.md is current"
fi
# docs/summary-reference.md likewise, by `mrnav reference --summary`.
if ! diff -q <("$mrnav" reference --summary) "$src/docs/summary-reference.md" > /dev/null; then
  echo "FAIL docs/summary-reference.md is stale: regenerate it with 'build/bin/mrnav reference --summary > docs/summary-reference.md'"
  failures=$((failures + 1))
else
  echo "ok   docs/summary-reference.md is current"
fi

echo "$failures failure(s)"
exit $((failures > 0))
