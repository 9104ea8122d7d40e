# Command-line tests of mrnav bench (the peer benchmarks): help, bad arguments, a tiny benchmark
# and its resumption. Included from tests/CMakeLists.txt; each run is 2 robots, a few seconds.
if(TARGET mrnav_cli)
  add_test(NAME cli.bench COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/bench.sh $<TARGET_FILE:mrnav_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.bench PROPERTIES LABELS cli TIMEOUT 300)
endif()
