# Unit tests: one executable per folder (tests/<layer>/ mirrors include/mrnav/<layer>/ and sim/).
# Every *_test.cpp in a folder is compiled into mrnav_test_<folder>; ctest runs each GTest case.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB MRNAV_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${MRNAV_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND NOT dir MATCHES "/support$")
    get_filename_component(layer ${dir} NAME)
    file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*_test.cpp)
    if(sources)
      set(exe mrnav_test_${layer})
      add_executable(${exe} ${sources})
      target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
      target_link_libraries(${exe} PRIVATE mrnav::mrnav mrnav::sim GTest::gtest GTest::gtest_main
        mrnav_build_flags)
      target_compile_definitions(${exe} PRIVATE
        MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MRNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
      gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${layer})
    endif()
  endif()
endforeach()

# Command-line behaviour of build/bin/mrnav (exit status 2 and located messages on bad input).
if(TARGET mrnav_cli)
  add_test(NAME cli.behaviour COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_cli.sh
           $<TARGET_FILE:mrnav_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.behaviour PROPERTIES LABELS cli TIMEOUT 120)
endif()

# Further command-line tests, one file per command family (ablation, render), when present.
file(GLOB MRNAV_CLI_TEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cmake)
foreach(f ${MRNAV_CLI_TEST_FILES})
  include(${f})
endforeach()
