# Benchmarks: built with the project, run by hand (make bench), outside ctest.
file(GLOB TEXRES_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
foreach(src ${TEXRES_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name}_bench ${src})
  set_target_properties(${name}_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  target_compile_options(${name}_bench PRIVATE ${TEXRES_WARNINGS})
  target_link_libraries(${name}_bench PRIVATE texres)
endforeach()
# The bare-Embree baseline reads the loaded scene's meshes and calls Embree itself.
target_include_directories(embree_bare_bench PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(embree_bare_bench PRIVATE embree)
