# Optional comparison of LH's grid A* with OMPL's sampling planners (RRT*, PRM*, RRTConnect) on
# the same maze map (Debian: libompl-dev). Built only when OMPL is found.
find_package(ompl QUIET)
if(OMPL_FOUND)
  add_executable(lh_ompl_bench lh_ompl_bench.cpp)
  target_include_directories(lh_ompl_bench SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(lh_ompl_bench PRIVATE mrnav::mrnav benchmark::benchmark ${OMPL_LIBRARIES}
    mrnav_build_flags)
  message(STATUS "mrnav: OMPL ${OMPL_VERSION} found, building lh_ompl_bench")
else()
  message(STATUS "mrnav: OMPL not found, lh_ompl_bench is not built")
endif()
