# An outside project using an installed mrnav through find_package (built in CI against the
# installed package: cmake -S examples/find_package_example -B build-ex -DCMAKE_PREFIX_PATH=<prefix>).
cmake_minimum_required(VERSION 3.16)
project(mrnav_find_package_example CXX)
find_package(mrnav 0.1 REQUIRED)
add_executable(hello_mrnav main.cpp)
target_link_libraries(hello_mrnav PRIVATE mrnav::mrnav mrnav::sim)
