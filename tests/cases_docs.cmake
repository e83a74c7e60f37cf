# The docs against the program: the defaults README.md and docs/*.md state
# are the ones --help prints (tests/docs_defaults.js).
add_test(NAME docs::defaults COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/docs_defaults.js $<TARGET_FILE:texres_cli>
  ${PROJECT_SOURCE_DIR})
# README.md's and docs/*.md's program output is written by
# scripts/doc_samples.sh; a stale block fails. Not under the sanitizers: it
# checks text, and its estimate runs long there.
if(NOT TEXRES_SANITIZE)
  add_test(NAME docs::samples COMMAND sh ${PROJECT_SOURCE_DIR}/scripts/doc_samples.sh $<TARGET_FILE:texres_cli> --check)
  set_tests_properties(docs::samples PROPERTIES TIMEOUT 300)
endif()
