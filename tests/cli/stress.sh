#!/usr/bin/env bash
# mrnav stress: draws, runs, reports and resumes (tiny runs: 3 variants of 2 simulated seconds).
set -u
mrnav=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
ok() { echo "ok   $*"; }
fail() { echo "FAIL $*"; failures=$((failures + 1)); }

"$mrnav" stress --seed 3 --count 3 --duration 2 --out "$tmp/a" -j 2 --quiet 2> "$tmp/err"; code=$?
[[ $code -eq 0 ]] && ok "stress exits 0" || { fail "stress exit $code"; cat "$tmp/err"; }
[[ -s $tmp/a/stress.md && -s $tmp/a/stress.csv ]] && ok "stress.md and stress.csv written" || fail "reports missing"
[[ $(grep -c '^| stress_' "$tmp/a/stress.md") -ge 3 ]] && ok "every draw in stress.md" || { fail "stress.md rows"; cat "$tmp/a/stress.md"; }
[[ $(($(wc -l < "$tmp/a/stress.csv") - 1)) -eq 3 ]] && ok "one CSV row per draw" || fail "stress.csv rows"
grep -q 'clean' "$tmp/a/stress.md" && ok "clean count reported" || fail "no clean count"
for k in 1 2 3; do
  [[ -s $tmp/a/variants/stress_$k.yaml && -s $tmp/a/runs/stress_$k/summary.json ]] || fail "draw $k files"
done
# Resumption: nothing runs again.
"$mrnav" stress --seed 3 --count 3 --duration 2 --out "$tmp/a" -j 2 2> "$tmp/err2"
grep -q 'skipped 3 already finished' "$tmp/err2" && ok "a second call skips the finished draws" || { fail "resume"; cat "$tmp/err2"; }
# The same seed draws the same variants; a variant file reruns to the same log hash.
"$mrnav" stress --seed 3 --count 1 --duration 2 --out "$tmp/b" -j 1 --quiet 2> /dev/null
cmp -s "$tmp/a/variants/stress_1.yaml" "$tmp/b/variants/stress_1.yaml" && ok "same seed, same variant" || fail "variants differ"
h1=$(grep -o '"log_hash": "[0-9a-f]*"' "$tmp/a/runs/stress_1/summary.json")
"$mrnav" run "$tmp/a/variants/stress_1.yaml" --out "$tmp/rerun" --quiet
h2=$(grep -o '"log_hash": "[0-9a-f]*"' "$tmp/rerun/summary.json")
[[ -n $h1 && $h1 == "$h2" ]] && ok "the reproduce command gives the same run" || fail "rerun hash '$h1' vs '$h2'"
# Bad input.
"$mrnav" stress --count 2 --out "$tmp/c" 2> /dev/null; [[ $? -eq 2 ]] && ok "--seed is required" || fail "missing --seed"
"$mrnav" stress --seed 1 --count 0 --out "$tmp/c" 2> /dev/null; [[ $? -eq 2 ]] && ok "--count 0 refused" || fail "--count 0"
echo "$failures failure(s)"
exit $((failures > 0))
