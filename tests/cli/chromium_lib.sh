# Sourced by the tests that play the replay page in headless Chromium: find_chromium sets $browser.
# MRNAV_CHROMIUM=PATH picks the browser (a path that does not exist: as if none were installed).
# Without chromium it exits 77 (ctest: skipped) with a SKIPPED message, unless MRNAV_REQUIRE_CHROMIUM
# is set (CI sets it): then it exits 1.
find_chromium() {
  browser=""
  if [[ -n ${MRNAV_CHROMIUM:-} ]]; then
    [[ -x $MRNAV_CHROMIUM ]] && browser=$MRNAV_CHROMIUM
  else
    for b in chromium chromium-browser google-chrome; do
      if command -v "$b" > /dev/null 2>&1; then browser=$(command -v "$b"); break; fi
    done
  fi
  if [[ -z $browser ]]; then
    if [[ -n ${MRNAV_REQUIRE_CHROMIUM:-} ]]; then
      echo "FAIL chromium not found and MRNAV_REQUIRE_CHROMIUM is set: install it (bash scripts/install-deps.sh)"
      exit 1
    fi
    echo "SKIPPED: chromium not found, the replay page was not tested in a browser (install the Debian package"
    echo "         'chromium', or set MRNAV_REQUIRE_CHROMIUM=1 to make this a failure)"
    exit 77
  fi
}
