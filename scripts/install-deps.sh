#!/usr/bin/env bash
# Installs the Debian 12 packages mrnav needs to build, test and run (as root, or with sudo).
# Safe to run again: apt-get only installs what is missing.
set -euo pipefail
packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libode-dev liboctomap-dev libfcl-dev libccd-dev libnlopt-cxx-dev libnlopt-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libcairo2-dev
  libgtest-dev libgmock-dev libbenchmark-dev parallel
  libjs-three  # three.js, inlined into the replay page for its 3-D view (examples/mrnav/render.cmake)
  chromium  # headless browser for the replay page's tests (tests/cli/render_replay*_chromium.sh)
  python3  # the picture tests' PNG reader and the 3-D replay test's browser driver (tests/cli/*.py, render_pngstat.sh)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
