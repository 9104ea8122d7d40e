#!/usr/bin/env bash
# The replay page in a real browser (headless Chromium): it loads, plays (the clock advances under
# Chromium's virtual time), and a screenshot shows every robot, in a different place after playing.
# Usage: render_replay_chromium.sh MRNAV_BINARY SOURCE_DIR
# Without chromium: exit 77 (ctest: skipped), or a failure with MRNAV_REQUIRE_CHROMIUM set (chromium_lib.sh).
# MRNAV_SCREENSHOT_OUT=FILE keeps the played screenshot.
set -u
mrnav=$1
src=$2
here=$(cd "$(dirname "$0")" && pwd)

source "$here/chromium_lib.sh"
find_chromium

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL $*"; failures=$((failures + 1)); }
ok() { echo "ok   $*"; }

chrome() {  # chrome URL ARGS... (each run gets a fresh profile; no network, no first-run UI)
  local url=$1
  shift
  timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync --disable-extensions \
    --user-data-dir="$(mktemp -d -p "$tmp")" --window-size=1000,800 --hide-scrollbars "$@" "$url" 2> "$tmp/chrome.err"
}

robots=3
"$mrnav" run "$src/scenarios/demo.yaml" --duration 20 --robots $robots --out "$tmp/run" --quiet || { echo "FAIL mrnav run"; exit 1; }
"$mrnav" replay "$tmp/run" --out "$tmp/replay.html" || { echo "FAIL mrnav replay"; exit 1; }
url="file://$tmp/replay.html"

# 1. Play: with ?play=1 and 3 s of virtual time at 2x, the page's clock must have advanced.
dom=$(chrome "$url?play=1&speed=2" --virtual-time-budget=3000 --dump-dom)
body=$(grep -o '<body[^>]*>' <<<"$dom" | head -1)
t=$(grep -oE 'data-t="[0-9.]+"' <<<"$body" | grep -oE '[0-9.]+')
drawn=$(grep -oE 'data-robots-drawn="[0-9]+"' <<<"$body" | grep -oE '[0-9]+')
frames=$(grep -oE 'data-frames="[0-9]+"' <<<"$body" | grep -oE '[0-9]+')
if [[ -z $t ]]; then
  fail "page did not run its script (body: '$body')"; tail -5 "$tmp/chrome.err"
elif awk -v t="$t" 'BEGIN { exit !(t >= 3.0) }'; then
  ok "playing: the clock reached t = $t s after 3 s of virtual time at 2x ($frames frames drawn)"
else
  fail "playing: the clock is at t = '$t' s after 3 s of virtual time at 2x (frames drawn: $frames)"
fi
[[ "$drawn" == "$robots" ]] && ok "page drew $drawn robots" || fail "page drew '$drawn' robots, expected $robots"

# 2. Screenshots at t = 0 and after seeking to t = 4 and playing: every robot's colour shows on the
# map (left part of the page), and at least one robot moved.
colours=('#1f77b4' '#2ca02c' '#9467bd')
chrome "$url?t=0" --screenshot="$tmp/t0.png" > /dev/null
chrome "$url?t=4&play=1&speed=2" --virtual-time-budget=2000 --screenshot="$tmp/t8.png" > /dev/null
moved=0
declare -A x0 y0
for shot in t0 t8; do
  if [[ ! -s $tmp/$shot.png ]]; then fail "no screenshot $shot.png"; tail -5 "$tmp/chrome.err"; continue; fi
  stats=$(bash "$here/render_pngstat.sh" "$tmp/$shot.png" --region 0 40 720 800 "${colours[@]}") || { fail "$shot.png: $stats"; continue; }
  for c in "${colours[@]}"; do
    read -r n cx cy <<<"$(awk -v c="$c" '$1 == "colour" && $2 == c {print $4, $6, $8}' <<<"$stats")"
    # A robot is a filled square of at least 10x10 pixels in its colour (trails are lighter).
    if ((n >= 60)); then ok "$shot.png: robot colour $c on $n pixels at ($cx, $cy)"; else fail "$shot.png: robot colour $c on only $n pixels"; fi
    if [[ $shot == t0 ]]; then x0[$c]=$cx; y0[$c]=$cy
    elif awk -v a="${x0[$c]:-0}" -v b="${y0[$c]:-0}" -v x="$cx" -v y="$cy" 'BEGIN { exit !((x-a)^2 + (y-b)^2 > 25) }'; then
      moved=$((moved + 1))
    fi
  done
done
((moved > 0)) && ok "$moved robot(s) moved between t = 0 and the played screenshot" || fail "no robot moved between the screenshots"
if [[ -n ${MRNAV_SCREENSHOT_OUT:-} ]]; then cp "$tmp/t8.png" "$MRNAV_SCREENSHOT_OUT"; fi

echo "$failures failure(s)"
exit $((failures > 0))
