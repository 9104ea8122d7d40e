#!/usr/bin/env bash
# Results do not depend on --jobs, and a sweep through --emit-jobs + GNU parallel + mrnav merge gives
# the same ablation.md (and CSV, machine columns aside) as the in-process ablation (issue 9).
# Usage: ablation_sweep.sh MRNAV_BINARY SOURCE_DIR
source "$(dirname "$0")/ablation_lib.sh"
args=("$tmp/tiny_a.yaml" --combinations LH+SH,SH --seeds 2,1)

"$mrnav" ablation "${args[@]}" --jobs 1 --out "$tmp/j1" --quiet 2> "$tmp/j1.err" || { fail "--jobs 1"; cat "$tmp/j1.err"; }
"$mrnav" ablation "${args[@]}" --jobs 2 --out "$tmp/j2" --quiet 2> "$tmp/j2.err" || { fail "--jobs 2"; cat "$tmp/j2.err"; }
same_results "--jobs 1 == --jobs 2" "$tmp/j1" "$tmp/j2"
grep -q '^| \*\*LH+SH\*\* |\|^| LH+SH |' "$tmp/j1/ablation.md" && grep -q '^| SH |\|^| \*\*SH\*\* |' "$tmp/j1/ablation.md" &&
  grep -q '^## tiny_a' "$tmp/j1/ablation.md" && ok "table has the rows" || { fail "table rows"; cat "$tmp/j1/ablation.md"; }
[[ $(wc -l < "$tmp/j1/ablation.csv") -eq 5 ]] && ok "one CSV row per run" || fail "CSV has not 4 rows"

# --emit-jobs writes nothing but the commands.
"$mrnav" ablation "${args[@]}" --emit-jobs --out "$tmp/sweep" > "$tmp/jobs.txt" 2> "$tmp/emit.err"
[[ $? -eq 0 && $(wc -l < "$tmp/jobs.txt") -eq 4 && ! -e $tmp/sweep ]] && ok "--emit-jobs: 4 commands, no files" ||
  { fail "--emit-jobs"; cat "$tmp/jobs.txt" "$tmp/emit.err"; }
grep -qv "^/.* run /.*--out /" "$tmp/jobs.txt" && fail "emitted commands are not absolute: $(head -1 "$tmp/jobs.txt")"

if command -v parallel > /dev/null; then
  (cd / && parallel --will-cite -j2 < "$tmp/jobs.txt") || fail "GNU parallel: a job failed"
  "$mrnav" merge "$tmp/sweep" 2> "$tmp/merge.err" || { fail "merge"; cat "$tmp/merge.err"; }
  same_results "emit-jobs + parallel + merge == in-process" "$tmp/j1" "$tmp/sweep"
  # Resuming a sweep: nothing left to emit.
  [[ $("$mrnav" ablation "${args[@]}" --emit-jobs --out "$tmp/sweep" 2> /dev/null | wc -l) -eq 0 ]] &&
    ok "--emit-jobs after the sweep: nothing left" || fail "--emit-jobs after the sweep still emits jobs"
else
  echo "skip GNU parallel is not installed: running the emitted jobs with bash"
  bash "$tmp/jobs.txt" || fail "emitted jobs"
  "$mrnav" merge "$tmp/sweep" 2> "$tmp/merge.err" || { fail "merge"; cat "$tmp/merge.err"; }
  same_results "emit-jobs + merge == in-process" "$tmp/j1" "$tmp/sweep"
fi

# merge of several trees into another directory; identical duplicates are ignored.
"$mrnav" merge "$tmp/j1/runs" "$tmp/j2/runs" --out "$tmp/merged" 2> "$tmp/merge2.err"
[[ $? -eq 0 ]] && grep -q "4 identical duplicate" "$tmp/merge2.err" && ok "merge of two trees" ||
  { fail "merge of two trees"; cat "$tmp/merge2.err"; }
same_results "merge --out of two trees == in-process" "$tmp/j1" "$tmp/merged"
finish
