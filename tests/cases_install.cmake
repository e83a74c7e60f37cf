# The installed package, used as a user would (tests/install_example.sh).
if(TEXRES_SANITIZE)
  set(TEXRES_EXAMPLE_FLAGS "-fsanitize=address,undefined")
endif()
add_test(NAME install::example COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_example.sh
  ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_C_COMPILER} "${TEXRES_EXAMPLE_FLAGS}")
set_tests_properties(install::example PROPERTIES TIMEOUT 300
  ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache;ASAN_OPTIONS=detect_leaks=0")
