# The format check (scripts/check_format.sh): the tree's sources, and the check itself refusing
# a file that is not formatted. 77: no clang-format of the list's version here.
add_test(NAME format_check COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
add_test(NAME format_check_refuses
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_check_format.sh ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
set_tests_properties(format_check format_check_refuses PROPERTIES SKIP_RETURN_CODE 77)
