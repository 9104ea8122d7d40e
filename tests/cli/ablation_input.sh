#!/usr/bin/env bash
# Bad input to the experiment commands exits with status 2 and a clear message; MH combinations run;
# the long run flushes its summary after every chunk and gives the same log as one uninterrupted run.
# Usage: ablation_input.sh MRNAV_BINARY SOURCE_DIR
source "$(dirname "$0")/ablation_lib.sh"

expect() {  # expect NAME STATUS PATTERN -- command...
  local name=$1 status=$2 pattern=$3
  shift 4
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [[ $rc -ne $status ]]; then fail "$name: exit status $rc, expected $status; output:"; echo "$out"; return; fi
  if [[ -n $pattern ]] && ! grep -qE -- "$pattern" <<< "$out"; then fail "$name: output does not match /$pattern/:"; echo "$out"; return; fi
  ok "$name"
}

expect bad-scenario-path 2 "no_such\.yaml' does not exist" -- "$mrnav" ablation "$tmp/no_such.yaml" --out "$tmp/o1"
[[ -e $tmp/o1 ]] && fail "bad scenario path: output directory was created"
printf 'name: x\nrobts: 2\n' > "$tmp/typo.yaml"
expect bad-scenario-key 2 "typo.yaml:2:1: unknown key 'robts'" -- "$mrnav" ablation "$tmp/typo.yaml" --out "$tmp/o2"
expect bad-seeds 2 "--seeds: 'x' in '1,x'" -- "$mrnav" ablation "$tmp/tiny_a.yaml" --seeds 1,x --out "$tmp/o3"
expect duplicate-seed 2 "seed 2 is given twice" -- "$mrnav" ablation "$tmp/tiny_a.yaml" --seeds 1-3,2 --out "$tmp/o3"
expect bad-combination 2 "unknown module 'xh'" -- "$mrnav" ablation "$tmp/tiny_a.yaml" --combinations SH,LH+XH --out "$tmp/o4"
expect same-name 2 "have the same name 'tiny_a'" -- "$mrnav" ablation "$tmp/tiny_a.yaml" "$tmp/tiny_a.yaml" --out "$tmp/o5"
expect no-out 2 "--out is required" -- "$mrnav" ablation "$tmp/tiny_a.yaml"
expect merge-nothing 2 "no complete run summary" -- "$mrnav" merge "$tmp"
expect merge-no-dir 2 "is not a directory" -- "$mrnav" merge "$tmp/nope"

# A broken summary.json (cut short, or with a figure of the wrong type) is named and never counted.
"$mrnav" run "$tmp/tiny_a.yaml" --duration 1 --no-log --quiet --out "$tmp/broken/a" || fail "run for the merge test"
mkdir -p "$tmp/broken/b" "$tmp/broken/c"
head -c 200 "$tmp/broken/a/summary.json" > "$tmp/broken/b/summary.json"
sed -e 's/"seed": 1,/"seed": 2,/' -e 's/"tasks": \([0-9]*\),/"tasks": "\1",/' "$tmp/broken/a/summary.json" > "$tmp/broken/c/summary.json"
out=$("$mrnav" merge "$tmp/broken" 2>&1)
rc=$?
if [[ $rc -eq 0 ]] && grep -q "skipping .*broken/b/summary.json: not a JSON object" <<< "$out" &&
   grep -q "skipping .*broken/c/summary.json: 'tasks' is not a count" <<< "$out" &&
   [[ $(grep -c '^tiny_a,' "$tmp/broken/ablation.csv") -eq 1 ]]; then
  ok "merge: broken summaries named, only the complete one counted"
else
  fail "merge of broken summaries (exit $rc):"; echo "$out"; cat "$tmp/broken/ablation.csv"
fi
expect merge-only-broken 2 "no complete run summary" -- "$mrnav" merge "$tmp/broken/b" "$tmp/broken/c"
# A resumed ablation runs again a run whose summary is broken, and says so.
"$mrnav" ablation "$tmp/tiny_a.yaml" --combinations SH --duration 1 --quiet --out "$tmp/resume" > /dev/null 2>&1 || fail "ablation for the resume test"
cut_summary="$tmp/resume/runs/tiny_a/sh/seed1/summary.json"
head -c 100 "$cut_summary" > "$tmp/cut.json" && mv "$tmp/cut.json" "$cut_summary"
expect resume-broken 0 "tiny_a SH seed 1: summary.json is not a complete summary \(not a JSON object.*running it again" -- "$mrnav" ablation "$tmp/tiny_a.yaml" --combinations SH --duration 1 --quiet --out "$tmp/resume"

# Every module is in this build: MH combinations run and report figures (the "n/a" path of
# batch.cpp remains for a build without a module; nothing here can trigger it).
expect mh-runs 0 "2 ok" -- "$mrnav" ablation "$tmp/tiny_a.yaml" --combinations SH,MH --duration 1 --jobs 2 --out "$tmp/mh"
if grep -q '^tiny_a,MH,mh,1,ok,' "$tmp/mh/ablation.csv"; then
  ok "MH row in ablation.csv"
else
  fail "no MH row:"; cat "$tmp/mh/ablation.csv"
fi

# A run that fails is reported with its stderr and does not stop the others; exit status 1.
sed -e 's/^name: tiny_a/name: crowded/; s/^robots: 2/robots: 100/' "$tmp/tiny_a.yaml" > "$tmp/crowded.yaml"
expect failed-run 1 "crowded SH seed 1 exited with status 2.*last lines:" -- "$mrnav" ablation "$tmp/crowded.yaml" "$tmp/tiny_a.yaml" --combinations SH --duration 1 --out "$tmp/fail"
if grep -q '^| SH | failed |' "$tmp/fail/ablation.md" && grep -q '^| \*\*SH\*\* | 0/2 |\|^| SH | [0-9]*/2 |' "$tmp/fail/ablation.md" &&
   grep -q '^crowded,SH,sh,1,failed,' "$tmp/fail/ablation.csv" && grep -q 'could not place' "$tmp/fail/runs/crowded/sh/seed1/run.stderr"; then
  ok "failed run: reported in the tables, stderr kept, the other run done"
else
  fail "failed run tables:"; cat "$tmp/fail/ablation.md" "$tmp/fail/ablation.csv"
fi

# long-run: one chunk per simulated second here; same log hash as one `mrnav run`.
expect long-run 0 "" -- "$mrnav" long-run "$tmp/tiny_a.yaml" --duration 3 --chunk 1 --no-log --out "$tmp/long"
[[ $(wc -l < "$tmp/long/progress.csv") -eq 4 ]] && head -1 "$tmp/long/progress.csv" | grep -q '^sim_time_s,wall_time_s,real_time_factor,' &&
  ok "progress.csv: one line per chunk" || { fail "progress.csv"; cat "$tmp/long/progress.csv"; }
# The last column is the peak heap in use, sampled each simulated second: at least the heap in
# use at the chunk's end (heap_mb, column 13). (Both are 0 under AddressSanitizer, whose malloc
# mallinfo2 does not see.)
awk -F, 'NR == 1 { ok = $13 == "heap_mb" && $NF == "peak_heap_mb" } NR > 1 { ok = ok && $NF ~ /^[0-9.]+$/ && $NF + 0 >= $13 + 0 }
         END { exit !ok }' "$tmp/long/progress.csv" &&
  ok "progress.csv: peak_heap_mb" || { fail "progress.csv peak_heap_mb"; cat "$tmp/long/progress.csv"; }
"$mrnav" run "$tmp/tiny_a.yaml" --duration 3 --no-log --quiet --out "$tmp/once" || fail "mrnav run"
h1=$(grep -o '"log_hash": "[0-9a-f]*"' "$tmp/long/summary.json")
h2=$(grep -o '"log_hash": "[0-9a-f]*"' "$tmp/once/summary.json")
[[ -n $h1 && $h1 == "$h2" ]] && ok "long-run in chunks == one run ($h1)" || fail "long-run log hash $h1 vs $h2"
expect long-run-bad 2 "no_such\.yaml" -- "$mrnav" long-run "$tmp/no_such.yaml" --out "$tmp/long2"
finish
