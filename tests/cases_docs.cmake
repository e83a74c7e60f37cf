# The docs against the program: the defaults README.md and docs/*.md state
# are the ones --help prints (tests/docs_defaults.js).
add_test(NAME docs::defaults COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/docs_defaults.js $<TARGET_FILE:texres_cli>
  ${PROJECT_SOURCE_DIR})
