silo_add_test(test_lammps_data test_lammps_data.cpp)
target_link_libraries(test_lammps_data PRIVATE silo_engine silo_process)
target_compile_definitions(test_lammps_data PRIVATE SILO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SILO_EXE="$<TARGET_FILE:silo>")
add_dependencies(test_lammps_data silo)
