# Hostile and broken input (issue 24, docs/security.md): the table of command-line cases
# (cases.txt, one ctest test per row), the rules behind them, and the fuzzing of the parsers.
# Rows hold ';', which CMake lists would split on: only the names are taken out.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/cases.txt silo_hostile_table)
string(REGEX MATCHALL "\n[a-z0-9_]+ *\\|" silo_hostile_names "\n${silo_hostile_table}")
foreach(match IN LISTS silo_hostile_names)
  string(REGEX MATCH "[a-z0-9_]+" case "${match}")
  add_test(NAME hostile.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_hostile.sh $<TARGET_FILE:silo>
                   ${CMAKE_CURRENT_SOURCE_DIR}/cases.txt ${case})
  set_tests_properties(hostile.${case} PROPERTIES TIMEOUT 120 LABELS hostile SKIP_RETURN_CODE 77
                       ENVIRONMENT "SILO_MUTATE_HDF5_FILE=$<TARGET_FILE:mutate_hdf5_file>")
endforeach()
# Rewrites one object of a valid run.h5 or analysis file as a damaged or hostile file would hold it.
add_executable(mutate_hdf5_file mutate_hdf5_file.cpp)
target_include_directories(mutate_hdf5_file PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(mutate_hdf5_file PRIVATE ${HDF5_C_LIBRARIES})
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cases.txt)

silo_add_test(test_input_rules test_input_rules.cpp)
target_link_libraries(test_input_rules PRIVATE silo_campaign)

silo_add_test(test_fuzz_inputs test_fuzz_inputs.cpp)
target_link_libraries(test_fuzz_inputs PRIVATE silo_campaign)
target_compile_definitions(test_fuzz_inputs PRIVATE SILO_BINARY="$<TARGET_FILE:silo>")
add_dependencies(test_fuzz_inputs silo)

# Run files and packs read back from disk, mutated (issue 41).
silo_add_test(test_fuzz_files test_fuzz_files.cpp)
target_link_libraries(test_fuzz_files PRIVATE silo_campaign)

# The analysis files read back from disk, each damaged one way (issue 41).
silo_add_test(test_analysis_files test_analysis_files.cpp)
target_link_libraries(test_analysis_files PRIVATE silo_reports)
target_compile_definitions(test_analysis_files PRIVATE MUTATE_HDF5_FILE="$<TARGET_FILE:mutate_hdf5_file>")
add_dependencies(test_analysis_files mutate_hdf5_file)
