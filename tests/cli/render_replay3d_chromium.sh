#!/usr/bin/env bash
# The replay page's 3-D view in headless Chromium (replay3d_check.py drives it over the DevTools
# protocol): scene contents against a made-up log, slider, play, camera, view switch, screenshots.
# Usage: render_replay3d_chromium.sh MRNAV_BINARY SOURCE_DIR
# Without chromium: exit 77 (ctest: skipped), or a failure with MRNAV_REQUIRE_CHROMIUM set (chromium_lib.sh).
# MRNAV_SCREENSHOT_OUT=FILE keeps a screenshot of the demo run's 3-D view.
set -u
here=$(cd "$(dirname "$0")" && pwd)
source "$here/chromium_lib.sh"
find_chromium
exec python3 -B "$here/replay3d_check.py" "$browser" "$1" "$2"
