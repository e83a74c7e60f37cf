# One program per module; each case is its own ctest test named module::case.
function(texres_test module)
  add_executable(test_${module} test_${module}.c ${TEXRES_TEST_EXTRA_${module}})
  target_compile_options(test_${module} PRIVATE ${TEXRES_WARNINGS})
  # TEXRES_TEST_WITH_<NAME> 0/1: what the build has, for the cases that need it
  target_compile_definitions(test_${module} PRIVATE TEXRES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TEXRES_CLI="$<TARGET_FILE:texres_cli>" TEXRES_TEST_WITH_WEBP=$<BOOL:${TEXRES_WITH_WEBP}>
    TEXRES_TEST_WITH_OPENEXR=$<BOOL:${TEXRES_WITH_OPENEXR}> TEXRES_TEST_WITH_ASSIMP=$<BOOL:${TEXRES_WITH_ASSIMP}>)
  target_include_directories(test_${module} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(test_${module} PRIVATE texres)
  # every case the program has must be a ctest test: one left out of the list never runs
  file(STRINGS test_${module}.c lines REGEX "TEST_CASE\\([a-z_0-9]+\\)")
  string(REGEX MATCHALL "TEST_CASE\\([a-z_0-9]+\\)" cases "${lines}")
  foreach(c ${cases})
    string(REGEX REPLACE "TEST_CASE\\(([a-z_0-9]+)\\)" "\\1" c "${c}")
    if(NOT c IN_LIST ARGN)
      message(FATAL_ERROR "tests/test_${module}.c: case ${c} is not in tests/cases_${module}.cmake")
    endif()
  endforeach()
  foreach(c ${ARGN})
    add_test(NAME ${module}::${c} COMMAND test_${module} ${c})
    # the content-analysis cache of the runs stays in the build folder, not the user's
    # exit 77: skipped, the case says why (SKIP_UNLESS in harness.h)
    set_tests_properties(${module}::${c} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
      ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache")
  endforeach()
endfunction()

file(GLOB TEXRES_TEST_MODULES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cases_*.cmake)
foreach(f ${TEXRES_TEST_MODULES})
  include(${f})
endforeach()
