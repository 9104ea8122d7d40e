# The mrnav command-line program (build/bin/mrnav) and small example programs.
file(GLOB MRNAV_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mrnav/*.cpp)
add_executable(mrnav_cli ${MRNAV_CLI_SOURCES})
set_target_properties(mrnav_cli PROPERTIES OUTPUT_NAME mrnav)
target_link_libraries(mrnav_cli PRIVATE mrnav::sim CLI11::CLI11 nlohmann_json::nlohmann_json mrnav_build_flags)
install(TARGETS mrnav_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Pictures, replay and plots (cairo): every mrnav program has them (`mrnav run --out` draws render.png).
include(${CMAKE_CURRENT_SOURCE_DIR}/mrnav/render.cmake)
