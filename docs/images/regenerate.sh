#!/usr/bin/env bash
# Regenerates the pictures in docs/images/ (README "Pictures", docs/getting-started.md): one LH+SH run
# of each of the paper's four environments (MH is not in the build yet), the forest_400 run's plots,
# and a headless-Chromium screenshot of its replay page.
# Usage: bash docs/images/regenerate.sh [BUILD_DIR (default build)]   (from the source tree's root)
set -euo pipefail
cd "$(dirname "$0")/../.."
mrnav=${1:-build}/bin/mrnav
runs=$(mktemp -d)
trap 'rm -rf "$runs"' EXIT
cd "$runs"
for s in forest_400 forest_0 maze_200 maze_0; do
  "$OLDPWD/$mrnav" run "$OLDPWD/scenarios/$s.yaml" --modules lh,sh --duration 120 --out "runs/$s" --quiet
  "$OLDPWD/$mrnav" render "runs/$s" --out "$OLDPWD/docs/images/$s.png"
done
"$OLDPWD/$mrnav" plot runs/forest_400 --out plots
for p in clearance plan_events sh_intervention; do cp "plots/$p.png" "$OLDPWD/docs/images/forest_400_$p.png"; done
"$OLDPWD/$mrnav" replay runs/forest_400 --out replay.html
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
  --disable-component-update --disable-sync --hide-scrollbars --user-data-dir="$(mktemp -d -p "$runs")" \
  --screenshot="$OLDPWD/docs/images/replay.png" --window-size=1100,800 --virtual-time-budget=2000 \
  "file://$runs/replay.html?t=84&play=1&speed=1&trail=20" 2> /dev/null
ls -l "$OLDPWD/docs/images/"*.png
