# The shared checks (validation/): their row logic, that each can fail, the whole-run checks,
# and `silo selftest` itself as CI runs it (the CPU; the cuda variant skips where no GPU is).
silo_add_test(test_check_rows test_check_rows.cpp)
target_link_libraries(test_check_rows PRIVATE silo_validation)
silo_add_test(test_checks_can_fail test_checks_can_fail.cpp)
target_link_libraries(test_checks_can_fail PRIVATE silo_validation)
silo_add_test(test_discharge_checks test_discharge_checks.cpp)
target_link_libraries(test_discharge_checks PRIVATE silo_validation)

# Alone (RUN_SERIAL): the command compares one CPU thread with two, which on cores shared with
# other tests wait for each other at every step; alone it takes about ten seconds on two cores.
add_test(NAME selftest.cpu COMMAND $<TARGET_FILE:silo> selftest --backend cpu)
set_tests_properties(selftest.cpu PROPERTIES TIMEOUT 120 LABELS selftest RUN_SERIAL TRUE)
# Without a GPU (or a CUDA build) the command says the backend is not available: a skip.
add_test(NAME selftest.cuda COMMAND $<TARGET_FILE:silo> selftest --backend cuda)
set_tests_properties(selftest.cuda PROPERTIES TIMEOUT 120 LABELS selftest RUN_SERIAL TRUE
                     SKIP_REGULAR_EXPRESSION "--backend cuda is not available")
foreach(case bad_backend bad_device extra_argument)
  add_test(NAME selftest.cli.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_selftest_cli.sh $<TARGET_FILE:silo> ${case})
  set_tests_properties(selftest.cli.${case} PROPERTIES TIMEOUT 30 LABELS selftest)
endforeach()
