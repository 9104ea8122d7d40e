# Optional comparison of LH's grid A* with OMPL's sampling planners (RRT*, PRM*, RRTConnect) on
# the same maze map (Debian: libompl-dev). Built only when OMPL is found *and* every library its
# package config names exists: Debian's libompl-dev lists libboost_serialization.so, which only
# libboost-serialization-dev provides, so a machine with OMPL but without that package would
# otherwise fail the whole build with "No rule to make target ...".
find_package(ompl QUIET)
set(_mrnav_ompl_usable ${OMPL_FOUND})
if(OMPL_FOUND)
  foreach(_lib IN LISTS OMPL_LIBRARIES)
    if(IS_ABSOLUTE "${_lib}" AND NOT EXISTS "${_lib}")
      message(STATUS "mrnav: OMPL found but ${_lib} is missing, lh_ompl_bench is not built")
      set(_mrnav_ompl_usable FALSE)
    endif()
  endforeach()
endif()
if(_mrnav_ompl_usable)
  add_executable(lh_ompl_bench lh_ompl_bench.cpp)
  target_include_directories(lh_ompl_bench SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(lh_ompl_bench PRIVATE mrnav::mrnav benchmark::benchmark ${OMPL_LIBRARIES}
    mrnav_build_flags)
  message(STATUS "mrnav: OMPL ${OMPL_VERSION} found, building lh_ompl_bench")
elseif(NOT OMPL_FOUND)
  message(STATUS "mrnav: OMPL not found, lh_ompl_bench is not built")
endif()
