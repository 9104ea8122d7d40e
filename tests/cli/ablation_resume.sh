#!/usr/bin/env bash
# Resumption (issue 9): an ablation killed mid-way and started again with the same arguments gives
# the same CSV (machine columns aside) and tables as an uninterrupted one, and does not run again
# what had finished (a "skipped N" line; their summary.json untouched).
# Usage: ablation_resume.sh MRNAV_BINARY SOURCE_DIR
source "$(dirname "$0")/ablation_lib.sh"
args=("$tmp/tiny_a.yaml" "$tmp/tiny_b.yaml" --combinations SH,LH+SH --seeds 1,2)

"$mrnav" ablation "${args[@]}" --jobs 2 --out "$tmp/ref" --quiet 2> "$tmp/ref.err" || { fail "reference ablation"; cat "$tmp/ref.err"; }

# Interrupted: one run at a time, SIGTERM once two summaries exist.
"$mrnav" ablation "${args[@]}" --jobs 1 --out "$tmp/int" 2> "$tmp/int1.err" &
pid=$!
for _ in $(seq 1 600); do
  n=$(find "$tmp/int/runs" -name summary.json 2> /dev/null | wc -l)
  [[ $n -ge 2 ]] && break
  sleep 0.05
done
kill -TERM "$pid"
wait "$pid"
rc=$?
done_before=$(find "$tmp/int/runs" -name summary.json | wc -l)
if [[ $rc -eq 143 ]] && grep -q "interrupted" "$tmp/int1.err"; then
  ok "killed mid-way (exit $rc, $done_before of 8 runs finished)"
else
  fail "interrupted ablation: exit status $rc (expected 143), $done_before summaries"; cat "$tmp/int1.err"
fi
[[ -e $tmp/int/ablation.csv ]] && fail "an interrupted ablation wrote ablation.csv"
find "$tmp/int/runs" -name summary.json -printf '%p %T@\n' | sort > "$tmp/mtimes.before"

sleep 1.1  # a re-run would now show a different mtime even on coarse clocks
"$mrnav" ablation "${args[@]}" --jobs 1 --out "$tmp/int" 2> "$tmp/int2.err"
rc=$?
[[ $rc -eq 0 ]] || { fail "resumed ablation exit status $rc"; cat "$tmp/int2.err"; }
if grep -q "skipped $done_before already finished" "$tmp/int2.err"; then
  ok "resumed: skipped $done_before finished run(s)"
else
  fail "resumed ablation does not say 'skipped $done_before already finished':"; cat "$tmp/int2.err"
fi
while read -r path mtime; do
  now=$(find "$path" -printf '%T@\n')
  [[ $now == "$mtime" ]] || fail "finished run was run again: $path ($mtime -> $now)"
done < "$tmp/mtimes.before"
[[ $(find "$tmp/int/runs" -name summary.json | wc -l) -eq 8 ]] || fail "resumed ablation: not 8 summaries"
same_results "interrupted + resumed == uninterrupted" "$tmp/ref" "$tmp/int"

# A third start finds everything done and runs nothing.
"$mrnav" ablation "${args[@]}" --jobs 1 --out "$tmp/int" 2> "$tmp/int3.err"
grep -q "skipped 8 already finished; running 0" "$tmp/int3.err" && ok "complete ablation: nothing run again" ||
  { fail "complete ablation ran something again"; cat "$tmp/int3.err"; }

# A summary of another run (here: another duration) is not taken as finished.
"$mrnav" ablation "${args[@]}" --duration 2 --jobs 2 --out "$tmp/int" --quiet 2> "$tmp/int4.err"
grep -q "skipped 0 already finished" "$tmp/int4.err" && grep -q "duration 5 s" "$tmp/int4.err" &&
  ok "changed duration: runs again" || { fail "changed duration was not detected"; cat "$tmp/int4.err"; }
finish
