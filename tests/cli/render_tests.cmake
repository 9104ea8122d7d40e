# Tests of mrnav render / replay / plot / plot-ablation (issue 10); included from tests/CMakeLists.txt.
if(TARGET mrnav_cli)
  add_test(NAME cli.render COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/render_check.sh
           $<TARGET_FILE:mrnav_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.render PROPERTIES LABELS cli TIMEOUT 600)
  # Headless Chromium plays the replay page; skipped (exit 77) without chromium unless
  # MRNAV_REQUIRE_CHROMIUM is set in the environment (CI), then it fails.
  add_test(NAME cli.replay_chromium COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/render_replay_chromium.sh
           $<TARGET_FILE:mrnav_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.replay_chromium PROPERTIES LABELS cli TIMEOUT 600 SKIP_RETURN_CODE 77)
  # The page's 3-D view (WebGL on SwiftShader), driven over the DevTools protocol; skipped like the above.
  add_test(NAME cli.replay3d_chromium COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/render_replay3d_chromium.sh
           $<TARGET_FILE:mrnav_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.replay3d_chromium PROPERTIES LABELS cli TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
