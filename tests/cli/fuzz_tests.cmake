# The input fuzz test (tests/cli/input_fuzz.cpp): seeded mutations of every shipped scenario, the
# nasty files of fuzz_corpus/, damaged run directories and bad command lines, each through the
# mrnav program under a time and a memory bound. Included from tests/CMakeLists.txt. The sanitizer
# build runs fewer cases (tests/support/volume.hpp). cli.input_fuzz_long (label slow, about four
# minutes in Release) is there with -DMRNAV_LONG_FUZZ=ON, so that CI's time budget holds.
option(MRNAV_LONG_FUZZ "Add cli.input_fuzz_long, the input fuzz test with 3000 mutations" OFF)
if(TARGET mrnav_cli)
  add_executable(mrnav_input_fuzz ${CMAKE_CURRENT_LIST_DIR}/input_fuzz.cpp ${CMAKE_CURRENT_LIST_DIR}/input_fuzz_mutate.cpp
    ${CMAKE_CURRENT_LIST_DIR}/input_fuzz_process.cpp ${CMAKE_CURRENT_LIST_DIR}/input_fuzz_commands.cpp)
  target_include_directories(mrnav_input_fuzz PRIVATE ${CMAKE_CURRENT_LIST_DIR}/..)
  target_link_libraries(mrnav_input_fuzz PRIVATE mrnav::sim mrnav_build_flags)
  add_test(NAME cli.input_fuzz
           COMMAND mrnav_input_fuzz --mrnav $<TARGET_FILE:mrnav_cli> --source ${PROJECT_SOURCE_DIR}
                   --work ${CMAKE_CURRENT_BINARY_DIR}/input_fuzz)
  set_tests_properties(cli.input_fuzz PROPERTIES LABELS cli TIMEOUT 600)
  if(MRNAV_LONG_FUZZ)
    add_test(NAME cli.input_fuzz_long
             COMMAND mrnav_input_fuzz --mrnav $<TARGET_FILE:mrnav_cli> --source ${PROJECT_SOURCE_DIR} --seed 2
                     --mutations 3000 --damaged-dirs 60 --work ${CMAKE_CURRENT_BINARY_DIR}/input_fuzz_long)
    set_tests_properties(cli.input_fuzz_long PROPERTIES LABELS "cli;slow" TIMEOUT 3600)
  endif()
endif()
