# Command-line tests: each case of test_cli.sh is one ctest test running the built `silo`.
set(SILO_CLI_CASES
  version
  help
  unknown_key
  unknown_top_key
  wrong_type
  wrong_type_number
  negative_orifice
  zero_orifice
  orifice_wider_than_silo
  silo_diameter_not_positive
  malformed_json
  missing_initial_state
  initial_state_not_found
  initial_state_mismatch
  simulate_fill
  halt_resume_refuse)
foreach(case IN LISTS SILO_CLI_CASES)
  add_test(NAME cli.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:silo> ${case})
  set_tests_properties(cli.${case} PROPERTIES TIMEOUT 120 LABELS cli)
endforeach()
