#!/usr/bin/env bash
# Helpers shared by the ablation command-line tests (sourced, not run): tiny scenarios (2 robots,
# a few seconds), a failure counter, and CSV comparison without the machine-dependent columns.
set -u
mrnav=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

fail() { echo "FAIL $*"; failures=$((failures + 1)); }
ok() { echo "ok   $*"; }
finish() { echo "$failures failure(s)"; exit $((failures > 0)); }

# tiny_scenario FILE NAME PILLARS OBSTACLES: a 2-robot forest scenario of 5 simulated seconds.
tiny_scenario() {
  cat > "$1" <<EOF
name: $2
seed: 1
duration_s: 5
robots: 2
modules: lh,sh
world:
  kind: forest
  workspace_min: [-4, -4, 0]
  workspace_max: [4, 4, 3]
  forest:
    num_pillars: $3
  dynamic:
    count: $4
    max_diagonal_m: 1.2
recorder:
  messages: false
EOF
}

# The CSV without its last three columns (wall_time_s, real_time_factor, peak_rss_mb).
strip_machine_columns() { sed -E 's/(,[^,]*){5}$//' "$1"; }  # kCsvMachineColumns

# same_results NAME DIR_A DIR_B: identical ablation.md and identical CSV (machine columns removed).
same_results() {
  local name=$1 a=$2 b=$3
  if ! cmp -s "$a/ablation.md" "$b/ablation.md"; then
    fail "$name: ablation.md differs"; diff "$a/ablation.md" "$b/ablation.md" | head -20
  elif ! diff -q <(strip_machine_columns "$a/ablation.csv") <(strip_machine_columns "$b/ablation.csv") > /dev/null; then
    fail "$name: ablation.csv differs"; diff <(strip_machine_columns "$a/ablation.csv") <(strip_machine_columns "$b/ablation.csv") | head -20
  else
    ok "$name"
  fi
}

tiny_scenario "$tmp/tiny_a.yaml" tiny_a 3 3
tiny_scenario "$tmp/tiny_b.yaml" tiny_b 2 0
