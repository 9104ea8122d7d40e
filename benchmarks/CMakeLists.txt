# Google Benchmark programs: every benchmarks/*_bench.cpp becomes build/bin/<name>.
find_package(benchmark REQUIRED)
file(GLOB MRNAV_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${MRNAV_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mrnav::mrnav mrnav::sim benchmark::benchmark mrnav_build_flags)
  target_compile_definitions(${name} PRIVATE MRNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
