# The JSON outputs against their schemas (docs/schema; tests/report_schemas.sh).
add_test(NAME report::schemas COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/report_schemas.sh $<TARGET_FILE:texres_cli>
  ${PROJECT_SOURCE_DIR})
set_tests_properties(report::schemas PROPERTIES TIMEOUT 300 ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache")
# docs/report.md is written from the schemas; stale is a failure.
add_test(NAME report::doc COMMAND node ${PROJECT_SOURCE_DIR}/scripts/report_doc.js --check)
