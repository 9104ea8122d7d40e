# Command-line tests of the experiment commands (mrnav ablation, merge, long-run; issue 9).
# Included from tests/CMakeLists.txt. Each run in them is 2 robots and at most 5 simulated seconds.
if(TARGET mrnav_cli)
  foreach(name resume sweep input)
    add_test(NAME cli.ablation_${name}
             COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/ablation_${name}.sh $<TARGET_FILE:mrnav_cli> ${PROJECT_SOURCE_DIR})
    set_tests_properties(cli.ablation_${name} PROPERTIES LABELS cli TIMEOUT 180)
  endforeach()
  add_test(NAME cli.stress COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/stress.sh $<TARGET_FILE:mrnav_cli>)
  set_tests_properties(cli.stress PROPERTIES LABELS cli TIMEOUT 180)
endif()
