#!/usr/bin/env bash
# mrnav render / plot / plot-ablation / replay (the page's file, not the browser: see
# render_replay_chromium.sh): pictures are valid PNG/SVG files that show the robots, collision markers
# exactly when the log has collisions, and bad input exits with status 2 and names the file and line.
# Usage: render_check.sh MRNAV_BINARY SOURCE_DIR
set -u
mrnav=$1
src=$2
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL $*"; failures=$((failures + 1)); }
ok() { echo "ok   $*"; }

expect() {  # expect NAME STATUS PATTERN -- command...
  local name=$1 status=$2 pattern=$3
  shift 4
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [[ $rc -ne $status ]]; then fail "$name: exit status $rc, expected $status; output:"; echo "$out"; return; fi
  if [[ -n $pattern ]] && ! grep -qE -- "$pattern" <<<"$out"; then
    fail "$name: output does not match /$pattern/:"; echo "$out"; return
  fi
  ok "$name"
}
pngstat() { bash "$here/render_pngstat.sh" "$@"; }
count_of() { awk -v c="$2" '$1 == "colour" && $2 == c {print $4}' <<<"$1"; }

# Robot colours of the palette (render_canvas.cpp) and the collision marker's red.
robot_colours=('#1f77b4' '#2ca02c' '#9467bd')
red='#d90d0d'

# A short run with SH (usually no collisions) and one without SH (LH only: usually some).
"$mrnav" run "$src/scenarios/demo.yaml" --modules lh,sh --duration 8 --robots 3 --out "$tmp/run" --quiet || fail "mrnav run (lh,sh)"
"$mrnav" run "$src/scenarios/demo.yaml" --modules lh --duration 15 --robots 3 --out "$tmp/lh" --quiet || fail "mrnav run (lh)"
# The full stack (the scenario's default modules, lh,mh,sh), for the MH plan-time plot.
"$mrnav" run "$src/scenarios/demo.yaml" --duration 8 --robots 3 --out "$tmp/mh" --quiet || fail "mrnav run (lh,mh,sh)"

# mrnav run --out DIR draws DIR/render.png itself (cmd_run.cpp calls mrnav::cli::render_run_dir), and
# nothing without a log.
if [[ -s $tmp/run/render.png ]]; then ok "mrnav run --out wrote render.png"
elif ! grep -q 'render_run_dir' "$src/examples/mrnav/cmd_run.cpp"; then
  echo "note: cmd_run.cpp does not call mrnav::cli::render_run_dir: mrnav run --out writes no picture"
else fail "mrnav run --out DIR wrote no DIR/render.png"; fi
"$mrnav" run "$src/scenarios/demo.yaml" --duration 1 --robots 2 --out "$tmp/nolog" --quiet --no-log || fail "mrnav run --no-log"
[[ ! -e $tmp/nolog/render.png ]] && ok "no render.png without events.log" || fail "render.png written without events.log"
rm -f "$tmp/run/render.png" "$tmp/lh/render.png"

for run in run lh; do
  dir=$tmp/$run
  expect "render $run (png)" 0 "wrote $dir/render.png" -- "$mrnav" render "$dir"
  read -r _ w h <<<"$(pngstat "$dir/render.png" | head -1)"
  if ((w < 600 || h < 400)); then fail "render $run: image is only ${w}x${h}"; fi
  # The map is left of the legend panel (the right 430 pixels).
  stats=$(pngstat "$dir/render.png" --region 0 0 $((w - 430)) "$h" "${robot_colours[@]}" "$red")
  if [[ $? -ne 0 ]]; then fail "render $run: not a PNG the checker reads"; echo "$stats"; continue; fi
  for c in "${robot_colours[@]}"; do
    n=$(count_of "$stats" "$c")
    # Each robot's end box is drawn in its colour (at least 7x7 pixels, black outline).
    if ((n < 25)); then fail "render $run: robot colour $c on only $n pixels of the map"; else ok "render $run: robot colour $c on $n pixels of the map"; fi
  done
  collisions=$(grep -c '^C ' "$dir/events.log")
  reds=$(count_of "$stats" "$red")
  if ((collisions > 0)); then
    if ((reds < 40)); then fail "render $run: $collisions collision(s) in the log but only $reds red pixels on the map"
    else ok "render $run: $collisions collision(s) in the log, $reds red pixels on the map"; fi
  else
    if ((reds > 0)); then fail "render $run: no collision in the log but $reds red pixels on the map"
    else ok "render $run: no collision in the log, no red on the map"; fi
  fi
done
if ! grep -q '^C ' "$tmp/lh/events.log"; then
  echo "note: the LH-only run had no collision this time; the collision-marker check ran on no collisions only"
fi

expect "render side view" 0 "render_side.png" -- "$mrnav" render "$tmp/lh" --view side
expect "render svg" 0 "wrote $tmp/pic.svg" -- "$mrnav" render "$tmp/lh" --out "$tmp/pic.svg"
grep -q "<svg" "$tmp/pic.svg" 2>/dev/null && ok "svg file is SVG" || fail "svg file is not SVG"
expect "render --format svg" 0 "render.svg" -- "$mrnav" render "$tmp/lh" --format svg
expect "render --size" 0 "" -- "$mrnav" render "$tmp/lh" --size 300 --out "$tmp/small.png"
read -r _ w h <<<"$(pngstat "$tmp/small.png" | head -1)"
((w < 900)) && ok "render --size 300 gives ${w}x${h}" || fail "render --size 300 gives ${w}x${h}"

# Without summary.json the picture still comes, with counts from the log.
mkdir -p "$tmp/nosummary" && cp "$tmp/lh/events.log" "$tmp/nosummary/"
expect "render without summary.json" 0 "wrote" -- "$mrnav" render "$tmp/nosummary"

# Bad input: exit status 2, message naming the file (and line).
expect "render missing dir" 2 "no_such_dir: no such run directory" -- "$mrnav" render "$tmp/no_such_dir"
mkdir -p "$tmp/empty_dir"
expect "render missing events.log" 2 "empty_dir/events.log: cannot open" -- "$mrnav" render "$tmp/empty_dir"
mkdir -p "$tmp/bad1" && : > "$tmp/bad1/events.log"
expect "render empty log" 2 "bad1/events.log: the event log is empty" -- "$mrnav" render "$tmp/bad1"
mkdir -p "$tmp/bad2" && head -40 "$tmp/lh/events.log" > "$tmp/bad2/events.log"
line=$(($(grep -n '^S ' "$tmp/bad2/events.log" | head -1 | cut -d: -f1)))
sed -i "${line}s/^S \([0-9]*\) \([0-9]*\) [^ ]*/S \1 \2 abc/" "$tmp/bad2/events.log"
expect "render malformed number" 2 "bad2/events.log:$line: S record: field 4 'abc' is not a finite number" -- "$mrnav" render "$tmp/bad2"
mkdir -p "$tmp/bad3" && head -40 "$tmp/lh/events.log" > "$tmp/bad3/events.log" && echo "S 1 2 3" >> "$tmp/bad3/events.log"
expect "render short record" 2 "bad3/events.log:41: S record needs 19 fields" -- "$mrnav" render "$tmp/bad3"
mkdir -p "$tmp/bad4" && echo "hello" > "$tmp/bad4/events.log"
expect "render not a log" 2 "bad4/events.log:1: not an mrnav event log" -- "$mrnav" render "$tmp/bad4"
mkdir -p "$tmp/bad5" && head -40 "$tmp/lh/events.log" > "$tmp/bad5/events.log" && echo "Q 1 2 3" >> "$tmp/bad5/events.log"
expect "render unknown tag" 2 "bad5/events.log:41: unknown record tag 'Q'" -- "$mrnav" render "$tmp/bad5"
mkdir -p "$tmp/bad6" && head -40 "$tmp/lh/events.log" > "$tmp/bad6/events.log" && echo "S 0 7 0 0 0 0 0 0 1 0 0 0 0 0 0 0 0 0" >> "$tmp/bad6/events.log"
expect "render robot out of range" 2 "bad6/events.log:41: S record: robot 7 outside 0..2" -- "$mrnav" render "$tmp/bad6"
# A log cut mid-line (killed run) still renders, with a warning.
mkdir -p "$tmp/cut" && head -c 20000 "$tmp/lh/events.log" > "$tmp/cut/events.log"
expect "render truncated log" 0 "warning: .*cut/events.log:[0-9]+: last line has no newline" -- "$mrnav" render "$tmp/cut"
expect "render bad --view" 2 "view" -- "$mrnav" render "$tmp/lh" --view front
expect "render --out/--format disagree" 2 "does not end in .svg" -- "$mrnav" render "$tmp/lh" --out "$tmp/x.png" --format svg

# Plots of a run.
expect "plot" 0 "sh_intervention.png" -- "$mrnav" plot "$tmp/run"
# The plot area is x in [80, 910) (the legend is right of it): robot 0's line must be in it; the
# event plot has a green triangle per task assignment.
for p in speed clearance sh_intervention; do
  if stats=$(pngstat "$tmp/run/plots/$p.png" --region 80 40 910 470 "${robot_colours[0]}" 2>&1); then
    n=$(count_of "$stats" "${robot_colours[0]}")
    ((n > 150)) && ok "plot $p.png: robot 0's line on $n pixels" || fail "plot $p.png: robot 0's colour on only $n pixels of the plot area"
  else
    fail "plot $p.png is not a PNG"; echo "$stats"
  fi
done
assigned=$(grep -c '^T .* assigned ' "$tmp/run/events.log")
if stats=$(pngstat "$tmp/run/plots/plan_events.png" --region 80 40 850 400 '#2ba12b' 2>&1); then
  n=$(count_of "$stats" '#2ba12b')
  ((n >= 15 * assigned)) && ok "plot plan_events.png: $assigned assignments, $n green pixels" || fail "plot plan_events.png: $assigned assignments but $n green pixels"
else
  fail "plot plan_events.png is not a PNG"; echo "$stats"
fi
# MH plan time: the top panel (x in [80, 790), y in [60, 390)) has a bar per statistic (median, mean,
# p99, max: robot colours 0-3) and the re-planning period as a red dashed line; the bottom panel
# (y in [470, 680)) stacks the failed plans ("P ... mh failed") in the stage colours.
mh_stat_colours=("${robot_colours[@]}" '#8c564b')
stage_colours=('#8c564b' '#e377c2' '#17becf' '#bcbd22')
expect "plot (lh,mh,sh)" 0 "wrote $tmp/mh/plots/mh_plan_time.png" -- "$mrnav" plot "$tmp/mh"
plans=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["timing"]["mh_plan_ms"]["count"])' "$tmp/mh/summary.json")
if stats=$(pngstat "$tmp/mh/plots/mh_plan_time.png" --region 80 60 790 390 "${mh_stat_colours[@]}" "$red" 2>&1); then
  for c in "${mh_stat_colours[@]}"; do
    n=$(count_of "$stats" "$c")
    ((n > 100)) && ok "plot mh_plan_time.png: $plans plans, bars of colour $c ($n pixels)" || fail "plot mh_plan_time.png: $plans plans in summary.json but colour $c on $n pixels"
  done
  n=$(count_of "$stats" "$red")
  ((n > 200)) && ok "plot mh_plan_time.png: re-planning period line ($n red pixels)" || fail "plot mh_plan_time.png: no re-planning period line ($n red pixels)"
else
  fail "plot mh_plan_time.png is not a PNG"; echo "$stats"
fi
failed=$(grep -cE '^P [0-9]+ [0-9]+ mh failed ' "$tmp/mh/events.log")
stats=$(pngstat "$tmp/mh/plots/mh_plan_time.png" --region 80 470 790 680 "${stage_colours[@]}")
n=0
for c in "${stage_colours[@]}"; do n=$((n + $(count_of "$stats" "$c"))); done
if ((failed > 0)); then
  ((n >= 10)) && ok "plot mh_plan_time.png: $failed failed plan(s) in the log, $n stage-coloured pixels" || fail "plot mh_plan_time.png: $failed failed plan(s) but $n stage-coloured pixels"
else
  ((n == 0)) && ok "plot mh_plan_time.png: no failed plan in the log, no failure bars" || fail "plot mh_plan_time.png: no failed plan in the log but $n stage-coloured pixels"
fi
# A run without MH gets the plot with a note and no bars; one without summary.json still plots.
stats=$(pngstat "$tmp/run/plots/mh_plan_time.png" --region 80 60 790 390 "${mh_stat_colours[@]}")
n=0
for c in "${mh_stat_colours[@]}"; do n=$((n + $(count_of "$stats" "$c"))); done
((n == 0)) && ok "plot mh_plan_time.png of an lh,sh run: no bars" || fail "plot mh_plan_time.png of an lh,sh run: $n bar pixels"
expect "plot without summary.json" 0 "mh_plan_time.png" -- "$mrnav" plot "$tmp/nosummary"
# A synthetic failure line lands in the bottom panel.
mkdir -p "$tmp/mhfail" && cp "$tmp/mh/summary.json" "$tmp/mhfail/" && grep -vE '^P [0-9]+ [0-9]+ mh failed ' "$tmp/mh/events.log" > "$tmp/mhfail/events.log"
echo "P 4000000000 1 mh failed search iteration_limit" >> "$tmp/mhfail/events.log"
"$mrnav" plot "$tmp/mhfail" > /dev/null 2>&1 || fail "plot with a synthetic failure line"
stats=$(pngstat "$tmp/mhfail/plots/mh_plan_time.png" --region 80 470 790 680 '#e377c2')
n=$(count_of "$stats" '#e377c2')
((n >= 10)) && ok "plot mh_plan_time.png: one search failure at t = 4 s, $n pixels" || fail "plot mh_plan_time.png: one search failure at t = 4 s but $n pixels"
expect "plot svg to a directory" 0 "wrote $tmp/plots_svg/speed.svg" -- "$mrnav" plot "$tmp/lh" --out "$tmp/plots_svg" --format svg
expect "plot missing log" 2 "events.log: cannot open" -- "$mrnav" plot "$tmp/empty_dir"

# Ablation bar chart from a CSV (columns by name, in any order, extra columns ignored).
cat > "$tmp/ablation.csv" <<'CSV'
seed,scenario,combination,robots,tasks,tasks_collided,tasks_completed,robots_deadlocked,avg_navigation_duration_s,extra
1,forest_400,lh,8,40,12,28,1,20.5,x
2,forest_400,lh,8,38,10,28,2,21.0,x
1,forest_400,"lh,sh",8,36,4,32,1,16.7,x
2,forest_400,"lh,sh",8,35,3,32,0,17.0,x
1,maze_200,lh,8,30,9,21,0,22.0,x
1,maze_200,"lh,sh",8,28,5,23,0,21.3,x
1,maze_200,sh,8,0,0,0,8,,x
CSV
expect "plot-ablation" 0 "wrote $tmp/ablation.png" -- "$mrnav" plot-ablation "$tmp/ablation.csv"
stats=$(pngstat "$tmp/ablation.png" "${robot_colours[@]}")
for c in "${robot_colours[@]}"; do
  n=$(count_of "$stats" "$c")
  ((n > 200)) && ok "plot-ablation: bars of colour $c ($n pixels)" || fail "plot-ablation: colour $c on $n pixels"
done
expect "plot-ablation svg" 0 "ab.svg" -- "$mrnav" plot-ablation "$tmp/ablation.csv" --out "$tmp/ab.svg"
# The header of mrnav ablation's CSV, with a run that failed and one of a module not in the build.
cat > "$tmp/status.csv" <<'CSV'
scenario,combination,modules,seed,status,sim_time_s,robots,robots_deadlocked,tasks,tasks_collided,tasks_completed,tasks_unfinished,avg_navigation_duration_s
forest_0,LH+SH,"lh,sh",1,ok,120,8,0,67,0,67,8,12.5
forest_0,LH+SH,"lh,sh",2,failed,,,,,,,,
forest_0,LH+MH+SH,"lh,mh,sh",1,n/a,,,,,,,,
CSV
expect "plot-ablation with status column" 0 "wrote $tmp/status.png" -- "$mrnav" plot-ablation "$tmp/status.csv"
printf 'scenario,modules,tasks\nx,lh,3\n' > "$tmp/short.csv"
expect "plot-ablation missing column" 2 "short.csv:1: the header has no column 'tasks_collided'" -- "$mrnav" plot-ablation "$tmp/short.csv"
printf 'scenario,modules,robots,tasks,tasks_collided,tasks_completed,robots_deadlocked\nx,lh,8,three,0,3,0\n' > "$tmp/badnum.csv"
expect "plot-ablation bad number" 2 "badnum.csv:2: column 'tasks': 'three' is not a number" -- "$mrnav" plot-ablation "$tmp/badnum.csv"
expect "plot-ablation missing file" 2 "nope.csv: cannot open" -- "$mrnav" plot-ablation "$tmp/nope.csv"

# Replay page: self-contained (no element that loads a file; the inlined three.js names web addresses
# in strings and comments, so render_replay3d_chromium.sh watches the browser's requests instead),
# with the run's data, bounded in size.
expect "replay" 0 "wrote $tmp/lh/replay.html" -- "$mrnav" replay "$tmp/lh"
page=$tmp/lh/replay.html
if grep -qE '<(script|link|img|iframe|source|video|audio|embed|object)[[:space:]][^>]*(src|href|data)=' "$page"; then
  fail "replay page loads something from outside"; else ok "replay page is self-contained"; fi
grep -qE 'REVISION="[0-9]+"' "$page" && ok "replay page has three.js inlined" || fail "replay page has no three.js"
grep -q '"rt":\[0,' "$page" && ok "replay page has the robot frames" || fail "replay page has no robot frames"
grep -q '/\*MRNAV_DATA\*/' "$page" && fail "replay page still has the data marker" || ok "replay page data filled in"
out=$("$mrnav" replay "$tmp/lh" --out "$tmp/small.html" --max-samples 300 2>&1)
frames=$(grep -oE '\(([0-9]+) frames' <<<"$out" | grep -oE '[0-9]+')
full=$(grep -cE '^S [0-9]+ 0 ' "$tmp/lh/events.log")
if [[ -n $frames ]] && ((frames < full && frames >= 50)); then ok "replay --max-samples 300 keeps $frames of $full frames"
else fail "replay --max-samples 300: '$out' (log has $full frames)"; fi
expect "replay missing log" 2 "events.log: cannot open" -- "$mrnav" replay "$tmp/empty_dir"

# The committed pictures (README "Pictures") stay small.
for f in "$src"/docs/images/*.png; do
  [[ -e $f ]] || continue
  size=$(stat -c %s "$f")
  ((size < 300000)) && ok "$(basename "$f") is $((size / 1000)) kB" || fail "$f is $size bytes (keep docs/images/*.png under 300 kB)"
done

echo "$failures failure(s)"
exit $((failures > 0))
