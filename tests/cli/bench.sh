#!/usr/bin/env bash
# mrnav bench: --help names both benchmarks; bad arguments exit 2 with a message naming the
# option; the shipped scenario files load; a tiny benchmark (two robots swapping, via --scenario)
# writes bench.md and bench.csv with one row per run, and a second start runs nothing again, a
# larger --trials only the new seeds.
# Usage: bench.sh MRNAV_BINARY SOURCE_DIR
source "$(dirname "$0")/ablation_lib.sh"

help=$("$mrnav" bench --help 2>&1)
[[ $help == *rmader-circle* && $help == *mader-circle* && $help == *--delays* && $help == *--lossy* ]] &&
  ok "bench --help" || fail "bench --help: $help"

# expect_bad NAME PATTERN ARGS...: exit status 2 and PATTERN in the message.
expect_bad() {
  local name=$1 pattern=$2
  shift 2
  "$mrnav" bench "$@" > "$tmp/bad.out" 2> "$tmp/bad.err"
  local rc=$?
  if [[ $rc -eq 2 ]] && grep -q -- "$pattern" "$tmp/bad.err"; then ok "bad input: $name"
  else fail "bad input $name: exit $rc, expected 2 and '$pattern':"; cat "$tmp/bad.err"; fi
}
expect_bad "unknown benchmark" "unknown benchmark 'circle'" circle --trials 1 --out "$tmp/x"
expect_bad "zero trials" "\-\-trials" rmader-circle --trials 0 --out "$tmp/x"
expect_bad "no trials" "\-\-trials" rmader-circle --out "$tmp/x"
expect_bad "repeated delay" "50" rmader-circle --trials 1 --delays 0,50,50 --out "$tmp/x"
expect_bad "delay not a number" "abc" rmader-circle --trials 1 --delays 0,abc --out "$tmp/x"
expect_bad "bad combination" "XY" rmader-circle --trials 1 --combinations XY --out "$tmp/x"
expect_bad "missing scenario" "\-\-scenario" rmader-circle --trials 1 --scenario "$tmp/none.yaml" --out "$tmp/x"

for f in rmader_circle mader_circle; do
  "$mrnav" check "$src/scenarios/$f.yaml" > "$tmp/check.out" 2>&1 && ok "scenarios/$f.yaml loads" ||
    { fail "scenarios/$f.yaml"; cat "$tmp/check.out"; }
done

cat > "$tmp/swap.yaml" <<EOF2
name: swap
duration_s: 20
robots: 2
modules: lh,mh,sh
world:
  kind: forest
  workspace_min: [-4, -4, 0]
  workspace_max: [4, 4, 3]
  forest: {num_pillars: 0}
  dynamic: {count: 0}
tasks: {goal_tolerance_m: 0.15}
benchmark: {enabled: true, stop_when_arrived: true}
script:
  - {start: [-1.5, 0, 1], goals: [[1.5, 0, 1]]}
  - {start: [1.5, 0, 1], goals: [[-1.5, 0, 1]], start_s: 0.25}
EOF2
args=(rmader-circle --scenario "$tmp/swap.yaml" --delays 0,100 -j 2)
"$mrnav" bench "${args[@]}" --trials 2 --out "$tmp/b" 2> "$tmp/b1.err" || { fail "tiny bench"; cat "$tmp/b1.err"; }
[[ -s $tmp/b/bench.md && $(wc -l < "$tmp/b/bench.csv") -eq 5 ]] && ok "tiny bench: bench.md, 4 CSV rows" ||
  { fail "tiny bench output"; cat "$tmp/b/bench.csv"; }
grep -q "| 100 ms | LH+MH+SH | 2 |" "$tmp/b/bench.md" && grep -q "RMADER (published)" "$tmp/b/bench.md" &&
  ok "bench.md: our rows beside the published ones" || { fail "bench.md rows"; cat "$tmp/b/bench.md"; }
sim_times=$(cut -d, -f17 "$tmp/b/bench.csv" | tail -n +2 | sort -u)
awk -v t="$sim_times" 'BEGIN { exit !(t + 0 > 0 && t + 0 < 20) }' && ok "runs ended at the arrival ($sim_times s)" ||
  fail "runs did not end early: $sim_times"
find "$tmp/b/runs" -name summary.json -printf '%p %T@\n' | sort > "$tmp/mtimes"
sleep 1.1
"$mrnav" bench "${args[@]}" --trials 2 --out "$tmp/b" 2> "$tmp/b2.err"
grep -q "skipped 4 already finished" "$tmp/b2.err" && ok "resumed: nothing run again" || { fail "resume"; cat "$tmp/b2.err"; }
while read -r path mtime; do
  [[ $(find "$path" -printf '%T@\n') == "$mtime" ]] || fail "finished run was run again: $path"
done < "$tmp/mtimes"
cut -d, -f1-18 "$tmp/b/bench.csv" > "$tmp/csv1"
"$mrnav" bench "${args[@]}" --trials 3 --out "$tmp/b" 2> "$tmp/b3.err"
grep -q "skipped 4 already finished" "$tmp/b3.err" && [[ $(wc -l < "$tmp/b/bench.csv") -eq 7 ]] &&
  ok "--trials 3: only the two new seeds run" || { fail "--trials 3"; cat "$tmp/b3.err"; }
unchanged=1
while read -r row; do grep -qF -- "$row" "$tmp/b/bench.csv" || unchanged=0; done < "$tmp/csv1"
[[ $unchanged -eq 1 ]] && ok "earlier rows unchanged" || fail "earlier rows changed"
finish
