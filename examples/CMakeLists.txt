# Builds examples/estimate.c against an installed texres:
#   cmake -S examples -B build-example -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.20)
project(texres_example LANGUAGES C)
find_package(texres 0.1 REQUIRED)
add_executable(estimate estimate.c)
target_link_libraries(estimate PRIVATE texres::texres)
